use crate::alloc_count;
use crate::pacer::Pacer;
use crate::ports::{Coverage, ErasedInput, ErasedOutput, InputPort, OutputPort, Stamp};
use crate::signals::Termination;
use crate::stats::LoopStats;
use crate::task::StepContext;
use crate::{
    ClockMode, InputHandle, Lag, NodeConfig, OutputHandle, RuntimeError, Task, TopicService,
    WaitMode, monotonic_ns,
};
use iceoryx2::prelude::*;
use shared_types::{ALL_NODES, Control, ControlCommand, NodeState, NodeStatus, WireSample, topics};
use std::time::Duration;

/// Longest single block on an event, so termination and heartbeats are never starved.
const WAIT_SLICE: Duration = Duration::from_millis(20);

/// A running kennel node: its config, its iceoryx2 node and ports, and the step loop.
pub struct Node {
    config: NodeConfig,
    iceoryx: iceoryx2::node::Node<ipc::Service>,
    inputs: Vec<Box<dyn ErasedInput>>,
    outputs: Vec<Box<dyn ErasedOutput>>,
    status: OutputPort<NodeStatus>,
    control: InputPort<Control>,
    termination: Termination,
    /// The input whose origin the node's samples carry ([`Node::origin_from`]).
    origin_input: Option<usize>,
}

/// Whether a step missed its deadline. Realtime: it must be done when the next step is due
/// (`due + period`), however the lateness split between waking and working; the first step
/// too. (Until 2026-12-25 a step counted only when its work alone exceeded the period or it
/// started a whole period late, so one that woke 0.9 of a period late and worked 0.3 went
/// uncounted, and so did a late first step.) Lockstep has no schedule: the step's work
/// against the period is its budget.
fn missed_deadline(
    clock: ClockMode,
    due: u64,
    period: u64,
    work_start: u64,
    work_end: u64,
) -> bool {
    match clock {
        ClockMode::Realtime => work_end > due.saturating_add(period),
        ClockMode::Lockstep => work_end.saturating_sub(work_start) > period,
    }
}

/// Why a wait ended without its input.
enum Interrupted {
    Stop,
}

impl Node {
    /// Reads the config the orchestrator passed and opens the node's iceoryx2 node.
    pub fn from_env() -> Result<Self, RuntimeError> {
        Self::new(NodeConfig::from_env()?)
    }

    /// Opens a node from an explicit config.
    pub fn new(config: NodeConfig) -> Result<Self, RuntimeError> {
        let termination = Termination::install()
            .map_err(|e| RuntimeError::ipc("installing signal handlers", e))?;
        let iceoryx = crate::open_iceoryx_node(&config.run_id, &config.node_name)?;
        let status_service = TopicService::open(&iceoryx, topics::NODE_STATUS, config.clock)?;
        let status = OutputPort::open(&status_service)?;
        let control_service = TopicService::open(&iceoryx, topics::CONTROL, config.clock)?;
        let control = InputPort::open(&control_service, Lag::Newest)?;
        Ok(Self {
            config,
            iceoryx,
            inputs: Vec::new(),
            outputs: Vec::new(),
            status,
            control,
            termination,
            origin_input: None,
        })
    }

    /// The node's config.
    pub fn config(&self) -> &NodeConfig {
        &self.config
    }

    /// The node-specific parameters from the graph.
    pub fn params<P: serde::de::DeserializeOwned>(&self) -> Result<P, RuntimeError> {
        self.config.params()
    }

