//! Watches the plant's ground truth and prints, when the run ends, how far the trunk went and
//! how close it came to falling: the distance along x, the lowest trunk height above the
//! terrain, and the largest roll and pitch. Tests use it to judge a walk without a recorder.
//!
//! ```toml
//! [[node]]
//! name = "monitor"
//! command = ["target/debug/examples/truth_monitor"]
//! rate_hz = 100.0
//! ```

use kennel_runtime::{InputHandle, Lag, Node, StepContext, Task, TaskError};
use shared_types::{GroundTruth, topics};

kennel_runtime::count_allocations!();

struct Monitor {
    truth: InputHandle<GroundTruth>,
    start_x: Option<f64>,
    last_x: f64,
    min_height: f64,
    max_roll: f64,
    max_pitch: f64,
}

/// Roll and pitch (ZYX Euler) of a `[w, x, y, z]` quaternion.
fn roll_pitch(q: [f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

impl Task for Monitor {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let Some(t) = ctx.input(&self.truth) else {
            return Ok(());
        };
        let x = t.base_position[0];
        self.start_x.get_or_insert(x);
        self.last_x = x;
        self.min_height = self.min_height.min(t.base_position[2] - t.terrain_height);
        let (roll, pitch) = roll_pitch(t.base_orientation);
        self.max_roll = self.max_roll.max(roll.abs());
        self.max_pitch = self.max_pitch.max(pitch.abs());
        Ok(())
    }

    fn finish(&mut self) -> Result<(), TaskError> {
        println!(
            "truth distance={:.4} min_height={:.4} max_roll={:.4} max_pitch={:.4}",
            self.last_x - self.start_x.unwrap_or(self.last_x),
            self.min_height,
            self.max_roll,
            self.max_pitch
        );
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<(), kennel_runtime::RuntimeError> {
    let mut node = Node::from_env()?;
    let truth = node.input(topics::GROUND_TRUTH, Lag::SameTick)?;
    node.run(Monitor {
        truth,
        start_x: None,
        last_x: 0.0,
        min_height: f64::INFINITY,
        max_roll: 0.0,
        max_pitch: 0.0,
    })
}
