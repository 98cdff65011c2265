//! `kennel reproduce paper-a|paper-b`: runs a paper's experiments on our simulator, records
//! every run, and writes the paper's tables (markdown and JSON, beside the paper's numbers),
//! its plots (SVG) and whether each of its findings holds here, into a results folder.

mod doc;
pub(crate) mod experiment;
mod paper_a;
mod paper_b;
pub(crate) mod plots;
mod recorded;
pub(crate) mod recovery;
pub(crate) mod recovery_plot;
pub(crate) mod seeds;
pub(crate) mod series;
pub(crate) mod stats;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Paper {
    /// Terrain complexity and terrain-vmc against vmc and zmp on paper A's four regions.
    PaperA,
    /// The ErKF on the slope; sawbc against hp and sp on rugged ground with a push.
    PaperB,
}

impl Paper {
    fn name(self) -> &'static str {
        match self {
            Self::PaperA => "paper-a",
            Self::PaperB => "paper-b",
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// The paper whose experiments to run.
    pub paper: Paper,
    /// Run seed (sensor noise and everything else seeded by the graph; for paper-b also the
    /// push's phase of the gait cycle); several, comma separated, give each seed's tables in
    /// `seed-<N>/` and their spread in `summary.md`.
    #[arg(long, value_delimiter = ',', default_value = "2")]
    pub seed: Vec<u64>,
    /// Shorter runs (still every region and the push), for tests and a first look.
    #[arg(long)]
    pub quick: bool,
    /// Results folder [default: results/<paper>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Analyse the recordings already in the results folder instead of running again.
    #[arg(long)]
    pub from_recordings: bool,
    /// Also write the tables into FILE (e.g. docs/results.md) between its
    /// `<!-- kennel reproduce <paper> summary -->` / `<!-- kennel reproduce <paper> seed N -->`
    /// and `<!-- end kennel reproduce -->` markers, and copy that seed's plots to
    /// `results/<paper>/` beside it. The text around the markers is left alone.
    #[arg(long, value_name = "FILE")]
    pub results_doc: Option<PathBuf>,
    /// Change one field of every run's graph, e.g.
    /// `plant.params.physics.actuator_disturbance.sigma=0.35`: the path as in the graph file,
    /// a node named by its name (plant, estimator, terrain, controller); repeatable, applied in
    /// order after the reproduction's own settings, which it may not change (seed, duration,
    /// variant, commanded speed, push start). The tables say so.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<crate::graph::Override>,
}

/// One of a paper's claims, and whether our runs bear it out.
#[derive(Debug, Serialize)]
pub struct Finding {
    pub claim: String,
    pub holds: bool,
}

impl Finding {
    pub fn new(claim: impl Into<String>, holds: bool) -> Self {
        Self {
            claim: claim.into(),
            holds,
        }
    }
}

/// What a reproduction reports.
trait Reproduction: Serialize {
    fn findings(&self) -> &[Finding];
    fn markdown(&self) -> String;
    /// The paper's headline numbers, ours beside the paper's, for the spread over seeds.
    fn figures(&self) -> Vec<seeds::Figure>;
}

fn findings_markdown(findings: &[Finding]) -> String {
    let mut md = String::from("\n## The paper's findings here\n\n");
    for f in findings {
        let mark = if f.holds {
            "holds"
        } else {
            "**does not hold**"
        };
        let _ = writeln!(md, "- {}: {mark}", f.claim);
    }
    md
}

pub fn run(args: ReproduceArgs) -> Result<()> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(args.paper.name()));
    refuse_a_file_as_folder(&out)?;
    let mut seen = std::collections::HashSet::new();
    if let Some(s) = args.seed.iter().find(|s| !seen.insert(**s)) {
        bail!("--seed: seed {s} is given twice");
    }
    if !args.set.is_empty() {
        if args.results_doc.is_some() {
            bail!(
                "--set with --results-doc: the results document holds the shipped graphs' \
                 tables; write the changed runs' tables to a results folder only"
            );
        }
        if args.from_recordings {
            bail!("--set with --from-recordings: the recordings are analysed as they were run");
        }
        // Before any folder is made; every seed's runs are changed alike.
        if let Some(&seed) = args.seed.first() {
            experiments(&args, seed)?;
        }
    }
    if let Some(doc) = &args.results_doc
        && !doc.is_file()
    {
        bail!("--results-doc {}: no such file", doc.display());
    }
    if !args.from_recordings {
        for &seed in &args.seed {
            let dir = match args.seed[..] {
                [_] => out.clone(),
                _ => out.join(format!("seed-{seed}")),
            };
            refuse_overwriting(&experiments(&args, seed)?, &dir)?;
        }
    }
    if let [seed] = args.seed[..] {
        // One seed: its tables at the top of the results folder.
        let outcome = reproduce_seed(&args, seed, &out)?;
        if let Some(doc) = &args.results_doc {
            refuse_changed_for_doc(&outcome.changes)?;
            doc::update(doc, args.paper.name(), None, &[outcome.report])?;
        }
        return Ok(());
    }
    let mut figures = Vec::new();
    let mut findings = Vec::new();
    let mut reports = Vec::new();
    let mut changes: Vec<String> = Vec::new();
    for &seed in &args.seed {
        let outcome = reproduce_seed(&args, seed, &out.join(format!("seed-{seed}")))?;
        figures.push(outcome.figures);
        findings.push(outcome.findings);
        reports.push(outcome.report);
        for c in outcome.changes {
            if !changes.contains(&c) {
                changes.push(c);
            }
        }
    }
    let views: Vec<&[Finding]> = findings.iter().map(Vec::as_slice).collect();
    let summary = seeds::summarize(args.paper.name(), &args.seed, &figures, &views);
    let md_path = out.join("summary.md");
    let json_path = out.join("summary.json");
    let markdown = format!("{}{}", overrides_note(&changes), summary.markdown());
    std::fs::write(&md_path, &markdown)
        .with_context(|| format!("writing {}", md_path.display()))?;
    let json = with_overrides(serde_json::to_string_pretty(&summary)?, &changes)?;
    std::fs::write(&json_path, json).with_context(|| format!("writing {}", json_path.display()))?;
    outln!("{markdown}");
    outln!(
        "Over {} seeds: {}, {}",
        args.seed.len(),
        md_path.display(),
        json_path.display()
    );
    if let Some(doc) = &args.results_doc {
        refuse_changed_for_doc(&changes)?;
        doc::update(doc, args.paper.name(), Some(&markdown), &reports)?;
    }
    Ok(())
}

