//! One run of a graph: launch, wait for ready, start, watch, stop in order, reap, clean up.

use crate::graph::{CONTROLLER_KIND, ESTIMATOR_KIND, ResolvedGraph, ResolvedNode};
use crate::launch::{self, NodeProcess};
use crate::motion_request::{self, Request as MotionRequest};
use crate::request;
use crate::run_dir::{self, RunDir};
use crate::summary::{NodeSummary, RunSummary, state_name};
use anyhow::{Context, Result, anyhow, bail};
use controller::resume::{ControllerResume, RESUME_PARAM};
use estimator::{RESUME_PARAM_PATH, ResumeState};
use kennel_runtime::{ClockMode, TopicPublisher, TopicService, TopicSubscriber};
use shared_types::{
    ALL_NODES, Control, ControlCommand, ControllerDiagnostics, Estimate, MOTION_VELOCITY,
    MotionCommand, NodeState, NodeStatus, topics,
};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a node gets to exit after its stop command, then after SIGTERM.
const STOP_GRACE: Duration = Duration::from_secs(3);
const POLL: Duration = Duration::from_millis(10);
/// While running, how often child exits are checked: bounds the time to detect a dead node.
const WATCH_POLL: Duration = Duration::from_millis(1);
/// How often `kennel swap` and `kennel command` requests are looked for.
const REQUEST_POLL: Duration = Duration::from_millis(50);

pub struct Supervisor {
    graph: ResolvedGraph,
    run: RunDir,
    processes: Vec<NodeProcess>,
    statuses: Vec<Option<NodeStatus>>,
    restarts: Vec<u32>,
    /// Swaps of the graph done so far.
    swaps_done: usize,
    status_rx: TopicSubscriber<NodeStatus>,
    control_tx: TopicPublisher<Control>,
    motion_tx: TopicPublisher<MotionCommand>,
    /// Per controller node, everything `kennel command` set so far: sent again to a process
    /// that replaces it (swap, restart), so the operator's command outlives the process.
    commanded: HashMap<String, MotionCommand>,
    /// The estimate, watched when an estimator may be restarted (realtime, restart policy):
    /// the last aligned one is what its successor resumes from.
    estimate_rx: Option<TopicSubscriber<Estimate>>,
    last_estimate: Option<ResumeState>,
    /// The same for a restartable controller: its last walking diagnostics.
    diagnostics_rx: Option<TopicSubscriber<ControllerDiagnostics>>,
    last_diagnostics: Option<ControllerResume>,
    interrupted: Arc<AtomicBool>,
    /// Set once every node was told to start (observers that publish wait for it).
    started: Arc<AtomicBool>,
    // Dropped last: the orchestrator's own iceoryx2 node.
    _iceoryx: iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
}

impl Supervisor {
    /// Cleans stale runs, creates this run's resources. Nothing is launched yet.
    pub fn new(graph: ResolvedGraph) -> Result<Self> {
        Self::with_run_id(graph, None)
    }

