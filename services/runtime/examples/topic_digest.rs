//! Hashes every sample of the sensor, ground-truth and joint-command topics it receives, with
//! the wall-clock header fields zeroed, and prints one line per topic when the run ends. Two
//! lockstep runs of the same graph and seed must print the same digests: this is how the tests
//! check determinism across processes.
//!
//! ```toml
//! [[node]]
//! name = "digest"
//! command = ["target/debug/examples/topic_digest"]
//! rate_hz = 1000.0   # the plant's rate: every sample is seen
//! ```

use kennel_runtime::{InputHandle, Lag, Node, StepContext, Task, TaskError};
use shared_types::{
    GroundTruth, JointCommand, SensorSample, WireSample, fnv1a, layout::mix, topics,
};

kennel_runtime::count_allocations!();

struct Digest {
    sensor: InputHandle<SensorSample>,
    truth: InputHandle<GroundTruth>,
    command: InputHandle<JointCommand>,
    hashes: [u64; 3],
    counts: [u64; 3],
    last_seq: [Option<u64>; 3],
}

/// Hash of a sample's bytes with the wall times (which differ run to run) zeroed.
fn sample_hash<T: WireSample>(sample: &T) -> u64 {
    let mut copy = *sample;
    copy.clear_wall_times();
    // SAFETY: wire samples are padding-free plain numbers (checked when shared_types compiles),
    // so every byte is initialized.
    let bytes =
        unsafe { std::slice::from_raw_parts(&copy as *const T as *const u8, size_of::<T>()) };
    fnv1a(bytes)
}

impl Digest {
    fn absorb<T: WireSample>(&mut self, i: usize, sample: Option<&T>) {
        let Some(sample) = sample else { return };
        // A slower producer's sample covers several ticks: hash each sample once.
        if self.last_seq[i] == Some(sample.header().seq) {
            return;
        }
        self.last_seq[i] = Some(sample.header().seq);
        self.hashes[i] = mix(self.hashes[i], sample_hash(sample));
        self.counts[i] += 1;
    }
}

impl Task for Digest {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let (s, t, c) = (
            ctx.input(&self.sensor).copied(),
            ctx.input(&self.truth).copied(),
            ctx.input(&self.command).copied(),
        );
        self.absorb(0, s.as_ref());
        self.absorb(1, t.as_ref());
        self.absorb(2, c.as_ref());
        Ok(())
    }

    fn finish(&mut self) -> Result<(), TaskError> {
        for (i, name) in ["sensor", "ground_truth", "joint_command"]
            .iter()
            .enumerate()
        {
            println!(
                "digest {name} samples={} hash={:016x}",
                self.counts[i], self.hashes[i]
            );
        }
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<(), kennel_runtime::RuntimeError> {
    let mut node = Node::from_env()?;
    let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
    let truth = node.input(topics::GROUND_TRUTH, Lag::SameTick)?;
    // The command of tick k arrives after the plant's tick k: take the previous tick's.
    let command = node.input(topics::JOINT_COMMAND, Lag::Ticks(1))?;
    let seed = fnv1a(b"kennel digest");
    node.run(Digest {
        sensor,
        truth,
        command,
        hashes: [seed; 3],
        counts: [0; 3],
        last_seq: [None; 3],
    })
}
