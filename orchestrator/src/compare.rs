//! `kennel compare [GRAPH] --variants a,b,...`: the same graph run once per controller variant,
//! in lockstep with the same seed, so the variants see the same terrain, sensor noise and
//! pushes; each run recorded, and one table of how each walked, judged from the ground truth.
//! With several seeds (`--seed 1,2,3`) every seed is such a comparison, and each figure is
//! also given over the seeds (mean, 95 % half-width, range), as `kennel reproduce` does.

use crate::graph;
use crate::reproduce::experiment::Experiment;
use crate::reproduce::recovery::{self, PushRecovery};
use crate::reproduce::seeds::{SeedSpread, spread};
use crate::reproduce::series::RunData;
use crate::reproduce::stats::Spread;
use anyhow::{Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Graph file (the embedded default without it); run in lockstep whatever its clock, and
    /// without its nodes' restart policies.
    graph: Option<PathBuf>,
    /// Controller variants to run, comma separated (e.g. vmc,zmp,terrain-vmc).
    #[arg(long, value_delimiter = ',', required = true)]
    variants: Vec<String>,
    /// The controller node whose variant changes.
    #[arg(long, default_value = "controller")]
    node: String,
    /// Override the graph's duration, s.
    #[arg(long)]
    duration: Option<f64>,
    /// Override the graph's seed; several, comma separated, run the comparison once per seed
    /// (recordings in `DIR/seed-<N>/`) and add each figure's spread over the seeds.
    #[arg(long, value_delimiter = ',')]
    seed: Vec<u64>,
    /// Judge from this simulated time on, s (the stand-up excluded).
    #[arg(long, default_value_t = 2.0)]
    from: f64,
    /// Folder for the recordings, one `<variant>.mcap` each (per seed with several seeds).
    #[arg(long, value_name = "DIR", default_value = "results/compare")]
    out: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// How one variant walked, from `from_s` on. Angles in degrees.
#[derive(Debug, Serialize)]
struct VariantResult {
    variant: String,
    /// Simulated time of the first fall (trunk below 60 % of its standing height, or |roll| or
    /// |pitch| above 0.6 rad), s.
    fell_at_s: Option<f64>,
    /// Largest x reached, m.
    final_x_m: f64,
    /// Horizontal displacement over the judged time, divided by it, m/s.
    speed_m_s: f64,
    /// Standard deviation of true minus commanded roll, pitch, yaw.
    std_roll_deg: f64,
    std_pitch_deg: f64,
    std_yaw_deg: f64,
    /// Largest |true minus commanded| roll and pitch.
    max_roll_deg: f64,
    max_pitch_deg: f64,
    /// QP failures over the whole run.
    qp_failures: u64,
    /// Plant safe-mode entries over the whole run.
    safe_mode_events: u64,
    /// The recovery from the graph's first push (paper B's measure), if it has one.
    push: Option<PushRecovery>,
    recording: String,
}

#[derive(Debug, Serialize)]
struct Report {
    graph: String,
    seed: u64,
    duration_s: f64,
    from_s: f64,
    results: Vec<VariantResult>,
}

/// Several seeds: each seed's report, and each variant's figures over the seeds.
#[derive(Debug, Serialize)]
struct SeedsReport {
    graph: String,
    seeds: Vec<u64>,
    duration_s: f64,
    from_s: f64,
    per_seed: Vec<Report>,
    over_seeds: Vec<VariantSpread>,
}

/// One variant over the seeds. A seed on which it fell, or did not recover within the window,
/// has no recovery; the other figures count every seed.
#[derive(Debug, Serialize)]
struct VariantSpread {
    variant: String,
    /// Seeds on which it fell.
    falls: usize,
    final_x_m: SeedSpread,
    speed_m_s: SeedSpread,
    std_roll_deg: SeedSpread,
    std_pitch_deg: SeedSpread,
    std_yaw_deg: SeedSpread,
    max_roll_deg: SeedSpread,
    max_pitch_deg: SeedSpread,
    /// The graph has a push: the recovery from it, over the seeds that recovered.
    recovery_s: Option<SeedSpread>,
    /// Seeds that recovered from the push.
    recovered: usize,
    /// QP failures over all the runs.
    qp_failures: u64,
}

pub fn run(args: CompareArgs) -> Result<()> {
    let resolved = graph::load(args.graph.as_deref())?;
    let at = |what: String| format!("{}: {what}", resolved.source);
    let Some(node) = resolved.graph.nodes.iter().find(|n| n.name == args.node) else {
        bail!(at(format!("no node named \"{}\" (--node)", args.node)));
    };
    if node.kind.as_deref() != Some(graph::CONTROLLER_KIND) {
        bail!(at(format!(
            "node \"{}\" is not of kind \"{}\"",
            args.node,
            graph::CONTROLLER_KIND
        )));
    }
    let seeds = if args.seed.is_empty() {
        vec![resolved.graph.seed]
    } else {
        args.seed.clone()
    };
    for (i, seed) in seeds.iter().enumerate() {
        if seeds[..i].contains(seed) {
            bail!("--seed: seed {seed} is given twice");
        }
    }
    let duration_s = args.duration.unwrap_or(resolved.graph.duration_s);
    if !(duration_s > 0.0 && duration_s.is_finite()) {
        bail!(at(format!(
            "compare needs a bounded run: duration_s = {duration_s}; give --duration"
        )));
    }
    if !(args.from >= 0.0 && args.from < duration_s) {
        bail!("--from {}: must be in [0, {duration_s}) s", args.from);
    }
    for (i, v) in args.variants.iter().enumerate() {
        if args.variants[..i].contains(v) {
            bail!("--variants: \"{v}\" is given twice");
        }
    }
    // Every variant's graph is checked before any runs, so a misspelled one costs nothing.
    let mut experiments = Vec::new();
    for &seed in &seeds {
        let mut of_seed = Vec::new();
        for variant in &args.variants {
            let mut e = Experiment::from_graph_text(variant, &resolved.text)?
                .with_source(format!("{} with variant \"{variant}\"", resolved.source));
            e.make_lockstep();
            e.set("duration_s", duration_s);
            e.set("seed", seed as i64);
            e.set_param(&args.node, &["variant"], variant.as_str())?;
            e.check()?;
            of_seed.push(e);
        }
        experiments.push((seed, of_seed));
    }
    let several = seeds.len() > 1;
    let mut reports = Vec::new();
    for (seed, of_seed) in &experiments {
        let dir = if several {
            args.out.join(format!("seed-{seed}"))
        } else {
            args.out.clone()
        };
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
        let recordings = crate::reproduce::run_all(of_seed, &dir)?;
        let mut results = Vec::new();
        for (variant, path) in args.variants.iter().zip(&recordings) {
            results.push(judge(variant, path, args.from)?);
        }
        reports.push(Report {
            graph: resolved.source.clone(),
            seed: *seed,
            duration_s,
            from_s: args.from,
            results,
        });
    }
    if !several {
        let report = &reports[0];
        if args.json {
            println!("{}", serde_json::to_string_pretty(report)?);
        } else {
            print!("{}", table(report));
        }
        return Ok(());
    }
    let over_seeds = args
        .variants
        .iter()
        .enumerate()
        .map(|(i, variant)| over_seeds(variant, reports.iter().map(|r| &r.results[i])))
        .collect();
    let report = SeedsReport {
        graph: resolved.source.clone(),
        seeds,
        duration_s,
        from_s: args.from,
        per_seed: reports,
        over_seeds,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for r in &report.per_seed {
            println!("{}", table(r));
        }
        print!("{}", seeds_table(&report));
    }
    Ok(())
}

/// One variant's results on every seed, as spreads.
fn over_seeds<'a>(
    variant: &str,
    runs: impl Iterator<Item = &'a VariantResult> + Clone,
) -> VariantSpread {
    let of = |f: fn(&VariantResult) -> f64| spread(&runs.clone().map(f).collect::<Vec<_>>());
    let recoveries: Vec<f64> = runs
        .clone()
        .filter_map(|r| r.push)
        .map(|p| p.recovery_s.unwrap_or(f64::NAN))
        .collect();
    VariantSpread {
        variant: variant.to_string(),
        falls: runs.clone().filter(|r| r.fell_at_s.is_some()).count(),
        final_x_m: of(|r| r.final_x_m),
        speed_m_s: of(|r| r.speed_m_s),
        std_roll_deg: of(|r| r.std_roll_deg),
        std_pitch_deg: of(|r| r.std_pitch_deg),
        std_yaw_deg: of(|r| r.std_yaw_deg),
        max_roll_deg: of(|r| r.max_roll_deg),
        max_pitch_deg: of(|r| r.max_pitch_deg),
        recovery_s: (!recoveries.is_empty()).then(|| spread(&recoveries)),
        recovered: recoveries.iter().filter(|t| t.is_finite()).count(),
        qp_failures: runs.map(|r| r.qp_failures).sum(),
    }
}

