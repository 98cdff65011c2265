//! `kennel reproduce paper-b`: paper B's experiments on its robot. Table 1: the ErKF's error
//! against the ground truth while `sawbc` climbs `paper-b-slope`. Table 2 and the recovery
//! times: `sawbc`, `hp` and `sp` on `paper-b-rugged` with paper B's 100 N lateral push.

use super::experiment::Experiment;
use super::plots::{self, Line, Panel};
use super::recovery::{
    self, DEFAULT_STEP_PERIOD_S, PushRecovery, RECOVERY_WINDOW_S, RecoveryTrace, SETTLED_MEAN_S,
    SETTLED_S, first_push, first_push_start, push_phase_offset_s,
};
use super::recovery_plot::{self, Recovered};
use super::seeds::Figure;
use super::series::{Row, RunData, roll_pitch_yaw};
use super::stats::{FallCheck, Spread, improvement};
use super::{Finding, Reproduction};
use crate::accuracy::PAPER_B_RMSE;
use anyhow::{Result, bail};
use estimator::accuracy::{PoseSample, Table1Accumulator};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SLOPE_GRAPH: &str = include_str!("../../../graphs/sawbc-slope.toml");
const RUGGED_GRAPH: &str = include_str!("../../../graphs/sawbc-rugged.toml");
pub const VARIANTS: [&str; 3] = ["sawbc", "hp", "sp"];
const OURS: usize = 0;
/// Run lengths, s: the slope run covers the whole slope; the rugged runs the push and its
/// aftermath (full: well into the randomized section).
const SLOPE_S: (f64, f64) = (55.0, 25.0);
const RUGGED_S: (f64, f64) = (45.0, 20.0);
/// Paper B's push, `RUGGED_GRAPH`'s: 100 N along +y for 0.2 s, on the 0.2 rad ramp, from this
/// time plus a phase of the gait cycle per seed (`push_start`). The tables and plots read the
/// push from the recordings.
const PUSH_FROM_S: f64 = 12.0;
/// Errors before this are the filter's start-up and the stand-up, s.
const FROM_S: f64 = 3.0;
/// Paper B's Table 2: std of roll, pitch, yaw in degrees for SI (sawbc), HP, SP.
const PAPER_TABLE2: [[f64; 3]; 3] = [
    [1.6500, 2.2409, 0.6344],
    [2.7827, 4.4980, 2.3116],
    [2.0721, 3.2449, 1.2188],
];
/// Paper B's recovery times (roll error within 0.02 rad after the push), s.
const PAPER_RECOVERY_S: [f64; 3] = [0.978, 1.95, 1.456];

#[derive(Debug, Serialize)]
pub struct ErrorRow {
    pub error: &'static str,
    pub unit: &'static str,
    pub max: f64,
    pub min: f64,
    pub mean: f64,
    pub rmse: f64,
    pub paper_rmse: f64,
}

#[derive(Debug, Serialize)]
pub struct VariantRun {
    pub variant: String,
    pub recording: String,
    pub fall: FallCheck,
    /// Std of the roll, pitch, yaw error (true minus commanded) over the walk, degrees.
    pub orientation_std_deg: [f64; 3],
    #[serde(flatten)]
    pub push: PushRecovery,
    pub paper_orientation_std_deg: [f64; 3],
    pub paper_recovery_s: f64,
}

#[derive(Debug, Serialize)]
pub struct PaperB {
    pub seed: u64,
    pub quick: bool,
    pub slope_run: FallCheck,
    pub table1: Vec<ErrorRow>,
    pub runs: Vec<VariantRun>,
    /// sawbc's recovery speed-up over sp and hp, (ours, paper's).
    pub recovery_speedup: Vec<(String, [f64; 2])>,
    /// The same of the first return to the band (`PushRecovery::first_return_s`), (ours,
    /// paper's): paper B's figures read as returns rather than settling times.
    pub first_return_speedup: Vec<(String, [f64; 2])>,
    /// The first push as the plant applied it in the first rugged run: force (N, world) and
    /// length (s), which a `--set` may have changed from paper B's.
    pub push_force_n: [f64; 3],
    pub push_duration_s: f64,
    pub findings: Vec<Finding>,
}

