//! The evaluator step never touches the heap (counted with a wrapping global allocator).

mod common;

use common::{CYCLE, ROUGH, Trot};
use terrain::{Evaluator, TerrainConfig};

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

#[test]
fn evaluator_step_does_not_allocate() {
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 11);
    // Warm-up fills every window to capacity (momentum 201 ticks, TCI 500, 20 cycles), so the
    // counted part also covers the ring buffers' steady state.
    let warmup = 25 * CYCLE;
    for k in 0..warmup {
        trot.tick(k);
        ev.step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite");
    }
    let mut nan = trot.diagnostics;
    nan.gait_phase[2] = f64::NAN;
    let before = kennel_runtime::alloc_count::thread_allocations();
    let mut checksum = 0.0;
    for k in warmup..warmup + 3 * CYCLE {
        trot.tick(k);
        let diag = if k == warmup + 10 {
            &nan
        } else {
            &trot.diagnostics
        };
        if let Ok(a) = ev.step(&trot.estimate, &trot.contact, diag) {
            checksum += a.complexity[0] + a.desired_orientation[1];
        }
    }
    let after = kennel_runtime::alloc_count::thread_allocations();
    assert!(kennel_runtime::alloc_count::enabled());
    assert!(checksum.is_finite());
    assert_eq!(ev.stats().rejected_inputs, 1);
    assert_eq!(after - before, 0, "allocations during steps");
}

#[test]
fn evaluator_step_from_cold_does_not_allocate_either() {
    // Rings are preallocated: even filling them does not allocate.
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 12);
    let before = kennel_runtime::alloc_count::thread_allocations();
    for k in 0..2 * CYCLE {
        trot.tick(k);
        ev.step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite");
    }
    assert_eq!(
        kennel_runtime::alloc_count::thread_allocations() - before,
        0
    );
}
