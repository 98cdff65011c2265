//! One run of a graph: launch, wait for ready, start, watch, stop in order, reap, clean up.

use crate::graph::{CONTROLLER_KIND, ESTIMATOR_KIND, ResolvedGraph, ResolvedNode};
use crate::launch::{self, NodeProcess};
use crate::run_dir::{self, RunDir};
use crate::summary::{NodeSummary, RunSummary, state_name};
use anyhow::{Context, Result, anyhow, bail};
use controller::resume::ControllerResume;
use estimator::ResumeState;
use kennel_runtime::{ClockMode, TopicPublisher, TopicService, TopicSubscriber};
use shared_types::{
    ALL_NODES, Control, ControlCommand, ControllerDiagnostics, Estimate, MotionCommand, NodeState,
    NodeStatus, STOP_AT_RUN_END, topics,
};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

mod operator;
mod restart;
mod swap;

use swap::SwapOutcome;

/// How long a node gets to exit after its stop command, then after SIGTERM.
const STOP_GRACE: Duration = Duration::from_secs(3);
const POLL: Duration = Duration::from_millis(10);
/// While running, how often child exits are checked: bounds the time to detect a dead node.
const WATCH_POLL: Duration = Duration::from_millis(1);
/// How long the failures that come with a node's failure are gathered before the run's error
/// names its cause ([`Supervisor::failure_cause`]).
const FAILURE_SETTLE: Duration = Duration::from_millis(300);
/// How often `kennel swap` and `kennel command` requests are looked for.
const REQUEST_POLL: Duration = Duration::from_millis(50);

