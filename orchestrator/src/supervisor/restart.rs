//! Restart policies: a dead node is launched again and resumes from its predecessor's last
//! state (an estimator from its last estimate, a controller from its last walking gait).

use anyhow::{Context, Result, anyhow, bail};
use controller::resume::{ControllerResume, RESUME_PARAM};
use estimator::{RESUME_PARAM_PATH, ResumeState};
use shared_types::{ControlCommand, NodeState};
use std::time::Duration;

use super::{Supervisor, controller_instance};
use crate::graph::{CONTROLLER_KIND, ESTIMATOR_KIND, ResolvedNode};
use crate::launch;

impl Supervisor {
    /// Restarts every dead node whose policy allows it; the others are left to `check_exits`.
    pub(super) fn restart_dead_nodes(&mut self) -> Result<()> {
        for i in 0..self.processes.len() {
            let Some(exit) = self.processes[i].poll_exit() else {
                continue;
            };
            let Some(policy) = self.processes[i].node.spec.restart else {
                continue;
            };
            // A controller retired by a swap stopped on purpose.
            let stopped = self.statuses[i].is_some_and(|s| s.state == NodeState::Stopped as u32);
            if stopped && exit.success() {
                continue;
            }
            let detected_ns = kennel_runtime::monotonic_ns();
            let name = self.processes[i].name().to_string();
            if self.restarts[i] >= policy.limit {
                bail!(
                    "node '{name}' died ({exit}) after {} restarts (restart.limit = {})",
                    self.restarts[i],
                    policy.limit
                );
            }
            self.restarts[i] += 1;
            errln!(
                "kennel: node '{name}' died ({exit}); detected at {}; restarting ({}/{})",
                self.run_time(detected_ns),
                self.restarts[i],
                policy.limit
            );
            // The dead process's ports still count against the services' limits: remove them.
            kennel_runtime::remove_run_resources(&self.run.id);
            std::thread::sleep(Duration::from_secs_f64(policy.backoff_s));
            let mut node = self.processes[i].node.clone();
            self.keep_last_states()?;
            self.hand_over_last_state(&mut node)?;
            self.statuses[i] = None;
            self.processes[i] = launch::spawn(&self.graph, &node, &self.run.id, &self.run.path)?;
            self.wait_node_ready(i)?;
            self.connect(node.index)?;
            self.send(ControlCommand::Start, node.index)?;
            // A node that selects by controller instance starts on the first one; after a
            // swap the robot walks on another.
            if self.active_instance != 1 {
                self.send_argument(ControlCommand::Activate, node.index, self.active_instance)?;
            }
            errln!(
                "kennel: node '{name}' restarted and running {:.1} ms after its death was detected",
                (kennel_runtime::monotonic_ns() - detected_ns) as f64 * 1e-6
            );
        }
        Ok(())
    }

    /// Reads the estimates and diagnostics that arrived and keeps the newest of each that a
    /// successor could resume from.
    pub(super) fn keep_last_states(&mut self) -> Result<()> {
        if let Some(rx) = &self.estimate_rx {
            while let Some(e) = rx.try_receive()? {
                if let Some(state) = ResumeState::from_estimate(&e, e.header.sim_time_ns) {
                    self.last_estimate = Some(state);
                }
            }
        }
        if let Some(rx) = &self.diagnostics_rx {
            while let Some(d) = rx.try_receive()? {
                if let Some(state) = ControllerResume::from_diagnostics(&d, d.header.sim_time_ns) {
                    self.last_diagnostics = Some(state);
                }
            }
        }
        Ok(())
    }

    /// Gives a node about to be restarted its predecessor's last state: an estimator the last
    /// estimate, a controller its last walking diagnostics (if they are its own instance's).
    fn hand_over_last_state(&self, node: &mut ResolvedNode) -> Result<()> {
        let name = node.spec.name.clone();
        let params = &mut node.spec.params;
        match node.spec.kind.as_deref() {
            Some(ESTIMATOR_KIND) => {
                if let Some(state) = self.last_estimate {
                    let value = toml::Value::try_from(state).context("the last estimate")?;
                    set_param(params, &RESUME_PARAM_PATH, value)
                        .with_context(|| format!("node '{name}': params"))?;
                    errln!(
                        "kennel: node '{name}' resumes from its last estimate (t = {:.3} s)",
                        state.sim_time_ns as f64 * 1e-9
                    );
                }
            }
            Some(CONTROLLER_KIND) => {
                // Swapped in, it took over from an instance that was stopped at the switch-over
                // (restarts happen only between swaps): waiting for that one's diagnostics, it
                // would never start.
                params.remove("takeover_from");
                let instance = controller_instance(params);
                if let Some(state) = self
                    .last_diagnostics
                    .filter(|d| d.controller_instance == instance)
                {
                    let value = toml::Value::try_from(state).context("the last diagnostics")?;
                    set_param(params, &[RESUME_PARAM], value)
                        .with_context(|| format!("node '{name}': params"))?;
                    errln!(
                        "kennel: node '{name}' takes over its last gait (t = {:.3} s)",
                        state.sim_time_ns as f64 * 1e-9
                    );
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Writes `value` into `params` at `path` (nested tables), keeping what the graph set around it.
fn set_param(params: &mut toml::Table, path: &[&str], value: toml::Value) -> Result<()> {
    let (leaf, tables) = path
        .split_last()
        .ok_or_else(|| anyhow!("empty param path"))?;
    let mut table = params;
    for key in tables {
        table = table
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{key}` is not a table"))?;
    }
    table.insert(leaf.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_state_joins_the_estimators_own_init_params() {
        let mut params: toml::Table =
            toml::from_str("robot = \"a1\"\n[filter.init]\nlevel_ground = true\n").expect("toml");
        let state = ResumeState {
            sim_time_ns: 7_250_000_000,
            position: [2.3, 0.05, 0.3],
            velocity: [0.4, 0.0, 0.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity: [0.0; 3],
            accel_bias: [0.05, -0.04, 0.08],
            gyro_bias: [0.0; 3],
            covariance_diagonal: [1e-4; 15],
        };
        let value = || toml::Value::try_from(state).expect("as TOML");
        set_param(&mut params, &RESUME_PARAM_PATH, value()).expect("set");
        let init = &params["filter"]["init"];
        assert_eq!(init["level_ground"].as_bool(), Some(true));
        // What the restarted estimator reads back.
        let back: estimator::InitConfig = init.clone().try_into().expect("init config");
        assert_eq!(back.resume, Some(state));
        assert!(back.level_ground);

        let mut empty = toml::Table::new();
        set_param(&mut empty, &RESUME_PARAM_PATH, value()).expect("set");
        assert!(empty["filter"]["init"]["resume"].is_table());

        let mut wrong: toml::Table = toml::from_str("filter = 3\n").expect("toml");
        let e = set_param(&mut wrong, &RESUME_PARAM_PATH, value()).expect_err("no table");
        assert!(e.to_string().contains("`filter` is not a table"), "{e}");
    }
}
