//! A controller restarted mid-walk (`params.resume`: no shadow, it drives from its first tick)
//! continues each swing from where the foot is. It never saw the lift-off, and starting the
//! spline at the foot put the target a blend and a lift ahead of it: up to 5 cm on both
//! swing feet at every restart.

mod common;

use controller::resume::ControllerResume;
use controller::{ControlOutput, Vmc, VmcParams, WholeBody};
use robot_model::Leg;
use sim_plant::Scenario;

fn params() -> VmcParams {
    VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    }
}

fn q_des(out: &ControlOutput) -> nalgebra::SVector<f64, 12> {
    nalgebra::SVector::from_fn(|j, _| out.command.q_des[j])
}

#[test]
fn a_controller_restarted_mid_swing_keeps_each_swing_target_at_the_foot_s() {
    let model = common::a1();
    let mut plant = common::plant(Scenario::Flat);
    let mut walking = Vmc::new(common::a1(), params()).expect("vmc");
    let mut last: Option<ControlOutput> = None;
    let (mut restarts, mut mid_swing, mut worst) = (0, 0, 0.0f64);
    for tick in 0..8_000u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            let out = walking.tick(plant.time(), &input, None, 1);
            // Every 97 controller ticks after 3 s (a different phase each time), a fresh
            // process would take over from the last diagnostics with no gap.
            if tick > 3000
                && tick % 194 == 0
                && let Some(previous) = &last
            {
                let now = (plant.time() * 1e9).round() as u64;
                let resume =
                    ControllerResume::from_diagnostics(&previous.diagnostics, now - 2_000_000)
                        .expect("walking diagnostics resume");
                let contact = input.contact.map(u8::from);
                let mut restarted = Vmc::new(common::a1(), params()).expect("vmc");
                assert!(restarted.take_over(&resume.diagnostics_at(now, &contact)));
                let first = restarted.tick(plant.time(), &input, None, 2);
                restarts += 1;
                for leg in Leg::ALL {
                    let i = leg.index();
                    let s = out.diagnostics.gait_phase[i];
                    if out.diagnostics.stance[i] == 0 && (0.55..0.95).contains(&s) {
                        mid_swing += 1;
                        let a = model.foot_position_base(&q_des(&out), leg);
                        let b = model.foot_position_base(&q_des(&first), leg);
                        worst = worst.max((b - a).norm());
                    }
                }
            }
            last = Some(out);
        }
        let actuation = last
            .as_ref()
            .map(|o| sim_plant::wire::actuation(&o.command));
        plant.advance(actuation.as_ref());
    }
    assert!(
        restarts >= 20 && mid_swing >= 20,
        "{restarts} restarts, {mid_swing} mid-swing legs"
    );
    // Before: 0.05 m (the target a blend and a lift ahead of the foot); now about 0.01 m, the
    // steady-trot lift-off estimate's error late in a swing.
    assert!(
        worst < 0.02,
        "a swing target jumped {worst:.4} m at a restart"
    );
    println!("{restarts} restarts, {mid_swing} mid-swing legs, worst jump {worst:.4} m");
}

/// A predecessor still in its stand phase hands over no gait: its diagnostics give no step
/// period, a restart does not resume from them, and a successor taking over stands up itself
/// instead of trotting off at once (it took the standing gait's phase and stepped on its
/// first tick).
#[test]
fn a_controller_taking_over_from_a_stand_stands_up_itself() {
    let mut plant = common::plant(Scenario::Flat);
    let mut standing = Vmc::new(common::a1(), params()).expect("vmc");
    let mut last: Option<ControlOutput> = None;
    for tick in 0..200u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            last = Some(standing.tick(plant.time(), &input, None, 1));
        }
        let actuation = last
            .as_ref()
            .map(|o| sim_plant::wire::actuation(&o.command));
        plant.advance(actuation.as_ref());
    }
    let d = last.expect("ticked").diagnostics;
    assert_eq!(d.stance, [1; 4], "0.2 s in, vmc still stands");
    assert_eq!(d.step_period, 0.0);
    assert!(ControllerResume::from_diagnostics(&d, 200_000_000).is_none());
    let state = *plant.state();
    let input = common::input_of(&plant, &state);
    let mut successor = Vmc::new(common::a1(), params()).expect("vmc");
    assert!(successor.take_over(&d));
    for k in 0..100 {
        let out = successor.tick(plant.time() + 0.002 * k as f64, &input, None, 2);
        assert_eq!(
            out.diagnostics.stance, [1; 4],
            "tick {k}: stepped from a stand"
        );
    }
}
