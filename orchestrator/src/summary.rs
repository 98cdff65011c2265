//! The per-node summary printed at the end of a run (and written as JSON on request).

use serde::Serialize;
use shared_types::{NodeState, NodeStatus};

#[derive(Debug, Clone, Serialize)]
pub struct NodeSummary {
    pub name: String,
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
    pub ticks: u64,
    pub wall_s: f64,
    pub nodes: Vec<NodeSummary>,
}

pub fn state_name(status: Option<&NodeStatus>) -> String {
    match status.and_then(|s| NodeState::from_wire(s.state)) {
        Some(state) => format!("{state:?}").to_lowercase(),
        None => "unknown".into(),
    }
}

pub fn print_table(summary: &RunSummary) {
    println!(
        "run {} ({}, {}, {} ticks, {:.2} s wall)",
        summary.run_id, summary.graph, summary.clock, summary.ticks, summary.wall_s
    );
    println!(
        "{:<16} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>7} {:>7} {:>9} {:>9}",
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
        "state"
    );
    for n in &summary.nodes {
        println!(
            "{:<16} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>8} {:>7} {:>7} {:>9} {:>9}",
            n.name,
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
            n.final_state
        );
    }
}
