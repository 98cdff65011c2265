//! `kennel compare [GRAPH] --variants a,b,...`: the same graph run once per controller variant,
//! in lockstep with the same seed, so the variants see the same terrain, sensor noise and
//! pushes; each run recorded, and one table of how each walked, judged from the ground truth.
//! With several seeds (`--seed 1,2,3`) every seed is such a comparison, and each figure is
//! also given over the seeds (mean, 95 % half-width, range), as `kennel reproduce` does.

mod judge;
mod over_seeds;
mod plot;
mod speedup;
mod tables;
mod walk;

use crate::graph::{self, ResolvedGraph};
use crate::reproduce::experiment::Experiment;
use crate::reproduce::recovery::{RECOVERY_WINDOW_S, push_phase_offset_s};
use crate::reproduce::recovery_plot::{self, Recovered};
use crate::reproduce::series::{RunData, robot_mass};
use anyhow::{Result, bail};
use controller::node_params::WalkCommand;
use judge::{VariantResult, judge, recovery_from_push};
use over_seeds::{VariantSpread, over_seeds};
use serde::{Deserialize, Serialize};
use speedup::{RecoverySpeedup, recovery_speedups};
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
    /// Move the graph's pushes by each seed's phase of a cycle this long, s (give the gait
    /// period): seed 1's pushes stay, seed 2's start 0.618 of it later, seed 3's 0.236, ...
    /// A push's recovery depends on the gait phase it meets more than on the noise.
    #[arg(long, value_name = "CYCLE_S")]
    push_spread: Option<f64>,
    /// Body velocity forward,left (heading frame, m/s) commanded to every variant. Without it
    /// every variant walks what the graph's own variant is commanded (its table's velocity and
    /// yaw rate); a compared variant's table that sets another one is refused.
    #[arg(long, value_name = "VX,VY", value_parser = crate::parse_pair, allow_hyphen_values = true)]
    velocity: Option<[f64; 2]>,
    /// Judge from this simulated time on, s (the stand-up excluded).
    #[arg(long, default_value_t = 2.0)]
    from: f64,
    /// Folder for the recordings, one `<variant>.mcap` each (per seed with several seeds).
    #[arg(long, value_name = "DIR", default_value = "results/compare")]
    out: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Change one field of the graph for every run, e.g. `plant.params.terrain.scenario=flat`:
    /// the path as in the file, a node named by its name; repeatable, applied in order. Not
    /// the compared node's `params.variant`, which `--variants` sets.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<graph::Override>,
}

#[derive(Debug, Serialize)]
struct Report {
    graph: String,
    seed: u64,
    duration_s: f64,
    from_s: f64,
    /// The walk every variant was commanded (none: a course, or standing).
    commanded: Option<WalkCommand>,
    results: Vec<VariantResult>,
    /// The first variant's recovery speed-up over each other one (a graph with a push).
    recovery_speedup: Vec<RecoverySpeedup>,
    /// Each variant's roll, pitch and yaw error over time (SVG).
    plot: String,
    /// Each variant's roll error around the first push, with its recovery (SVG; a graph with
    /// a push).
    recovery_plot: Option<String>,
}

/// Several seeds: each seed's report, and each variant's figures over the seeds.
#[derive(Debug, Serialize)]
struct SeedsReport {
    graph: String,
    seeds: Vec<u64>,
    duration_s: f64,
    from_s: f64,
    commanded: Option<WalkCommand>,
    per_seed: Vec<Report>,
    over_seeds: Vec<VariantSpread>,
    /// The first variant's recovery speed-up over each other one, over the seeds.
    recovery_speedup: Vec<RecoverySpeedup>,
}

