//! `kennel latency --graph GRAPH`: the latency of the real control loop. The graph runs in
//! realtime while an observer in this process subscribes to the estimate, the joint command
//! and the ground truth, and follows each plant tick through the headers:
//!
//! - `plant->estimator`: estimate published − its origin sensor sample published;
//! - `estimator->controller`: command published − the estimate of the same tick published
//!   (`plant->controller` when the graph has no estimator);
//! - `controller->plant`: the plant took the command from shared memory − command published;
//! - `end-to-end`: the plant took the command − the plant published the sensor sample it was
//!   computed from.
//!
//! All times are the processes' own `CLOCK_MONOTONIC` stamps, so the observer adds nothing
//! but its subscriptions. `lost` counts commands the plant never applied (superseded or late).

use super::{CaseResult, Measured};
use crate::graph;
use crate::summary::RunSummary;
use crate::supervisor;
use anyhow::{Result, bail};
use kennel_runtime::{ClockMode, TopicService, WaitMode};
use serde::Serialize;
use shared_types::{Estimate, JointCommand, topics};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Samples remembered per topic for matching across hops (seconds at kHz rates).
const RING: usize = 8192;

#[derive(Serialize)]
struct NodeMisses {
    name: String,
    rate_hz: f64,
    steps: u64,
    deadline_misses: u64,
    loop_p99_ns: u64,
}

#[derive(Serialize)]
struct Report {
    results: Vec<CaseResult>,
    nodes: Vec<NodeMisses>,
}

pub fn run(path: &Path, set: &[graph::Override], duration: Option<f64>, json: bool) -> Result<()> {
    let mut resolved = graph::load(Some(path), set)?;
    let mut g = resolved.graph.clone();
    g.clock = ClockMode::Realtime;
    if let Some(d) = duration {
        g.duration_s = d;
    }
    if g.duration_s <= 0.0 {
        bail!(
            "{}: the latency test needs a bounded run: give duration_s or --duration",
            resolved.source
        );
    }
    let wait = g.wait;
    resolved = graph::revalidate(&resolved.source, &resolved.text, g)?;
    let stop = Arc::new(AtomicBool::new(false));
    let observer_stop = Arc::clone(&stop);
    let has_estimator = resolved
        .nodes
        .iter()
        .any(|n| n.spec.kind.as_deref() == Some(graph::ESTIMATOR_KIND));
    let attach = move |run_id: &str, _started| {
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let run_id = run_id.to_string();
        let handle =
            std::thread::spawn(move || observe(&run_id, has_estimator, &observer_stop, &ready_tx));
        // Nothing is launched before the observer's subscriptions exist.
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => bail!("the latency observer did not start"),
        }
    };
    let detach = |handle: std::thread::JoinHandle<Result<Hops>>| {
        stop.store(true, Ordering::Relaxed);
        handle.join()
    };
    let (summary, observed) = supervisor::run_graph(resolved, attach, detach)?;
    let hops = match observed {
        Ok(hops) => hops?,
        Err(_) => bail!("the latency observer panicked"),
    };
    let report = report(hops, &summary, wait);
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        super::print_table(&report.results);
        for n in &report.nodes {
            println!(
                "{:<16} {:>8} steps at {:>7.1} Hz, {:>5} deadline misses, loop p99 {:.1} us",
                n.name,
                n.steps,
                n.rate_hz,
                n.deadline_misses,
                n.loop_p99_ns as f64 / 1e3
            );
        }
    }
    Ok(())
}

struct Hops {
    plant_estimator: Measured,
    estimator_controller: Measured,
    plant_controller: Measured,
    controller_plant: Measured,
    end_to_end: Measured,
}

fn report(hops: Hops, summary: &RunSummary, wait: WaitMode) -> Report {
    let wait = match wait {
        WaitMode::Busy => super::Wait::Busy,
        _ => super::Wait::Event,
    };
    let mut results = Vec::new();
    let mut push = |name: &'static str, m: Measured, bytes: usize| {
        if !m.histogram.is_empty() {
            let mut r = m.into_result("iceoryx2", wait, bytes);
            r.hop = Some(name);
            results.push(r);
        }
    };
    push(
        "plant->estimator",
        hops.plant_estimator,
        size_of::<Estimate>(),
    );
    push(
        "estimator->controller",
        hops.estimator_controller,
        size_of::<JointCommand>(),
    );
    push(
        "plant->controller",
        hops.plant_controller,
        size_of::<JointCommand>(),
    );
    push(
        "controller->plant",
        hops.controller_plant,
        size_of::<JointCommand>(),
    );
    push("end-to-end", hops.end_to_end, size_of::<JointCommand>());
    let nodes = summary
        .nodes
        .iter()
        .map(|n| NodeMisses {
            name: n.name.clone(),
            rate_hz: n.rate_hz,
            steps: n.steps,
            deadline_misses: n.deadline_misses,
            loop_p99_ns: n.loop_p99_ns,
        })
        .collect();
    Report { results, nodes }
}

