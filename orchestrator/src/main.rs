//! `kennel`: launches a graph of node processes, records, swaps, and measures latency.

#[macro_use]
mod console;

mod accuracy;
mod compare;
mod course;
mod dynamics;
mod graph;
mod inspect;
mod interrupt;
mod latency;
mod launch;
mod motion_request;
mod node_check;
mod outputs;
mod record;
mod replay;
mod reproduce;
mod request;
mod run_dir;
mod summary;
mod supervisor;
mod swap_request;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "kennel",
    version,
    about = "Runtime for quadruped-robot control stacks"
)]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Subcommand)]
enum Commands {
    /// Run a graph (the embedded default graph without GRAPH).
    Run {
        /// Graph file (TOML).
        graph: Option<PathBuf>,
        /// Override the graph's duration, s (0: until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Override the graph's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Write the per-node summary as JSON to this file.
        #[arg(long)]
        summary_json: Option<PathBuf>,
        /// Record every topic of the run into this MCAP file (adds a recorder node).
        #[arg(long, value_name = "PATH")]
        record: Option<PathBuf>,
        /// Run under this id (letters, digits, '-') instead of a new one; refused while
        /// another kennel runs it.
        #[arg(long, value_name = "ID")]
        run_id: Option<String>,
        /// Change one field of the graph, e.g. `plant.params.terrain.scenario=flat`: the path as
        /// in the file, a node named by its name; repeatable, applied in order.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<graph::Override>,
    },
    /// Swap a running controller for another variant: a new process takes over, runs in
    /// shadow, then becomes the plant's command source; the old one stops (realtime runs).
    Swap {
        /// The controller node to swap.
        node: String,
        /// The variant to run instead.
        #[arg(long)]
        to: String,
        /// The run (as given to `kennel run --run-id`).
        #[arg(long, value_name = "ID")]
        run_id: String,
        /// Shadow time before the switch-over, s.
        #[arg(long, default_value_t = 0.3)]
        shadow_s: f64,
    },
    /// Send a running controller a new body velocity or gait timing (realtime runs). Parts
    /// left out keep their current values; a replacement process (swap, restart) gets them too.
    Command {
        /// The run (as given to `kennel run --run-id`).
        #[arg(long, value_name = "ID")]
        run_id: String,
        /// The controller node.
        #[arg(long, default_value = "controller")]
        node: String,
        /// Body velocity forward,left in the heading frame, m/s (e.g. 0.3,0).
        #[arg(long, value_name = "VX,VY", value_parser = parse_pair, allow_hyphen_values = true)]
        velocity: Option<[f64; 2]>,
        /// Yaw rate, rad/s.
        #[arg(long, allow_hyphen_values = true)]
        yaw_rate: Option<f64>,
        /// Gait period, s.
        #[arg(long)]
        gait_period: Option<f64>,
        /// Stance fraction of the gait period.
        #[arg(long)]
        duty_factor: Option<f64>,
    },
    /// Show what a recording holds: topics, message counts, rates, duration, metadata.
    Inspect {
        /// An MCAP file written by `kennel run --record` or a recorder node.
        file: PathBuf,
    },
    /// Check a graph file without running it.
    Check {
        /// Graph file (TOML).
        graph: Option<PathBuf>,
        /// Change one field of the graph, e.g. `plant.params.terrain.scenario=flat`: the path as
        /// in the file, a node named by its name; repeatable, applied in order.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<graph::Override>,
    },
    /// Paper B's Table 1 for a graph run in lockstep: max, min, mean error and RMSE of X, Y, Z,
    /// roll, pitch and yaw of the estimate against the ground truth.
    Accuracy {
        /// Graph file (the embedded default without it); it needs an estimator node.
        graph: Option<PathBuf>,
        /// Override the graph's duration, s.
        #[arg(long)]
        duration: Option<f64>,
        /// Override the graph's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Count errors from this simulated time on, s (the filter's start-up excluded).
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Change one field of the graph, e.g. `plant.params.terrain.scenario=flat`: the path as
        /// in the file, a node named by its name; repeatable, applied in order.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<graph::Override>,
    },
    /// Run one graph once per controller variant, in lockstep with the same seed, record each
    /// run, and print how each walked: falls, distance, speed, orientation deviation, QP
    /// failures.
    Compare(compare::CompareArgs),
    /// Replay one node of a recorded lockstep run: a fresh process of it gets the recorded
    /// inputs, and its outputs must match the recorded ones bit for bit.
    Replay {
        /// The recording (`kennel run --record`).
        recording: PathBuf,
        /// The node to replay (kind estimator or controller).
        #[arg(long)]
        node: String,
    },
    /// Forward/inverse dynamics and mass matrix of a robot for JSON Lines states on stdin.
    Dynamics {
        /// URDF file of the robot.
        #[arg(long)]
        robot: PathBuf,
    },
    /// Reproduce a paper's experiments: run and record them, write its tables (markdown,
    /// JSON) and plots (SVG) into a results folder, and say which of its findings hold here.
    Reproduce(reproduce::ReproduceArgs),
    /// Transport latency test between two processes: iceoryx2 (busy, event) and a Unix socket.
    Latency(latency::LatencyArgs),
    /// The echo side of `kennel latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(latency::PeerArgs),
}

fn main() {
    if let Err(e) = real_main() {
        errln!("kennel: error: {}", kennel_runtime::error_chain(e.as_ref()));
        std::process::exit(1);
    }
}

