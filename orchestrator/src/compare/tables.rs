//! `kennel compare`'s tables: one seed's, and the figures over the seeds.

use super::speedup;
use super::{Report, SeedsReport};
use crate::reproduce::recovery::{self, PushRecovery};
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
        "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6} {:>8}\n",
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
        "safe",
        "recov s"
    ));
    for r in &report.results {
        let fell = r.fell_at_s.map_or("no".to_string(), |t| format!("{t:.2}"));
        let recovered = match r.push {
            None => "–".to_string(),
            Some(PushRecovery {
                recovery_s: Some(t),
                ..
            }) => format!("{t:.3}"),
            Some(_) => "none".to_string(),
        };
        out.push_str(&format!(
            "{:<14} {:>8} {:>8.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>8.2} {:>6} {:>6} {:>8}\n",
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
            r.safe_mode_events,
            recovered
        ));
    }
    if let Some(push) = report.results.iter().find_map(|r| r.push) {
        out.push_str(&format!(
            "recov s: from the first push ({:.3} s) until the roll error, averaged over a gait \
             cycle, stays within {} rad (\"none\": not within {} s)\n",
            push.push_at_s,
            recovery::RECOVERY_BAND,
            recovery::RECOVERY_WINDOW_S
        ));
    }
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

/// The figures over the seeds: mean ± 95 % half-width per variant.
pub fn seeds_table(report: &SeedsReport) -> String {
    let seeds: Vec<String> = report.seeds.iter().map(u64::to_string).collect();
    let mut out = format!(
        "over seeds {}: mean ± half-width of its 95 % confidence interval (Student's t)\n",
        seeds.join(",")
    );
    out.push_str(&format!(
        "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>7}\n",
        "variant",
        "falls",
        "x m",
        "σ roll",
        "σ pitch",
        "σ yaw",
        "σ y mom",
        "recov s",
        "recov'd",
        "qp fail"
    ));
    let n = report.seeds.len();
    for v in &report.over_seeds {
        let (recovery, recovered) = match &v.recovery_s {
            Some(r) => (plus_minus(r, 3), format!("{}/{n}", v.recovered)),
            None => ("–".to_string(), "–".to_string()),
        };
        out.push_str(&format!(
            "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>7}\n",
            v.variant,
            format!("{}/{n}", v.falls),
            plus_minus(&v.final_x_m, 2),
            plus_minus(&v.std_roll_deg, 3),
            plus_minus(&v.std_pitch_deg, 3),
            plus_minus(&v.std_yaw_deg, 3),
            plus_minus(&v.std_y_momentum, 3),
            recovery,
            recovered,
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
