//! The recorder's side of the node protocol: its own heartbeats, and what it learns from the
//! other nodes' heartbeats (which it records anyway).

use kennel_runtime::alloc_count::LoopAllocations;
use kennel_runtime::{LoopStats, NodeConfig, TopicPublisher, monotonic_ns};
use shared_types::{NodeState, NodeStatus};

pub struct Heartbeat {
    publisher: TopicPublisher<NodeStatus>,
    node_index: u32,
    tick_period: u64,
    period_ns: u64,
    next_ns: u64,
    started_ns: u64,
    /// Drain passes that moved samples (the recorder's "loop time").
    pub loop_stats: LoopStats,
}

/// What the heartbeat reports.
pub struct Progress {
    /// Plant ticks recorded (sensor samples).
    pub ticks: u64,
    /// The last plant tick seen, for the heartbeat's stamp.
    pub last_tick: u64,
    pub tick_ns: u64,
    /// Samples of lossless topics the recorder could not keep.
    pub lost: u64,
    pub allocations: LoopAllocations,
}

impl Heartbeat {
    pub fn new(publisher: TopicPublisher<NodeStatus>, config: &NodeConfig) -> Self {
        Self {
            publisher,
            node_index: config.node_index,
            tick_period: config.divisor(),
            period_ns: (config.heartbeat_s * 1e9) as u64,
            next_ns: 0,
            started_ns: monotonic_ns(),
            loop_stats: LoopStats::new(),
        }
    }

    pub fn start_clock(&mut self) {
        self.started_ns = monotonic_ns();
    }

    pub fn if_due(&mut self, state: NodeState, progress: &Progress) {
        if monotonic_ns() >= self.next_ns {
            self.publish(state, progress);
        }
    }

    pub fn publish(&mut self, state: NodeState, progress: &Progress) {
        let now = monotonic_ns();
        self.next_ns = now + self.period_ns;
        let elapsed_s = now.saturating_sub(self.started_ns) as f64 * 1e-9;
        let mut status = NodeStatus {
            steps: progress.ticks,
            loop_p50_ns: self.loop_stats.p50(),
            loop_p99_ns: self.loop_stats.p99(),
            loop_max_ns: self.loop_stats.max(),
            achieved_rate_hz: if elapsed_s > 0.0 {
                progress.ticks as f64 / elapsed_s
            } else {
                0.0
            },
            step_allocations: progress.allocations.own,
            ipc_allocations: progress.allocations.ipc,
            fault_events: progress.lost,
            node_index: self.node_index,
            state: state as u32,
            pid: std::process::id(),
            ..NodeStatus::default()
        };
        status.header.origin_seq = progress.last_tick;
        status.header.origin_wall_ns = now;
        status.header.tick_period = self.tick_period;
        status.header.sim_time_ns = progress.last_tick.saturating_mul(progress.tick_ns);
        // A lost heartbeat is not fatal; the orchestrator notices missing ones.
        let _ = self.publisher.publish(status);
    }
}

/// The latest state each other node of the graph reported.
pub struct Peers {
    own_index: u32,
    states: Vec<Option<NodeState>>,
}

impl Peers {
    pub fn new(node_count: usize, own_index: u32) -> Self {
        Self {
            own_index,
            states: vec![None; node_count],
        }
    }

    pub fn observe(&mut self, status: &NodeStatus) {
        if let Some(slot) = self.states.get_mut(status.node_index as usize) {
            *slot = NodeState::from_wire(status.state);
        }
    }

    /// Whether every other node has reported at least once. A node reports only after it has
    /// opened all its ports, so then every publisher of the run exists.
    pub fn all_others_seen(&self) -> bool {
        self.states
            .iter()
            .enumerate()
            .all(|(i, s)| i as u32 == self.own_index || s.is_some())
    }

    /// Whether every other node has done all its steps: then everything it will publish in
    /// the run is already in the recorder's queues (lockstep publishers deliver before they
    /// return, and a node reports Finished after its last step).
    pub fn all_others_done(&self) -> bool {
        self.states.iter().enumerate().all(|(i, s)| {
            i as u32 == self.own_index
                || matches!(
                    s,
                    Some(NodeState::Finished | NodeState::Stopped | NodeState::Failed)
                )
        })
    }
}
