//! `kennel`: launches a graph of node processes, records, swaps, and measures latency.

mod dynamics;
mod graph;
mod latency;
mod launch;
mod run_dir;
mod summary;
mod supervisor;

use anyhow::{Context, Result};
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
    },
    /// Check a graph file without running it.
    Check {
        /// Graph file (TOML).
        graph: Option<PathBuf>,
    },
    /// Forward/inverse dynamics and mass matrix of a robot for JSON Lines states on stdin.
    Dynamics {
        /// URDF file of the robot.
        #[arg(long)]
        robot: PathBuf,
    },
    /// Transport latency test between two processes: iceoryx2 (busy, event) and a Unix socket.
    Latency(latency::LatencyArgs),
    /// The echo side of `kennel latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(latency::PeerArgs),
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("kennel: error: {e:#}");
        std::process::exit(1);
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Commands::Run {
            graph,
            duration,
            seed,
            summary_json,
        } => {
            let mut resolved = graph::load(graph.as_deref())?;
            if let Some(d) = duration {
                let text = resolved.text.clone();
                let mut g = resolved.graph.clone();
                g.duration_s = d;
                resolved = graph::revalidate(&resolved.source, &text, g)?;
            }
            if let Some(s) = seed {
                resolved.graph.seed = s;
            }
            let mut supervisor = supervisor::Supervisor::new(resolved)?;
            let run_id = supervisor.run_id().to_string();
            let result = supervisor.run();
            drop(supervisor);
            kennel_runtime::remove_persistent_segment(&run_id);
            let clean = supervisor::check_clean(&run_id);
            let summary = result?;
            summary::print_table(&summary);
            if let Some(path) = summary_json {
                let json = serde_json::to_string_pretty(&summary)?;
                std::fs::write(&path, json)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            clean
        }
        Commands::Check { graph } => {
            let resolved = graph::load(graph.as_deref())?;
            println!(
                "{}: ok ({} nodes, {} Hz ticks, {} ticks)",
                resolved.source,
                resolved.nodes.len(),
                resolved.tick_rate_hz,
                resolved.ticks()
            );
            Ok(())
        }
        Commands::Dynamics { robot } => dynamics::run(&robot),
        Commands::Latency(args) => latency::run(args),
        Commands::LatencyPeer(args) => latency::peer(args),
    }
}