/// What one seed's reproduction gives back: its headline figures, its findings, and its
/// tables and plots.
struct SeedOutcome {
    figures: Vec<seeds::Figure>,
    findings: Vec<Finding>,
    report: doc::SeedReport,
    /// The `--set` changes its runs' graphs had (given, or read from the recordings).
    changes: Vec<String>,
}

/// One seed's reproduction into `out`: runs (or reads) its recordings, writes its tables and
/// plots, and returns what it found.
fn reproduce_seed(args: &ReproduceArgs, seed: u64, out: &Path) -> Result<SeedOutcome> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let experiments = experiments(args, seed)?;
    let recordings = if args.from_recordings {
        experiments
            .iter()
            .map(|e| {
                let path = out.join(format!("{}.mcap", e.name));
                if !path.exists() {
                    bail!(
                        "{}: no recording to analyse (run without --from-recordings)",
                        path.display()
                    );
                }
                Ok(path)
            })
            .collect::<Result<Vec<_>>>()?
    } else {
        run_all(&experiments, out)?
    };
    // Each recording is read once, for the tables and the plots alike.
    let data = recordings
        .iter()
        .map(|p| series::RunData::read(p))
        .collect::<Result<Vec<_>>>()?;
    if args.from_recordings {
        for (e, d) in experiments.iter().zip(&data) {
            recorded::check_as_asked(e, d)?;
        }
    }
    let (report, figures, findings) = match args.paper {
        Paper::PaperA => {
            let r = paper_a::analyse(seed, args.quick, &data)?;
            let plots = paper_a::plot(out, &data)?;
            (report(&r, plots)?, r.figures(), r.findings)
        }
        Paper::PaperB => {
            let r = paper_b::analyse(seed, args.quick, &data)?;
            let plots = paper_b::plot(out, &data)?;
            (report(&r, plots)?, r.figures(), r.findings)
        }
    };
    let (markdown, json, holding, plots) = report;
    // Recordings analysed again say themselves whether their graphs were changed.
    let changes = if args.from_recordings {
        recorded_changes(&data)
    } else {
        args.set.iter().map(ToString::to_string).collect()
    };
    let markdown = format!("{}{markdown}", overrides_note(&changes));
    let json = with_overrides(json, &changes)?;
    let md_path = out.join("tables.md");
    let json_path = out.join("tables.json");
    std::fs::write(&md_path, &markdown)
        .with_context(|| format!("writing {}", md_path.display()))?;
    std::fs::write(&json_path, json).with_context(|| format!("writing {}", json_path.display()))?;
    outln!("{markdown}");
    outln!(
        "{} of {} findings hold. Tables: {}, {}; plots: {}; recordings: {}",
        holding.0,
        holding.1,
        md_path.display(),
        json_path.display(),
        plots
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        out.display()
    );
    Ok(SeedOutcome {
        figures,
        findings,
        report: doc::SeedReport {
            seed,
            markdown,
            plots,
        },
        changes,
    })
}

