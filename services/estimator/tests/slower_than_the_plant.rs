//! An estimator stepping at a tenth of the plant's rate (`Filter::step_readings` on the ten
//! readings of each step): a corrupt reading among them is dropped whole and counted, as one
//! at the plant's rate is.

use estimator::{EstimatorConfig, Filter, NominalState, StepOutcome};
use nalgebra::Vector3;
use shared_types::SensorSample;
use std::f64::consts::TAU;

const TICK: f64 = 0.001;
const STRIDE: usize = 10;

fn standing_filter() -> Filter {
    let model = robot_model::load_robot("a1").expect("a1");
    let cov = estimator::Cov::identity() * 1e-4;
    Filter::with_initial_state(
        EstimatorConfig::default(),
        model,
        NominalState::default(),
        cov,
    )
    .expect("filter")
}

/// Standing still on four flagged feet whose load sways by ±7.5 N at 10 Hz.
fn reading(k: usize) -> SensorSample {
    let t = k as f64 * TICK;
    let force = 67.5 + 7.5 * (TAU * 10.0 * t).sin();
    SensorSample {
        imu_specific_force: Vector3::new(0.0, 0.0, 9.81).into(),
        joint_position: [0.0, 0.8, -1.6].repeat(4).try_into().expect("12 joints"),
        foot_contact: [1; 4],
        foot_normal_force: [force; 4],
        ..SensorSample::default()
    }
}

#[test]
fn a_corrupt_reading_among_several_is_dropped_whole_and_counted() {
    let dt = TICK * STRIDE as f64;
    let mut filter = standing_filter();
    let mut batch: Vec<SensorSample> = (0..STRIDE).map(reading).collect();
    // A packet whose joint velocity is garbage: its IMU and contacts are not to be trusted.
    batch[STRIDE - 1].joint_velocity[4] = f64::NAN;
    batch[STRIDE - 1].imu_specific_force = [0.0, 0.0, 50.0];
    batch[3].imu_angular_rate[0] = f64::INFINITY;
    assert_eq!(filter.step_readings(&batch, dt), StepOutcome::Updated);
    assert_eq!(filter.stats().rejected_samples, 2);
    // Its 50 m/s² took no part in the propagation: the trunk is still at rest.
    let v = filter.state().velocity.norm();
    assert!(v < 1e-3, "velocity {v} m/s");
    // Every reading corrupt: the step is rejected, each counted, and its time carried.
    let all_bad: Vec<SensorSample> = (0..STRIDE)
        .map(|k| {
            let mut r = reading(k);
            r.joint_position[0] = f64::NAN;
            r
        })
        .collect();
    assert_eq!(filter.step_readings(&all_bad, dt), StepOutcome::Rejected);
    assert_eq!(filter.stats().rejected_samples, 2 + STRIDE as u64);
}
