//! Closed-loop runs of the filter on the simulated A1 (motion: common::sway, feet planted).

mod common;

use common::*;
use estimator::{EstimatorConfig, Filter, StepOutcome, Table1, Table1Accumulator};

/// 20 s of sway on paper-b-slope's 0.2 rad section (x = 9 m); Table 1 after 2 s of settling.
fn slope_table(extra: &str) -> Table1 {
    let mut plant = plant("paper-b-slope", 9.0, extra);
    let mut f = filter();
    let mut acc = Table1Accumulator::default();
    run(
        &mut plant,
        &mut f,
        20.0,
        |_, _| {},
        |t, o, f, p| {
            if o == StepOutcome::Updated && t > 2.0 {
                acc.add(&estimate_pose(f), &truth_pose(p))
                    .expect("finite pose");
            }
        },
    );
    acc.table().expect("table")
}

#[test]
fn slope_rmse_within_bounds() {
    for seed in [0, 7, 123] {
        let t = slope_table(&format!("[sensors]\nseed = {seed}\n"));
        println!("seed {seed}\n{t}");
        // Position: GPS at 10 Hz (2-3 cm) fused with leg odometry; bounds at paper B's Table 1.
        assert!(t.x.rmse < 0.0083, "seed {seed}: X {}", t.x.rmse);
        assert!(t.y.rmse < 0.0075, "seed {seed}: Y {}", t.y.rmse);
        assert!(t.z.rmse < 0.0127, "seed {seed}: Z {}", t.z.rmse);
        // Attitude over these seeds: roll <= 0.005, pitch <= 0.0072, yaw <= 0.0046 rad. The
        // bounds leave about 1.7x for other seeds; tilt is only weakly separable from the
        // horizontal accel bias under this sway (docs/papers-estimator.md).
        assert!(t.roll.rmse < 0.0085, "seed {seed}: roll {}", t.roll.rmse);
        assert!(t.pitch.rmse < 0.012, "seed {seed}: pitch {}", t.pitch.rmse);
        assert!(t.yaw.rmse < 0.008, "seed {seed}: yaw {}", t.yaw.rmse);
    }
}

/// Two-sided 95 % bounds of the mean of `n` independent chi-square(`k`) samples:
/// chi2_{nk}(0.025) / n and chi2_{nk}(0.975) / n (Wilson-Hilferty: within 0.1 % here).
fn chi2_mean_bounds(k: f64, n: f64) -> (f64, f64) {
    let dof = n * k;
    let a = 2.0 / (9.0 * dof);
    let q = |z: f64| dof * (1.0 - a + z * a.sqrt()).powi(3) / n;
    (q(-1.959_964), q(1.959_964))
}

/// Mean NEES of position (3 dof) and of the whole error state (15) over `seeds` independent
/// runs of the planted-feet filter, started at 1 s (after the drop onto the slope, when the
/// feet slide while the trunk settles: outside the model), one sample a second from 2 s.
fn mean_nees(seeds: &[u64]) -> (f64, f64) {
    mean_nees_every(seeds, 1)
}

/// As [`mean_nees`], the filter taking every `stride`-th sample.
fn mean_nees_every(seeds: &[u64], stride: usize) -> (f64, f64) {
    let (mut sum_p, mut sum_full) = (0.0, 0.0);
    for &seed in seeds {
        let mut plant = plant("paper-b-slope", 9.0, &format!("[sensors]\nseed = {seed}\n"));
        let model = robot_model::load_robot("a1").expect("a1 model");
        let mut f = Filter::new(EstimatorConfig::planted_feet(), model).expect("filter");
        let (mut run_p, mut run_full, mut n) = (0.0, 0.0, 0.0);
        run_every(
            &mut plant,
            &mut f,
            1.0,
            20.0,
            stride,
            |_, _| {},
            |t, o, f, p| {
                let tick = (t * 1000.0).round() as u64;
                if o == StepOutcome::Updated
                    && t > 2.0
                    && (50..50 + stride as u64).contains(&(tick % 1000))
                {
                    let e = error_state(f, p);
                    let cov = f.covariance();
                    let ep = e.fixed_rows::<3>(0);
                    let pp = cov.fixed_view::<3, 3>(0, 0).try_inverse().expect("pos cov");
                    run_p += (ep.transpose() * pp * ep)[(0, 0)];
                    run_full += (e.transpose() * cov.try_inverse().expect("cov") * e)[(0, 0)];
                    n += 1.0;
                }
            },
        );
        println!(
            "seed {seed}: mean position NEES {:.2}, full {:.2}",
            run_p / n,
            run_full / n
        );
        sum_p += run_p / n;
        sum_full += run_full / n;
    }
    let runs = seeds.len() as f64;
    (sum_p / runs, sum_full / runs)
}