    /// As [`Self::new`], on the run id `run_id` (a new one without it); refuses, touching
    /// nothing of it, when a live kennel holds that run.
    pub fn with_run_id(graph: ResolvedGraph, run_id: Option<&str>) -> Result<Self> {
        for id in run_dir::clean_stale_runs() {
            eprintln!("kennel: cleaned resources left by crashed run {id}");
        }
        let run = RunDir::create(run_id)?;
        let iceoryx = kennel_runtime::open_iceoryx_node(&run.id, "kennel")?;
        let clock = graph.graph.clock;
        let status_rx = TopicService::open(&iceoryx, topics::NODE_STATUS, clock)?.subscriber()?;
        let control_tx = TopicService::open(&iceoryx, topics::CONTROL, clock)?.publisher()?;
        let motion_tx = TopicService::open(&iceoryx, topics::MOTION_COMMAND, clock)?.publisher()?;
        // Restarts are realtime only, where the services keep the newest samples: one more
        // reader never holds a node back.
        let restartable = |kind: &str| {
            clock == ClockMode::Realtime
                && graph
                    .nodes
                    .iter()
                    .any(|n| n.spec.kind.as_deref() == Some(kind) && n.spec.restart.is_some())
        };
        let estimate_rx = if restartable(ESTIMATOR_KIND) {
            Some(TopicService::open(&iceoryx, topics::ESTIMATE, clock)?.subscriber()?)
        } else {
            None
        };
        let diagnostics_rx = if restartable(CONTROLLER_KIND) {
            Some(
                TopicService::open(&iceoryx, topics::CONTROLLER_DIAGNOSTICS, clock)?
                    .subscriber()?,
            )
        } else {
            None
        };
        let interrupted = Arc::new(AtomicBool::new(false));
        signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&interrupted))?;
        signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&interrupted))?;
        let statuses = vec![None; graph.nodes.len()];
        let restarts = vec![0; graph.nodes.len()];
        Ok(Self {
            graph,
            run,
            processes: Vec::new(),
            statuses,
            restarts,
            swaps_done: 0,
            status_rx,
            control_tx,
            motion_tx,
            commanded: HashMap::new(),
            estimate_rx,
            last_estimate: None,
            diagnostics_rx,
            last_diagnostics: None,
            interrupted,
            started: Arc::new(AtomicBool::new(false)),
            _iceoryx: iceoryx,
        })
    }

    pub fn run_id(&self) -> &str {
        &self.run.id
    }

    /// Runs the graph to its end. Whatever happens, every node is stopped and reaped.
    pub fn run(&mut self) -> Result<RunSummary> {
        let started = Instant::now();
        let outcome = self.launch_and_watch();
        let stop = self.stop_all();
        let summary = self.summary(started.elapsed().as_secs_f64());
        outcome?;
        stop?;
        Ok(summary)
    }

    fn launch_and_watch(&mut self) -> Result<()> {
        for node in self.graph.nodes.clone() {
            let process = launch::spawn(&self.graph, &node, &self.run.id, &self.run.path)?;
            self.processes.push(process);
        }
        self.wait_ready()?;
        // Every node has created its services by now: their directories become owner-only.
        kennel_runtime::restrict_run_files(&self.run.id)?;
        self.connect(ALL_NODES)?;
        self.send(ControlCommand::Start, ALL_NODES)?;
        self.started.store(true, Ordering::Relaxed);
        self.watch()
    }

    fn wait_ready(&mut self) -> Result<()> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.graph.graph.ready_timeout_s);
        loop {
            self.drain_statuses()?;
            self.check_exits("before becoming ready")?;
            if self.statuses.iter().all(Option::is_some) {
                return Ok(());
            }
            if self.interrupted.load(Ordering::Relaxed) {
                bail!("interrupted while waiting for the nodes to become ready");
            }
            if Instant::now() > deadline {
                let missing: Vec<&str> = self
                    .processes
                    .iter()
                    .zip(&self.statuses)
                    .filter(|(_, s)| s.is_none())
                    .map(|(p, _)| p.name())
                    .collect();
                bail!(
                    "node(s) {} did not become ready within ready_timeout_s = {} s",
                    missing.join(", "),
                    self.graph.graph.ready_timeout_s
                );
            }
            self.status_rx.wait(POLL)?;
        }
    }

    fn watch(&mut self) -> Result<()> {
        let wall_deadline = match (self.graph.graph.clock, self.graph.graph.duration_s) {
            (ClockMode::Realtime, d) if d > 0.0 => {
                Some(Instant::now() + Duration::from_secs_f64(d))
            }
            _ => None,
        };
        let lockstep_bounded =
            self.graph.graph.clock == ClockMode::Lockstep && self.graph.ticks() > 0;
        let run_start = Instant::now();
        let mut next_request_poll = Instant::now();
        loop {
            if let Some(swap) = self.graph.graph.swaps.get(self.swaps_done).cloned()
                && run_start.elapsed().as_secs_f64() >= swap.at_s
            {
                self.swaps_done += 1;
                self.swap(&swap)?;
            }
            if Instant::now() >= next_request_poll {
                next_request_poll = Instant::now() + REQUEST_POLL;
                self.serve_swap_requests()?;
                self.serve_command_requests()?;
            }
            self.drain_statuses()?;
            self.keep_last_states()?;
            self.restart_dead_nodes()?;
            self.check_exits("during the run")?;
            if let Some((i, _)) = self
                .statuses
                .iter()
                .enumerate()
                .find(|(_, s)| s.is_some_and(|s| s.state == NodeState::Failed as u32))
            {
                bail!(
                    "node '{}' failed: {}",
                    self.processes[i].name(),
                    self.processes[i].last_output()
                );
            }
            if lockstep_bounded && self.all_in(&[NodeState::Finished, NodeState::Stopped]) {
                return Ok(());
            }
            if wall_deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(());
            }
            if self.interrupted.load(Ordering::Relaxed) {
                eprintln!("kennel: interrupted; stopping the nodes");
                return Ok(());
            }
            // SIGINT interrupts the wait itself (iceoryx2 reports InterruptSignal): the flag
            // checked above then ends the run in order instead of failing it.
            if let Err(e) = self.status_rx.wait(WATCH_POLL)
                && !self.interrupted.load(Ordering::Relaxed)
            {
                return Err(e.into());
            }
        }
    }

    /// Performs the `kennel swap` requests filed in the run directory. A request that cannot
    /// be done (lockstep, unknown node) is answered with the reason and the run goes on; a
    /// swap that fails half-way fails the run, as a node failure would.
    fn serve_swap_requests(&mut self) -> Result<()> {
        for path in request::pending(&self.run.path, request::SWAP) {
            let swap = match crate::swap_request::take(&path) {
                Ok(swap) => swap,
                Err(e) => {
                    request::answer(&path, Err(format!("{e:#}")));
                    continue;
                }
            };
            let refusal = if self.graph.graph.clock != ClockMode::Realtime {
                Some("swaps need clock = \"realtime\": in lockstep a new process cannot join a running tick".to_string())
            } else if !self
                .processes
                .iter()
                .any(|p| p.name() == swap.node && p.node.spec.kind.as_deref() == Some("controller"))
            {
                Some(format!("no controller node named '{}'", swap.node))
            } else {
                None
            };
            if let Some(reason) = refusal {
                request::answer(&path, Err(reason));
                continue;
            }
            match self.swap(&swap) {
                Ok(report) => request::answer(&path, Ok(report)),
                // Refused before the switch-over (e.g. an unknown variant): the old controller
                // runs on. After it, a failure is a node failure and ends the run.
                Err(e) => {
                    request::answer(&path, Err(format!("{e:#}")));
                    eprintln!("kennel: {e:#}");
                }
            }
        }
        Ok(())
    }

    /// Sends the `kennel command` requests filed in the run directory to their controller.
    /// A request that cannot be sent is answered with the reason and the run goes on.
    fn serve_command_requests(&mut self) -> Result<()> {
        for path in request::pending(&self.run.path, request::COMMAND) {
            let outcome = request::take::<MotionRequest>(&path, request::COMMAND)
                .map_err(|e| format!("{e:#}"))
                .and_then(|r| self.command(&r));
            request::answer(&path, outcome);
        }
        Ok(())
    }

    /// Publishes an operator's command to the running process of a controller node.
    fn command(&mut self, request: &MotionRequest) -> Result<String, String> {
        if self.graph.graph.clock != ClockMode::Realtime {
            return Err(
                "commands need clock = \"realtime\": in lockstep a command from outside \
                        would land on no defined tick, and the run would no longer be \
                        reproducible"
                    .into(),
            );
        }
        let command = request.command().map_err(|e| format!("{e:#}"))?;
        let Some(i) = self.running_process_of(&request.node) else {
            return Err(format!("no running node named '{}'", request.node));
        };
        let spec = &self.processes[i].node.spec;
        if spec.kind.as_deref() != Some("controller") {
            return Err(format!("node '{}' is not a controller", request.node));
        }
        if command.fields & MOTION_VELOCITY != 0 && spec.params.contains_key("course") {
            return Err(format!(
                "node '{}' follows its params.course, which sets the velocity; only \
                 --gait-period and --duty-factor apply",
                request.node
            ));
        }
        let merged = motion_request::merge(self.commanded.get(&request.node), &command);
        self.commanded.insert(request.node.clone(), merged);
        let index = self.processes[i].node.index;
        self.publish_motion(command, index)?;
        Ok(format!(
            "kennel: sent to '{}' (node {index}): {}",
            request.node,
            motion_request::describe(&command)
        ))
    }

    fn publish_motion(&mut self, mut command: MotionCommand, target: u32) -> Result<(), String> {
        command.target = target;
        self.motion_tx
            .publish(command)
            .map(drop)
            .map_err(|e| format!("publishing the command: {e}"))
    }

    /// The newest process of a node that has not exited (a node may have been swapped).
    fn running_process_of(&self, node: &str) -> Option<usize> {
        (0..self.processes.len())
            .rev()
            .find(|&i| self.processes[i].name() == node && self.processes[i].exit.is_none())
    }

    /// A live controller swap: a new process of the node with the new variant takes over the
    /// running one's state, runs in shadow, becomes the plant's command source at a tick
    /// boundary (Activate), and the old process is stopped. Every step is on the control topic,
    /// so the recording has it.
    fn swap(&mut self, swap: &crate::graph::Swap) -> Result<String> {
        let began = kennel_runtime::monotonic_ns();
        // The running process of that node: its newest (a node may have been swapped before).
        let Some(old) = self.running_process_of(&swap.node) else {
            bail!("swap of '{}': the node is not running", swap.node);
        };
        let old_instance = self.processes[old]
            .node
            .spec
            .params
            .get("instance")
            .and_then(toml::Value::as_integer)
            .unwrap_or(1) as u64;
        let new_instance = old_instance + 1;
        let mut node = self.processes[old].node.clone();
        node.index = self.processes.len() as u32;
        let params = &mut node.spec.params;
        params.insert("variant".into(), toml::Value::String(swap.to.clone()));
        // A variant that would not start is refused before anything is launched.
        crate::node_check::check_controller(params)
            .map_err(|e| anyhow!("swap of '{}' to \"{}\": {e}", swap.node, swap.to))?;
        params.insert("instance".into(), toml::Value::Integer(new_instance as i64));
        params.insert(
            "takeover_from".into(),
            toml::Value::Integer(old_instance as i64),
        );
        let process = launch::spawn(&self.graph, &node, &self.run.id, &self.run.path)?;
        self.processes.push(process);
        self.statuses.push(None);
        self.restarts.push(0);
        let new = self.processes.len() - 1;
        if let Err(e) = self.start_swapped_in(new) {
            // The old controller still drives the robot: drop the new process, keep the run.
            let mut failed = self.processes.pop().expect("just pushed");
            if failed.poll_exit().is_none() {
                let _ = failed.child.kill();
                let _ = failed.child.wait();
            }
            self.statuses.pop();
            self.restarts.pop();
            kennel_runtime::remove_run_resources(&self.run.id);
            return Err(e.context(format!("swap of '{}' to {}", swap.node, swap.to)));
        }
        let started = kennel_runtime::monotonic_ns();
        let shadow_end = Instant::now() + Duration::from_secs_f64(swap.shadow_s);
        while Instant::now() < shadow_end {
            self.drain_statuses()?;
            self.check_exits("during a swap's shadow")?;
            self.status_rx.wait(WATCH_POLL)?;
        }
        // Every node with an instance-selected input switches at its next tick boundary.
        self.send_argument(ControlCommand::Activate, ALL_NODES, new_instance)?;
        let activated = kennel_runtime::monotonic_ns();
        let old_index = self.processes[old].node.index;
        self.send(ControlCommand::Stop, old_index)?;
        if !self.wait_exit(old, STOP_GRACE) {
            bail!("swap of '{}': the old controller did not stop", swap.node);
        }
        let report = format!(
            "kennel: swap '{}' -> {} (instance {new_instance}): launched and started in {:.1} ms, \
             shadow {:.0} ms, active at {activated} ns (CLOCK_MONOTONIC), old instance {old_instance} stopped",
            swap.node,
            swap.to,
            (started - began) as f64 * 1e-6,
            (activated - started) as f64 * 1e-6,
        );
        eprintln!("{report}");
        Ok(report)
    }

    /// Brings a swapped-in controller up to running (it takes over once it steps).
    fn start_swapped_in(&mut self, i: usize) -> Result<()> {
        self.wait_node_ready(i)?;
        kennel_runtime::restrict_run_files(&self.run.id)?;
        let index = self.processes[i].node.index;
        self.connect(index)?;
        self.send(ControlCommand::Start, index)?;
        // A replacement walks what the operator last asked of the node, not its parameters.
        if let Some(command) = self.commanded.get(self.processes[i].name()).copied() {
            self.publish_motion(command, index)
                .map_err(|e| anyhow!(e))?;
        }
        Ok(())
    }

    /// Restarts every dead node whose policy allows it; the others are left to `check_exits`.
    fn restart_dead_nodes(&mut self) -> Result<()> {
        for i in 0..self.processes.len() {
            let Some(exit) = self.processes[i].poll_exit() else {
                continue;
            };
            let Some(policy) = self.processes[i].node.spec.restart else {
                continue;
            };
            // A controller retired by a swap stopped on purpose.
            let stopped = self.statuses[i].is_some_and(|s| s.state == NodeState::Stopped as u32);
            if stopped && exit.success() {
                continue;
            }
            let detected_ns = kennel_runtime::monotonic_ns();
            let name = self.processes[i].name().to_string();
            if self.restarts[i] >= policy.limit {
                bail!(
                    "node '{name}' died ({exit}) after {} restarts (restart.limit = {})",
                    self.restarts[i],
                    policy.limit
                );
            }
            self.restarts[i] += 1;
            eprintln!(
                "kennel: node '{name}' died ({exit}); detected at {detected_ns} ns (CLOCK_MONOTONIC); restarting ({}/{})",
                self.restarts[i], policy.limit
            );
            // The dead process's ports still count against the services' limits: remove them.
            kennel_runtime::remove_run_resources(&self.run.id);
            std::thread::sleep(Duration::from_secs_f64(policy.backoff_s));
            let mut node = self.processes[i].node.clone();
            self.keep_last_states()?;
            self.hand_over_last_state(&mut node)?;
            self.statuses[i] = None;
            self.processes[i] = launch::spawn(&self.graph, &node, &self.run.id, &self.run.path)?;
            self.wait_node_ready(i)?;
            self.connect(node.index)?;
            self.send(ControlCommand::Start, node.index)?;
            eprintln!(
                "kennel: node '{name}' restarted and running {:.1} ms after its death was detected",
                (kennel_runtime::monotonic_ns() - detected_ns) as f64 * 1e-6
            );
        }
        Ok(())
    }

    /// Has the target node(s) connect their ports and waits until they report it: only then
    /// can no sample of the first ticks be lost.
    fn connect(&mut self, target: u32) -> Result<()> {
        self.send(ControlCommand::Connect, target)?;
        let targets: Vec<usize> = (0..self.processes.len())
            .filter(|&i| target == ALL_NODES || self.processes[i].node.index == target)
            .collect();
        let deadline = Instant::now() + Duration::from_secs_f64(self.graph.graph.ready_timeout_s);
        loop {
            self.drain_statuses()?;
            self.check_exits("while connecting")?;
            let pending: Vec<&str> = targets
                .iter()
                .filter(|&&i| {
                    self.statuses[i].is_none_or(|s| s.state != NodeState::Connected as u32)
                })
                .map(|&i| self.processes[i].name())
                .collect();
            if pending.is_empty() {
                return Ok(());
            }
            if self.interrupted.load(Ordering::Relaxed) {
                bail!("interrupted while the nodes were connecting");
            }
            if Instant::now() > deadline {
                bail!(
                    "node(s) {} did not connect their ports within ready_timeout_s",
                    pending.join(", ")
                );
            }
            self.status_rx.wait(WATCH_POLL)?;
        }
    }

    fn wait_node_ready(&mut self, i: usize) -> Result<()> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.graph.graph.ready_timeout_s);
        while self.statuses[i].is_none() {
            if let Some(exit) = self.processes[i].poll_exit() {
                bail!(
                    "node '{}' exited while restarting ({exit}):\n  {}",
                    self.processes[i].name(),
                    self.processes[i].last_output()
                );
            }
            if Instant::now() > deadline {
                bail!(
                    "restarted node '{}' did not become ready within ready_timeout_s",
                    self.processes[i].name()
                );
            }
            self.status_rx.wait(WATCH_POLL)?;
            self.drain_statuses()?;
        }
        Ok(())
    }

    fn all_in(&self, states: &[NodeState]) -> bool {
        self.statuses.iter().all(|s| {
            s.and_then(|s| NodeState::from_wire(s.state))
                .is_some_and(|state| states.contains(&state))
        })
    }

    /// Reads the estimates and diagnostics that arrived and keeps the newest of each that a
    /// successor could resume from.
    fn keep_last_states(&mut self) -> Result<()> {
        if let Some(rx) = &self.estimate_rx {
            while let Some(e) = rx.try_receive()? {
                if let Some(state) = ResumeState::from_estimate(&e, e.header.sim_time_ns) {
                    self.last_estimate = Some(state);
                }
            }
        }
        if let Some(rx) = &self.diagnostics_rx {
            while let Some(d) = rx.try_receive()? {
                if let Some(state) = ControllerResume::from_diagnostics(&d, d.header.sim_time_ns) {
                    self.last_diagnostics = Some(state);
                }
            }
        }
        Ok(())
    }

    /// Gives a node about to be restarted its predecessor's last state: an estimator the last
    /// estimate, a controller its last walking diagnostics (if they are its own instance's).
    fn hand_over_last_state(&self, node: &mut ResolvedNode) -> Result<()> {
        let name = node.spec.name.clone();
        let params = &mut node.spec.params;
        match node.spec.kind.as_deref() {
            Some(ESTIMATOR_KIND) => {
                if let Some(state) = self.last_estimate {
                    let value = toml::Value::try_from(state).context("the last estimate")?;
                    set_param(params, &RESUME_PARAM_PATH, value)
                        .with_context(|| format!("node '{name}': params"))?;
                    eprintln!(
                        "kennel: node '{name}' resumes from its last estimate (t = {:.3} s)",
                        state.sim_time_ns as f64 * 1e-9
                    );
                }
            }
            Some(CONTROLLER_KIND) => {
                let instance = params
                    .get("instance")
                    .and_then(toml::Value::as_integer)
                    .map_or(1, |i| i as u64);
                if let Some(state) = self
                    .last_diagnostics
                    .filter(|d| d.controller_instance == instance)
                {
                    let value = toml::Value::try_from(state).context("the last diagnostics")?;
                    set_param(params, &[RESUME_PARAM], value)
                        .with_context(|| format!("node '{name}': params"))?;
                    eprintln!(
                        "kennel: node '{name}' takes over its last gait (t = {:.3} s)",
                        state.sim_time_ns as f64 * 1e-9
                    );
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn drain_statuses(&mut self) -> Result<()> {
        while let Some(status) = self.status_rx.try_receive()? {
            let i = status.node_index as usize;
            // A restarted node's predecessor may still have statuses in flight: ignore them.
            let current = self
                .processes
                .get(i)
                .is_none_or(|p| p.child.id() == status.pid);
            if let (Some(slot), true) = (self.statuses.get_mut(i), current) {
                *slot = Some(status);
            }
        }
        Ok(())
    }

    fn check_exits(&mut self, when: &str) -> Result<()> {
        for i in 0..self.processes.len() {
            if let Some(exit) = self.processes[i].poll_exit() {
                let stopped =
                    self.statuses[i].is_some_and(|s| s.state == NodeState::Stopped as u32);
                if !stopped || !exit.success() {
                    let p = &self.processes[i];
                    return Err(anyhow!(
                        "node '{}' exited {when} ({exit}):\n  {}",
                        p.name(),
                        p.last_output()
                    ));
                }
            }
        }
        Ok(())
    }

    fn send(&mut self, command: ControlCommand, target: u32) -> Result<()> {
        self.send_argument(command, target, 0)
    }

    fn send_argument(&mut self, command: ControlCommand, target: u32, argument: u64) -> Result<()> {
        let control = Control {
            command: command as u32,
            target,
            argument,
            ..Control::default()
        };
        self.control_tx
            .publish(control)
            .map_err(|e| anyhow!("sending {command:?}: {e}"))?;
        Ok(())
    }

    /// Stop order: the plant (the clock) first, then the others in reverse launch order, and
    /// recorders last, so they keep everything the others publish until they exit.
    fn stop_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.processes.len()).rev().collect();
        order.sort_by_key(|&i| {
            let node = &self.processes[i].node;
            (!node.is_plant, node.is_recorder)
        });
        order
    }

    fn stop_all(&mut self) -> Result<()> {
        let mut unclean = Vec::new();
        for i in self.stop_order() {
            if self.processes[i].poll_exit().is_some() {
                continue;
            }
            let index = self.processes[i].node.index;
            let _ = self.send(ControlCommand::Stop, index);
            if !self.wait_exit(i, STOP_GRACE) {
                // SAFETY: plain kill(2) on our own child's pid.
                unsafe { libc::kill(self.processes[i].child.id() as i32, libc::SIGTERM) };
                if !self.wait_exit(i, STOP_GRACE) {
                    let _ = self.processes[i].child.kill();
                    let _ = self.processes[i].child.wait();
                    unclean.push(self.processes[i].name().to_string());
                }
            }
        }
        let _ = self.drain_statuses();
        // Nodes that died without cleaning up (killed, crashed) leave files: iceoryx2 removes them.
        kennel_runtime::remove_run_resources(&self.run.id);
        if !unclean.is_empty() {
            bail!(
                "node(s) {} did not stop and were killed",
                unclean.join(", ")
            );
        }
        Ok(())
    }

    fn wait_exit(&mut self, i: usize, grace: Duration) -> bool {
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if self.processes[i].poll_exit().is_some() {
                return true;
            }
            let _ = self.drain_statuses();
            std::thread::sleep(POLL);
        }
        false
    }

    fn summary(&self, wall_s: f64) -> RunSummary {
        let ticks = self.graph.ticks();
        // Swapped-in controllers are extra processes after the graph's nodes.
        let launched: Vec<&ResolvedNode> = if self.processes.len() >= self.graph.nodes.len() {
            self.processes.iter().map(|p| &p.node).collect()
        } else {
            self.graph.nodes.iter().collect()
        };
        let nodes = launched
            .into_iter()
            .enumerate()
            .map(|(i, node)| {
                let status = self.statuses[i].as_ref();
                let divisor = (self.graph.tick_rate_hz / node.spec.rate_hz).round() as u64;
                NodeSummary {
                    name: node.spec.name.clone(),
                    pid: self.processes.get(i).map(|p| p.child.id()).unwrap_or(0),
                    rate_hz: node.spec.rate_hz,
                    steps: status.map_or(0, |s| s.steps),
                    expected_steps: ticks.div_ceil(divisor),
                    achieved_rate_hz: status.map_or(0.0, |s| s.achieved_rate_hz),
                    loop_p50_ns: status.map_or(0, |s| s.loop_p50_ns),
                    loop_p99_ns: status.map_or(0, |s| s.loop_p99_ns),
                    loop_max_ns: status.map_or(0, |s| s.loop_max_ns),
                    deadline_misses: status.map_or(0, |s| s.deadline_misses),
                    step_allocations: status.map_or(0, |s| s.step_allocations),
                    ipc_allocations: status.map_or(0, |s| s.ipc_allocations),
                    rejected_inputs: status.map_or(0, |s| s.rejected_inputs),
                    fault_events: status.map_or(0, |s| s.fault_events),
                    restarts: self.restarts[i],
                    final_state: state_name(status),
                    exit_code: self
                        .processes
                        .get(i)
                        .and_then(|p| p.exit)
                        .and_then(|e| e.code()),
                }
            })
            .collect();
        RunSummary {
            run_id: self.run.id.clone(),
            graph: if self.graph.graph.name.is_empty() {
                self.graph.source.clone()
            } else {
                format!("{} ({})", self.graph.graph.name, self.graph.source)
            },
            clock: format!("{:?}", self.graph.graph.clock).to_lowercase(),
            ticks,
            wall_s,
            nodes,
        }
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        for p in &mut self.processes {
            if p.poll_exit().is_none() {
                let _ = p.child.kill();
                let _ = p.child.wait();
            }
        }
    }
}

