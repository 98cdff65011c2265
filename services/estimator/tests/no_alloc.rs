//! The filter step never touches the heap (counted with a wrapping global allocator).

use estimator::{EstimatorConfig, Filter};
use shared_types::SensorSample;

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

#[test]
fn filter_step_does_not_allocate() {
    let model = robot_model::load_robot("a1").expect("a1");
    let mut f = Filter::new(EstimatorConfig::default(), model).expect("filter");
    let mut s = SensorSample {
        imu_specific_force: [0.1, -0.05, 9.8],
        imu_angular_rate: [0.01, -0.02, 0.005],
        foot_normal_force: [40.0; 4],
        foot_contact: [1; 4],
        gps_position: [0.0, 0.0, 0.3],
        gps_valid: 1,
        ..SensorSample::default()
    };
    for j in 0..12 {
        s.joint_position[j] = [0.0, 0.8, -1.6][j % 3];
        s.joint_velocity[j] = 0.01 * j as f64;
    }
    let mut nan = s;
    nan.imu_angular_rate[0] = f64::NAN;
    let before = kennel_runtime::alloc_count::thread_allocations() as usize;
    let mut checksum = 0.0;
    for k in 0..200u32 {
        s.gps_valid = k.is_multiple_of(100) as u8;
        let sample = if k == 50 { &nan } else { &s };
        f.step(sample, 0.001);
        let e = f.estimate();
        checksum += e.position[2] + e.covariance_diagonal[0];
    }
    // A tenth of the plant's rate: ten readings a step, merged, one of them corrupt.
    let mut batch = [s; 10];
    batch[4] = nan;
    for _ in 0..20 {
        f.step_readings(&batch, 0.01);
        checksum += f.estimate().position[2];
    }
    let after = kennel_runtime::alloc_count::thread_allocations() as usize;
    assert!(checksum.is_finite());
    assert_eq!(f.stats().rejected_samples, 21);
    assert_eq!(
        after - before,
        0,
        "heap allocations in Filter::step/step_readings/estimate"
    );
}
