//! `kennel compare`'s tables: one seed's, and the figures over the seeds.

use super::judge::VariantResult;
use super::speedup;
use super::{Report, SeedsReport};
use crate::reproduce::recovery;
use crate::reproduce::seeds::SeedSpread;
use controller::node_params::WalkCommand;

/// One seed's comparison.
pub fn table(report: &Report) -> String {
    let mut out = format!(
        "{} in lockstep, seed {}, {} s, {}, judged from {} s (angles: true minus commanded, deg; y mom: true minus desired y momentum, kg m/s)\n",
        report.graph,
        report.seed,
        report.duration_s,
        commanded(report.commanded.as_ref()),
        report.from_s
    );
    out.push_str(&format!(
        "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6}\n",
        "variant",
        "fell s",
        "x m",
        "speed",
        "σ roll",
        "σ pitch",
        "σ yaw",
        "σ y mom",
        "max roll",
        "max pit",
        "qp fail",
        "safe"
    ));
    for r in &report.results {
        let fell = r.fell_at_s.map_or("no".to_string(), |t| format!("{t:.2}"));
        out.push_str(&format!(
            "{:<14} {:>8} {:>8.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>8.2} {:>6} {:>6}\n",
            r.variant,
            fell,
            r.final_x_m,
            r.speed_m_s,
            r.std_roll_deg,
            r.std_pitch_deg,
            r.std_yaw_deg,
            r.std_y_momentum,
            r.max_roll_deg,
            r.max_pitch_deg,
            r.qp_failures,
            r.safe_mode_events
        ));
    }
    out.push_str(&push_table(&report.results));
    if let Some(line) = speedup::line(&report.recovery_speedup, 1) {
        out.push_str(&line);
    }
    for r in &report.results {
        out.push_str(&format!("recording {}: {}\n", r.variant, r.recording));
    }
    out.push_str(&format!("plot (roll, pitch, yaw error): {}\n", report.plot));
    if let Some(path) = &report.recovery_plot {
        out.push_str(&format!("plot (roll error around the push): {path}\n"));
    }
    out
}

/// Each variant's return from the first push in detail (empty without a push): the recovery
/// beside the first return into the band, the raw error's recovery, the gait's rocking before
/// the push and where the return settles.
fn push_table(results: &[VariantResult]) -> String {
    let Some(first) = results.iter().find_map(|r| r.push) else {
        return String::new();
    };
    let time = |t: Option<f64>| t.map_or("none".to_string(), |t| format!("{t:.3}"));
    // A robot that fell within the window has no return to judge (its trace ends there).
    let fell = |r: &VariantResult, p: &recovery::PushRecovery| p.fell_in_window(r.fell_at_s);
    let mut out = format!(
        "the first push, at {:.3} s:\n{:<14} {:>8} {:>8} {:>8} {:>8} {:>8}\n",
        first.push_at_s, "variant", "recov s", "return s", "raw s", "rocking", "settled"
    );
    for r in results {
        let Some(p) = r.push else { continue };
        let (recovery, raw, settled) = if p.window_observed {
            (
                time(p.recovery_s),
                time(p.recovery_raw_s),
                format!("{:+.4}", p.settled_roll_error_rad),
            )
        } else {
            let short = if fell(r, &p) { "fell" } else { "cut" }.to_string();
            (short.clone(), short.clone(), short)
        };
        out.push_str(&format!(
            "{:<14} {:>8} {:>8} {:>8} {:>8.4} {:>8}\n",
            r.variant,
            recovery,
            time(p.first_return_s),
            raw,
            p.rocking_before_push_rad,
            settled
        ));
    }
    out.push_str(&format!(
        "recov s: from the push's start until the roll error, averaged over a gait cycle, stays \
         within {} rad (\"none\": not within {} s); return s: until that mean, having left the \
         band, is first back inside it (an overshoot delays only recov s); raw s: recov s on the \
         raw error; rocking: largest |roll error| in the 2 s before the push, rad; settled: mean \
         roll error 2-3 s after it, rad (negative: the push's side)\n",
        recovery::RECOVERY_BAND,
        recovery::RECOVERY_WINDOW_S
    ));
    if results
        .iter()
        .any(|r| r.push.is_some_and(|p| !p.window_observed && fell(r, &p)))
    {
        out.push_str(&format!(
            "fell: the robot fell before {} s after the push had passed, so it has no return to \
             judge (a return before the fall is shown)\n",
            recovery::RECOVERY_WINDOW_S
        ));
    }
    if results
        .iter()
        .any(|r| r.push.is_some_and(|p| !p.window_observed && !fell(r, &p)))
    {
        out.push_str(&format!(
            "cut: the run ends less than {} s after the push, so whether the error stays in the \
             band cannot be seen; run longer (--duration)\n",
            recovery::RECOVERY_WINDOW_S
        ));
    }
    out
}