pub fn run(args: CompareArgs) -> Result<()> {
    if let Some(o) = args
        .set
        .iter()
        .find(|o| o.touches(&[args.node.as_str(), "params", "variant"]))
    {
        bail!("{o}: compare runs each of --variants in turn; it sets the variant itself");
    }
    let resolved = graph::load(args.graph.as_deref(), &args.set)?;
    let (seeds, duration_s) = checked_args(&args, &resolved)?;
    crate::reproduce::refuse_a_file_as_folder(&args.out)?;
    if let Some(note) = push_window_note(&args, &resolved, &seeds, duration_s) {
        errln!("kennel: {note}");
    }
    let commanded = walk::shared_walk(&resolved, &args.node, args.velocity)?;
    let mass = robot_mass(&resolved.source, &resolved.graph)?;
    // Every run's graph is checked before any runs, so a misspelled variant costs nothing.
    let mut experiments = Vec::new();
    for &seed in &seeds {
        let graphs = variant_graphs(&args, &resolved, commanded.as_ref(), seed, duration_s)?;
        experiments.push((seed, graphs));
    }
    let several = seeds.len() > 1;
    let dir_of = |seed: u64| {
        if several {
            args.out.join(format!("seed-{seed}"))
        } else {
            args.out.clone()
        }
    };
    for (seed, graphs) in &experiments {
        crate::reproduce::refuse_overwriting(graphs, &dir_of(*seed))?;
    }
    let mut reports = Vec::new();
    for (seed, graphs) in &experiments {
        let dir = dir_of(*seed);
        let (results, plot, recovery_plot) =
            run_variants(&args, graphs, &dir, mass, &resolved.graph.name)?;
        reports.push(Report {
            graph: resolved.source.clone(),
            seed: *seed,
            duration_s,
            from_s: args.from,
            commanded,
            recovery_speedup: recovery_speedups(std::iter::once(results.as_slice())),
            results,
            plot,
            recovery_plot,
        });
    }
    if !several {
        let report = &reports[0];
        if args.json {
            outln!("{}", serde_json::to_string_pretty(report)?);
        } else {
            out!("{}", tables::table(report));
        }
        return Ok(());
    }
    let over_seeds = args
        .variants
        .iter()
        .enumerate()
        .map(|(i, variant)| over_seeds(variant, reports.iter().map(|r| &r.results[i])))
        .collect();
    let recovery_speedup = recovery_speedups(reports.iter().map(|r| r.results.as_slice()));
    let report = SeedsReport {
        graph: resolved.source.clone(),
        seeds,
        duration_s,
        from_s: args.from,
        commanded,
        per_seed: reports,
        over_seeds,
        recovery_speedup,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for r in &report.per_seed {
            outln!("{}", tables::table(r));
        }
        out!("{}", tables::seeds_table(&report));
    }
    Ok(())
}

/// The seeds and the run length, once the arguments are checked against the graph.
fn checked_args(args: &CompareArgs, resolved: &ResolvedGraph) -> Result<(Vec<u64>, f64)> {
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
    let duration_s = graph::bounded_duration(
        "compare",
        &resolved.source,
        args.duration,
        resolved.graph.duration_s,
    )?;
    if !(args.from >= 0.0 && args.from < duration_s) {
        bail!("--from {}: must be in [0, {duration_s}) s", args.from);
    }
    if let Some(cycle_s) = args.push_spread
        && !(cycle_s > 0.0 && cycle_s.is_finite())
    {
        bail!("--push-spread {cycle_s}: must be a cycle length > 0 s");
    }
    for (i, v) in args.variants.iter().enumerate() {
        if args.variants[..i].contains(v) {
            bail!("--variants: \"{v}\" is given twice");
        }
        // Judged by what its diagnostics say it was asked (momentum, forces): a variant
        // without them would fail after every run. An unknown name is the graph check's.
        let variant = controller::variant::Variant::deserialize(toml::Value::String(v.clone()));
        if variant.is_ok_and(|variant| !variant.walks()) {
            bail!(
                "--variants: \"{v}\" only holds a pose and publishes no controller \
                 diagnostics, which compare judges a walk by; compare walking variants"
            );
        }
    }
    Ok((seeds, duration_s))
}

/// A note when the run ends before the first push's recovery window does: the recovery then
/// cannot be judged (or there is no push to judge), which is better said before the runs.
fn push_window_note(
    args: &CompareArgs,
    resolved: &ResolvedGraph,
    seeds: &[u64],
    duration_s: f64,
) -> Option<String> {
    let plant = resolved
        .graph
        .nodes
        .iter()
        .find(|n| n.kind.as_deref() == Some(graph::PLANT_KIND))?;
    let first = plant
        .params
        .get("pushes")?
        .as_array()?
        .iter()
        .filter_map(|p| p.get("start").and_then(walk::toml_number))
        .fold(f64::INFINITY, f64::min);
    let latest_offset = args.push_spread.map_or(0.0, |cycle_s| {
        seeds
            .iter()
            .map(|&seed| push_phase_offset_s(seed, cycle_s))
            .fold(0.0, f64::max)
    });
    let needed = first + latest_offset + RECOVERY_WINDOW_S;
    if !first.is_finite() || needed <= duration_s {
        return None;
    }
    let what = if first + latest_offset >= duration_s {
        "there is no push to measure a recovery from"
    } else {
        "its recovery cannot be judged (cut)"
    };
    let latest = if latest_offset > 0.0 {
        " (on the seed it meets last)"
    } else {
        ""
    };
    Some(format!(
        "the first push starts at {:.3} s{latest} and the run lasts {duration_s} s: {what}; \
         --duration {needed:.2} or more covers its {RECOVERY_WINDOW_S} s recovery window",
        first + latest_offset
    ))
}

