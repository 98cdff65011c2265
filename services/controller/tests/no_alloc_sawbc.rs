//! Heap use of the `sawbc` tick (and so `hp` / `sp`, the same code), counted with a wrapping
//! global allocator over a trot on paper B's robot, with a terrain assessment present: our
//! code allocates nothing; clarabel 0.11's `solve` makes exactly one allocation per call (its
//! timer tree, see no_alloc.rs).

mod common;

use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use shared_types::TerrainAssessment;
use sim_plant::Scenario;

kennel_runtime::count_allocations!();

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
fn sawbc_tick_allocates_only_inside_clarabel_solve() {
    let mut plant = common::plant_of(common::paper_b(), Scenario::Flat, &[]);
    let mut ctrl = Sawbc::new(
        common::paper_b(),
        SawbcParams::default(),
        StiffnessMode::Adaptive,
    )
    .expect("builds");
    let terrain = TerrainAssessment {
        desired_orientation: [0.01, -0.02, 0.0],
        support_normal: [0.0, 0.0, 1.0],
        ..TerrainAssessment::default()
    };
    let (mut in_tick, mut ticks) = (0, 0);
    for _ in 0..3000 {
        let state = *plant.state();
        let input = common::input_of(&plant, &state);
        let (n, out) = count(|| ctrl.tick(plant.time(), &input, Some(&terrain), 1));
        // Every tick from the first: each pattern's solver was solved once at setup.
        in_tick += n;
        ticks += 1;
        let act = sim_plant::wire::actuation(&out.command);
        plant.advance(Some(&act));
        plant.advance(Some(&act));
    }
    assert_eq!(ticks, 3000);
    assert_eq!(ctrl.qp_failures(), 0);
    assert!(plant.state().base_pos.x > 1.0, "really walking");
    assert_eq!(in_tick, ticks, "allocations in {ticks} trot ticks");
}