/// Wall times keyed by a sequence number, in a ring.
struct Ring {
    seq: Vec<u64>,
    a: Vec<u64>,
    b: Vec<u64>,
}

impl Ring {
    fn new() -> Self {
        Self {
            seq: vec![u64::MAX; RING],
            a: vec![0; RING],
            b: vec![0; RING],
        }
    }
    fn put(&mut self, seq: u64, a: u64, b: u64) {
        let i = (seq % RING as u64) as usize;
        self.seq[i] = seq;
        self.a[i] = a;
        self.b[i] = b;
    }
    fn get(&self, seq: u64) -> Option<(u64, u64)> {
        let i = (seq % RING as u64) as usize;
        (self.seq[i] == seq).then(|| (self.a[i], self.b[i]))
    }
}

fn record(m: &mut Measured, later: u64, earlier: u64) {
    if later >= earlier && earlier > 0 {
        m.histogram.saturating_record((later - earlier).max(1));
    }
}

fn observe(
    run_id: &str,
    has_estimator: bool,
    stop: &AtomicBool,
    ready: &std::sync::mpsc::Sender<Result<()>>,
) -> Result<Hops> {
    let setup = || -> Result<_> {
        let node = kennel_runtime::open_iceoryx_node(run_id, "kennel-latency")?;
        let estimate =
            TopicService::open(&node, topics::ESTIMATE, ClockMode::Realtime)?.subscriber()?;
        let command =
            TopicService::open(&node, topics::JOINT_COMMAND, ClockMode::Realtime)?.subscriber()?;
        let truth =
            TopicService::open(&node, topics::GROUND_TRUTH, ClockMode::Realtime)?.subscriber()?;
        Ok((node, estimate, command, truth))
    };
    let (_node, estimate_rx, command_rx, truth_rx) = match setup() {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow::anyhow!("latency observer: {e:#}")));
            bail!("observer setup failed");
        }
    };
    let mut hops = Hops {
        plant_estimator: Measured::new(),
        estimator_controller: Measured::new(),
        plant_controller: Measured::new(),
        controller_plant: Measured::new(),
        end_to_end: Measured::new(),
    };
    // estimate publish time by origin tick; command (publish, origin wall) by its seq.
    let mut estimates = Ring::new();
    let mut commands = Ring::new();
    let mut last_applied: Option<u64> = None;
    let mut received_commands = Vec::with_capacity(RING);
    let mut received_applied = Vec::with_capacity(RING);
    let mut stopped = false;
    loop {
        // A last pass after the stop: what the nodes published last is still in the buffers.
        stopped |= stop.load(Ordering::Relaxed);
        if !stopped {
            truth_rx.wait(Duration::from_millis(5))?;
        }
        // Each stream before the one it refers to: a plant tick's applied command was
        // published before the tick, and a command's estimate before the command, so whatever
        // a sample taken here refers to is in the ring by the time it is matched. In the other
        // order a sample published between two reads left its partner unmatched (a different
        // few on every run).
        while let Some(t) = truth_rx.try_receive()? {
            received_applied.push((t.applied_command_seq, t.applied_command_received_wall_ns));
        }
        while let Some(c) = command_rx.try_receive()? {
            received_commands.push(c.header);
        }
        while let Some(e) = estimate_rx.try_receive()? {
            let h = e.header;
            estimates.put(h.origin_seq, h.publish_wall_ns, 0);
            record(
                &mut hops.plant_estimator,
                h.publish_wall_ns,
                h.origin_wall_ns,
            );
        }
        for h in received_commands.drain(..) {
            commands.put(h.seq, h.publish_wall_ns, h.origin_wall_ns);
            match estimates.get(h.origin_seq) {
                Some((estimate_published, _)) => record(
                    &mut hops.estimator_controller,
                    h.publish_wall_ns,
                    estimate_published,
                ),
                // With an estimator, a command whose estimate was not seen (the controller's
                // first ticks) is not a plant->controller hop.
                None if !has_estimator => record(
                    &mut hops.plant_controller,
                    h.publish_wall_ns,
                    h.origin_wall_ns,
                ),
                None => {}
            }
        }
        for (seq, received_wall_ns) in received_applied.drain(..) {
            observe_applied(
                seq,
                received_wall_ns,
                &commands,
                &mut last_applied,
                &mut hops,
            );
        }
        if stopped {
            break;
        }
    }
    Ok(hops)
}

/// A plant tick that applied command `seq`, taken from shared memory at `received_wall_ns`.
fn observe_applied(
    seq: u64,
    received_wall_ns: u64,
    commands: &Ring,
    last_applied: &mut Option<u64>,
    hops: &mut Hops,
) {
    if seq == u64::MAX || *last_applied == Some(seq) {
        return;
    }
    if let Some(last) = *last_applied
        && seq > last + 1
    {
        hops.controller_plant.lost += seq - last - 1;
    }
    *last_applied = Some(seq);
    if let Some((published, origin_wall)) = commands.get(seq) {
        record(&mut hops.controller_plant, received_wall_ns, published);
        record(&mut hops.end_to_end, received_wall_ns, origin_wall);
    }
}