/// The graph of each variant for one seed, each checked as `kennel check` does.
fn variant_graphs(
    args: &CompareArgs,
    resolved: &ResolvedGraph,
    commanded: Option<&WalkCommand>,
    seed: u64,
    duration_s: f64,
) -> Result<Vec<Experiment>> {
    let mut graphs = Vec::new();
    for variant in &args.variants {
        // The recording's graph source says what compare changed, as `run`'s names its flags.
        let mut changed = vec![
            format!("variant \"{variant}\""),
            format!("duration_s = {duration_s}"),
            format!("seed = {seed}"),
        ];
        if resolved.graph.clock != kennel_runtime::ClockMode::Lockstep {
            changed.push("clock = \"lockstep\"".into());
        }
        if let Some(walk) = commanded {
            let [vx, vy] = walk.velocity;
            changed.push(format!("walk {vx}, {vy} m/s and {} rad/s", walk.yaw_rate));
        }
        if let Some(cycle_s) = args.push_spread {
            let offset = push_phase_offset_s(seed, cycle_s);
            changed.push(format!(
                "pushes {offset:.3} s later (--push-spread {cycle_s})"
            ));
        }
        let mut e = Experiment::from_graph_text(variant, &resolved.text)?.with_source(format!(
            "{} with {} (kennel compare)",
            resolved.source,
            changed.join(", ")
        ));
        e.make_lockstep();
        e.set("duration_s", duration_s);
        e.set("seed", seed as i64);
        e.set_param(&args.node, &["variant"], variant.as_str())?;
        if let Some(walk) = commanded {
            let forced = args.velocity.is_some();
            walk::command_walk(&mut e, &args.node, variant, walk, forced)
                .map_err(|err| anyhow::anyhow!("{}: {err}", resolved.source))?;
        }
        if let Some(cycle_s) = args.push_spread {
            spread_pushes(&mut e, resolved, seed, cycle_s)?;
        }
        e.check()?;
        graphs.push(e);
    }
    Ok(graphs)
}

/// Starts every push of the plant `push_phase_offset_s(seed, cycle_s)` later.
fn spread_pushes(
    e: &mut Experiment,
    resolved: &ResolvedGraph,
    seed: u64,
    cycle_s: f64,
) -> Result<()> {
    let at = |what: &str| format!("{}: --push-spread {cycle_s}: {what}", resolved.source);
    let plant = resolved
        .graph
        .nodes
        .iter()
        .find(|n| n.kind.as_deref() == Some(graph::PLANT_KIND))
        .ok_or_else(|| anyhow::anyhow!(at("the graph has no sim_plant node")))?;
    let Some(toml::Value::Array(pushes)) = e.param(&plant.name, &["pushes"]).cloned() else {
        bail!(at("the plant has no [[node.params.pushes]]"));
    };
    let offset = push_phase_offset_s(seed, cycle_s);
    let mut moved = Vec::new();
    for push in pushes {
        let mut push = push;
        let start = push.get("start").and_then(walk::toml_number);
        match (push.as_table_mut(), start) {
            (Some(table), Some(start)) => {
                table.insert("start".into(), (start + offset).into());
            }
            _ => bail!(at("a push without a start time")),
        }
        moved.push(push);
    }
    e.set_param(&plant.name, &["pushes"], toml::Value::Array(moved))
}

/// Runs one seed's variants, recorded into `dir`, and judges each; returns the results, the
/// orientation plot and, when the graph pushes, the recovery plot.
fn run_variants(
    args: &CompareArgs,
    graphs: &[Experiment],
    dir: &Path,
    mass: f64,
    title: &str,
) -> Result<(Vec<VariantResult>, String, Option<String>)> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
    let recordings = crate::reproduce::run_all(graphs, dir)?;
    // One recording in memory at a time: each is judged and its plot series kept.
    let mut results = Vec::new();
    let mut errors = Vec::new();
    let mut recovered = Vec::new();
    let mut push_s = None;
    for (variant, path) in args.variants.iter().zip(&recordings) {
        let data = RunData::read(path)?;
        let pushed = recovery_from_push(&data).map(|(trace, start, length)| {
            push_s.get_or_insert(length);
            Recovered::new(variant, trace, start)
        });
        let push = pushed.as_ref().map(|r| r.recovery);
        results.push(judge(variant, &data, path, args.from, mass, push)?);
        errors.push(plot::Errors::of(variant, &data, args.from));
        recovered.extend(pushed);
    }
    let plot = plot::write(dir, &errors)?;
    // Every variant meets the same pushes; a run that ends before one has none to show.
    let recovery_plot = match push_s {
        Some(push_s) if recovered.len() == results.len() => {
            let path = dir.join(recovery_plot::FILE);
            recovery_plot::write(&path, title, push_s, &recovered)?;
            Some(path.display().to_string())
        }
        _ => None,
    };
    Ok((results, plot.display().to_string(), recovery_plot))
}