/// Consistency: the mean NEES lies inside its two-sided chi-square 95 % bounds. Effective N
/// is the number of runs: samples 1 s apart within a run are correlated (GPS averages the
/// position over about 5 s; the bias errors hardly change in a run), so each run's mean
/// counts as one chi-square sample. Its true spread is smaller, so these bounds are wider
/// than exact ones, never narrower.
#[test]
fn nees_is_within_chi_square_bounds() {
    let seeds = [1, 2, 3, 4, 5, 6, 7, 8];
    let (mean_p, mean_full) = mean_nees(&seeds);
    let n = seeds.len() as f64;
    let (lo_p, hi_p) = chi2_mean_bounds(3.0, n);
    let (lo_f, hi_f) = chi2_mean_bounds(15.0, n);
    println!(
        "mean position NEES {mean_p:.3} in [{lo_p:.2}, {hi_p:.2}], full {mean_full:.3} in [{lo_f:.2}, {hi_f:.2}]"
    );
    assert!((lo_p..=hi_p).contains(&mean_p), "position NEES {mean_p}");
    assert!((lo_f..=hi_f).contains(&mean_full), "full NEES {mean_full}");
}

/// An estimator node at a tenth of the plant's rate merges the ten readings of each step
/// (`Filter::step_readings`), and the filter stays consistent: full NEES
/// 12.9 (14.8 at the plant's rate). Taking the newest reading alone put it at 166: one
/// reading's noise held over ten readings' time, and one joint-velocity difference carrying
/// all its noise where the leg update's setting counts on consecutive differences cancelling.
/// The merge alone left 32.9: its means stand for the middle of the step, 4.5 ms before its
/// end, where the sway's acceleration had moved the velocity by more than its uncertainty.
#[test]
fn nees_is_within_chi_square_bounds_at_a_tenth_of_the_imu_rate() {
    let seeds = [1, 2, 3, 4, 5, 6, 7, 8];
    let (mean_p, mean_full) = mean_nees_every(&seeds, 10);
    let n = seeds.len() as f64;
    let (lo_p, hi_p) = chi2_mean_bounds(3.0, n);
    let (lo_f, hi_f) = chi2_mean_bounds(15.0, n);
    println!(
        "every 10th sample: mean position NEES {mean_p:.3} in [{lo_p:.2}, {hi_p:.2}], full {mean_full:.3} in [{lo_f:.2}, {hi_f:.2}]"
    );
    assert!((lo_p..=hi_p).contains(&mean_p), "position NEES {mean_p}");
    assert!((lo_f..=hi_f).contains(&mean_full), "full NEES {mean_full}");
}

#[test]
fn gps_dropout_grows_uncertainty_and_recovers() {
    let extra = "[sensors.gps]\ndropouts = [{ start = 8.0, duration = 5.0 }]\n";
    let mut plant = plant("paper-b-slope", 9.0, extra);
    let mut f = filter();
    let (mut sd_before, mut sd_end, mut sd_after) = (0.0, 0.0, 0.0);
    let (mut err_after, mut max_err_dropout) = (0.0, 0.0f64);
    let mut last_sd = 0.0;
    run(
        &mut plant,
        &mut f,
        16.0,
        |_, _| {},
        |t, _, f, p| {
            let sd = f.covariance()[(0, 0)].sqrt();
            let e = error_state(f, p);
            let err = norm3(&e.as_slice()[0..3]);
            let tick = (t * 1000.0).round() as u64;
            if tick == 7950 {
                sd_before = sd;
            }
            if (8000..13000).contains(&tick) {
                max_err_dropout = max_err_dropout.max(err);
                // Without fixes the position variance only grows.
                if tick.is_multiple_of(1000) {
                    assert!(sd > last_sd, "sd {sd} at {t} s not above {last_sd}");
                    last_sd = sd;
                }
            }
            if tick == 12990 {
                sd_end = sd;
            }
            if tick == 15950 {
                sd_after = sd;
                err_after = err;
            }
        },
    );
    println!(
        "sd x before {sd_before} end of dropout {sd_end} after {sd_after}; max err in dropout {max_err_dropout}, err after {err_after}"
    );
    assert!(sd_end > 1.1 * sd_before, "uncertainty must grow");
    assert!(sd_after < 1.05 * sd_before, "uncertainty must come back");
    assert!(err_after < 0.01, "estimate must recover: {err_after}");
}

