//! What both dynamics benches share: the A1, random states, and the timing harness.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::{SVector, UnitQuaternion, Vector3};
use robot_model::{RobotModel, RobotState};

pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The A1 from robots/, or the process exits with the load error.
pub fn a1() -> (PathBuf, RobotModel) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../robots/a1.urdf");
    match RobotModel::from_urdf_file(&path) {
        Ok(m) => (path, m),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}

/// `n` random states around the standing pose, anywhere and in any attitude.
pub fn random_states(rng: &mut Rng, n: usize) -> Vec<RobotState> {
    (0..n)
        .map(|_| RobotState {
            base_pos: Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0)),
            base_quat: UnitQuaternion::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            ),
            base_lin_vel: Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0)),
            base_ang_vel: Vector3::from_fn(|_, _| rng.uniform(-2.0, 2.0)),
            q: SVector::from_fn(|j, _| [0.0, 0.9, -1.8][j % 3] + rng.uniform(-0.3, 0.3)),
            qd: SVector::from_fn(|_, _| rng.uniform(-5.0, 5.0)),
        })
        .collect()
}

/// Optional filter: `cargo bench -p robot_model --bench dynamics -- ABA` runs only the
/// benchmarks whose name contains "ABA".
fn selected(name: &str) -> bool {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()))
}

/// Prints the median over 15 batches of the mean time per call of `f` in a batch of
/// `per_batch` calls, after one warm-up batch.
pub fn time<F: FnMut(usize) -> f64>(name: &str, per_batch: usize, mut f: F) {
    if !selected(name) {
        return;
    }
    let mut sink = 0.0;
    for i in 0..per_batch {
        sink += f(i); // warm-up
    }
    let mut samples: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for i in 0..per_batch {
                sink += f(i);
            }
            t.elapsed().as_secs_f64() / per_batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    black_box(sink);
    println!(
        "{name:<44} median {:>7.3} us   (min {:.3}, max {:.3})",
        samples[7] * 1e6,
        samples[0] * 1e6,
        samples[14] * 1e6
    );
}
