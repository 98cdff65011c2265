//! Timing of the dynamics on the A1 (plain std::time harness).
//!
//!     cargo bench -p robot_model --bench dynamics
//!
//! Each figure is the median over 15 batches of the mean time per call in a batch, cycling
//! through 64 pre-generated random states (so branch predictors see varied inputs).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use nalgebra::{SVector, UnitQuaternion, Vector3};
use robot_model::{Acceleration, BodyId, ExternalForces, Leg, RobotModel, RobotState};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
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

fn time<F: FnMut(usize) -> f64>(name: &str, per_batch: usize, mut f: F) {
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
        "{name:<34} median {:>7.3} us   (min {:.3}, max {:.3})",
        samples[7] * 1e6,
        samples[0] * 1e6,
        samples[14] * 1e6
    );
}

fn main() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../robots/a1.urdf");
    let model = match RobotModel::from_urdf_file(&path) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut rng = Rng(0x5eed);
    let states: Vec<RobotState> = (0..64)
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
        .collect();
    let taus: Vec<SVector<f64, 12>> = (0..64)
        .map(|_| SVector::from_fn(|_, _| rng.uniform(-20.0, 20.0)))
        .collect();
    let accs: Vec<Acceleration> = states
        .iter()
        .zip(&taus)
        .map(|(s, t)| model.forward_dynamics(s, t, &ExternalForces::NONE))
        .collect();
    let mut contact = ExternalForces::NONE;
    for leg in Leg::ALL {
        contact.add_point_force(
            BodyId::foot(leg),
            Vector3::new(1.0, -2.0, 30.0),
            model.foot_position_world(&states[0], leg),
        );
    }
    let none = ExternalForces::NONE;
    let n = 20_000;
    println!(
        "robot_model dynamics on {} ({} bodies), release build:",
        path.display(),
        robot_model::BODY_COUNT
    );
    time("ABA (forward_dynamics)", n, |i| {
        let k = i % 64;
        black_box(model.forward_dynamics(black_box(&states[k]), &taus[k], &none)).qdd[11]
    });
    time("ABA + 4 foot contact forces", n, |i| {
        let k = i % 64;
        black_box(model.forward_dynamics(black_box(&states[k]), &taus[k], &contact)).qdd[11]
    });
    time("RNEA (inverse_dynamics)", n, |i| {
        let k = i % 64;
        black_box(model.inverse_dynamics(black_box(&states[k]), &accs[k], &none)).tau[11]
    });
    time("CRBA (mass_matrix 18x18)", n, |i| {
        let k = i % 64;
        black_box(model.mass_matrix(black_box(&states[k])))[(17, 17)]
    });
    time("nonlinear_effects (RNEA, a = 0)", n, |i| {
        let k = i % 64;
        black_box(model.nonlinear_effects(black_box(&states[k])))[17]
    });
    time("CRBA + Cholesky solve (M⁻¹(τ-h))", n / 2, |i| {
        let k = i % 64;
        let m = model.mass_matrix(&states[k]);
        let mut rhs = -model.nonlinear_effects(&states[k]);
        for j in 0..12 {
            rhs[6 + j] += taus[k][j];
        }
        m.cholesky().map_or(0.0, |c| black_box(c.solve(&rhs))[17])
    });
    time("4 contact Jacobians (3x18)", n, |i| {
        let k = i % 64;
        Leg::ALL
            .iter()
            .map(|&l| black_box(model.contact_jacobian(&states[k], l))[(2, 17)])
            .sum()
    });
    time("RK4 step (4 ABA)", n / 4, |i| {
        let k = i % 64;
        black_box(model.step_rk4(&states[k], &taus[k], &none, 1e-3)).q[0]
    });
    time("semi-implicit Euler step (1 ABA)", n, |i| {
        let k = i % 64;
        black_box(model.step_semi_implicit_euler(&states[k], &taus[k], &none, 1e-3)).q[0]
    });
}
