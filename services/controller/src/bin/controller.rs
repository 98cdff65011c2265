//! The controller node: subscribes to what its variant needs and publishes joint commands.

use anyhow::Result;
use controller::stand::{Stand, StandParams};
use controller::variant::Variant;
use kennel_runtime::{InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError};
use serde::Deserialize;
use shared_types::{JointCommand, SensorSample, topics};

kennel_runtime::count_allocations!();

/// The node's parameters: the variant, the instance id, and one table per variant.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    variant: Variant,
    /// Id this instance stamps on its commands (the plant accepts only the active one).
    #[serde(default = "default_instance")]
    instance: u64,
    #[serde(default)]
    stand: StandParams,
}

fn default_instance() -> u64 {
    1
}

struct StandTask {
    stand: Stand,
    instance: u64,
    sensor: InputHandle<SensorSample>,
    command: OutputHandle<JointCommand>,
}

impl Task for StandTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let Some(sensor) = ctx.input(&self.sensor).copied() else {
            return Ok(());
        };
        let command = self.stand.command(ctx.sim_time(), &sensor, self.instance);
        ctx.publish(&self.command, command)
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<()> {
    let mut node = Node::from_env()?;
    let params: Params = node.params()?;
    match params.variant {
        Variant::Stand => {
            let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
            let command = node.output(topics::JOINT_COMMAND)?;
            let task = StandTask {
                stand: Stand::new(params.stand),
                instance: params.instance,
                sensor,
                command,
            };
            node.run(task)?;
        }
    }
    Ok(())
}