/// When the push starts in the runs of `seed`, s: 12 s plus the seed's phase of sawbc's gait
/// cycle ([`push_phase_offset_s`]: seed 1 at 12 s, seed 2 0.618 of a cycle later, seed 3
/// 0.236, ...). With the same start on every seed, the seeds would only vary the sensor noise
/// and sample one phase.
pub fn push_start(seed: u64) -> f64 {
    PUSH_FROM_S + push_phase_offset_s(seed, DEFAULT_STEP_PERIOD_S)
}

/// The first instant the plant applied a push, s, read back from the recording.
fn recorded_push_start(data: &RunData) -> Result<f64> {
    first_push_start(data)
        .ok_or_else(|| anyhow::anyhow!("{}: the recording has no push", data.path))
}

fn pick(quick: bool, (full, short): (f64, f64)) -> f64 {
    if quick { short } else { full }
}

/// What [`experiments`] sets in each run's graph besides `experiment::SET_IN_EVERY_RUN`, which a
/// `--set` may not change (the push's
/// force and length may change; its start is the seed's).
pub const SET_HERE: &[(&[&str], &str)] = &[
    (
        &["controller", "params", "variant"],
        "it runs sawbc, hp and sp",
    ),
    (
        &["plant", "params", "pushes", "#", "start"],
        "the seed sets when the push lands",
    ),
];

pub fn experiments(seed: u64, quick: bool) -> Result<Vec<Experiment>> {
    let mut slope = Experiment::from_graph_text("erkf-slope", SLOPE_GRAPH)?;
    slope.set("seed", seed as i64);
    slope.set("duration_s", pick(quick, SLOPE_S));
    slope.set("name", "paper-b-erkf-slope");
    let mut out = vec![slope];
    for variant in VARIANTS {
        let mut e = Experiment::from_graph_text(&format!("rugged-{variant}"), RUGGED_GRAPH)?;
        e.set("seed", seed as i64);
        e.set("duration_s", pick(quick, RUGGED_S));
        e.set("name", format!("paper-b-rugged-{variant}"));
        let mut push = the_push(&e)?;
        push.insert("start".into(), push_start(seed).into());
        e.set_param("plant", &["pushes"], toml::Value::Array(vec![push.into()]))?;
        e.set_param("controller", &["variant"], variant)?;
        out.push(e);
    }
    Ok(out)
}

/// The rugged graph's one push, to be moved to the seed's start.
fn the_push(e: &Experiment) -> Result<toml::Table> {
    match e.param("plant", &["pushes"]).and_then(|p| p.as_array()) {
        Some(pushes) if pushes.len() == 1 => pushes[0]
            .as_table()
            .cloned()
            .ok_or_else(|| anyhow::anyhow!("graphs/sawbc-rugged.toml: the push is not a table")),
        _ => bail!("graphs/sawbc-rugged.toml: the plant needs exactly one [[node.params.pushes]]"),
    }
}

fn table1(data: &RunData) -> Result<Vec<ErrorRow>> {
    let truth: std::collections::HashMap<u64, PoseSample> = data
        .truth
        .iter()
        .map(|t| {
            let pose = PoseSample {
                position: t.base_position,
                orientation: t.base_orientation,
            };
            (t.header.origin_seq, pose)
        })
        .collect();
    let mut acc = Table1Accumulator::default();
    for e in &data.estimates {
        if (e.header.sim_time_ns as f64) * 1e-9 < FROM_S {
            continue;
        }
        if let Some(t) = truth.get(&e.header.origin_seq) {
            let estimate = PoseSample {
                position: e.position,
                orientation: e.orientation,
            };
            acc.add(&estimate, t)?;
        }
    }
    let table = acc.table()?;
    Ok(table
        .rows()
        .iter()
        .zip(PAPER_B_RMSE)
        .map(|((error, unit, s), paper_rmse)| ErrorRow {
            error,
            unit,
            max: s.max,
            min: s.min,
            mean: s.mean,
            rmse: s.rmse,
            paper_rmse,
        })
        .collect())
}

