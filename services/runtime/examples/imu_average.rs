//! A user's own node in ten lines of logic: it subscribes to the plant's sensor samples at its
//! own rate, keeps the running mean of the accelerometer over every reading (also those that
//! arrive between its steps), and prints it when the run ends.
//! Put it into a graph as an external command:
//!
//! ```toml
//! [[node]]
//! name = "imu-average"
//! command = ["target/debug/examples/imu_average"]
//! rate_hz = 100.0
//! ```

use kennel_runtime::{InputHandle, Lag, Node, StepContext, Task, TaskError};
use shared_types::{SensorSample, topics};

kennel_runtime::count_allocations!();

struct ImuAverage {
    sensor: InputHandle<SensorSample>,
    sum: [f64; 3],
    count: u64,
}

impl Task for ImuAverage {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        for sample in ctx.inputs_this_step(&self.sensor) {
            for (sum, value) in self.sum.iter_mut().zip(sample.imu_specific_force) {
                *sum += value;
            }
            self.count += 1;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), TaskError> {
        let n = self.count.max(1) as f64;
        println!(
            "mean specific force over {} samples: [{:.3}, {:.3}, {:.3}] m/s^2",
            self.count,
            self.sum[0] / n,
            self.sum[1] / n,
            self.sum[2] / n
        );
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<(), kennel_runtime::RuntimeError> {
    let mut node = Node::from_env()?;
    let sensor = node.input_every_sample(topics::SENSOR, Lag::SameTick)?;
    node.run(ImuAverage {
        sensor,
        sum: [0.0; 3],
        count: 0,
    })
}