/// The runs of one seed, changed by the `--set` overrides and each checked as `kennel check`
/// does, so a bad override is refused before anything runs.
fn experiments(args: &ReproduceArgs, seed: u64) -> Result<Vec<experiment::Experiment>> {
    let (mut experiments, set_here) = match args.paper {
        Paper::PaperA => (paper_a::experiments(seed, args.quick)?, paper_a::SET_HERE),
        Paper::PaperB => (paper_b::experiments(seed, args.quick)?, paper_b::SET_HERE),
    };
    if args.set.is_empty() {
        return Ok(experiments);
    }
    let mut used = vec![false; args.set.len()];
    for e in &mut experiments {
        for (u, applied) in used.iter_mut().zip(e.apply(&args.set, set_here)?) {
            *u |= applied;
        }
        e.check()?;
    }
    if let Some((o, _)) = args.set.iter().zip(&used).find(|(_, u)| !**u) {
        bail!("{o}: no run of {} has that element", args.paper.name());
    }
    Ok(experiments)
}

/// The `--set` changes the recordings' graphs were run with, read from their recorded source
/// (`reproduction <run> with --set a=1 --set b=2`), each once.
fn recorded_changes(data: &[series::RunData]) -> Vec<String> {
    let mut changes: Vec<String> = Vec::new();
    for change in data.iter().flat_map(recorded::changes) {
        if !changes.contains(&change) {
            changes.push(change);
        }
    }
    changes
}

/// The results document holds the shipped experiments' tables only.
fn refuse_changed_for_doc(changes: &[String]) -> Result<()> {
    if changes.is_empty() {
        return Ok(());
    }
    bail!(
        "--results-doc: the recordings' graphs were changed ({}), so their tables stay in the \
         results folder",
        changes.join(" ")
    )
}

/// The line that says a results folder's runs are not the shipped experiments.
fn overrides_note(changes: &[String]) -> String {
    if changes.is_empty() {
        return String::new();
    }
    let list: Vec<String> = changes.iter().map(|o| format!("`{o}`")).collect();
    format!(
        "> The runs' graphs were changed by {}: these are not the shipped experiments.\n\n",
        list.join(", ")
    )
}

/// `json` (an object) with the `--set` changes as `graph_overrides`.
fn with_overrides(json: String, changes: &[String]) -> Result<String> {
    if changes.is_empty() {
        return Ok(json);
    }
    let mut value: serde_json::Value = serde_json::from_str(&json)?;
    if let Some(object) = value.as_object_mut() {
        let list = changes.iter().map(|o| o.clone().into()).collect();
        object.insert("graph_overrides".into(), serde_json::Value::Array(list));
    }
    Ok(serde_json::to_string_pretty(&value)?)
}

type Report = (String, String, (usize, usize), Vec<PathBuf>);

