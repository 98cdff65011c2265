//! The filter step never touches the heap (counted with a wrapping global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use estimator::{EstimatorConfig, Filter};
use shared_types::SensorSample;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn filter_step_does_not_allocate() {
    let model = estimator::load_robot("a1").expect("a1");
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
    // Single test in this binary, so the counter only sees this thread's work.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut checksum = 0.0;
    for k in 0..200u32 {
        s.gps_valid = k.is_multiple_of(100) as u8;
        let sample = if k == 50 { &nan } else { &s };
        f.step(sample, 0.001);
        let e = f.estimate();
        checksum += e.position[2] + e.covariance_diagonal[0];
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(checksum.is_finite());
    assert_eq!(f.stats().rejected_samples, 1);
    assert_eq!(
        after - before,
        0,
        "heap allocations in Filter::step/estimate"
    );
}