    /// Subscribes to `topic`; in lockstep the node waits for it per `lag`.
    pub fn input<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
        lag: Lag,
    ) -> Result<InputHandle<T>, RuntimeError> {
        let service = TopicService::open(&self.iceoryx, topic, self.config.clock)?;
        self.inputs.push(Box::new(InputPort::open(&service, lag)?));
        Ok(InputHandle::new(self.inputs.len() - 1))
    }

    /// As [`Node::input`], and also keeps every sample taken for a step, oldest first
    /// ([`StepContext::inputs_this_step`]): for a node slower than its producer that must not
    /// lose what arrives between its steps (an estimator averaging the IMU readings, a GPS fix
    /// on a tick it skips).
    pub fn input_every_sample<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
        lag: Lag,
    ) -> Result<InputHandle<T>, RuntimeError> {
        let service = TopicService::open(&self.iceoryx, topic, self.config.clock)?;
        let mut port = InputPort::open(&service, lag)?;
        port.keep_every_sample();
        self.inputs.push(Box::new(port));
        Ok(InputHandle::new(self.inputs.len() - 1))
    }

    /// Subscribes to `topic`, a topic several controller instances publish on, taking only
    /// the samples of `instance` (`instance_of` reads it from a sample). The orchestrator's
    /// [`ControlCommand::Activate`] switches it at a tick boundary.
    pub fn input_of_instance<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
        lag: Lag,
        instance_of: fn(&T) -> u64,
        instance: u64,
    ) -> Result<InputHandle<T>, RuntimeError> {
        self.selected_input(topic, lag, instance_of, instance, true)
    }

    /// As [`Node::input_of_instance`], but for good: Activate does not switch it. For a new
    /// controller that follows the one it takes over from, which Activate must not turn into
    /// a follower of itself.
    pub fn input_of_one_instance<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
        lag: Lag,
        instance_of: fn(&T) -> u64,
        instance: u64,
    ) -> Result<InputHandle<T>, RuntimeError> {
        self.selected_input(topic, lag, instance_of, instance, false)
    }

    fn selected_input<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
        lag: Lag,
        instance_of: fn(&T) -> u64,
        instance: u64,
        follows_activation: bool,
    ) -> Result<InputHandle<T>, RuntimeError> {
        let service = TopicService::open(&self.iceoryx, topic, self.config.clock)?;
        let mut port = InputPort::open(&service, lag)?;
        port.select(instance_of, instance, follows_activation);
        self.inputs.push(Box::new(port));
        Ok(InputHandle::new(self.inputs.len() - 1))
    }

    /// The node's samples carry the origin of `handle`'s sample in use: the input its
    /// outputs are computed from along the data path (a controller's estimate, not the sensor
    /// sample it also reads). Without it a node stamps the newest origin of its same-tick
    /// inputs, which in realtime names a sensor sample newer than the estimate a controller
    /// used when the estimate is late, so its latency was understated by a tick. The step's
    /// own tick and simulated time ([`StepContext::tick`]) stay the newest.
    pub fn origin_from<T>(&mut self, handle: &InputHandle<T>) {
        self.origin_input = Some(handle.index);
    }

    /// Publishes on `topic`.
    pub fn output<T: WireSample + ZeroCopySend>(
        &mut self,
        topic: topics::Topic<T>,
    ) -> Result<OutputHandle<T>, RuntimeError> {
        let service = TopicService::open(&self.iceoryx, topic, self.config.clock)?;
        // A subscriber that stops draining a lossless topic fails the publish, or at once on
        // SIGTERM, instead of holding the node inside iceoryx2 for good. A node blocked there
        // sends no heartbeat, so it gives up two heartbeats before kennel would kill it for its
        // silence (which would name the blocked node, not the one that stopped reading), and
        // before its consumers' own lockstep stall.
        let stall = self.config.stall_timeout_s;
        let bound = crate::endpoints::DeliveryBound {
            termination: self.termination.flag(),
            stall_timeout: Duration::from_secs_f64(
                (stall - 2.0 * self.config.heartbeat_s).max(stall / 2.0),
            ),
        };
        self.outputs
            .push(Box::new(OutputPort::open_bounded(service, bound)?));
        Ok(OutputHandle::new(self.outputs.len() - 1))
    }

    /// Reports ready, waits for the start, steps the task for the run, then waits to be
    /// stopped. Returns when the node should exit.
    pub fn run<T: Task>(mut self, mut task: T) -> Result<(), RuntimeError> {
        let mut runner = Runner::new(&self.config);
        runner.publish_status(&mut self.status, NodeState::Ready, &task, 0);
        if self.wait_for_start(&mut runner, &task)? {
            // Running from the Start on, not from the first heartbeat `heartbeat_s` later: a
            // node that hangs in between would otherwise still read `connected`, which the
            // orchestrator's stall check took for a node not yet running.
            runner.publish_status(&mut self.status, NodeState::Running, &task, 0);
            let result = self.step_loop(&mut runner, &mut task);
            if let Err(e) = result {
                runner.publish_status(&mut self.status, NodeState::Failed, &task, 0);
                return Err(e);
            }
        }
        task.finish().map_err(|source| RuntimeError::Task {
            tick: runner.last_tick,
            source,
        })?;
        runner.publish_status(
            &mut self.status,
            NodeState::Stopped,
            &task,
            runner.last_tick,
        );
        Ok(())
    }

    /// Returns `false` when stopped before the start.
    fn wait_for_start<T: Task>(
        &mut self,
        runner: &mut Runner,
        task: &T,
    ) -> Result<bool, RuntimeError> {
        let mut state = NodeState::Ready;
        loop {
            match self.poll_control()? {
                Some(ControlCommand::Start) => return Ok(true),
                Some(ControlCommand::Stop) => return Ok(false),
                Some(ControlCommand::Connect) => {
                    self.connect_all()?;
                    runner.publish_status(&mut self.status, NodeState::Connected, task, 0);
                    state = NodeState::Connected;
                }
                // Handled inside poll_control.
                Some(ControlCommand::Activate) | None => {}
            }
            if self.termination.requested() {
                return Ok(false);
            }
            runner.heartbeat_if_due(&mut self.status, state, task, 0);
            self.control.wait_event(WAIT_SLICE)?;
        }
    }

    /// Both ends of an iceoryx2 connection must be set up before a sample can be delivered.
    fn connect_all(&mut self) -> Result<(), RuntimeError> {
        for input in &self.inputs {
            input.connect()?;
        }
        for output in &self.outputs {
            output.connect()?;
        }
        self.control.connect()?;
        self.status.connect()
    }

    fn step_loop<T: Task>(
        &mut self,
        runner: &mut Runner,
        task: &mut T,
    ) -> Result<(), RuntimeError> {
        let config = self.config.clone();
        let period_ns = config.divisor() * config.tick_ns();
        let steps = config.steps();
        // Realtime pacing on an absolute schedule (crate::pacer says why not a WaitSet), at the
        // node's phase of its period.
        let mut pacer = Pacer::aligned(period_ns, config.phase_ns(), monotonic_ns());
        runner.start_wall_ns = match config.clock {
            ClockMode::Lockstep => monotonic_ns(),
            ClockMode::Realtime => pacer.next_due_ns(),
        };
        let mut step_index = 0_u64;
        let mut allocations_before_loop = alloc_count::LoopAllocations::default();
        loop {
            if steps != 0 && step_index >= steps {
                break;
            }
            let tick = step_index * config.divisor();
            let ready = match config.clock {
                ClockMode::Lockstep => self.wait_inputs_lockstep(runner, task, tick)?,
                ClockMode::Realtime => self.wait_period_realtime(&mut pacer, runner)?,
            };
            if !ready {
                // Stopped while waiting: the stop is consumed, so do not wait for another.
                return Ok(());
            }
            if step_index == 1 {
                allocations_before_loop = alloc_count::LoopAllocations::now();
            }
            let work_start = monotonic_ns();
            let step = self.stamp(tick, work_start, &config, None);
            let stamp = match self.origin_input {
                Some(index) => self.stamp(tick, work_start, &config, Some(index)),
                None => step,
            };
            runner.last_tick = step.origin_seq;
            let mut ctx = StepContext {
                inputs: &self.inputs,
                outputs: &mut self.outputs,
                stamp,
                tick: step.origin_seq,
                sim_time_ns: step.sim_time_ns,
                step_index,
            };
            task.step(&mut ctx).map_err(|source| RuntimeError::Task {
                tick: step.origin_seq,
                source,
            })?;
            let work_end = monotonic_ns();
            runner.stats.record(work_end - work_start);
            task.report();
            if missed_deadline(
                config.clock,
                runner.scheduled_ns,
                period_ns,
                work_start,
                work_end,
            ) {
                runner.stats.deadline_misses += 1;
            }
            step_index += 1;
            runner.steps = step_index;
            if step_index > 1 {
                let loop_allocations = alloc_count::LoopAllocations::since(allocations_before_loop);
                runner.ipc_allocations = loop_allocations.ipc;
                runner.allocations = loop_allocations.own;
            }
            runner.lost_inputs = self.inputs.iter().map(|input| input.lost()).sum();
            runner.heartbeat_if_due(&mut self.status, NodeState::Running, task, step.origin_seq);
            if matches!(self.poll_control()?, Some(ControlCommand::Stop))
                || self.termination.requested()
            {
                return Ok(());
            }
        }
        // Every tick done (or stopped): report and wait to be stopped.
        runner.publish_status(
            &mut self.status,
            NodeState::Finished,
            task,
            runner.last_tick,
        );
        loop {
            if matches!(self.poll_control()?, Some(ControlCommand::Stop))
                || self.termination.requested()
            {
                return Ok(());
            }
            runner.heartbeat_if_due(
                &mut self.status,
                NodeState::Finished,
                task,
                runner.last_tick,
            );
            self.control.wait_event(WAIT_SLICE)?;
        }
    }

    /// Header stamp of this step: the plant tick and wall time it descends from, that of input
    /// `from` (when it has a sample) or the newest of the same-tick inputs.
    fn stamp(&self, tick: u64, now: u64, config: &NodeConfig, from: Option<usize>) -> Stamp {
        let newest = || {
            self.inputs
                .iter()
                .filter(|input| input.lag() == Lag::SameTick)
                .filter_map(|input| input.origin())
                .max_by_key(|(seq, _)| *seq)
        };
        let primary = from
            .and_then(|index| self.inputs[index].origin())
            .or_else(newest);
        let (origin_seq, origin_wall_ns) = match (config.clock, primary) {
            (ClockMode::Lockstep, Some((seq, wall))) if seq == tick => (tick, wall),
            (ClockMode::Lockstep, _) => (tick, now),
            (ClockMode::Realtime, Some(origin)) => origin,
            (ClockMode::Realtime, None) => (tick, now),
        };
        Stamp {
            origin_seq,
            origin_wall_ns,
            tick_period: config.divisor(),
            // Saturating: in realtime `origin_seq` comes from another process's header.
            sim_time_ns: origin_seq.saturating_mul(config.tick_ns()),
            // A node without a same-tick input originates its samples. Its step's start would
            // charge its own work (the plant's physics, p50 14 us, p99 60 us) to the next hop.
            origin_at_publish: primary.is_none(),
        }
    }

    /// Lockstep: returns `false` when stopped while waiting.
    fn wait_inputs_lockstep<T: Task>(
        &mut self,
        runner: &mut Runner,
        task: &T,
        tick: u64,
    ) -> Result<bool, RuntimeError> {
        for input in &mut self.inputs {
            input.begin_step();
        }
        for index in 0..self.inputs.len() {
            let target = match self.inputs[index].lag() {
                Lag::SameTick => tick,
                Lag::Ticks(n) if tick >= n => tick - n,
                Lag::Ticks(_) => continue,
                Lag::Newest => {
                    self.inputs[index].take_newest()?;
                    continue;
                }
            };
            if let Err(Interrupted::Stop) = self.wait_covered(index, target, runner, task)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn wait_covered<T: Task>(
        &mut self,
        index: usize,
        target: u64,
        runner: &mut Runner,
        task: &T,
    ) -> Result<Result<(), Interrupted>, RuntimeError> {
        let started = monotonic_ns();
        loop {
            if self.inputs[index].advance_to(target)? == Coverage::Covered {
                return Ok(Ok(()));
            }
            let waited = monotonic_ns() - started;
            match self.config.wait {
                WaitMode::Busy => std::hint::spin_loop(),
                WaitMode::Spin { spin_us } if waited < spin_us * 1000 => std::hint::spin_loop(),
                _ => self.inputs[index].wait_event(WAIT_SLICE)?,
            }
            if waited as f64 > self.config.stall_timeout_s * 1e9 {
                return Err(RuntimeError::Stall {
                    topic: self.inputs[index].topic().into(),
                    tick: target,
                    waited_s: waited as f64 * 1e-9,
                });
            }
            if waited > WAIT_SLICE.as_nanos() as u64 {
                runner.heartbeat_if_due(
                    &mut self.status,
                    NodeState::Running,
                    task,
                    runner.last_tick,
                );
                if matches!(self.poll_control()?, Some(ControlCommand::Stop))
                    || self.termination.requested()
                {
                    return Ok(Err(Interrupted::Stop));
                }
            }
        }
    }

    /// Realtime: waits for the next period; returns `false` when stopped.
    fn wait_period_realtime(
        &mut self,
        pacer: &mut Pacer,
        runner: &mut Runner,
    ) -> Result<bool, RuntimeError> {
        let (due, dropped) = pacer.wait();
        runner.stats.deadline_misses += dropped;
        runner.scheduled_ns = due;
        if self.termination.requested() {
            return Ok(false);
        }
        for input in &mut self.inputs {
            input.begin_step();
            input.take_newest()?;
        }
        Ok(true)
    }

    /// The newest control command addressed to this node, if any arrived.
    fn poll_control(&mut self) -> Result<Option<ControlCommand>, RuntimeError> {
        let mut command = None;
        while let Some(control) = self.control.take_one()? {
            if control.target == self.config.node_index || control.target == ALL_NODES {
                let decoded = ControlCommand::from_wire(control.command);
                if decoded == Some(ControlCommand::Activate) {
                    for input in &self.inputs {
                        input.activate(control.argument);
                    }
                    continue;
                }
                command = decoded.or(command);
            }
        }
        Ok(command)
    }
}

/// Loop bookkeeping: statistics, heartbeat timing.
struct Runner {
    stats: LoopStats,
    node_index: u32,
    heartbeat_ns: u64,
    next_heartbeat_ns: u64,
    start_wall_ns: u64,
    scheduled_ns: u64,
    steps: u64,
    allocations: u64,
    ipc_allocations: u64,
    /// Samples of every-sample inputs no step saw, as of the last step.
    lost_inputs: u64,
    last_tick: u64,
    tick_period: u64,
    tick_ns: u64,
}

impl Runner {
    fn new(config: &NodeConfig) -> Self {
        Self {
            stats: LoopStats::new(),
            node_index: config.node_index,
            heartbeat_ns: (config.heartbeat_s * 1e9) as u64,
            next_heartbeat_ns: 0,
            start_wall_ns: monotonic_ns(),
            scheduled_ns: 0,
            steps: 0,
            allocations: 0,
            ipc_allocations: 0,
            lost_inputs: 0,
            last_tick: 0,
            tick_period: config.divisor(),
            tick_ns: config.tick_ns(),
        }
    }

    fn heartbeat_if_due<T: Task>(
        &mut self,
        port: &mut OutputPort<NodeStatus>,
        state: NodeState,
        task: &T,
        tick: u64,
    ) {
        if monotonic_ns() >= self.next_heartbeat_ns {
            self.publish_status(port, state, task, tick);
        }
    }

    fn publish_status<T: Task>(
        &mut self,
        port: &mut OutputPort<NodeStatus>,
        state: NodeState,
        task: &T,
        tick: u64,
    ) {
        let now = monotonic_ns();
        self.next_heartbeat_ns = now + self.heartbeat_ns;
        let elapsed_s = (now.saturating_sub(self.start_wall_ns)) as f64 * 1e-9;
        let status = NodeStatus {
            steps: self.steps,
            loop_p50_ns: self.stats.p50(),
            loop_p99_ns: self.stats.p99(),
            loop_max_ns: self.stats.max(),
            deadline_misses: self.stats.deadline_misses,
            achieved_rate_hz: if elapsed_s > 0.0 {
                self.steps as f64 / elapsed_s
            } else {
                0.0
            },
            step_allocations: self.allocations,
            ipc_allocations: self.ipc_allocations,
            rejected_inputs: task.rejected_inputs(),
            lost_inputs: self.lost_inputs,
            fault_events: task.fault_events(),
            node_index: self.node_index,
            state: state as u32,
            pid: std::process::id(),
            ..NodeStatus::default()
        };
        let stamp = Stamp {
            origin_seq: tick,
            origin_wall_ns: now,
            tick_period: self.tick_period,
            sim_time_ns: tick.saturating_mul(self.tick_ns),
            origin_at_publish: false,
        };
        // A lost heartbeat is not fatal; the orchestrator notices missing ones.
        let _ = port.send(status, stamp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD: u64 = 1_000_000;

    #[test]
    fn a_realtime_step_misses_when_it_ends_after_the_next_one_is_due() {
        let due = 10 * PERIOD;
        let miss =
            |start: u64, end: u64| missed_deadline(ClockMode::Realtime, due, PERIOD, start, end);
        // On time, and late but done before the next step is due.
        assert!(!miss(due, due + PERIOD / 2));
        assert!(!miss(due + PERIOD / 2, due + PERIOD));
        // Woke 0.9 of a period late and worked 0.3: neither alone exceeds a period.
        assert!(miss(due + 9 * PERIOD / 10, due + 12 * PERIOD / 10));
        // Work longer than a period from an on-time start.
        assert!(miss(due, due + PERIOD + 1));
    }

    #[test]
    fn a_lockstep_step_misses_when_its_work_exceeds_the_period() {
        let miss =
            |start: u64, end: u64| missed_deadline(ClockMode::Lockstep, 0, PERIOD, start, end);
        assert!(!miss(5 * PERIOD, 6 * PERIOD));
        assert!(miss(5 * PERIOD, 6 * PERIOD + 1));
    }
}
