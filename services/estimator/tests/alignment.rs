//! Starting and recovering: a realtime estimator may see its first sample at any tick, and a
//! filter that has drifted must not be locked out by its own gate.

mod common;

use common::*;
use estimator::{Cov, EstimatorConfig, Filter, NominalState, StepOutcome};
use nalgebra::Vector3;

const G: f64 = 9.81;

/// Roll/pitch error of the filter against the plant, rad.
fn tilt_error(f: &Filter, p: &sim_plant::Plant) -> f64 {
    let e = error_state(f, p);
    e[6].hypot(e[7])
}

#[test]
fn a_filter_started_in_the_landing_free_fall_waits_for_rest_and_levels_itself() {
    // The plant starts with its feet touching the ground unloaded: for a few ms the trunk
    // falls freely while the contacts build up. A realtime estimator that joins at tick 1
    // sees that sample first (the CI failure this test stands for: levelled from it, the
    // filter believed a 0.3 rad tilt and the robot fell).
    let mut plant = plant("flat", 0.0, "");
    let mut f = filter();
    let mut outcomes = Vec::new();
    let mut first_force = None;
    let mut tilt_at_init = None;
    let mut tilt_at_1s = None;
    run_from(
        &mut plant,
        &mut f,
        0.001,
        1.0,
        |_, s| {
            first_force.get_or_insert(norm3(&s.imu_specific_force));
        },
        |t, o, f, p| {
            outcomes.push(o);
            if o == StepOutcome::Initialized {
                tilt_at_init = Some(tilt_error(f, p));
            }
            if (t - 1.0).abs() < 1e-9 {
                tilt_at_1s = Some(tilt_error(f, p));
            }
            assert_eq!(
                f.estimate().aligned,
                u8::from(f.is_initialized()),
                "t = {t}"
            );
        },
    );
    let first_force = first_force.expect("a sample");
    assert!(
        first_force < 0.5 * G,
        "the first sample is free fall: {first_force}"
    );
    assert_eq!(outcomes[0], StepOutcome::AwaitingRest);
    let init = outcomes
        .iter()
        .position(|o| *o == StepOutcome::Initialized)
        .expect("initialized within 1 s");
    assert!(
        outcomes[..init]
            .iter()
            .all(|o| *o == StepOutcome::AwaitingRest)
    );
    assert_eq!(f.stats().samples_awaiting_rest, init as u64);
    let tilt_at_init = tilt_at_init.expect("tilt");
    let tilt_at_1s = tilt_at_1s.expect("tilt");
    println!("aligned after {init} samples, tilt error {tilt_at_init:.4} then {tilt_at_1s:.4} rad");
    // The first sample near g is still in the landing: its 0.7 m/s^2 of braking reads as
    // 0.08 rad of tilt, which the leg updates then take out.
    assert!(tilt_at_init < 0.1, "levelled {tilt_at_init} rad off");
    assert!(tilt_at_1s < 0.02, "tilt error at 1 s: {tilt_at_1s} rad");
}

#[test]
fn without_a_fix_the_base_starts_at_the_legs_height_above_the_ground() {
    // Joining at 0.55 s, between two 10 Hz fixes, on flat ground at z = 0.
    let mut plant = plant("flat", 0.0, "");
    let mut f = filter();
    let mut height_error = None;
    run_from(
        &mut plant,
        &mut f,
        0.55,
        0.55,
        |_, s| assert_eq!(s.gps_valid, 0, "no fix at the first sample"),
        |_, o, f, p| {
            if o == StepOutcome::Initialized {
                height_error = Some(f.state().position.z - p.state().base_pos.z);
            }
        },
    );
    let height_error = height_error.expect("initialized");
    println!("start height error {height_error:.4} m");
    assert!(height_error.abs() < 0.01, "{height_error} m");
}

/// A settled robot and a filter that believes it moves at 0.5 m/s with 1 mm/s certainty.
fn run_diverged(cfg: EstimatorConfig) -> (f64, u64) {
    let mut plant = plant("flat", 0.0, "");
    let mut cov = Cov::identity() * 1e-6;
    for k in 0..3 {
        cov[(k, k)] = 1e-4;
    }
    let model = robot_model::load_robot("a1").expect("a1");
    let mut f = Filter::with_initial_state(
        cfg,
        model,
        NominalState {
            position: Vector3::new(0.0, 0.0, 0.3),
            velocity: Vector3::new(0.5, 0.0, 0.0),
            ..NominalState::default()
        },
        cov,
    )
    .expect("filter");
    let mut velocity_error = 0.0;
    run_from(
        &mut plant,
        &mut f,
        0.5,
        0.9,
        |_, _| {},
        |_, _, f, p| velocity_error = (f.state().velocity - p.state().base_lin_vel).norm(),
    );
    (velocity_error, f.stats().forced_leg_updates)
}

#[test]
fn a_drifted_filter_is_not_locked_out_by_the_leg_gate() {
    let (recovered, forced) = run_diverged(EstimatorConfig::default());
    let mut never = EstimatorConfig::default();
    never.leg.max_gated_s = 1e9;
    let (locked, never_forced) = run_diverged(never);
    println!(
        "velocity error after 0.4 s: {recovered:.4} m/s ({forced} forced updates), {locked:.4} m/s \
         without forcing"
    );
    assert_eq!(never_forced, 0);
    assert!(locked > 0.3, "the gate alone rejects every foot: {locked}");
    assert!(
        forced > 0 && recovered < 0.05,
        "{recovered} m/s after {forced} forced updates"
    );
}
