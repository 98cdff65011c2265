//! The linearizations match finite differences of the nonlinear models.

use estimator::leg_odometry::{Vec12, leg_measurement};
use estimator::propagate::propagate;
use estimator::{Cov, ErrVec, ImuNoise, LegConfig, NominalState};
use nalgebra::{UnitQuaternion, Vector3};
use robot_model::Leg;

fn nominal() -> NominalState {
    NominalState {
        position: Vector3::new(0.1, -0.2, 0.3),
        velocity: Vector3::new(0.4, -0.3, 0.2),
        orientation: UnitQuaternion::from_euler_angles(0.2, -0.3, 0.5),
        accel_bias: Vector3::new(0.05, -0.04, 0.08),
        gyro_bias: Vector3::new(0.01, -0.02, 0.03),
    }
}

fn difference(a: &NominalState, b: &NominalState) -> ErrVec {
    let mut e = ErrVec::zeros();
    e.fixed_rows_mut::<3>(0)
        .copy_from(&(a.position - b.position));
    e.fixed_rows_mut::<3>(3)
        .copy_from(&(a.velocity - b.velocity));
    e.fixed_rows_mut::<3>(6)
        .copy_from(&(b.orientation.inverse() * a.orientation).scaled_axis());
    e.fixed_rows_mut::<3>(9)
        .copy_from(&(a.accel_bias - b.accel_bias));
    e.fixed_rows_mut::<3>(12)
        .copy_from(&(a.gyro_bias - b.gyro_bias));
    e
}

#[test]
fn propagation_jacobian_matches_finite_difference() {
    let zero = ImuNoise {
        accel_noise_density: 0.0,
        accel_bias_random_walk: 0.0,
        accel_vibration_density: 0.0,
        gyro_noise_density: 0.0,
        gyro_bias_random_walk: 0.0,
    };
    let g = Vector3::new(0.0, 0.0, -9.81);
    let f = Vector3::new(1.0, -2.0, 9.0);
    let w = Vector3::new(0.5, -0.7, 0.9);
    let dt = 0.01;
    for k in 0..15 {
        let mut dx = ErrVec::zeros();
        dx[k] = 1e-6;
        let x0 = nominal();
        let mut xp = x0;
        xp.inject(&dx);
        let (mut a, mut b) = (x0, xp);
        let mut cov = Cov::zeros();
        propagate(&mut a, &mut cov, &f, &w, dt, &g, &zero);
        let mut cov_b = Cov::zeros();
        propagate(&mut b, &mut cov_b, &f, &w, dt, &g, &zero);
        let fd = difference(&b, &a);
        // Column k of F from the covariance of a rank-one P = e_k e_k^T.
        let mut p1 = Cov::zeros();
        p1[(k, k)] = 1.0;
        let mut c = nominal();
        propagate(&mut c, &mut p1, &f, &w, dt, &g, &zero);
        let fk = p1.column(k) / p1[(k, k)].sqrt();
        let lin = fk * 1e-6;
        let err = (fd - lin).norm();
        assert!(err < 1e-9, "column {k}: fd {fd:?} lin {lin:?}");
    }
}

#[test]
fn leg_jacobian_matches_finite_difference() {
    let model = robot_model::load_robot("a1").expect("a1");
    let q = Vec12::from_fn(|j, _| [0.1, 0.8, -1.6][j % 3]);
    let qd = Vec12::from_fn(|j, _| 0.1 * j as f64 - 0.5);
    let w = Vector3::new(0.3, -0.2, 0.4);
    let cfg = LegConfig::default();
    let x0 = nominal();
    let (p, j) = model.foot_position_and_jacobian(&q, Leg::FL);
    let base = leg_measurement(&p, &j, &x0, &qd, &w, Leg::FL, &cfg, 1e-4, 1.0);
    for k in 0..15 {
        let mut dx = ErrVec::zeros();
        dx[k] = 1e-6;
        let mut xp = x0;
        xp.inject(&dx);
        let m = leg_measurement(&p, &j, &xp, &qd, &w, Leg::FL, &cfg, 1e-4, 1.0);
        // innovation = z - h(x): its change is -H dx.
        let fd = (base.innovation - m.innovation) / 1e-6;
        let lin = base.jacobian.column(k);
        assert!(
            (fd - lin).norm() < 1e-5,
            "column {k}: fd {fd:?} lin {lin:?}"
        );
    }
}
