//! The per-node summary printed at the end of a run (and written as JSON on request).

use serde::Serialize;
use shared_types::{NodeState, NodeStatus};

#[derive(Debug, Clone, Serialize)]
pub struct NodeSummary {
    pub name: String,
    /// A controller's instance (1, then one more per swap); `None` for other nodes.
    pub instance: Option<u64>,
    pub pid: u32,
    pub rate_hz: f64,
    pub steps: u64,
    pub expected_steps: u64,
    pub achieved_rate_hz: f64,
    pub loop_p50_ns: u64,
    pub loop_p99_ns: u64,
    pub loop_max_ns: u64,
    pub deadline_misses: u64,
    pub step_allocations: u64,
    pub ipc_allocations: u64,
    pub rejected_inputs: u64,
    /// Samples of every-sample inputs that no step saw (a node too slow for its producer).
    pub lost_inputs: u64,
    pub fault_events: u64,
    /// Times the orchestrator restarted the node after it died.
    pub restarts: u32,
    pub final_state: String,
    pub exit_code: Option<i32>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub run_id: String,
    pub graph: String,
    pub clock: String,
    /// The ticks the graph asked for (0: until stopped).
    pub ticks: u64,
    /// The ticks the plant stepped; `None` in a graph without a plant.
    pub ticks_run: Option<u64>,
    /// Whether a signal (Ctrl-C, SIGTERM, SIGHUP) ended the run.
    pub interrupted: bool,
    /// Whether the run failed (a node died or failed, a node did not start, ...); `error`
    /// says why, and each node's `final_state` how it ended.
    pub failed: bool,
    pub error: Option<String>,
    pub wall_s: f64,
    /// How the robot walked, as the plant reported at its end (the run's log line, by the
    /// rule of `sim_plant::walk_log`); `None` without a plant, or one that did not end its run
    /// (killed).
    pub walk: Option<sim_plant::walk_log::WalkReport>,
    pub nodes: Vec<NodeSummary>,
}

/// "1000 ticks", or what ran of them: "41060 of 1000000 ticks, interrupted", "41060 ticks,
/// until interrupted".
fn ticks_text(summary: &RunSummary) -> String {
    let asked = summary.ticks;
    let how = if summary.failed {
        ", failed"
    } else if summary.interrupted {
        ", interrupted"
    } else {
        ""
    };
    match summary.ticks_run {
        Some(run) if asked == 0 && summary.failed => format!("{run} ticks, until it failed"),
        Some(run) if asked == 0 => format!("{run} ticks, until interrupted"),
        Some(run) if run < asked || !how.is_empty() => format!("{run} of {asked} ticks{how}"),
        _ => format!("{asked} ticks{how}"),
    }
}

pub fn state_name(status: Option<&NodeStatus>) -> String {
    match status.and_then(|s| NodeState::from_wire(s.state)) {
        Some(state) => format!("{state:?}").to_lowercase(),
        None => "unknown".into(),
    }
}

pub fn print_table(summary: &RunSummary) {
    outln!(
        "run {} ({}, {}, {}, {:.2} s wall)",
        summary.run_id,
        summary.graph,
        summary.clock,
        ticks_text(summary),
        summary.wall_s
    );
    outln!(
        "{:<16} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>7} {:>7} {:>9} {:>8} {:>9}",
        "node",
        "steps",
        "rate Hz",
        "achieved",
        "p50 us",
        "p99 us",
        "max us",
        "misses",
        "lost",
        "allocs",
        "ipc alloc",
        "restarts",
        "state"
    );
    let swapped = summary
        .nodes
        .iter()
        .any(|n| n.instance.is_some_and(|i| i > 1));
    for n in &summary.nodes {
        // After a swap one node has several rows: each says its instance.
        let name = match n.instance {
            Some(i) if swapped => format!("{}#{i}", n.name),
            _ => n.name.clone(),
        };
        outln!(
            "{:<16} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>8} {:>7} {:>7} {:>9} {:>8} {:>9}",
            name,
            n.steps,
            n.rate_hz,
            n.achieved_rate_hz,
            n.loop_p50_ns as f64 / 1e3,
            n.loop_p99_ns as f64 / 1e3,
            n.loop_max_ns as f64 / 1e3,
            n.deadline_misses,
            n.lost_inputs,
            n.step_allocations,
            n.ipc_allocations,
            n.restarts,
            n.final_state
        );
    }
}
