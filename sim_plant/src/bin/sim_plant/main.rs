//! The plant node: steps the simulated robot once per tick under the active controller's
//! command and publishes what its sensors see (and, for evaluation only, the ground truth).

use anyhow::{Context, Result};
use kennel_runtime::{
    ClockMode, InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError,
};
use shared_types::{GroundTruth, JointCommand, SensorSample, topics};
use sim_plant::node_params::PlantParams;
use sim_plant::walk_log::{self, WalkLog};
use sim_plant::{Plant, wire};

kennel_runtime::count_allocations!();

struct PlantTask {
    plant: Plant,
    clock: ClockMode,
    /// Realtime: a command older than this (wall time since publication) is stale, ns.
    command_deadline_ns: u64,
    command: Option<InputHandle<JointCommand>>,
    sensor: OutputHandle<SensorSample>,
    ground_truth: OutputHandle<GroundTruth>,
    walk: WalkLog,
    /// Where the walk report goes at the end (None: no run directory to put it in).
    walk_report: Option<std::path::PathBuf>,
}

impl PlantTask {
    /// The command to apply over the tick that ends now, if there is a valid one, with its
    /// trace (controller seq, wall time the plant took it).
    fn command(
        &self,
        ctx: &StepContext<'_>,
    ) -> Option<(sim_plant::Actuation, wire::AppliedCommand)> {
        let handle = self.command.as_ref()?;
        // Only the active controller instance's commands reach here (input_of_instance).
        let command = ctx.input(handle)?;
        match self.clock {
            // Lockstep: the runtime delivered the command of the previous tick.
            ClockMode::Lockstep => {}
            ClockMode::Realtime => {
                let age =
                    kennel_runtime::monotonic_ns().saturating_sub(command.header.publish_wall_ns);
                if age > self.command_deadline_ns {
                    return None;
                }
            }
        }
        let trace = wire::AppliedCommand {
            seq: command.header.seq,
            received_wall_ns: ctx.input_received_wall_ns(handle),
        };
        Some((wire::actuation(command), trace))
    }
}

impl Task for PlantTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        // Tick 0 publishes the initial state; every later tick first integrates the last one.
        let mut applied = wire::AppliedCommand::NONE;
        if ctx.step_index() > 0 {
            let command = self.command(ctx);
            self.plant
                .advance(command.as_ref().map(|(actuation, _)| actuation));
            if let Some((_, trace)) = command {
                applied = trace;
            }
            if !self.plant.is_finite() {
                return Err(TaskError::Other(format!(
                    "the simulation diverged at t = {:.4} s: its state is no longer finite \
                     (a gain or a contact or end-stop stiffness beyond what the physics step \
                     can integrate)",
                    self.plant.time(),
                )));
            }
        }
        let output = self.plant.sense();
        ctx.publish(&self.sensor, wire::sensor_sample(&output))?;
        let truth = wire::ground_truth(&self.plant, applied);
        self.walk.observe(self.plant.time(), &truth);
        ctx.publish(&self.ground_truth, truth)
    }

    /// The run's log says how the walk went, and kennel's summary gets it as a report.
    fn finish(&mut self) -> Result<(), TaskError> {
        eprintln!("plant: {}", self.walk);
        if let (Some(path), Some(report)) = (&self.walk_report, self.walk.report()) {
            let written = serde_json::to_string(&report)
                .map_err(std::io::Error::other)
                .and_then(|text| std::fs::write(path, text));
            if let Err(e) = written {
                eprintln!(
                    "plant: cannot write the walk report {}: {e}",
                    path.display()
                );
            }
        }
        Ok(())
    }

    fn rejected_inputs(&self) -> u64 {
        self.plant.rejected_commands()
    }

    fn fault_events(&self) -> u64 {
        self.plant.safe_mode_events()
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<()> {
    let mut node = Node::from_env()?;
    let params: PlantParams = node.params()?;
    let config = node.config().clone();
    let plant = params
        .build(1.0 / config.plant_rate_hz, config.seed)
        .with_context(|| format!("node '{}': invalid plant parameters", config.node_name))?;
    let command = if params.expect_command {
        // The plant accepts commands only from the active controller instance; a swap's
        // Activate moves it to the new one at a tick boundary.
        Some(node.input_of_instance(
            topics::JOINT_COMMAND,
            Lag::Ticks(1),
            |c: &JointCommand| c.controller_instance,
            params.active_instance,
        )?)
    } else {
        None
    };
    let task = PlantTask {
        plant,
        clock: config.clock,
        command_deadline_ns: (params.command_deadline_s * 1e9) as u64,
        command,
        sensor: node.output(topics::SENSOR)?,
        ground_truth: node.output(topics::GROUND_TRUTH)?,
        walk: WalkLog::default(),
        // Beside the node's config, in the run's directory (where kennel looks for it).
        walk_report: std::env::var_os(kennel_runtime::CONFIG_ENV)
            .and_then(|config| Some(std::path::PathBuf::from(config).parent()?.to_path_buf()))
            .map(|dir| walk_log::report_file(&dir, &config.node_name)),
    };
    node.run(task)?;
    Ok(())
}