/// Context helper for errors about a run's leftover files.
pub fn check_clean(run_id: &str) -> Result<()> {
    let left = kennel_runtime::leftover_files(run_id);
    if !left.is_empty() {
        let names: Vec<String> = left.iter().map(|p| p.display().to_string()).collect();
        return Err(anyhow!(
            "shared-memory files of run {run_id} were left behind: {}",
            names.join(", ")
        ))
        .context("cleanup");
    }
    Ok(())
}

/// Runs a graph to its end on run id `run_id` (a new one without it) and cleans up after it:
/// the run's shared memory is removed and checked gone.
pub fn run_to_end(graph: ResolvedGraph, run_id: Option<&str>) -> Result<RunSummary> {
    let mut supervisor = Supervisor::with_run_id(graph, run_id)?;
    let run_id = supervisor.run_id().to_string();
    let result = supervisor.run();
    drop(supervisor);
    kennel_runtime::remove_persistent_segment(&run_id);
    let clean = check_clean(&run_id);
    let summary = result?;
    clean?;
    Ok(summary)
}

/// Runs a graph to its end and cleans up after it. `attach` runs once the run exists (its id
/// known, nothing launched yet), e.g. to subscribe an observer to the run's topics; it gets a
/// flag set once the nodes' ports are connected and they were told to start; `detach`
/// gets what it returned after the nodes stopped and before the run's files are checked, so
/// the observer's own iceoryx2 resources are gone by then.
pub fn run_graph<T, R>(
    graph: ResolvedGraph,
    attach: impl FnOnce(&str, Arc<AtomicBool>) -> Result<T>,
    detach: impl FnOnce(T) -> R,
) -> Result<(RunSummary, R)> {
    let mut supervisor = Supervisor::new(graph)?;
    let run_id = supervisor.run_id().to_string();
    let result = match attach(&run_id, Arc::clone(&supervisor.started)) {
        Ok(attached) => {
            let summary = supervisor.run();
            let detached = detach(attached);
            summary.map(|summary| (summary, detached))
        }
        Err(e) => Err(e),
    };
    drop(supervisor);
    kennel_runtime::remove_persistent_segment(&run_id);
    let clean = check_clean(&run_id);
    let out = result?;
    clean?;
    Ok(out)
}