#[test]
fn nan_samples_are_rejected_and_counted() {
    let mut plant = plant("paper-b-slope", 9.0, "");
    let mut f = filter();
    let mut last_err = 0.0;
    run(
        &mut plant,
        &mut f,
        8.0,
        |t, s| {
            let tick = (t * 1000.0).round() as u64;
            // Ten poisoned samples, NaN in a different field each time.
            if (5000..6000).contains(&tick) && tick.is_multiple_of(100) {
                match (tick / 100) % 3 {
                    0 => s.imu_specific_force[1] = f64::NAN,
                    1 => s.joint_velocity[4] = f64::INFINITY,
                    _ => s.foot_normal_force[2] = f64::NAN,
                }
            }
        },
        |_, _, f, p| {
            let e = f.estimate();
            assert!(
                e.position
                    .iter()
                    .chain(&e.covariance_diagonal)
                    .all(|v| v.is_finite())
            );
            last_err = norm3(&error_state(f, p).as_slice()[0..3]);
        },
    );
    assert_eq!(f.stats().rejected_samples, 10);
    assert_eq!(f.estimate().rejected_samples, 10);
    assert!(last_err < 0.03, "filter must go on: {last_err}");
}

#[test]
fn accel_bias_step_is_tracked() {
    let mut plant = plant("paper-b-slope", 9.0, "");
    let mut f = filter();
    let step = 0.3;
    let mut errs = Vec::new();
    run(
        &mut plant,
        &mut f,
        20.0,
        |t, s| {
            if t >= 4.0 {
                s.imu_specific_force[2] += step;
            }
        },
        |t, _, f, p| {
            let tick = (t * 1000.0).round() as u64;
            if tick >= 4000 && tick.is_multiple_of(2000) {
                let truth = p.world().sensors.imu.accel_bias().z + step;
                errs.push(f.state().accel_bias.z - truth);
            }
        },
    );
    println!("accel bias z error every 2 s after a {step} m/s^2 step at 4 s: {errs:?}");
    // The filter models the bias as a slow random walk (the sim's 3e-3 m/s^3/sqrt(Hz)) under
    // 0.015 m/s^2/sqrt(Hz) of velocity noise, so a step is followed with a time constant of about
    // sqrt(q_v / q_ba) = 5 s (about 4 s measured): the error must shrink every 2 s and be below
    // half the step 16 s after it.
    for w in errs[1..].windows(2) {
        assert!(w[1].abs() < w[0].abs(), "not converging: {errs:?}");
    }
    let last = errs.last().copied().unwrap_or(f64::NAN);
    assert!(last.abs() < 0.5 * step, "{errs:?}");
}

#[test]
fn gps_glitch_is_gated() {
    let mut plant = plant("paper-b-slope", 9.0, "");
    let mut f = filter();
    let mut max_err: f64 = 0.0;
    run(
        &mut plant,
        &mut f,
        8.0,
        |t, s| {
            // One fix 1 m off at t = 5 s.
            if (t * 1000.0).round() as u64 == 5000 {
                assert_eq!(s.gps_valid, 1);
                s.gps_position[0] += 1.0;
            }
        },
        |t, _, f, p| {
            if t > 4.0 {
                max_err = max_err.max(norm3(&error_state(f, p).as_slice()[0..3]));
            }
        },
    );
    assert_eq!(f.stats().gated_gps_updates, 1);
    assert!(max_err < 0.02, "glitch leaked into the estimate: {max_err}");
}

#[test]
fn slipping_foot_is_gated() {
    let mut plant = plant("paper-b-slope", 9.0, "");
    let mut f = filter();
    let mut fl_confidence_in_slip: f64 = 0.0;
    let mut max_err: f64 = 0.0;
    let before = std::cell::Cell::new(0);
    run(
        &mut plant,
        &mut f,
        8.0,
        |t, s| {
            // The FL foot "slides": its knee reports 3 rad/s more for 50 ms from t = 5 s.
            if (5.0..5.05).contains(&t) {
                s.joint_velocity[5] += 3.0;
            }
        },
        |t, _, f, p| {
            if (t * 1000.0).round() as u64 == 4999 {
                before.set(f.stats().gated_leg_updates);
            }
            if (5.0..5.05).contains(&t) {
                fl_confidence_in_slip = fl_confidence_in_slip.max(f.stance_confidence()[1]);
            }
            if t > 4.0 {
                max_err = max_err.max(norm3(&error_state(f, p).as_slice()[3..6]));
            }
        },
    );
    let gated = f.stats().gated_leg_updates - before.get();
    println!("gated leg updates in the slip: {gated}, max velocity error {max_err}");
    assert!(gated >= 45, "only {gated} of 50 slipping updates gated");
    assert_eq!(fl_confidence_in_slip, 0.0);
    assert!(max_err < 0.05, "{max_err}");
}
