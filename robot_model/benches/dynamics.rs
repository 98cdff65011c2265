//! Timing of the dynamics on the A1 (plain std::time harness).
//!
//!     cargo bench -p robot_model --bench dynamics
//!
//! Each figure is the median over 15 batches of the mean time per call in a batch, cycling
//! through 64 pre-generated random states (so branch predictors see varied inputs).

mod common;

use std::hint::black_box;

use common::{Rng, a1, random_states, time};
use nalgebra::{SVector, Vector3};
use robot_model::{Acceleration, BodyId, ExternalForces, Leg, RobotState};

fn main() {
    let (path, model) = a1();
    let mut rng = Rng(0x5eed);
    let states: Vec<RobotState> = random_states(&mut rng, 64);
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
