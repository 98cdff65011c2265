//! The `vmc` variant really trots: >= 10 m at 0.3-0.5 m/s without falling (trunk above 60 %
//! of its standing height, |roll|, |pitch| < 0.6 rad), controller on the plant's true state.
//! Run in release: `cargo test --release -p controller --test walk`.

mod common;

use controller::VmcParams;
use sim_plant::Scenario;

fn check(scenario: Scenario, seconds: f64, encoders: bool) {
    let params = VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    };
    check_with(scenario, params, seconds, encoders);
}

fn check_with(scenario: Scenario, params: VmcParams, seconds: f64, encoders: bool) {
    let r = common::walk_with(scenario, params, seconds, encoders);
    println!("{scenario} (encoders: {encoders}): {r:?}");
    assert!(r.fell_at.is_none(), "fell: {r:?}");
    assert!(r.distance >= 10.0, "walked only {:.2} m", r.distance);
    assert!(r.min_height_ratio > 0.6 && r.max_roll < 0.6 && r.max_pitch < 0.6);
    assert_eq!(r.qp_failures, 0, "QP fell back");
    // Really stepping, not sliding: every foot lifted off about once per gait cycle (rough
    // ground adds a few bounces).
    let cycles = (seconds / params.gait_period) as u32;
    let slack = (cycles / 10).max(5);
    assert!(
        r.liftoffs
            .iter()
            .all(|&n| n + slack >= cycles && n <= cycles + slack),
        "{:?}",
        r.liftoffs
    );
    assert!(r.max_clearance > 0.04, "feet barely left the ground");
}

#[test]
fn trots_ten_metres_on_flat() {
    check(Scenario::Flat, 25.0, false);
}

/// The whole course: regions 1-4 end at 16 m; 70 s at 0.5 m/s reach about 30 m.
#[test]
fn trots_the_whole_paper_a_regions_course() {
    check(Scenario::PaperARegions, 70.0, false);
}

/// Paper B's slope (0.4 rad for 2-7 m, 0.2 rad for 7-12 m, friction 0.8) and beyond, at
/// 0.3 m/s with the QP's friction coefficient set to 0.6 for that course's ground (the default
/// 0.4 is below tan(0.4 rad) = 0.42 and cannot hold the robot on the slope at all).
#[test]
fn climbs_the_whole_paper_b_slope() {
    let mut params = VmcParams {
        velocity: [0.3, 0.0],
        ..VmcParams::default()
    };
    params.qp.mu = 0.6;
    check_with(Scenario::PaperBSlope, params, 50.0, false);
}

#[test]
fn trots_ten_metres_on_flat_with_encoder_joints() {
    check(Scenario::Flat, 25.0, true);
}

/// Sign of tau = -J' f: with stance joint stiffness zero, only the QP forces hold the robot up
/// (a flipped sign would fold the legs within a fraction of a second).
#[test]
fn stands_on_the_qp_forces_alone() {
    let params = VmcParams {
        stand_time: 100.0,
        ..VmcParams::default()
    };
    let r = common::walk(Scenario::Flat, params, 3.0);
    println!("stand: {r:?}");
    assert!(r.fell_at.is_none());
    assert!(
        r.min_height_ratio > 0.97,
        "sagged to {:.3}",
        r.min_height_ratio
    );
    assert!(
        r.distance.abs() < 0.02 && r.lateral.abs() < 0.02,
        "drifted {r:?}"
    );
    assert_eq!(r.liftoffs, [0; 4]);
}

/// Paper A's `terrain-vmc`, the terrain evaluator in the loop (in-process, on the true state).
fn check_terrain_vmc(scenario: Scenario, params: VmcParams, seconds: f64, min_distance: f64) {
    let mut controller = controller::Vmc::terrain_aware(common::a1(), params).expect("builds");
    let r = common::walk_controller(
        common::a1(),
        scenario,
        &mut controller,
        seconds,
        &common::WalkOptions::default(),
    );
    println!("terrain-vmc {scenario}: {r:?}");
    assert!(r.fell_at.is_none(), "fell: {r:?}");
    assert!(
        r.distance >= min_distance,
        "walked only {:.2} m",
        r.distance
    );
    assert!(r.min_height_ratio > 0.6 && r.max_roll < 0.6 && r.max_pitch < 0.6);
    assert_eq!(r.qp_failures, 0, "QP fell back");
    assert!(r.max_clearance > 0.04, "feet barely left the ground");
    // Rough terrain shortens the gait period below T_f = 0.45 s: more steps than vmc's. Flat
    // ground scores about 0 (paper A's region 1: mean C_m 0.04), so the period stays.
    let vmc_cycles = (seconds / params.gait_period) as u32;
    let adapted = r.liftoffs.iter().all(|&n| n > vmc_cycles + vmc_cycles / 20);
    assert_eq!(
        adapted,
        scenario != Scenario::Flat,
        "{:?} lift-offs vs {vmc_cycles} cycles at T_f",
        r.liftoffs
    );
}

#[test]
fn terrain_vmc_trots_on_flat() {
    let params = VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    };
    check_terrain_vmc(Scenario::Flat, params, 30.0, 10.0);
}

#[test]
fn terrain_vmc_trots_the_whole_paper_a_regions_course() {
    let params = VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    };
    check_terrain_vmc(Scenario::PaperARegions, params, 80.0, 20.0);
}

#[test]
fn terrain_vmc_climbs_the_whole_paper_b_slope() {
    let mut params = VmcParams {
        velocity: [0.3, 0.0],
        ..VmcParams::default()
    };
    params.qp.mu = 0.6;
    check_terrain_vmc(Scenario::PaperBSlope, params, 60.0, 13.0);
}
