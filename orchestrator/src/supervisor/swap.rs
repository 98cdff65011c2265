//! Live controller swaps: the `kennel swap` requests and the graph's `[[swap]]` entries.

use anyhow::{Result, anyhow, bail};
use kennel_runtime::ClockMode;
use shared_types::{ALL_NODES, ControlCommand, NodeState};
use std::time::{Duration, Instant};

use super::{RunEnd, STOP_GRACE, Supervisor, controller_instance};
use crate::{launch, request};

/// How a swap ended, short of an error that ends the run.
pub(super) enum SwapOutcome {
    /// The new process drives the robot; the report gives the swap's timing.
    Active(String),
    /// The run ended (its duration, or a Ctrl-C) during the shadow: the old controller still
    /// drives, to the end.
    Abandoned(RunEnd),
    /// Refused before anything was launched, or given up before the switch-over with the new
    /// process removed: the old controller drives on. For a requested swap that another
    /// node's death stopped, the death is then handled as at any time (its restart policy, or
    /// the run's end); a graph's scheduled swap that fails ends the run. The reason.
    Failed(String),
}

/// What an abandoned swap says, on stderr and to the `kennel swap` that asked for it.
pub(super) fn abandoned(swap: &crate::graph::Swap, end: RunEnd) -> String {
    format!(
        "swap of '{}' to {} abandoned: the run {} during its shadow; the old controller drove \
         to the end",
        swap.node,
        swap.to,
        match end {
            RunEnd::Finished => "ended",
            RunEnd::Interrupted => "was interrupted",
        }
    )
}