fn judge(variant: &str, path: &Path, from_s: f64) -> Result<VariantResult> {
    let data = RunData::read(path)?;
    let fall = data.fall_check();
    let rows: Vec<_> = data.rows().into_iter().filter(|r| r.t >= from_s).collect();
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        bail!("{}: no controller tick after {from_s} s", path.display());
    };
    let push = recovery::first_push_start(&data).map(|at| recovery::measure(&rows, at));
    let mut spread = [Spread::default(); 3];
    let (mut max_roll, mut max_pitch) = (0.0_f64, 0.0_f64);
    for r in &rows {
        let e = r.orientation_error();
        for (s, v) in spread.iter_mut().zip(e) {
            s.push(v);
        }
        max_roll = max_roll.max(e[0].abs());
        max_pitch = max_pitch.max(e[1].abs());
    }
    let horizontal = |r: &crate::reproduce::series::Row<'_>| {
        [r.truth.base_position[0], r.truth.base_position[1]]
    };
    let ([x0, y0], [x1, y1]) = (horizontal(first), horizontal(last));
    let judged_s = last.t - first.t;
    let speed = if judged_s > 0.0 {
        (x1 - x0).hypot(y1 - y0) / judged_s
    } else {
        0.0
    };
    Ok(VariantResult {
        variant: variant.to_string(),
        fell_at_s: fall.fell_at_s,
        final_x_m: fall.final_x_m,
        speed_m_s: speed,
        std_roll_deg: spread[0].std().to_degrees(),
        std_pitch_deg: spread[1].std().to_degrees(),
        std_yaw_deg: spread[2].std().to_degrees(),
        max_roll_deg: max_roll.to_degrees(),
        max_pitch_deg: max_pitch.to_degrees(),
        qp_failures: data.diagnostics.last().map_or(0, |d| d.qp_failures),
        safe_mode_events: data.truth.last().map_or(0, |t| t.safe_mode_events),
        push,
        recording: path.display().to_string(),
    })
}