fn variant_run(i: usize, data: &RunData) -> Result<VariantRun> {
    let push_at = recorded_push_start(data)?;
    let rows = data.rows();
    let judged: Vec<&Row<'_>> = rows.iter().filter(|r| r.t >= FROM_S).collect();
    let mut spread = [Spread::default(); 3];
    for r in &judged {
        for (s, v) in spread.iter_mut().zip(r.orientation_error()) {
            s.push(v.to_degrees());
        }
    }
    let fall = data.fall_check();
    Ok(VariantRun {
        variant: VARIANTS[i].to_string(),
        recording: data.path.clone(),
        push: recovery::measure(judged, push_at, fall.fell_at_s),
        fall,
        orientation_std_deg: spread.map(|s| s.std()),
        paper_orientation_std_deg: PAPER_TABLE2[i],
        paper_recovery_s: PAPER_RECOVERY_S[i],
    })
}

fn findings(slope: &FallCheck, runs: &[VariantRun]) -> Vec<Finding> {
    let mut out = vec![Finding::new(
        "sawbc climbs paper-b-slope on the estimate without falling",
        slope.fell_at_s.is_none(),
    )];
    for run in runs {
        out.push(Finding::new(
            format!("{} walks paper-b-rugged through the push", run.variant),
            run.fall.fell_at_s.is_none(),
        ));
    }
    let ours = &runs[OURS];
    for (baseline, run) in runs.iter().enumerate().filter(|(i, _)| *i != OURS) {
        let other = VARIANTS[baseline];
        for (axis, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
            out.push(Finding::new(
                format!("sawbc's {name} deviation is below {other}'s"),
                ours.orientation_std_deg[axis] < run.orientation_std_deg[axis],
            ));
        }
        let faster = match (ours.push.recovery_s, run.push.recovery_s) {
            (Some(a), Some(b)) => a < b,
            (Some(_), None) => true,
            (None, _) => false,
        };
        out.push(Finding::new(
            format!("sawbc recovers from the push faster than {other}"),
            faster,
        ));
    }
    out
}

/// The tables and findings from the runs of [`experiments`], in their order.
pub fn analyse(seed: u64, quick: bool, recordings: &[RunData]) -> Result<PaperB> {
    let (slope, rugged) = recordings
        .split_first()
        .ok_or_else(|| anyhow::anyhow!("paper B: no recordings"))?;
    let table1 = table1(slope)?;
    let slope_run = slope.fall_check();
    let runs: Vec<VariantRun> = rugged
        .iter()
        .enumerate()
        .map(|(i, d)| variant_run(i, d))
        .collect::<Result<_>>()?;
    let speedup = |other: usize, time: fn(&PushRecovery) -> Option<f64>| {
        // A baseline that never left the band (0 s) has no speed-up over it: NaN, as for a
        // run that did not recover (the table says which).
        let ours = match (time(&runs[other].push), time(&runs[OURS].push)) {
            (Some(theirs), Some(ours)) if theirs > 0.0 => improvement(theirs, ours),
            _ => f64::NAN,
        };
        let paper = improvement(PAPER_RECOVERY_S[other], PAPER_RECOVERY_S[OURS]);
        (format!("over {}", VARIANTS[other]), [ours, paper])
    };
    let settling = |p: &PushRecovery| p.recovery_s;
    let first_return = |p: &PushRecovery| p.first_return_s;
    let recovery_speedup = vec![speedup(2, settling), speedup(1, settling)];
    let first_return_speedup = vec![speedup(2, first_return), speedup(1, first_return)];
    let findings = findings(&slope_run, &runs);
    let (push_force_n, push_duration_s) = match rugged.first() {
        Some(d) => applied_push(d)?,
        None => bail!("paper B: no rugged recordings"),
    };
    Ok(PaperB {
        seed,
        quick,
        slope_run,
        table1,
        runs,
        recovery_speedup,
        first_return_speedup,
        push_force_n,
        push_duration_s,
        findings,
    })
}

/// The force and length of the first push of a recording.
fn applied_push(data: &RunData) -> Result<([f64; 3], f64)> {
    let (start, end) = first_push(data)
        .ok_or_else(|| anyhow::anyhow!("{}: the recording has no push", data.path))?;
    let force = data
        .truth
        .iter()
        .find(|g| g.header.sim_time_ns as f64 * 1e-9 > start)
        .map_or([0.0; 3], |g| g.push_force);
    Ok((force, end - start))
}

