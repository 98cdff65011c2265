//! Energy (and momentum) conservation of the free-floating robot: no gravity, damping, contact
//! or torque, RK4 at a fixed step.

mod common;

use common::load;
use nalgebra::{SVector, UnitQuaternion, Vector3};
use robot_model::{ExternalForces, RobotState};

/// Small deterministic generator (xorshift) so the test needs no rand crate.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

const DT: f64 = 1e-3;
const DURATION: f64 = 10.0;

fn run(robot: &str, seed: u64) {
    let mut model = load(robot);
    model.set_gravity(Vector3::zeros());
    let mut rng = Rng(seed);
    let mut s = RobotState {
        base_pos: Vector3::new(0.0, 0.0, 0.3),
        base_quat: UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7),
        base_lin_vel: Vector3::from_fn(|_, _| rng.uniform(-0.5, 0.5)),
        base_ang_vel: Vector3::from_fn(|_, _| rng.uniform(-2.0, 2.0)),
        q: SVector::from_fn(|j, _| [0.0, 0.8, -1.6][j % 3] + rng.uniform(-0.2, 0.2)),
        qd: SVector::from_fn(|_, _| rng.uniform(-5.0, 5.0)),
    };
    let e0 = model.kinetic_energy(&s);
    let h0 = model.centroidal_momentum(&s);
    let tau = SVector::zeros();
    let steps = (DURATION / DT).round() as usize;
    let mut worst = 0.0f64;
    for _ in 0..steps {
        s = model.step_rk4(&s, &tau, &ExternalForces::NONE, DT);
        worst = worst.max((model.kinetic_energy(&s) - e0).abs() / e0);
    }
    let h = model.centroidal_momentum(&s);
    eprintln!(
        "{robot}: E0 {e0:.4} J, max relative energy drift over {DURATION} s at dt {DT}: {worst:.2e}, \
         momentum drift lin {:.1e} ang {:.1e}",
        (h.linear - h0.linear).norm(),
        (h.angular - h0.angular).norm()
    );
    assert!(
        worst < 1e-6,
        "{robot}: relative kinetic energy drift {worst:e}"
    );
    assert!((h.linear - h0.linear).norm() < 1e-8 * h0.linear.norm().max(1.0));
    assert!((h.angular - h0.angular).norm() < 1e-8 * h0.angular.norm().max(1.0));
}

#[test]
fn a1_kinetic_energy_is_conserved() {
    run("a1", 0x9e3779b97f4a7c15);
}

#[test]
fn paper_b_kinetic_energy_is_conserved() {
    run("paper-b", 0x2545f4914f6cdd1d);
}
