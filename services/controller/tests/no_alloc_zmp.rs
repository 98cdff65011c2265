//! Heap use of the `zmp` control tick, counted with a wrapping global allocator over a trot
//! (both diagonals, the four-foot stand before it, and swing feet with IK): none at all. The
//! distribution is closed-form, so unlike `vmc` there is no solver allocation to allow for.

mod common;

use controller::zmp::Zmp;
use controller::zmp_params::ZmpParams;
use sim_plant::Scenario;

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

/// Allocations of one call of `f`.
fn count<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = kennel_runtime::alloc_count::thread_allocations();
    let r = f();
    (
        kennel_runtime::alloc_count::thread_allocations() - before,
        r,
    )
}

// One test in this binary, so the counter only sees this thread's work.
#[test]
fn zmp_tick_never_allocates() {
    let mut plant = common::plant(Scenario::PaperBSlope);
    let mut zmp = Zmp::new(common::a1(), ZmpParams::default()).expect("builds");
    let (mut in_tick, mut ticks, mut swing_ticks) = (0, 0, 0);
    // The counter itself works: a Vec in the closure is seen.
    let (n, _) = count(|| vec![1u8; 8]);
    assert!(n >= 1);
    for tick in 0..3000 {
        let state = *plant.state();
        let input = common::input_of(&plant, &state);
        let (n, out) = count(|| zmp.tick(plant.time(), &input, 1));
        // From the second tick (the first measures the stand and the URDF's inertia).
        if tick > 0 {
            in_tick += n;
            ticks += 1;
            swing_ticks += u64::from(out.diagnostics.stance.contains(&0));
        }
        let act = sim_plant::wire::actuation(&out.command);
        plant.advance(Some(&act));
        plant.advance(Some(&act));
    }
    assert!(
        swing_ticks > 2000,
        "the gait ran: {swing_ticks} ticks with a swing leg"
    );
    assert_eq!(in_tick, 0, "allocations in {ticks} ticks");
}
