//! The push-recovery plot: each variant's roll error from just before a push to the end of the
//! recovery window, on its gait-cycle mean (what the recovery is measured on) and raw, with
//! paper B's ±0.02 rad band and each variant's recovery marked (and named in the legend, with
//! the first return when an overshoot left the band again). `kennel reproduce paper-b`
//! and `kennel compare` (when the graph pushes) both write it.

use super::plots::{self, Line, Panel};
use super::recovery::{PushRecovery, RECOVERY_BAND, RECOVERY_WINDOW_S, RecoveryTrace};
use anyhow::Result;
use std::path::Path;

/// File name of the plot in a results folder.
pub const FILE: &str = "recovery.svg";

/// The plot starts this long before the push, s: the gait's rocking before it, for scale.
const BEFORE_S: f64 = 0.5;

/// One variant's roll error around the push, and the recovery measured on it.
pub struct Recovered {
    pub variant: String,
    pub trace: RecoveryTrace,
    pub recovery: PushRecovery,
}

impl Recovered {
    pub fn new(variant: impl Into<String>, trace: RecoveryTrace, push_at_s: f64) -> Self {
        let recovery = trace.recovery(push_at_s);
        Self {
            variant: variant.into(),
            trace,
            recovery,
        }
    }
}

/// Writes the plot of `runs` (all pushed alike) to `path`; `title` names the course, and the
/// push, `push_s` long, is shaded.
pub fn write(path: &Path, title: &str, push_s: f64, runs: &[Recovered]) -> Result<()> {
    let band = [(0.0, push_s, "push".to_string())];
    let rules = [-RECOVERY_BAND, RECOVERY_BAND];
    let panel = |what: &str,
                 series: fn(&RecoveryTrace) -> &[(f64, f64)],
                 recovery: fn(&PushRecovery) -> Option<f64>,
                 first_return: fn(&PushRecovery) -> Option<f64>| {
        Panel {
            title: format!("{title}: roll error after the push, {what}"),
            x_label: "time after the push's start (s)",
            y_label: "rad",
            lines: runs
                .iter()
                .map(|r| {
                    let mut label = match recovery(&r.recovery) {
                        Some(t) => format!("{}: {t:.3} s", r.variant),
                        None => {
                            let why = r.recovery.describe(None, r.trace.cut_by_fall);
                            format!("{}: {why}", r.variant)
                        }
                    };
                    // An overshoot out of the band: when the return first came back into it.
                    if let Some(back) = first_return(&r.recovery)
                        .filter(|back| recovery(&r.recovery) != Some(*back))
                    {
                        label.push_str(&format!(" (first back at {back:.3} s)"));
                    }
                    let shown = series(&r.trace)
                        .iter()
                        .copied()
                        .filter(|(t, _)| (-BEFORE_S..=RECOVERY_WINDOW_S).contains(t));
                    Line::new(label, plots::thin(shown, 2))
                })
                .collect(),
            bands: &band,
            y_rules: &rules,
            x_marks: runs
                .iter()
                .enumerate()
                .filter_map(|(i, r)| recovery(&r.recovery).map(|t| (t, i)))
                .collect(),
        }
    };
    let panels = [
        panel(
            "its gait-cycle mean (the recovery's measure)",
            |t| &t.cycle_mean,
            |r| r.recovery_s,
            |r| r.first_return_s,
        ),
        panel("raw", |t| &t.raw, |r| r.recovery_raw_s, |_| None),
    ];
    plots::write_svg(path, &panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot pushed over in the window: its legend said "the run ended first", against the
    /// table's "fell".
    #[test]
    fn a_robot_that_fell_in_the_window_is_said_to_have_fallen() {
        let raw: Vec<(f64, f64)> = (-450..1200).map(|k| (k as f64 * 1e-3, 0.1)).collect();
        let trace = |cut_by_fall| RecoveryTrace {
            cycle_mean: raw.clone(),
            raw: raw.clone(),
            rocking_before_push_rad: 0.0,
            cut_by_fall,
        };
        let runs = [
            Recovered::new("pushed-over", trace(true), 6.0),
            Recovered::new("cut-short", trace(false), 6.0),
        ];
        let dir = std::env::temp_dir().join(format!("kennel-recovery-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let path = dir.join(FILE);
        write(&path, "test", 0.2, &runs).expect("plot written");
        let svg = std::fs::read_to_string(&path).expect("plot read");
        std::fs::remove_dir_all(&dir).expect("scratch removed");
        assert!(svg.contains("pushed-over: fell"), "{svg}");
        assert!(!svg.contains("pushed-over: the run ended first"), "{svg}");
        assert!(svg.contains("cut-short: the run ended first"), "{svg}");
    }
}
