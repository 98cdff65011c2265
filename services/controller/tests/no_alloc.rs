//! Heap use of the control tick, counted with a wrapping global allocator over every stance
//! pattern of a trot. Our code allocates nothing; clarabel 0.11's `solve` makes exactly one
//! small allocation per call (its timer tree: resetting the "solve" timer drops the child
//! timers' HashMaps, which are re-created on the next solve), freed again on the next solve.

mod common;

use controller::qp::{ForceQp, QpParams, tuned_settings};
use controller::{Vmc, VmcParams};
use nalgebra::{Vector3, Vector6};
use sim_plant::Scenario;

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

/// Allocations of one call of `f`.
fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = kennel_runtime::alloc_count::thread_allocations() as usize;
    let r = f();
    (
        kennel_runtime::alloc_count::thread_allocations() as usize - before,
        r,
    )
}

// One test in this binary, so the counter only sees this thread's work.
#[test]
fn tick_allocates_only_inside_clarabel_solve() {
    // The QP alone: exactly one allocation per solve, whatever the stance pattern.
    let mut qp = ForceQp::new(QpParams::default(), &tuned_settings()).expect("builds");
    let r = [(0.18, -0.13), (0.18, 0.13), (-0.18, -0.13), (-0.18, 0.13)]
        .map(|(x, y)| Vector3::new(x, y, -0.28));
    let b = Vector6::new(0.0, 0.0, 130.0, 0.0, 0.0, 0.0);
    let patterns = [
        [true; 4],
        [true, false, false, true],
        [false, true, true, false],
    ];
    for stance in patterns.iter().cycle().take(6) {
        qp.solve(stance, &r, &b);
    }
    for stance in &patterns {
        let (n, out) = count(|| qp.solve(stance, &r, &b));
        assert_eq!(n, 1, "clarabel solve allocations for {stance:?}");
        assert_eq!(out.status as u32, 0);
    }

    let mut plant = common::plant(Scenario::Flat);
    let mut vmc = Vmc::new(common::a1(), VmcParams::default()).expect("builds");
    let mut in_tick = 0;
    let mut ticks = 0;
    for _ in 0..3000 {
        let state = *plant.state();
        let input = common::input_of(&plant, &state);
        let (n, out) = count(|| vmc.tick(plant.time(), &input, None, 1));
        // Every tick from the first: each pattern's solver was solved once at setup, so the
        // first tick of a pattern allocates no more than the others (it made two).
        in_tick += n;
        ticks += 1;
        let act = sim_plant::wire::actuation(&out.command);
        plant.advance(Some(&act));
        plant.advance(Some(&act));
    }
    assert_eq!(ticks, 3000);
    // Everything but clarabel's one per solve (one solve per tick): zero.
    assert_eq!(in_tick, ticks, "allocations in {ticks} trot ticks");

    // An operator's command arrives in the tick: applied or refused, no heap (a refusal's
    // message was formatted there).
    let command = |fields, yaw_rate, gait_period| shared_types::MotionCommand {
        fields,
        yaw_rate,
        gait_period,
        ..shared_types::MotionCommand::default()
    };
    for (c, applies) in [
        (command(shared_types::MOTION_YAW_RATE, 0.2, 0.0), true),
        (command(shared_types::MOTION_GAIT_PERIOD, 0.0, 0.4), true),
        (command(shared_types::MOTION_YAW_RATE, 50.0, 0.0), false),
        (command(shared_types::MOTION_GAIT_PERIOD, 0.0, 0.01), false),
        (command(0, 0.0, 0.0), false),
    ] {
        let (n, applied) = count(|| controller::motion::apply(&mut vmc, &c));
        assert_eq!(applied.is_ok(), applies, "{c:?}");
        assert_eq!(n, 0, "allocations applying {c:?}");
    }
}
