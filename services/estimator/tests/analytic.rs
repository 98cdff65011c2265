//! Noise-free propagation against closed-form motion.

use estimator::{Cov, EstimatorConfig, Filter, NominalState, StepOutcome};
use nalgebra::{UnitQuaternion, Vector3};
use shared_types::SensorSample;

const G: f64 = 9.81;

fn filter(x: NominalState) -> Filter {
    let model = robot_model::load_robot("a1").expect("a1");
    let cov = Cov::identity() * 1e-4;
    Filter::with_initial_state(EstimatorConfig::default(), model, x, cov).expect("filter")
}

/// A sample with only the IMU: no foot in contact, no GPS fix.
fn imu(f: Vector3<f64>, w: Vector3<f64>) -> SensorSample {
    SensorSample {
        imu_specific_force: f.into(),
        imu_angular_rate: w.into(),
        ..SensorSample::default()
    }
}

fn is_spd(cov: &Cov) -> bool {
    (cov - cov.transpose()).abs().max() < 1e-15 && cov.cholesky().is_some()
}

#[test]
fn constant_rotation_rate_about_gravity() {
    // Spinning about world z in place: the specific force stays (0, 0, g) in the base frame.
    let w = Vector3::new(0.0, 0.0, 0.7);
    let q0 = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3);
    let mut f = filter(NominalState {
        orientation: q0,
        ..NominalState::default()
    });
    let dt = 0.001;
    let n = 5000;
    for _ in 0..n {
        assert_eq!(
            f.step(&imu(Vector3::new(0.0, 0.0, G), w), dt),
            StepOutcome::Updated
        );
    }
    let t = n as f64 * dt;
    let truth = q0 * UnitQuaternion::from_scaled_axis(w * t);
    let x = f.state();
    assert!(x.orientation.angle_to(&truth) < 1e-9);
    assert!(x.position.norm() < 1e-9 && x.velocity.norm() < 1e-9);
    assert!(is_spd(f.covariance()));
}

#[test]
fn constant_rotation_rate_about_a_tilted_axis() {
    let w = Vector3::new(0.3, -0.5, 0.2);
    let q0 = UnitQuaternion::from_euler_angles(0.1, 0.2, -0.4);
    let mut f = filter(NominalState {
        orientation: q0,
        ..NominalState::default()
    });
    let dt = 0.001;
    for _ in 0..3000 {
        f.step(&imu(Vector3::zeros(), w), dt);
    }
    // q(t) = q0 Exp(w t) exactly, since the per-step rotation is exact for a constant rate.
    let truth = q0 * UnitQuaternion::from_scaled_axis(w * 3.0);
    assert!(f.state().orientation.angle_to(&truth) < 1e-9);
}

#[test]
fn constant_acceleration() {
    let a = Vector3::new(0.5, -0.2, 0.1);
    let v0 = Vector3::new(0.1, 0.0, -0.05);
    let p0 = Vector3::new(1.0, 2.0, 0.3);
    let q0 = UnitQuaternion::from_euler_angles(0.05, -0.1, 1.0);
    let mut f = filter(NominalState {
        position: p0,
        velocity: v0,
        orientation: q0,
        ..NominalState::default()
    });
    // Accelerometer: R^T (a - g_world) with g_world = (0, 0, -g).
    let spec = q0.inverse_transform_vector(&(a + Vector3::new(0.0, 0.0, G)));
    let dt = 0.002;
    let n = 2500;
    for _ in 0..n {
        f.step(&imu(spec, Vector3::zeros()), dt);
    }
    let t = n as f64 * dt;
    let x = f.state();
    assert!((x.velocity - (v0 + a * t)).norm() < 1e-9);
    assert!((x.position - (p0 + v0 * t + 0.5 * a * t * t)).norm() < 1e-8);
    assert!(is_spd(f.covariance()));
    // Without any update the uncertainty only grows.
    assert!(f.covariance()[(0, 0)] > 1e-4);
}

#[test]
fn initializes_tilt_from_the_accelerometer() {
    let model = robot_model::load_robot("a1").expect("a1");
    let mut f = Filter::new(EstimatorConfig::default(), model).expect("filter");
    let q = UnitQuaternion::from_euler_angles(0.1, -0.15, 0.0);
    let spec = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, G));
    let mut s = imu(spec, Vector3::zeros());
    s.gps_valid = 1;
    s.gps_position = [1.0, 2.0, 0.3];
    assert_eq!(f.step(&s, 0.001), StepOutcome::Initialized);
    let (r, p, y) = f.state().orientation.euler_angles();
    assert!((r - 0.1).abs() < 1e-12 && (p + 0.15).abs() < 1e-12 && y.abs() < 1e-12);
    assert_eq!(f.state().position, Vector3::new(1.0, 2.0, 0.3));
}

#[test]
fn invalid_config_names_the_field() {
    let mut cfg = EstimatorConfig::default();
    cfg.gps.vertical_std = -1.0;
    let model = robot_model::load_robot("a1").expect("a1");
    let err = Filter::new(cfg, model).err().map(|e| e.to_string());
    assert!(err.is_some_and(|e| e.contains("gps.vertical_std")));
    let parsed: Result<EstimatorConfig, _> = toml::from_str("[gps]\nbogus = 1.0\n");
    assert!(parsed.is_err());
}