/// Why a run is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunEnd {
    /// Its duration is up (realtime) or every node finished its ticks (lockstep).
    Finished,
    /// SIGINT, SIGTERM or SIGHUP.
    Interrupted,
}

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
    /// The controller instance the last Activate named (1 before any swap): a node restarted
    /// after a swap is told it too.
    active_instance: u64,
    /// When each process (by pid) was last heard from on the status topic.
    heard: HashMap<u32, Instant>,
    /// Realtime with a duration: when the run ends (set when it starts).
    run_deadline: Option<Instant>,
    /// The run reached its planned end: the nodes' Stop says so (a recorder marks a file of a
    /// run stopped before it as ended early, whatever its tick count).
    reached_end: bool,
    interrupted: Arc<AtomicBool>,
    /// Set once every node was told to start (observers that publish wait for it).
    started: Arc<AtomicBool>,
    /// When every node was told to start: the run's time 0, which a realtime plant's
    /// simulated time follows (it lags only by its deadline misses).
    run_started: Option<Instant>,
    /// When the run's end began (CLOCK_MONOTONIC ns; 0 before): what the nodes publish while
    /// they are stopped one after the other is no part of the run an observer measures.
    stopping_at_ns: Arc<AtomicU64>,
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
            errln!("kennel: cleaned resources left by crashed run {id}");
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
        for signal in crate::interrupt::SIGNALS {
            signal_hook::flag::register(signal, Arc::clone(&interrupted))?;
        }
        // One that came before this flag was registered (`kennel run`'s first steps).
        if crate::interrupt::caught_early() {
            interrupted.store(true, Ordering::Relaxed);
        }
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
            active_instance: 1,
            heard: HashMap::new(),
            run_deadline: None,
            reached_end: false,
            interrupted,
            started: Arc::new(AtomicBool::new(false)),
            run_started: None,
            stopping_at_ns: Arc::new(AtomicU64::new(0)),
            _iceoryx: iceoryx,
        })
    }

    pub fn run_id(&self) -> &str {
        &self.run.id
    }

    /// Now as an operator reads it: seconds into the run (where a realtime run's recording
    /// has it on its simulated-time axis, to within the plant's deadline misses) and the
    /// `CLOCK_MONOTONIC` stamp (a recording's publish time) of `monotonic_ns`.
    fn run_time(&self, monotonic_ns: u64) -> String {
        match self.run_started {
            Some(t0) => format!(
                "{:.3} s into the run ({monotonic_ns} ns CLOCK_MONOTONIC)",
                t0.elapsed().as_secs_f64()
            ),
            None => format!("{monotonic_ns} ns (CLOCK_MONOTONIC), before the run started"),
        }
    }

    /// Runs the graph to its end. Whatever happens, every node is stopped and reaped.
    pub fn run(&mut self) -> Result<RunSummary, FailedRun> {
        let started = Instant::now();
        let outcome = self.launch_and_watch();
        self.stopping_at_ns
            .store(kennel_runtime::monotonic_ns(), Ordering::Relaxed);
        let stop = self.stop_all();
        let summary = self.summary(started.elapsed().as_secs_f64());
        match outcome.and(stop) {
            Ok(()) => Ok(summary),
            Err(error) => Err(FailedRun::new(error, Some(summary))),
        }
    }

    fn launch_and_watch(&mut self) -> Result<()> {
        for node in self.graph.nodes.clone() {
            // A signal already caught launches nothing more (a node that is not listening
            // yet misses the Stop, and costs its stop grace).
            if self.interrupted.load(Ordering::Relaxed) {
                bail!("interrupted while the nodes were being launched");
            }
            let process = launch::spawn(&self.graph, &node, &self.run.id, &self.run.path)?;
            self.processes.push(process);
        }
        self.wait_ready()?;
        // Every node has created its services by now: their directories become owner-only.
        kennel_runtime::restrict_run_files(&self.run.id)?;
        self.connect(ALL_NODES)?;
        self.send(ControlCommand::Start, ALL_NODES)?;
        self.started.store(true, Ordering::Relaxed);
        self.run_started = Some(Instant::now());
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
        self.run_deadline = match (self.graph.graph.clock, self.graph.graph.duration_s) {
            (ClockMode::Realtime, d) if d > 0.0 => {
                Some(Instant::now() + Duration::from_secs_f64(d))
            }
            _ => None,
        };
        let run_start = Instant::now();
        let mut next_request_poll = Instant::now();
        loop {
            if let Some(swap) = self.graph.graph.swaps.get(self.swaps_done).cloned()
                && run_start.elapsed().as_secs_f64() >= swap.at_s
            {
                self.swaps_done += 1;
                // The graph asked for this swap: a run that ends before its shadow is over
                // did not do what its graph says, and says so (a Ctrl-C is the user's own).
                let outcome = self.swap(&swap)?;
                if let SwapOutcome::Failed(reason) = &outcome {
                    bail!("swap[{}] of the graph: {reason}", self.swaps_done - 1);
                }
                if let SwapOutcome::Abandoned(end) = outcome {
                    if matches!(end, RunEnd::Interrupted)
                        || self.interrupted.load(Ordering::Relaxed)
                    {
                        errln!("kennel: {}", swap::abandoned(&swap, end));
                    } else {
                        bail!(
                            "swap[{}] of '{}' to {} at {} s was abandoned: the run reached its end \
                         (duration_s = {} s) {:.3} s after at_s, before the new controller had \
                         started and run its shadow of {} s; the old controller drove to the \
                         end. Schedule the swap earlier or run longer",
                            self.swaps_done - 1,
                            swap.node,
                            swap.to,
                            swap.at_s,
                            self.graph.graph.duration_s,
                            run_start.elapsed().as_secs_f64() - swap.at_s,
                            swap.shadow_s,
                        );
                    }
                }
            }
            if Instant::now() >= next_request_poll {
                next_request_poll = Instant::now() + REQUEST_POLL;
                self.serve_swap_requests()?;
                self.serve_command_requests()?;
            }
            if let Some(end) = self.tend()? {
                match end {
                    RunEnd::Interrupted => errln!("kennel: interrupted; stopping the nodes"),
                    RunEnd::Finished => self.reached_end = true,
                }
                return Ok(());
            }
            self.wait_for_status()?;
        }
    }

    /// One round of watching the running nodes: statuses, stalls, restarts, exits and
    /// failures, then whether the run is over. Shared by the run's loop and a swap's shadow,
    /// so a long shadow neither hides a dead node nor outlasts the run or a Ctrl-C.
    fn tend(&mut self) -> Result<Option<RunEnd>> {
        self.tend_nodes(true)
    }

    /// [`Self::tend`] during a swap's shadow: a node's death (also one killed for a stall
    /// just now) is left to the shadow's loop, which gives the swap up first; restarted here,
    /// it would join in the middle of the hand-over.
    fn tend_in_shadow(&mut self) -> Result<Option<RunEnd>> {
        self.tend_nodes(false)
    }

    fn tend_nodes(&mut self, handle_deaths: bool) -> Result<Option<RunEnd>> {
        self.drain_statuses()?;
        self.keep_last_states()?;
        self.kill_silent_nodes();
        if handle_deaths {
            self.restart_dead_nodes()?;
            self.check_exits("during the run")?;
        }
        if let Some(i) = self.first_failed() {
            return Err(self.failure_cause(i));
        }
        let lockstep_bounded =
            self.graph.graph.clock == ClockMode::Lockstep && self.graph.ticks() > 0;
        if lockstep_bounded && self.all_in(&[NodeState::Finished, NodeState::Stopped]) {
            return Ok(Some(RunEnd::Finished));
        }
        if self.run_deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(Some(RunEnd::Finished));
        }
        if self.interrupted.load(Ordering::Relaxed) {
            return Ok(Some(RunEnd::Interrupted));
        }
        Ok(None)
    }

    fn first_failed(&self) -> Option<usize> {
        self.statuses
            .iter()
            .position(|s| s.is_some_and(|s| s.state == NodeState::Failed as u32))
    }

    /// The error of a run in which node `first` failed, naming the node that caused it. One
    /// node that stops reading a lockstep topic fails several at once, each within
    /// milliseconds of `stall_timeout_s`: its producer's publish ("subscriber node 'x' has
    /// not drained its buffer"), the producer's consumers waiting for an input ("lockstep
    /// stall"), and, when it is frozen, its own silence. The first failure to arrive was
    /// often a consumer's, which names the input it waited for, not the node that stopped
    /// it (before 2026-12-25: "[controller] waited 2.0 s for 'estimate'" with the recorder
    /// SIGSTOPped). So the failures of the next moment are gathered first, and a node killed
    /// for its silence, then a subscriber that did not drain, is the cause reported.
    fn failure_cause(&mut self, first: usize) -> anyhow::Error {
        // A publisher gives up two heartbeats before its silence would be a stall: the frozen
        // subscriber's own silence reaches the stall timeout within them.
        let settle = Instant::now()
            + FAILURE_SETTLE
            + Duration::from_secs_f64(2.0 * self.graph.graph.heartbeat_s);
        while Instant::now() < settle {
            let _ = self.drain_statuses();
            self.kill_silent_nodes();
            for p in &mut self.processes {
                let _ = p.poll_exit();
            }
            std::thread::sleep(POLL);
        }
        if let Some(p) = self.processes.iter_mut().find(|p| p.killed_for.is_some()) {
            let why = p.killed_for.clone().unwrap_or_default();
            let output = p.last_output();
            return anyhow!(
                "node '{}' was killed by kennel: it {why}:\n  {output}",
                p.name()
            );
        }
        let failed: Vec<usize> = (0..self.processes.len())
            .filter(|&i| {
                self.statuses
                    .get(i)
                    .copied()
                    .flatten()
                    .is_some_and(|s| s.state == NodeState::Failed as u32)
            })
            .collect();
        let not_drained = failed.iter().copied().find(|&i| {
            self.processes[i]
                .last_output()
                .contains(kennel_runtime::NOT_DRAINING)
        });
        let i = not_drained.unwrap_or(first);
        let output = self.processes[i].last_output();
        anyhow!("node '{}' failed: {output}", self.processes[i].name())
    }

    /// Waits for the next status sample (at most `WATCH_POLL`). SIGINT interrupts the wait
    /// itself (iceoryx2 reports InterruptSignal): the flag `tend` checks then ends the run in
    /// order instead of failing it.
    fn wait_for_status(&mut self) -> Result<()> {
        if let Err(e) = self.status_rx.wait(WATCH_POLL)
            && !self.interrupted.load(Ordering::Relaxed)
        {
            return Err(e.into());
        }
        Ok(())
    }

    /// Kills a running node that has sent no heartbeat for `stall_timeout_s`: a process stuck
    /// in its step (a deadlock, an endless loop, SIGSTOP) is alive, so nothing else would notice
    /// it. Killed, it is a dead node: restarted by its policy, or the end of the run.
    ///
    /// Every process here was told to start (this runs only while the run is watched, and a
    /// restarted or swapped-in node is started before the watch goes on), so a node whose last
    /// word is Ready or Connected counts too: one that hangs before it took its Start, or in
    /// the `heartbeat_s` before its first Running heartbeat (before 2026-12-25 it said Running
    /// only then), was never killed, and its restart policy never fired. Only a node that
    /// reported its end (Stopped, Failed) may be silent.
    fn kill_silent_nodes(&mut self) {
        let timeout = Duration::from_secs_f64(self.graph.graph.stall_timeout_s);
        for i in 0..self.processes.len() {
            let running = self.statuses[i].is_some_and(|s| {
                s.state != NodeState::Stopped as u32 && s.state != NodeState::Failed as u32
            });
            let pid = self.processes[i].child.id();
            let Some(last) = self.heard.get(&pid).copied() else {
                continue;
            };
            if !running || self.processes[i].exit.is_some() || last.elapsed() < timeout {
                continue;
            }
            let why = format!(
                "sent no heartbeat for {:.1} s (stall_timeout_s = {} s)",
                last.elapsed().as_secs_f64(),
                self.graph.graph.stall_timeout_s
            );
            errln!(
                "kennel: node '{}' {why}: killing it",
                self.processes[i].name()
            );
            self.heard.remove(&pid);
            let _ = self.processes[i].child.kill();
            self.processes[i].killed_for = Some(why);
        }
    }

    /// The newest process of a node that has not exited (a node may have been swapped).
    fn running_process_of(&self, node: &str) -> Option<usize> {
        (0..self.processes.len())
            .rev()
            .find(|&i| self.processes[i].name() == node && self.processes[i].exit.is_none())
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
                let output = self.processes[i].last_output();
                bail!(
                    "node '{}' exited while restarting ({exit}):\n  {output}",
                    self.processes[i].name(),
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
                self.heard.insert(status.pid, Instant::now());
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
                    let p = &mut self.processes[i];
                    let output = p.last_output();
                    // Noticed `when` something else happened; kennel's own kill says why.
                    if let Some(why) = &p.killed_for {
                        return Err(anyhow!(
                            "node '{}' was killed by kennel: it {why}:\n  {output}",
                            p.name(),
                        ));
                    }
                    return Err(anyhow!(
                        "node '{}' exited {when} ({exit}):\n  {output}",
                        p.name(),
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
            let at_end = if self.reached_end { STOP_AT_RUN_END } else { 0 };
            // A node never heard from may not be listening for Stop yet (a signal during the
            // start-up): SIGTERM at once, which the runtime takes as a stop, not after a grace.
            let listening = self.statuses[i].is_some();
            if listening {
                let _ = self.send_argument(ControlCommand::Stop, index, at_end);
            }
            if !listening || !self.wait_exit(i, STOP_GRACE) {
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
        let nodes: Vec<NodeSummary> = launched
            .into_iter()
            .enumerate()
            .map(|(i, node)| {
                let status = self.statuses[i].as_ref();
                let divisor = (self.graph.tick_rate_hz / node.spec.rate_hz).round() as u64;
                NodeSummary {
                    name: node.spec.name.clone(),
                    instance: (node.spec.kind.as_deref() == Some(CONTROLLER_KIND))
                        .then(|| controller_instance(&node.spec.params)),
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
                    lost_inputs: status.map_or(0, |s| s.lost_inputs),
                    fault_events: status.map_or(0, |s| s.fault_events),
                    restarts: self.restarts[i],
                    final_state: final_state(status, self.processes.get(i).and_then(|p| p.exit)),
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
            ticks_run: self
                .graph
                .nodes
                .iter()
                .position(|n| n.is_plant)
                .map(|i| nodes[i].steps),
            interrupted: self.interrupted.load(Ordering::Relaxed),
            failed: false,
            error: None,
            wall_s,
            walk: self.walk_report(),
            nodes,
        }
    }

    /// The plant's walk report, which it writes into the run's directory as it ends.
    fn walk_report(&self) -> Option<sim_plant::walk_log::WalkReport> {
        let plant = self.graph.nodes.iter().find(|n| n.is_plant)?;
        let path = sim_plant::walk_log::report_file(&self.run.path, &plant.spec.name);
        let text = std::fs::read_to_string(&path).ok()?;
        match serde_json::from_str(&text) {
            Ok(report) => Some(report),
            Err(e) => {
                errln!(
                    "kennel: the plant's walk report {} is unreadable: {e}",
                    path.display()
                );
                None
            }
        }
    }
}

/// A node's last reported state, unless its process ended without reporting its end (killed,
/// or crashed): then how it ended, not the "running" it last said.
fn final_state(status: Option<&NodeStatus>, exit: Option<std::process::ExitStatus>) -> String {
    use std::os::unix::process::ExitStatusExt;
    let reported = status.and_then(|s| NodeState::from_wire(s.state));
    match (reported, exit) {
        (Some(NodeState::Stopped | NodeState::Failed), _) | (_, None) => state_name(status),
        (_, Some(exit)) if exit.signal().is_some() => "killed".into(),
        (_, Some(_)) => "exited".into(),
    }
}

/// A run that failed, and its summary when the run had begun (every node's final state, and
/// the failure in its `error`): the summary is most useful exactly when a run fails.
#[derive(Debug)]
pub struct FailedRun {
    pub error: anyhow::Error,
    /// Boxed: a `Result` carries it by value.
    pub summary: Option<Box<RunSummary>>,
}

impl FailedRun {
    fn new(error: anyhow::Error, summary: Option<RunSummary>) -> Self {
        let summary = summary.map(|mut summary| {
            summary.failed = true;
            summary.error = Some(kennel_runtime::error_chain(error.as_ref()));
            Box::new(summary)
        });
        Self { error, summary }
    }
}

impl From<FailedRun> for anyhow::Error {
    fn from(failed: FailedRun) -> Self {
        failed.error
    }
}

/// The instance a controller process runs as, from its params: 1, or what a swap gave it.
fn controller_instance(params: &toml::Table) -> u64 {
    params
        .get("instance")
        .and_then(toml::Value::as_integer)
        .map_or(1, |i| i as u64)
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
/// A failed run's error carries its summary.
pub fn run_to_end(graph: ResolvedGraph, run_id: Option<&str>) -> Result<RunSummary, FailedRun> {
    let mut supervisor =
        Supervisor::with_run_id(graph, run_id).map_err(|e| FailedRun::new(e, None))?;
    let run_id = supervisor.run_id().to_string();
    let result = supervisor.run();
    drop(supervisor);
    kennel_runtime::remove_persistent_segment(&run_id);
    let clean = check_clean(&run_id);
    let summary = result?;
    match clean {
        Ok(()) => Ok(summary),
        Err(e) => Err(FailedRun::new(e, Some(summary))),
    }
}

/// Runs a graph to its end and cleans up after it. `attach` runs once the run exists (its id
/// known, nothing launched yet), e.g. to subscribe an observer to the run's topics; it gets a
/// flag set once the nodes' ports are connected and they were told to start, and the time
/// the run's end began (0 before: see `Supervisor::stopping_at_ns`); `detach`
/// gets what it returned after the nodes stopped and before the run's files are checked, so
/// the observer's own iceoryx2 resources are gone by then.
pub fn run_graph<T, R>(
    graph: ResolvedGraph,
    attach: impl FnOnce(&str, Arc<AtomicBool>, Arc<AtomicU64>) -> Result<T>,
    detach: impl FnOnce(T) -> R,
) -> Result<(RunSummary, R)> {
    let mut supervisor = Supervisor::new(graph)?;
    let run_id = supervisor.run_id().to_string();
    let result = match attach(
        &run_id,
        Arc::clone(&supervisor.started),
        Arc::clone(&supervisor.stopping_at_ns),
    ) {
        Ok(attached) => {
            let summary = supervisor.run();
            let detached = detach(attached);
            summary
                .map(|summary| (summary, detached))
                .map_err(anyhow::Error::from)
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