/// `x,y` as two numbers.
fn parse_pair(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!("`{text}`: expected two numbers, e.g. 0.3,0"));
    };
    let number = |v: &str| v.parse::<f64>().map_err(|e| format!("`{v}`: {e}"));
    Ok([number(x)?, number(y)?])
}

/// `--duration` and `--seed` of `kennel run`, as changes of the graph's `duration_s` and
/// `seed`.
fn run_options(duration: Option<f64>, seed: Option<u64>) -> Result<Vec<graph::Override>> {
    let mut out = Vec::new();
    if let Some(d) = duration {
        graph::check_duration_flag(d)?;
        out.push(graph::Override::option(
            "--duration",
            &d.to_string(),
            "duration_s",
            d.into(),
        ));
    }
    if let Some(s) = seed {
        // The recorded graph must hold it, and a TOML integer is an i64.
        let value = i64::try_from(s)
            .map_err(|_| anyhow::anyhow!("--seed {s}: at most {} (a graph's seed)", i64::MAX))?;
        out.push(graph::Override::option(
            "--seed",
            &s.to_string(),
            "seed",
            value.into(),
        ));
    }
    Ok(out)
}

fn real_main() -> Result<()> {
    // Before any run file or iceoryx2 resource exists; the nodes inherit it.
    kennel_runtime::restrict_new_files();
    let cli = Cli::parse();
    match cli.command {
        Commands::Run {
            graph,
            duration,
            seed,
            summary_json,
            record,
            run_id,
            set,
        } => {
            // Before any file of the run exists: a Ctrl-C from here on ends it in order.
            interrupt::catch_early()?;
            let flags: Vec<_> = [
                outputs::flag("--record", record.as_deref(), outputs::Holds::Recording),
                outputs::flag(
                    "--summary-json",
                    summary_json.as_deref(),
                    outputs::Holds::Json,
                ),
            ]
            .into_iter()
            .flatten()
            .collect();
            // Before the graph is read too: a flag onto the graph file is the first thing
            // to say, whatever else is wrong with the graph.
            outputs::refuse_overwriting(graph.as_deref(), &flags)?;
            // Applied to the graph's text after the `--set`s, so the recorded graph (its
            // attachment, `kennel.graph`) runs the same again and its source names them.
            let mut set = set;
            set.extend(run_options(duration, seed)?);
            let mut resolved = graph::load(graph.as_deref(), &set)?;
            let mut outputs = outputs::recorder_nodes(&resolved);
            outputs.extend(flags);
            outputs::refuse_overwriting(graph.as_deref(), &outputs)?;
            for note in resolved.notes() {
                errln!("kennel: note: {note}");
            }
            if let Some(path) = record {
                resolved = record::append_recorder(resolved, &path)?;
            }
            record::inject_graph(&mut resolved);
            let summary_file = summary_json
                .as_deref()
                .map(outputs::SummaryFile::open)
                .transpose()?;
            // A failed run's summary is printed and written too: it is most useful then.
            let (summary, failure) = match supervisor::run_to_end(resolved, run_id.as_deref()) {
                Ok(summary) => (Some(summary), None),
                Err(failed) => (failed.summary.map(|s| *s), Some(failed.error)),
            };
            let mut written = Ok(());
            if let Some(summary) = &summary {
                summary::print_table(summary);
            }
            match (&summary, summary_file) {
                (Some(summary), Some(file)) => {
                    written = serde_json::to_string_pretty(summary)
                        .map_err(anyhow::Error::from)
                        .and_then(|json| file.write(&json));
                }
                (None, Some(file)) => file.discard(),
                _ => {}
            }
            match failure {
                Some(error) => {
                    if let Err(e) = written {
                        errln!("kennel: error: {e:#}");
                    }
                    Err(error)
                }
                None => written,
            }
        }
        Commands::Swap {
            node,
            to,
            run_id,
            shadow_s,
        } => swap_request::request(
            &run_id,
            &node,
            &to,
            shadow_s,
            std::time::Duration::from_secs(20),
        ),
        Commands::Command {
            run_id,
            node,
            velocity,
            yaw_rate,
            gait_period,
            duty_factor,
        } => {
            let request = motion_request::Request {
                node,
                velocity,
                yaw_rate,
                gait_period,
                duty_factor,
            };
            motion_request::request(&run_id, &request, std::time::Duration::from_secs(10))
        }
        Commands::Check { graph, set } => {
            let resolved = graph::load(graph.as_deref(), &set)?;
            outputs::refuse_overwriting(graph.as_deref(), &outputs::recorder_nodes(&resolved))?;
            for note in resolved.notes() {
                errln!("kennel: note: {note}");
            }
            outln!(
                "{}: ok ({} nodes, {} Hz ticks, {} ticks)",
                resolved.source,
                resolved.nodes.len(),
                resolved.tick_rate_hz,
                resolved.ticks()
            );
            Ok(())
        }
        Commands::Dynamics { robot } => dynamics::run(&robot),
        Commands::Replay { recording, node } => replay::run(&recording, &node),
        Commands::Accuracy {
            graph,
            duration,
            seed,
            from,
            json,
            set,
        } => accuracy::run(accuracy::AccuracyArgs {
            graph: graph.as_deref(),
            set: &set,
            duration,
            seed,
            from_s: from,
            json,
        }),
        Commands::Inspect { file } => inspect::run(&file),
        Commands::Reproduce(args) => reproduce::run(args),
        Commands::Compare(args) => compare::run(args),
        Commands::Latency(args) => latency::run(args),
        Commands::LatencyPeer(args) => latency::peer(args),
    }
}