impl Reproduction for PaperB {
    fn findings(&self) -> &[Finding] {
        &self.findings
    }

    /// Per variant, σ of roll, pitch and yaw (degrees), the recovery time (s) and the settled
    /// roll error (rad); sawbc's recovery speed-up over sp and hp (%, the goals); then
    /// the ErKF's RMSE per axis.
    fn figures(&self) -> Vec<Figure> {
        let mut out = Vec::new();
        for r in &self.runs {
            for (axis, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
                out.push(Figure {
                    name: format!("{} σ {name} (deg)", r.variant),
                    ours: r.orientation_std_deg[axis],
                    paper: r.paper_orientation_std_deg[axis],
                });
            }
            out.push(Figure {
                name: format!("{} recovery (s)", r.variant),
                ours: r.push.recovery_s.unwrap_or(f64::NAN),
                paper: r.paper_recovery_s,
            });
            out.push(Figure {
                name: format!("{} first return (s)", r.variant),
                ours: r.push.first_return_s.unwrap_or(f64::NAN),
                paper: r.paper_recovery_s,
            });
            // Paper B gives none.
            out.push(Figure {
                name: format!("{} settled roll error (rad)", r.variant),
                ours: r.push.settled_roll_error_rad,
                paper: f64::NAN,
            });
        }
        for (over, [ours, paper]) in &self.recovery_speedup {
            out.push(Figure {
                name: format!("sawbc's recovery speed-up {over} (%)"),
                ours: 100.0 * ours,
                paper: 100.0 * paper,
            });
        }
        for (over, [ours, paper]) in &self.first_return_speedup {
            out.push(Figure {
                name: format!("sawbc's first-return speed-up {over} (%)"),
                ours: 100.0 * ours,
                paper: 100.0 * paper,
            });
        }
        for row in &self.table1 {
            out.push(Figure {
                name: format!("ErKF RMSE {} ({})", row.error, row.unit),
                ours: row.rmse,
                paper: row.paper_rmse,
            });
        }
        out
    }

    fn markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Paper B (seed {}{})\n\n## Table 1: ErKF error while sawbc climbs `paper-b-slope`\n",
            self.seed,
            if self.quick { ", quick" } else { "" }
        );
        let fell = self
            .slope_run
            .fell_at_s
            .map_or("no".into(), |t| format!("at {t:.1} s"));
        let _ = writeln!(
            md,
            "Reached x = {:.1} m, fell: {fell}. Errors from t = {FROM_S} s.\n",
            self.slope_run.final_x_m
        );
        md.push_str(
            "| error | unit | max | min | mean | RMSE | paper RMSE |\n|---|---|---|---|---|---|---|\n",
        );
        for r in &self.table1 {
            let _ = writeln!(
                md,
                "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                r.error, r.unit, r.max, r.min, r.mean, r.rmse, r.paper_rmse
            );
        }
        let push_at = self.runs.first().map_or(f64::NAN, |r| r.push.push_at_s);
        let [fx, fy, fz] = self.push_force_n;
        let force = (fx * fx + fy * fy + fz * fz).sqrt();
        let lateral = if fx == 0.0 && fz == 0.0 {
            " lateral"
        } else {
            ""
        };
        let duration = self.push_duration_s;
        let _ = writeln!(
            md,
            "\n## Table 2 on `paper-b-rugged` with the {force:.0} N{lateral} push at \
             {push_at:.2} s ({duration:.2} s)\n\n\
             Std of the orientation error (true minus commanded) from t = {FROM_S} s, degrees. \
             Recovery: from the push's start until the roll error, averaged over one gait cycle, \
             stays within 0.02 rad (it must be inside over the last {SETTLED_S} s of the \
             {RECOVERY_WINDOW_S} s after the push). First return: until that mean, having left \
             the band, first comes back inside it; an overshoot that leaves the band again \
             delays the recovery, not the first return. The raw error's recovery and the gait's own \
             rocking (largest |roll error| in the 2 s before the push) are beside it: where the \
             rocking reaches 0.02 rad, the raw error cannot settle in the band. Settled: the \
             mean roll error over the window's last {SETTLED_MEAN_S} s (negative: on the push's \
             side; positive: an overshoot).\n"
        );
        md.push_str(
            "| method | fell | σ roll | σ pitch | σ yaw | recovery (s) | first return (s) | raw recovery (s) | rocking (rad) | settled (rad) | paper σ roll | paper σ pitch | paper σ yaw | paper recovery (s) |\n\
             |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in &self.runs {
            let fell = r
                .fall
                .fell_at_s
                .map_or("no".into(), |t| format!("at {t:.1} s"));
            let [a, b, c] = r.orientation_std_deg;
            let [pa, pb, pc] = r.paper_orientation_std_deg;
            let fell_in_window = r.push.fell_in_window(r.fall.fell_at_s);
            let recovery = |t: Option<f64>| r.push.describe(t, fell_in_window);
            let _ = writeln!(
                md,
                "| {} | {fell} | {a:.3} | {b:.3} | {c:.3} | {} | {} | {} | {:.4} | {:+.4} | {pa:.3} | {pb:.3} | {pc:.3} | {:.3} |",
                r.variant,
                recovery(r.push.recovery_s),
                recovery(r.push.first_return_s),
                recovery(r.push.recovery_raw_s),
                r.push.rocking_before_push_rad,
                r.push.settled_roll_error_rad,
                r.paper_recovery_s
            );
        }
        md.push_str(
            "\n| sawbc's speed-up | recovery | first return | paper |\n|---|---|---|---|\n",
        );
        let percent = |x: f64| {
            if x.is_finite() {
                format!("{:.0} %", 100.0 * x)
            } else {
                "– (one did not recover, or the other never left the band)".into()
            }
        };
        for ((name, [ours, paper]), (_, [first, _])) in
            self.recovery_speedup.iter().zip(&self.first_return_speedup)
        {
            let _ = writeln!(
                md,
                "| {name} | {} | {} | {:.0} % |",
                percent(*ours),
                percent(*first),
                100.0 * paper
            );
        }
        md.push_str(&super::findings_markdown(&self.findings));
        md
    }
}