/// Writes `value` into `params` at `path` (nested tables), keeping what the graph set around it.
fn set_param(params: &mut toml::Table, path: &[&str], value: toml::Value) -> Result<()> {
    let (leaf, tables) = path
        .split_last()
        .ok_or_else(|| anyhow!("empty param path"))?;
    let mut table = params;
    for key in tables {
        table = table
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{key}` is not a table"))?;
    }
    table.insert(leaf.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_state_joins_the_estimators_own_init_params() {
        let mut params: toml::Table =
            toml::from_str("robot = \"a1\"\n[filter.init]\nlevel_ground = true\n").expect("toml");
        let state = ResumeState {
            sim_time_ns: 7_250_000_000,
            position: [2.3, 0.05, 0.3],
            velocity: [0.4, 0.0, 0.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity: [0.0; 3],
            accel_bias: [0.05, -0.04, 0.08],
            gyro_bias: [0.0; 3],
            covariance_diagonal: [1e-4; 15],
        };
        let value = || toml::Value::try_from(state).expect("as TOML");
        set_param(&mut params, &RESUME_PARAM_PATH, value()).expect("set");
        let init = &params["filter"]["init"];
        assert_eq!(init["level_ground"].as_bool(), Some(true));
        // What the restarted estimator reads back.
        let back: estimator::InitConfig = init.clone().try_into().expect("init config");
        assert_eq!(back.resume, Some(state));
        assert!(back.level_ground);

        let mut empty = toml::Table::new();
        set_param(&mut empty, &RESUME_PARAM_PATH, value()).expect("set");
        assert!(empty["filter"]["init"]["resume"].is_table());

        let mut wrong: toml::Table = toml::from_str("filter = 3\n").expect("toml");
        let e = set_param(&mut wrong, &RESUME_PARAM_PATH, value()).expect_err("no table");
        assert!(e.to_string().contains("`filter` is not a table"), "{e}");
    }
}