fn report(r: &impl Reproduction, plots: Vec<PathBuf>) -> Result<Report> {
    let mut markdown = r.markdown();
    markdown.push_str("\n## Plots\n\n");
    for p in &plots {
        let name = p
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let _ = writeln!(markdown, "- [{name}]({name})");
    }
    let holding = r.findings().iter().filter(|f| f.holds).count();
    Ok((
        markdown,
        serde_json::to_string_pretty(r)?,
        (holding, r.findings().len()),
        plots,
    ))
}

/// Runs every experiment in turn, with a progress line; Ctrl-C stops after the current run's
/// nodes are stopped and its recording is finalized.
/// `--out DIR` must name a folder (or nothing yet): a file there made "File exists" the
/// message, from the folder's creation.
pub(crate) fn refuse_a_file_as_folder(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        bail!("--out {}: that is a file, not a folder", out.display());
    }
    Ok(())
}

/// Refuses a run whose recording `out/<name>.mcap` would overwrite a file that is not an
/// earlier recording (`kennel run --record`'s rule), before anything runs.
pub(crate) fn refuse_overwriting(experiments: &[experiment::Experiment], out: &Path) -> Result<()> {
    let outputs: Vec<crate::outputs::Output> = experiments
        .iter()
        .map(|e| {
            let path = out.join(format!("{}.mcap", e.name));
            crate::outputs::Output {
                named_by: format!("the recording of run {}", e.name),
                described: format!("--out {}: the recording {}", out.display(), path.display()),
                path,
                holds: crate::outputs::Holds::Recording,
            }
        })
        .collect();
    crate::outputs::refuse_overwriting(None, &outputs)
}

pub(crate) fn run_all(experiments: &[experiment::Experiment], out: &Path) -> Result<Vec<PathBuf>> {
    refuse_overwriting(experiments, out)?;
    let interrupted = Arc::new(AtomicBool::new(false));
    for signal in crate::interrupt::SIGNALS {
        signal_hook::flag::register(signal, Arc::clone(&interrupted))?;
    }
    let bar = ProgressBar::new(experiments.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] run {pos}/{len}: {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    let mut recordings = Vec::new();
    for e in experiments {
        bar.set_message(e.name.clone());
        let started = Instant::now();
        let path = e.run_recorded(out);
        bar.suspend(|| match &path {
            Ok(p) => errln!(
                "kennel: {} done in {:.0} s: {}",
                e.name,
                started.elapsed().as_secs_f64(),
                p.display()
            ),
            Err(err) => errln!(
                "kennel: {} failed: {}",
                e.name,
                kennel_runtime::error_chain(err.as_ref())
            ),
        });
        recordings.push(path?);
        if interrupted.load(Ordering::Relaxed) {
            bar.abandon();
            bail!(
                "interrupted; the recordings so far are in {}",
                out.display()
            );
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(recordings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recorded(source: Option<&str>) -> series::RunData {
        series::RunData {
            graph_source: source.map(str::to_string),
            ..series::RunData::of_samples(Vec::new(), Vec::new())
        }
    }

    #[test]
    fn recordings_say_which_changes_their_graphs_had() {
        let data = [
            recorded(Some("reproduction erkf-slope")),
            recorded(Some(
                "reproduction rugged-sawbc with --set a.b=1 --set c=[0.0, 2.0]",
            )),
            recorded(Some(
                "reproduction rugged-hp with --set a.b=1 --set c=[0.0, 2.0]",
            )),
            recorded(None),
        ];
        let changes = recorded_changes(&data);
        assert_eq!(changes, ["--set a.b=1", "--set c=[0.0, 2.0]"]);
        let note = overrides_note(&changes);
        assert!(
            note.contains("`--set a.b=1`, `--set c=[0.0, 2.0]`"),
            "{note}"
        );
        assert!(refuse_changed_for_doc(&changes).is_err());
        // The shipped experiments: no note, and the results document takes their tables.
        let shipped = recorded_changes(&data[..1]);
        assert!(shipped.is_empty() && overrides_note(&shipped).is_empty());
        assert!(refuse_changed_for_doc(&shipped).is_ok());
        let json = with_overrides("{\"seed\": 1}".into(), &changes).expect("an object");
        assert!(json.contains("graph_overrides"), "{json}");
    }
}
