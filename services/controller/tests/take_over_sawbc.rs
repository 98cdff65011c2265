//! A live swap from `sp` to `sawbc` in-process, the shadow fed the running controller's newest
//! diagnostics every tick, as the controller node does: while the robot stands on the old
//! controller's forces, the new one's wrench observer must take those as the applied ones, or
//! it reads the difference between the two controllers as an external wrench and stiffens.

mod common;

use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use controller::{ControlOutput, WholeBody};
use sim_plant::Scenario;

fn fresh(mode: StiffnessMode) -> Sawbc {
    let params = SawbcParams {
        velocity: [0.32, 0.0],
        ..SawbcParams::default()
    };
    Sawbc::new(common::paper_b(), params, mode).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn sawbc_taking_over_does_not_stiffen_against_its_predecessor() {
    const SWAP_TICK: u64 = 4_000;
    // Controller ticks in shadow (0.3 s, as `kennel swap`'s default).
    const SHADOW: u64 = 150;
    let mut plant = common::plant_of(common::paper_b(), Scenario::Flat, &[]);
    let mut active = fresh(StiffnessMode::FixedSoft);
    let mut shadow: Option<(Sawbc, u64)> = None;
    let mut last: Option<ControlOutput> = None;
    // The largest lateral and roll stiffness variation K_v of the new controller, from the
    // start of its shadow to 0.5 s after it took over.
    let mut largest = [0.0f64; 2];
    for tick in 0..6_000u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            if tick == SWAP_TICK {
                let mut next = fresh(StiffnessMode::Adaptive);
                assert!(next.take_over(&last.expect("walking").diagnostics));
                shadow = Some((next, 0));
            }
            let out = active.tick(plant.time(), &input, None, 1);
            if let Some((next, ticks)) = shadow.as_mut() {
                *ticks += 1;
                if *ticks > 1 {
                    assert!(next.take_over(&out.diagnostics));
                }
                next.tick(plant.time(), &input, None, 2);
                if *ticks >= SHADOW {
                    active = shadow.take().expect("in shadow").0;
                }
            }
            if (SWAP_TICK..SWAP_TICK + 2 * SHADOW + 1_000).contains(&tick) {
                let kv = match &shadow {
                    Some((next, _)) => next.stiffness_variation(),
                    None => active.stiffness_variation(),
                };
                largest = [largest[0].max(kv[1]), largest[1].max(kv[3])];
            }
            last = Some(out);
        }
        let a = last
            .as_ref()
            .map(|o| sim_plant::wire::actuation(&o.command));
        plant.advance(a.as_ref());
        let (roll, pitch, _) = plant.state().base_quat.euler_angles();
        assert!(
            roll.abs() < 0.6 && pitch.abs() < 0.6,
            "fell at {:.2} s",
            plant.time()
        );
    }
    assert!(shadow.is_none(), "the swap happened");
    eprintln!(
        "largest K_v after the swap: lateral {:.1} N/m, roll {:.1} N m/rad",
        largest[0], largest[1]
    );
    // Steady walking moves K_v,y by about 1 N/m; reading sp's forces as a disturbance raised
    // it to 30 N/m by the switch-over.
    assert!(largest[0] < 10.0, "K_v,y rose to {:.1} N/m", largest[0]);
}

/// A stand hands over no forces (it reports no gait): a sawbc in shadow after it keeps its own
/// applied forces for the wrench observer. Taking the stand's zeros, the observer read the
/// robot's whole weight as an external push for the shadow, and the stiffness adapted to it.
#[test]
fn sawbc_in_shadow_after_a_stand_does_not_read_the_weight_as_a_push() {
    // The robot stands under a sawbc that does not walk (no velocity): what a stand holds.
    let standing = SawbcParams {
        velocity: [0.0, 0.0],
        ..SawbcParams::default()
    };
    let mut plant = common::plant_of(common::paper_b(), Scenario::Flat, &[]);
    let mut active = Sawbc::new(common::paper_b(), standing, StiffnessMode::FixedSoft)
        .unwrap_or_else(|e| panic!("{e}"));
    let stand = controller::stand::Stand::diagnostics(1);
    let mut shadow: Option<Sawbc> = None;
    let mut largest_force = 0.0f64;
    let mut last: Option<ControlOutput> = None;
    for tick in 0..3_000u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            if tick == 2_000 {
                let mut next = fresh(StiffnessMode::Adaptive);
                assert!(next.take_over(&stand));
                shadow = Some(next);
            }
            let out = active.tick(plant.time(), &input, None, 1);
            if let Some(next) = shadow.as_mut() {
                assert!(next.take_over(&stand));
                let seen = next.tick(plant.time(), &input, None, 2);
                let f = seen.diagnostics.disturbance_force;
                largest_force = largest_force.max(f[2].abs());
            }
            last = Some(out);
        }
        let a = last
            .as_ref()
            .map(|o| sim_plant::wire::actuation(&o.command));
        plant.advance(a.as_ref());
    }
    // The robot's weight is about 161 N; the shadow read 130-150 N of it as a push.
    eprintln!("largest vertical disturbance estimate in shadow: {largest_force:.1} N");
    assert!(
        largest_force < 5.0,
        "the observer read {largest_force:.1} N of push on a standing robot"
    );
}