impl Supervisor {
    /// Performs the `kennel swap` requests filed in the run directory. A request that cannot
    /// be done (lockstep, unknown node, a variant that would not start, a new process that
    /// fails in its shadow) is answered with the reason and the run goes on; an error of the
    /// run during the swap (a node failed, the old controller would not stop) ends it.
    pub(super) fn serve_swap_requests(&mut self) -> Result<()> {
        for path in request::pending(&self.run.path, request::SWAP) {
            let swap = match crate::swap_request::take(&path) {
                Ok(swap) => swap,
                Err(e) => {
                    request::answer(&path, Err(format!("{e:#}")));
                    continue;
                }
            };
            let refusal = if self.graph.graph.clock != ClockMode::Realtime {
                Some("swaps need clock = \"realtime\": in lockstep a new process cannot join a running tick".to_string())
            } else if !self
                .processes
                .iter()
                .any(|p| p.name() == swap.node && p.node.spec.kind.as_deref() == Some("controller"))
            {
                Some(format!("no controller node named '{}'", swap.node))
            } else {
                None
            };
            let refusal = refusal.or_else(|| {
                let left = self
                    .run_deadline?
                    .saturating_duration_since(Instant::now())
                    .as_secs_f64();
                (swap.shadow_s >= left).then(|| {
                    format!(
                        "a shadow of {} s outlasts the run, which ends in {left:.1} s",
                        swap.shadow_s
                    )
                })
            });
            if let Some(reason) = refusal {
                request::answer(&path, Err(reason));
                continue;
            }
            match self.swap(&swap) {
                Ok(SwapOutcome::Active(report)) => request::answer(&path, Ok(report)),
                Ok(SwapOutcome::Abandoned(end)) => {
                    errln!("kennel: {}", abandoned(&swap, end));
                    request::answer(&path, Err(abandoned(&swap, end)));
                }
                Ok(SwapOutcome::Failed(reason)) => {
                    errln!("kennel: {reason}");
                    request::answer(&path, Err(reason));
                }
                // The run fails (a node failed, the old controller would not stop): the
                // request is answered so first.
                Err(e) => {
                    request::answer(&path, Err(format!("{e:#}")));
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// A live controller swap: a new process of the node with the new variant takes over the
    /// running one's state, runs in shadow, becomes the plant's command source at a tick
    /// boundary (Activate), and the old process is stopped. Every step is on the control topic,
    /// so the recording has it. The caller says what an abandoned swap means: a requested one
    /// is answered, a scheduled one the run's end cut off fails the run.
    pub(super) fn swap(&mut self, swap: &crate::graph::Swap) -> Result<SwapOutcome> {
        let failed = |reason: String| Ok(SwapOutcome::Failed(reason));
        let began = kennel_runtime::monotonic_ns();
        // Requests and graphs bound the shadow; should one slip through, the swap is refused
        // before anything is launched rather than ending the run on a panic.
        let Ok(shadow) = Duration::try_from_secs_f64(swap.shadow_s) else {
            return failed(format!(
                "swap of '{}': a shadow of {} s is not one a swap can have",
                swap.node, swap.shadow_s
            ));
        };
        // The running process of that node: its newest (a node may have been swapped before).
        let Some(old) = self.running_process_of(&swap.node) else {
            return failed(format!("swap of '{}': the node is not running", swap.node));
        };
        let old_instance = controller_instance(&self.processes[old].node.spec.params);
        let new_instance = old_instance + 1;
        let mut node = self.processes[old].node.clone();
        node.index = self.processes.len() as u32;
        let params = &mut node.spec.params;
        params.insert("variant".into(), toml::Value::String(swap.to.clone()));
        // A variant that would not start is refused before anything is launched.
        let built = match crate::node_check::check_controller(params) {
            Ok(built) => built,
            Err(e) => return failed(format!("swap of '{}' to \"{}\": {e}", swap.node, swap.to)),
        };
        // So is one that would run as something else (terrain-vmc without a terrain node).
        let who = format!("swap of '{}' to \"{}\": the variant", swap.node, swap.to);
        if let Some(reason) = self.graph.unpublished_input(&who, &built.waits_for()) {
            return failed(reason);
        }
        params.insert("instance".into(), toml::Value::Integer(new_instance as i64));
        params.insert(
            "takeover_from".into(),
            toml::Value::Integer(old_instance as i64),
        );
        let process = match launch::spawn(&self.graph, &node, &self.run.id, &self.run.path) {
            Ok(process) => process,
            Err(e) => return failed(format!("swap of '{}' to {}: {e:#}", swap.node, swap.to)),
        };
        self.processes.push(process);
        self.statuses.push(None);
        self.restarts.push(0);
        let new = self.processes.len() - 1;
        if let Err(e) = self.start_swapped_in(new) {
            self.drop_swapped_in();
            return failed(format!("swap of '{}' to {}: {e:#}", swap.node, swap.to));
        }
        let started = kennel_runtime::monotonic_ns();
        // Elapsed time against the shadow, not a sum that a long shadow could overflow.
        let shadow_start = Instant::now();
        let mut next_request_poll = Instant::now();
        while shadow_start.elapsed() < shadow {
            self.drain_statuses()?;
            // Operator commands reach both processes during the shadow; another swap request
            // waits for this one to end.
            if Instant::now() >= next_request_poll {
                next_request_poll = Instant::now() + super::REQUEST_POLL;
                self.serve_command_requests()?;
            }
            // The new process failing in shadow fails the swap, not the run: the old controller
            // still drives the robot.
            let new_failed =
                self.statuses[new].is_some_and(|s| s.state == NodeState::Failed as u32);
            if new_failed || self.processes[new].poll_exit().is_some() {
                let output = self.processes[new].last_output();
                let how = self.processes[new]
                    .poll_exit()
                    .map_or("failed in its shadow".to_string(), |exit| {
                        format!("exited in its shadow ({exit})")
                    });
                self.drop_swapped_in();
                return failed(format!(
                    "swap of '{}' to {}: the new controller {how}:\n  {output}",
                    swap.node, swap.to
                ));
            }
            // Another node's death gives the swap up, with the new process removed, before
            // the death is handled (its restart policy, or the run's end) as at any time: a
            // restart in the middle of a hand-over would start a third controller, and a
            // swap left half-done left its new process running beside the old one.
            if let Some((dead, exit)) = self.died_during_shadow(new) {
                let output = self.processes[dead].last_output();
                let name = self.processes[dead].name().to_string();
                self.drop_swapped_in();
                return failed(format!(
                    "swap of '{}' to {} given up: node '{name}' exited during its shadow \
                     ({exit}); the new controller was removed:\n  {output}",
                    swap.node, swap.to
                ));
            }
            let end = match self.tend_in_shadow() {
                Ok(end) => end,
                Err(e) => {
                    self.drop_swapped_in();
                    return Err(e);
                }
            };
            if let Some(end) = end {
                self.drop_swapped_in();
                return Ok(SwapOutcome::Abandoned(end));
            }
            if let Err(e) = self.wait_for_status() {
                self.drop_swapped_in();
                return Err(e);
            }
        }
        // Every node with an instance-selected input switches at its next tick boundary.
        self.send_argument(ControlCommand::Activate, ALL_NODES, new_instance)?;
        self.active_instance = new_instance;
        let activated = kennel_runtime::monotonic_ns();
        let old_index = self.processes[old].node.index;
        self.send(ControlCommand::Stop, old_index)?;
        if !self.wait_exit(old, STOP_GRACE) {
            bail!("swap of '{}': the old controller did not stop", swap.node);
        }
        let report = format!(
            "kennel: swap '{}' -> {} (instance {new_instance}): launched and started in {:.1} ms, \
             shadow {:.0} ms, active at {}, old instance {old_instance} stopped",
            swap.node,
            swap.to,
            (started - began) as f64 * 1e-6,
            (activated - started) as f64 * 1e-6,
            self.run_time(activated),
        );
        errln!("{report}");
        Ok(SwapOutcome::Active(report))
    }

    /// A node other than the swap's new process `new` that has exited, short of a controller
    /// a swap retired (stopped, exit 0): its index and exit.
    fn died_during_shadow(&mut self, new: usize) -> Option<(usize, std::process::ExitStatus)> {
        (0..self.processes.len())
            .filter(|&i| i != new)
            .find_map(|i| {
                let retired =
                    self.statuses[i].is_some_and(|s| s.state == NodeState::Stopped as u32);
                let exit = self.processes[i].poll_exit()?;
                (!(retired && exit.success())).then_some((i, exit))
            })
    }

    /// Removes the process just launched for a swap that failed before its switch-over: the
    /// old controller still drives the robot, and the run goes on.
    fn drop_swapped_in(&mut self) {
        let mut failed = self.processes.pop().expect("a swapped-in process");
        if failed.poll_exit().is_none() {
            let _ = failed.child.kill();
            let _ = failed.child.wait();
        }
        self.statuses.pop();
        self.restarts.pop();
        kennel_runtime::remove_run_resources(&self.run.id);
    }

    /// Brings a swapped-in controller up to running (it takes over once it steps).
    fn start_swapped_in(&mut self, i: usize) -> Result<()> {
        self.wait_node_ready(i)?;
        kennel_runtime::restrict_run_files(&self.run.id)?;
        let index = self.processes[i].node.index;
        self.connect(index)?;
        self.send(ControlCommand::Start, index)?;
        // A replacement walks what the operator last asked of the node, not its parameters.
        if let Some(command) = self.commanded.get(self.processes[i].name()).copied() {
            self.publish_motion(command, index)
                .map_err(|e| anyhow!(e))?;
        }
        Ok(())
    }
}