/// Orientation angles of the three variants around the push, and the estimate against the
/// ground truth on the slope.
pub fn plot(out: &Path, recordings: &[RunData]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let (slope, runs) = recordings
        .split_first()
        .ok_or_else(|| anyhow::anyhow!("paper B: no recordings"))?;
    let truth: std::collections::HashMap<u64, &shared_types::GroundTruth> = slope
        .truth
        .iter()
        .map(|t| (t.header.origin_seq, t))
        .collect();
    let pairs: Vec<(f64, [f64; 6], [f64; 6])> = slope
        .estimates
        .iter()
        .step_by(20)
        .filter_map(|e| {
            let t = truth.get(&e.header.origin_seq)?;
            let pose = |p: &[f64; 3], q: &[f64; 4]| {
                let [r, pi, y] = roll_pitch_yaw(q);
                [p[0], p[1], p[2], r, pi, y]
            };
            Some((
                e.header.sim_time_ns as f64 * 1e-9,
                pose(&e.position, &e.orientation),
                pose(&t.base_position, &t.base_orientation),
            ))
        })
        .collect();
    let names = [
        ("X", "m"),
        ("Y", "m"),
        ("Z", "m"),
        ("roll", "rad"),
        ("pitch", "rad"),
        ("yaw", "rad"),
    ];
    let panels: Vec<Panel<'_>> = names
        .iter()
        .enumerate()
        .map(|(i, (name, unit))| Panel {
            title: format!("paper-b-slope, sawbc: {name}, estimate and ground truth"),
            x_label: "t (s)",
            y_label: unit,
            lines: vec![
                Line::new("estimate", pairs.iter().map(|p| (p.0, p.1[i])).collect()),
                Line::new(
                    "ground truth",
                    pairs.iter().map(|p| (p.0, p.2[i])).collect(),
                ),
            ],
            bands: &[],
            ..Default::default()
        })
        .collect();
    let path = out.join("estimate_vs_truth.svg");
    plots::write_svg(&path, &panels)?;
    written.push(path);

    // The push as the plant applied it (a `--set` may have changed it).
    let (push_at, push_end) = match runs.first() {
        Some(d) => {
            first_push(d).ok_or_else(|| anyhow::anyhow!("{}: the recording has no push", d.path))?
        }
        None => bail!("paper B: no rugged recordings to plot"),
    };
    let push_band = [(push_at, push_end, "push".to_string())];
    let panels: Vec<Panel<'_>> = ["roll", "pitch", "yaw"]
        .iter()
        .enumerate()
        .map(|(axis, name)| Panel {
            title: format!("paper-b-rugged: {name} error (true minus commanded)"),
            x_label: "t (s)",
            y_label: "rad",
            lines: variant_lines(runs, |r| r.orientation_error()[axis]),
            bands: &push_band,
            ..Default::default()
        })
        .collect();
    let path = out.join("orientation.svg");
    plots::write_svg(&path, &panels)?;
    written.push(path);

    // The impedance each variant used: sawbc's adaptation against hp's and sp's fixed values.
    let panels: Vec<Panel<'_>> = [(1, "lateral (y)", "N/m"), (3, "roll", "N m/rad")]
        .iter()
        .map(|&(axis, name, unit)| Panel {
            title: format!("paper-b-rugged: {name} stiffness of the trunk impedance"),
            x_label: "t (s)",
            y_label: unit,
            lines: variant_lines(runs, |r| r.diagnostics.impedance_stiffness[axis]),
            bands: &push_band,
            ..Default::default()
        })
        .collect();
    let path = out.join("stiffness.svg");
    plots::write_svg(&path, &panels)?;
    written.push(path);

    // The recovery close up, on the series it is measured on.
    let recovered = runs
        .iter()
        .zip(VARIANTS)
        .map(|(d, v)| {
            let at = recorded_push_start(d)?;
            let rows = d.rows();
            let judged = rows.iter().filter(|r| r.t >= FROM_S);
            let fell_at = d.fall_check().fell_at_s;
            Ok(Recovered::new(
                v,
                RecoveryTrace::of(judged, at, fell_at),
                at,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let path = out.join(recovery_plot::FILE);
    recovery_plot::write(&path, "paper-b-rugged", push_end - push_at, &recovered)?;
    written.push(path);
    Ok(written)
}

/// One line per variant's rugged run: `value` of every row from `FROM_S` on, thinned.
fn variant_lines(runs: &[RunData], value: impl Fn(&Row<'_>) -> f64) -> Vec<Line> {
    runs.iter()
        .zip(VARIANTS)
        .map(|(d, v)| {
            let rows = d.rows();
            let points = rows
                .iter()
                .filter(|r| r.t >= FROM_S)
                .map(|r| (r.t, value(r)));
            Line::new(v, plots::thin(points, 5))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twelve_seeds_push_at_twelve_phases_spread_over_the_gait_cycle() {
        assert_eq!(push_start(1), PUSH_FROM_S);
        let mut phases: Vec<f64> = (1..=12)
            .map(|seed| (push_start(seed) - PUSH_FROM_S) / DEFAULT_STEP_PERIOD_S)
            .collect();
        assert!(phases.iter().all(|p| (0.0..1.0).contains(p)), "{phases:?}");
        phases.sort_by(f64::total_cmp);
        let mut gaps: Vec<f64> = phases.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.push(1.0 + phases[0] - phases[11]);
        // Distinct, and no part of the cycle left out: with 12 even phases every gap is 1/12.
        assert!(gaps.iter().all(|g| (0.05..0.15).contains(g)), "{phases:?}");
    }

    #[test]
    fn the_rugged_graph_holds_paper_b_push_which_each_seed_moves() {
        let runs = experiments(2, true).expect("paper B's experiments");
        for run in &runs[1..] {
            let push = the_push(run).expect("one push");
            assert_eq!(push["start"].as_float(), Some(push_start(2)), "{push:?}");
            assert_eq!(push["duration"].as_float(), Some(0.2), "{push:?}");
            let force: Vec<f64> = push["force"]
                .as_array()
                .expect("force")
                .iter()
                .filter_map(|v| v.as_float())
                .collect();
            assert_eq!(force, [0.0, 100.0, 0.0]);
        }
        let graph = Experiment::from_graph_text("rugged", RUGGED_GRAPH).expect("the graph");
        assert_eq!(
            the_push(&graph).expect("one push")["start"].as_float(),
            Some(PUSH_FROM_S)
        );
    }
}