fn table(report: &Report) -> String {
    let mut out = format!(
        "{} in lockstep, seed {}, {} s, judged from {} s (angles: true minus commanded, deg)\n",
        report.graph, report.seed, report.duration_s, report.from_s
    );
    out.push_str(&format!(
        "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6} {:>8}\n",
        "variant",
        "fell s",
        "x m",
        "speed",
        "σ roll",
        "σ pitch",
        "σ yaw",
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
            "{:<14} {:>8} {:>8.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.2} {:>8.2} {:>6} {:>6} {:>8}\n",
            r.variant,
            fell,
            r.final_x_m,
            r.speed_m_s,
            r.std_roll_deg,
            r.std_pitch_deg,
            r.std_yaw_deg,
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
    for r in &report.results {
        out.push_str(&format!("recording {}: {}\n", r.variant, r.recording));
    }
    out
}

/// The figures over the seeds: mean ± 95 % half-width per variant.
fn seeds_table(report: &SeedsReport) -> String {
    let seeds: Vec<String> = report.seeds.iter().map(u64::to_string).collect();
    let mut out = format!(
        "over seeds {}: mean ± half-width of its 95 % confidence interval (Student's t)\n",
        seeds.join(",")
    );
    out.push_str(&format!(
        "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>7}\n",
        "variant", "falls", "x m", "σ roll", "σ pitch", "σ yaw", "recov s", "recov'd", "qp fail"
    ));
    let n = report.seeds.len();
    for v in &report.over_seeds {
        let (recovery, recovered) = match &v.recovery_s {
            Some(r) => (plus_minus(r, 3), format!("{}/{n}", v.recovered)),
            None => ("–".to_string(), "–".to_string()),
        };
        out.push_str(&format!(
            "{:<14} {:>6} {:>15} {:>15} {:>15} {:>15} {:>15} {:>8} {:>7}\n",
            v.variant,
            format!("{}/{n}", v.falls),
            plus_minus(&v.final_x_m, 2),
            plus_minus(&v.std_roll_deg, 3),
            plus_minus(&v.std_pitch_deg, 3),
            plus_minus(&v.std_yaw_deg, 3),
            recovery,
            recovered,
            v.qp_failures
        ));
    }
    out
}

fn plus_minus(s: &SeedSpread, decimals: usize) -> String {
    if s.mean.is_nan() {
        return "–".to_string();
    }
    format!("{:.decimals$} ± {:.decimals$}", s.mean, s.ci95)
}
