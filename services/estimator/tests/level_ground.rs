//! The level-ground start (`init.level_ground`): standing on level ground, the feet's plane
//! tells the accelerometer's bias from a tilt; on ground that is not level it is refused.

mod common;

use common::*;
use estimator::{EstimatorConfig, Filter};
use nalgebra::{Rotation3, Vector3};

fn filter_with(level_ground: bool) -> Filter {
    let mut cfg = EstimatorConfig::default();
    cfg.init.level_ground = level_ground;
    Filter::new(cfg, robot_model::load_robot("a1").expect("a1 model")).expect("filter")
}

/// Roll/pitch error (rad) and accelerometer-bias error (m/s^2) after `seconds` of the sway on
/// flat ground, the filter joining at `start` s, with the plant's default IMU (initial bias
/// (0.05, -0.04, 0.08) m/s^2);
/// `tilt_accel` rotates every accelerometer reading about x by that angle, as a slope under
/// the feet would tilt gravity against their plane.
fn run_sway(f: &mut Filter, start: f64, seconds: f64, tilt_accel: f64) -> (f64, f64) {
    let mut p = plant("flat", 0.0, "");
    let rotate = Rotation3::from_axis_angle(&Vector3::x_axis(), tilt_accel);
    run_from(
        &mut p,
        f,
        start,
        seconds,
        |_, s| {
            s.imu_specific_force = (rotate * Vector3::from(s.imu_specific_force)).into();
        },
        |_, _, _, _| {},
    );
    let e = error_state(f, &p);
    (e[6].hypot(e[7]), Vector3::new(e[9], e[10], 0.0).norm())
}

/// The same run with the flag off and on (joining after the landing): each filter with its
/// tilt and bias errors.
fn off_and_on(seconds: f64, tilt_accel: f64) -> [(Filter, f64, f64); 2] {
    [false, true].map(|level_ground| {
        let mut f = filter_with(level_ground);
        let (tilt, bias) = run_sway(&mut f, 0.05, seconds, tilt_accel);
        (f, tilt, bias)
    })
}

#[test]
fn standing_on_level_ground_the_feet_separate_tilt_from_accelerometer_bias() {
    let [(off, tilt_off, bias_off), (on, tilt_on, bias_on)] = off_and_on(4.0, 0.0);
    println!(
        "tilt error {tilt_off:.4} -> {tilt_on:.4} rad, horizontal bias error {bias_off:.4} -> \
         {bias_on:.4} m/s^2"
    );
    assert_eq!(on.stats().level_ground_updates, 1);
    assert_eq!(on.stats().level_ground_refused, 0);
    assert_eq!(off.stats().level_ground_updates, 0);
    // Without it the horizontal bias (0.064 m/s^2) reads as a tilt of about 0.0065 rad.
    assert!(
        tilt_off > 0.004,
        "tilt error without the level start: {tilt_off}"
    );
    assert!(
        tilt_on < 0.0015,
        "tilt error with the level start: {tilt_on}"
    );
    assert!(
        bias_on < 0.015,
        "bias error with the level start: {bias_on}"
    );
}

#[test]
fn on_ground_that_is_not_level_the_feet_are_not_believed() {
    // 0.05 rad between the feet's plane and gravity: more than a bias explains.
    let [(_, tilt_off, _), (on, tilt_on, _)] = off_and_on(2.0, 0.05);
    println!("tilt error {tilt_off:.4} (off) and {tilt_on:.4} rad (on, refused)");
    assert_eq!(on.stats().level_ground_refused, 1);
    assert_eq!(on.stats().level_ground_updates, 0);
    assert!(
        (tilt_on - tilt_off).abs() < 1e-9,
        "a refused reading must leave the filter as if it were off"
    );
}

#[test]
fn a_filter_joining_in_the_landing_still_levels_from_the_feet() {
    // From the first tick: free fall, then alignment on a sample still braking the landing
    // (tests/alignment.rs), which the window's average must not take for a slope.
    let mut on = filter_with(true);
    let (tilt_on, _) = run_sway(&mut on, 0.0, 4.0, 0.0);
    println!("tilt error {tilt_on:.4} rad");
    assert_eq!(on.stats().level_ground_updates, 1);
    assert!(
        tilt_on < 0.0015,
        "tilt error with the level start: {tilt_on}"
    );
}