/// The figures over the seeds: mean ± 95 % half-width per variant.
pub fn seeds_table(report: &SeedsReport) -> String {
    let seeds: Vec<String> = report.seeds.iter().map(u64::to_string).collect();
    let mut out = format!(
        "over seeds {}: mean ± half-width of its 95 % confidence interval (Student's t; \"(1)\": one seed has a value)\n",
        seeds.join(",")
    );
    out.push_str(&format!(
        "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>15} {:>7}\n",
        "variant",
        "falls",
        "x m",
        "σ roll",
        "σ pitch",
        "σ yaw",
        "σ y mom",
        "recov s",
        "recov'd",
        "return s",
        "qp fail"
    ));
    let n = report.seeds.len();
    let pushed =
        |s: &Option<SeedSpread>| s.as_ref().map_or("–".to_string(), |s| plus_minus(s, 3));
    for v in &report.over_seeds {
        let recovered = match &v.recovery_s {
            Some(_) => format!("{}/{n}", v.recovered),
            None => "–".to_string(),
        };
        out.push_str(&format!(
            "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>15} {:>7}\n",
            v.variant,
            format!("{}/{n}", v.falls),
            plus_minus(&v.final_x_m, 2),
            plus_minus(&v.std_roll_deg, 3),
            plus_minus(&v.std_pitch_deg, 3),
            plus_minus(&v.std_yaw_deg, 3),
            plus_minus(&v.std_y_momentum, 3),
            pushed(&v.recovery_s),
            recovered,
            pushed(&v.first_return_s),
            v.qp_failures
        ));
    }
    if let Some(line) = speedup::line(&report.recovery_speedup, n) {
        out.push_str(&line);
    }
    out
}

fn plus_minus(s: &SeedSpread, decimals: usize) -> String {
    if s.mean.is_nan() {
        return "–".to_string();
    }
    if s.ci95.is_nan() {
        // One seed has a value: no interval to give.
        return format!("{:.decimals$} (1)", s.mean);
    }
    format!("{:.decimals$} ± {:.decimals$}", s.mean, s.ci95)
}

/// The walk every variant was commanded, for a table's title.
fn commanded(walk: Option<&WalkCommand>) -> String {
    match walk {
        Some(w) => format!(
            "every variant commanded {}, {} m/s and {} rad/s",
            w.velocity[0], w.velocity[1], w.yaw_rate
        ),
        None => "no velocity command (the node follows its params.course, or stands)".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::judge::test_result;
    use crate::reproduce::recovery::PushRecovery;

    #[test]
    fn the_push_table_gives_each_pushed_variant_s_return_and_none_without_a_push() {
        let pushed = |recovery_s, first_return_s| {
            Some(PushRecovery {
                push_at_s: 12.0,
                recovery_s,
                recovery_raw_s: None,
                first_return_s,
                rocking_before_push_rad: 0.0153,
                window_observed: true,
                settled_roll_error_rad: -0.0047,
            })
        };
        let table = push_table(&[
            test_result("hp", pushed(Some(1.577), Some(0.653))),
            test_result("sp", pushed(None, None)),
        ]);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines[0], "the first push, at 12.000 s:");
        let row = |i: usize| lines[i].split_whitespace().collect::<Vec<_>>();
        assert_eq!(
            row(2),
            ["hp", "1.577", "0.653", "none", "0.0153", "-0.0047"]
        );
        assert_eq!(row(3), ["sp", "none", "none", "none", "0.0153", "-0.0047"]);
        assert!(push_table(&[test_result("vmc", None)]).is_empty());
        let ended = Some(PushRecovery {
            window_observed: false,
            settled_roll_error_rad: f64::NAN,
            ..pushed(None, Some(0.7)).expect("pushed")
        });
        let table = push_table(&[test_result("zmp", ended)]);
        let row: Vec<&str> = table
            .lines()
            .nth(2)
            .expect("row")
            .split_whitespace()
            .collect();
        assert_eq!(row, ["zmp", "cut", "0.700", "cut", "0.0153", "cut"]);
        assert!(
            table.contains("cut: the run ends less than 3 s after the push"),
            "{table}"
        );
    }
}
