//! `kennel latency --graph GRAPH`: the latency of the real control loop. The graph runs in
//! realtime while an observer in this process subscribes to the estimate, the joint command
//! and the ground truth, and follows each plant tick through the headers:
//!
//! - `plant->estimator`: estimate published − its origin sensor sample published;
//! - `estimator->controller`: command published − the estimate it was computed from published
//!   (the command carries the estimate's origin; `plant->controller` when the graph has no
//!   estimator);
//! - `controller->plant`: the plant took the command from shared memory − command published;
//! - `end-to-end`: the plant took the command − the plant published the sensor sample it was
//!   computed from.
//!
//! All times are the processes' own `CLOCK_MONOTONIC` stamps, so the observer adds nothing
//! but its subscriptions. `lost` counts commands the plant never applied (superseded or late),
//! in `controller->plant` and `end-to-end` alike;
//! `unmatched` the samples whose partner the observer did not see or that came out of order.

use super::{CaseResult, Measured};
use crate::graph;
use crate::summary::RunSummary;
use crate::supervisor;
use anyhow::{Result, bail};
use kennel_runtime::{ClockMode, TopicService};
use serde::Serialize;
use shared_types::{Estimate, Header, JointCommand, topics};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    /// A signal ended the run early: the hops cover it until the stop began.
    interrupted: bool,
}

pub fn run(path: &Path, set: &[graph::Override], duration: Option<f64>, json: bool) -> Result<()> {
    if let Some(d) = duration {
        graph::check_duration_flag(d)?;
    }
    let mut resolved = graph::load(Some(path), set)?;
    let mut g = resolved.graph.clone();
    if g.clock == ClockMode::Lockstep {
        errln!(
            "kennel: {} is a lockstep graph; the latency test runs it in realtime",
            resolved.source
        );
    }
    g.clock = ClockMode::Realtime;
    g.duration_s =
        graph::bounded_duration("the latency test", &resolved.source, duration, g.duration_s)?;
    let run_s = g.duration_s;
    resolved = graph::revalidate(&resolved.source, &resolved.text, g)?;
    let stop = Arc::new(AtomicBool::new(false));
    let observer_stop = Arc::clone(&stop);
    let has_estimator = resolved
        .nodes
        .iter()
        .any(|n| n.spec.kind.as_deref() == Some(graph::ESTIMATOR_KIND));
    let attach = move |run_id: &str, _started, stopping_at: Arc<AtomicU64>| {
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let run_id = run_id.to_string();
        let handle = std::thread::spawn(move || {
            observe(
                &run_id,
                has_estimator,
                &observer_stop,
                &stopping_at,
                &ready_tx,
            )
        });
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
    let report = report(hops, &summary);
    super::warn_thin_tails(&report.results);
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        super::print_table(&report.results);
        for n in &report.nodes {
            outln!(
                "{:<16} {:>8} steps at {:>7.1} Hz, {:>5} deadline misses, loop p99 {:.1} us",
                n.name,
                n.steps,
                n.rate_hz,
                n.deadline_misses,
                n.loop_p99_ns as f64 / 1e3
            );
        }
    }
    if report.interrupted {
        bail!(
            "interrupted by a signal after {:.1} s of {:.1} s: the hops above cover the run \
             until the stop began",
            summary.wall_s,
            run_s
        );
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

fn report(hops: Hops, summary: &RunSummary) -> Report {
    let mut results = Vec::new();
    let mut push = |name: &'static str, m: Measured, bytes: usize| {
        if !m.histogram.is_empty() || m.unmatched > 0 {
            let unmatched = m.unmatched;
            let mut r = m.into_result("iceoryx2", super::Wait::Event, bytes);
            // Realtime nodes sleep to their schedule and take the newest sample; they wait
            // on no input, so the graph's lockstep wait mode does not apply.
            r.wait = "paced";
            // Late pongs are the transport test's; a hop has none.
            r.late = None;
            r.hop = Some(name);
            r.unmatched = Some(unmatched);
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
    Report {
        results,
        nodes,
        interrupted: summary.interrupted,
    }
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

/// Records `later - earlier`; a pair out of order, or without its earlier stamp, is counted
/// as unmatched instead (it was dropped silently before, so a hop showed `lost 0` while some
/// of its samples were missing).
fn record(m: &mut Measured, later: u64, earlier: u64) {
    if later >= earlier && earlier > 0 {
        m.histogram.saturating_record((later - earlier).max(1));
    } else {
        m.unmatched += 1;
    }
}

/// Follows the plant ticks through the headers the observer receives and fills the hops.
/// Each stream must be fed before the ones that refer to it (an estimate before the commands
/// computed from it, a command before the plant tick that applied it).
struct Matcher {
    has_estimator: bool,
    /// First and last publish time of the estimates of each origin tick: an estimator step
    /// without a fresh sensor sample publishes again with the same origin.
    estimates: Ring,
    /// The lowest origin of an estimate seen: commands before it were computed without one.
    first_estimate_origin: Option<u64>,
    newest_estimate_origin: Option<u64>,
    /// Each command's publish time and origin wall time, by its seq.
    commands: Ring,
    last_applied: Option<u64>,
    /// Samples published after this (the run's stop began) are not the run's: while the nodes
    /// stop in turn, the estimator republished the stopped plant's last origin and
    /// plant->estimator's p99.9 showed 23 ms.
    until_ns: u64,
    hops: Hops,
}

impl Matcher {
    fn new(has_estimator: bool) -> Self {
        Self {
            has_estimator,
            estimates: Ring::new(),
            first_estimate_origin: None,
            newest_estimate_origin: None,
            commands: Ring::new(),
            last_applied: None,
            until_ns: u64::MAX,
            hops: Hops {
                plant_estimator: Measured::new(),
                estimator_controller: Measured::new(),
                plant_controller: Measured::new(),
                controller_plant: Measured::new(),
                end_to_end: Measured::new(),
            },
        }
    }

    /// The run's stop began at `at_ns`.
    fn stopping_at(&mut self, at_ns: u64) {
        self.until_ns = self.until_ns.min(at_ns);
    }

    fn on_estimate(&mut self, h: &Header) {
        if h.publish_wall_ns > self.until_ns {
            return;
        }
        if let Some((first, _)) = self.estimates.get(h.origin_seq) {
            // The same sensor sample again: its plant->estimator hop is counted once.
            self.estimates.put(h.origin_seq, first, h.publish_wall_ns);
            return;
        }
        if self
            .newest_estimate_origin
            .is_some_and(|n| h.origin_seq < n)
        {
            self.hops.plant_estimator.unmatched += 1;
            return;
        }
        self.newest_estimate_origin = Some(h.origin_seq);
        self.first_estimate_origin.get_or_insert(h.origin_seq);
        self.estimates
            .put(h.origin_seq, h.publish_wall_ns, h.publish_wall_ns);
        record(
            &mut self.hops.plant_estimator,
            h.publish_wall_ns,
            h.origin_wall_ns,
        );
    }

    fn on_command(&mut self, h: &Header) {
        if h.publish_wall_ns > self.until_ns {
            return;
        }
        self.commands
            .put(h.seq, h.publish_wall_ns, h.origin_wall_ns);
        if !self.has_estimator {
            record(
                &mut self.hops.plant_controller,
                h.publish_wall_ns,
                h.origin_wall_ns,
            );
            return;
        }
        match self.estimates.get(h.origin_seq) {
            // The controller took the newest estimate of that origin published before it.
            Some((first, last)) => {
                let used = if last <= h.publish_wall_ns {
                    last
                } else {
                    first
                };
                record(&mut self.hops.estimator_controller, h.publish_wall_ns, used);
            }
            // The controller's first ticks, before any estimate: not an estimator->controller
            // pair at all.
            None if self
                .first_estimate_origin
                .is_none_or(|first| h.origin_seq < first) => {}
            None => self.hops.estimator_controller.unmatched += 1,
        }
    }

    /// A plant tick that applied command `seq`, taken from shared memory at `received_wall_ns`.
    fn on_applied(&mut self, seq: u64, received_wall_ns: u64) {
        if seq == u64::MAX || self.last_applied == Some(seq) || received_wall_ns > self.until_ns {
            return;
        }
        let hops = &mut self.hops;
        if let Some(last) = self.last_applied {
            if seq > last + 1 {
                // A command never applied closes no loop either: lost end to end too (the row
                // said 0 where controller->plant lost 17).
                hops.controller_plant.lost += seq - last - 1;
                hops.end_to_end.lost += seq - last - 1;
            } else if seq < last {
                // Another controller instance (a swap) numbers from its own start.
                hops.controller_plant.unmatched += 1;
            }
        }
        self.last_applied = Some(seq);
        match self.commands.get(seq) {
            Some((published, origin_wall)) => {
                record(&mut hops.controller_plant, received_wall_ns, published);
                record(&mut hops.end_to_end, received_wall_ns, origin_wall);
            }
            None => {
                hops.controller_plant.unmatched += 1;
                hops.end_to_end.unmatched += 1;
            }
        }
    }
}

fn observe(
    run_id: &str,
    has_estimator: bool,
    stop: &AtomicBool,
    stopping_at: &AtomicU64,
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
    let mut matcher = Matcher::new(has_estimator);
    let mut received_commands = Vec::with_capacity(RING);
    let mut received_applied = Vec::with_capacity(RING);
    let mut stopped = false;
    loop {
        // A last pass after the stop: what the nodes published last is still in the buffers.
        stopped |= stop.load(Ordering::Relaxed);
        match stopping_at.load(Ordering::Relaxed) {
            0 => {}
            at => matcher.stopping_at(at),
        }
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
            matcher.on_estimate(&e.header);
        }
        for h in received_commands.drain(..) {
            matcher.on_command(&h);
        }
        for (seq, received_wall_ns) in received_applied.drain(..) {
            matcher.on_applied(seq, received_wall_ns);
        }
        if stopped {
            break;
        }
    }
    Ok(matcher.hops)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(seq: u64, origin_seq: u64, origin_wall_ns: u64, publish_wall_ns: u64) -> Header {
        Header {
            seq,
            origin_seq,
            origin_wall_ns,
            publish_wall_ns,
            ..Header::default()
        }
    }

    fn values(m: &Measured) -> Vec<u64> {
        // Exact below 2048 ns at the histogram's 3 significant digits.
        m.histogram
            .iter_recorded()
            .flat_map(|v| std::iter::repeat_n(v.value_iterated_to(), v.count_at_value() as usize))
            .collect()
    }

    #[test]
    fn the_ring_keeps_the_newest_seq_of_each_slot() {
        let mut ring = Ring::new();
        assert_eq!(ring.get(3), None);
        ring.put(3, 30, 31);
        assert_eq!(ring.get(3), Some((30, 31)));
        ring.put(3 + RING as u64, 40, 41);
        assert_eq!(ring.get(3), None, "overwritten by the seq a ring later");
        assert_eq!(ring.get(3 + RING as u64), Some((40, 41)));
    }

    #[test]
    fn a_pair_out_of_order_or_without_its_earlier_stamp_is_counted_not_dropped() {
        let mut m = Measured::new();
        record(&mut m, 1_500, 1_000);
        record(&mut m, 900, 1_000);
        record(&mut m, 900, 0);
        assert_eq!(values(&m), vec![500]);
        assert_eq!(m.unmatched, 2);
    }

    /// A command names the estimate it was computed from; one naming an estimate that never
    /// came (the controller's origin was the newer sensor sample) is unmatched, not silently
    /// left out, while the controller's commands before any estimate are no pair at all.
    #[test]
    fn commands_are_matched_to_their_estimate_and_the_rest_counted() {
        let mut m = Matcher::new(true);
        m.on_command(&header(0, 9, 9_000, 9_100));
        m.on_estimate(&header(0, 10, 10_000, 10_250));
        m.on_command(&header(1, 10, 10_000, 10_530));
        m.on_command(&header(2, 11, 11_000, 11_400));
        // Published before the estimate it names: out of order.
        m.on_estimate(&header(1, 12, 12_000, 12_300));
        m.on_command(&header(3, 12, 12_000, 12_200));
        let hop = &m.hops.estimator_controller;
        assert_eq!(values(hop), vec![280]);
        assert_eq!(hop.unmatched, 2);
        assert_eq!(values(&m.hops.plant_estimator), vec![250, 300]);
        assert!(m.hops.plant_controller.histogram.is_empty());
    }

    /// An estimator step without a fresh sensor sample publishes again with the same origin:
    /// its plant->estimator hop is counted once, and a command is matched to the newest of the
    /// estimates it could have read.
    #[test]
    fn a_republished_origin_is_counted_once() {
        let mut m = Matcher::new(true);
        m.on_estimate(&header(0, 5, 5_000, 5_200));
        m.on_estimate(&header(1, 5, 5_000, 6_200));
        m.on_estimate(&header(2, 5, 5_000, 7_200));
        assert_eq!(values(&m.hops.plant_estimator), vec![200]);
        assert_eq!(m.hops.plant_estimator.unmatched, 0);
        m.on_command(&header(0, 5, 5_000, 7_500));
        assert_eq!(values(&m.hops.estimator_controller), vec![300]);
        // An estimate of an older origin after a newer one is out of order.
        m.on_estimate(&header(3, 6, 6_000, 6_800));
        m.on_estimate(&header(4, 4, 4_000, 8_300));
        assert_eq!(values(&m.hops.plant_estimator), vec![200, 800]);
        assert_eq!(m.hops.plant_estimator.unmatched, 1);
    }

    /// What the nodes publish once the run's stop began (the estimator republishing the
    /// stopped plant's last origin) is not measured.
    #[test]
    fn nothing_published_after_the_stop_began_is_measured() {
        let mut m = Matcher::new(true);
        m.on_estimate(&header(0, 5, 5_000, 5_200));
        m.on_command(&header(0, 5, 5_000, 5_500));
        m.stopping_at(6_000);
        m.on_estimate(&header(1, 6, 6_000, 6_300));
        m.on_command(&header(1, 6, 6_000, 6_600));
        m.on_applied(0, 5_900);
        m.on_applied(1, 6_900);
        assert_eq!(values(&m.hops.plant_estimator), vec![200]);
        assert_eq!(values(&m.hops.estimator_controller), vec![300]);
        assert_eq!(values(&m.hops.controller_plant), vec![400]);
        assert_eq!(m.hops.controller_plant.lost, 0);
        assert_eq!(m.hops.estimator_controller.unmatched, 0);
    }

    #[test]
    fn a_command_never_applied_is_lost_and_one_never_seen_unmatched() {
        let mut m = Matcher::new(false);
        for seq in 0..4 {
            m.on_command(&header(seq, 2 * seq, 1_000 * seq + 1, 1_000 * seq + 100));
        }
        m.on_applied(u64::MAX, 0);
        m.on_applied(0, 400);
        m.on_applied(0, 400);
        m.on_applied(3, 3_600);
        // Never seen by the observer.
        m.on_applied(9, 9_900);
        let hops = &m.hops;
        assert_eq!(values(&hops.plant_controller), vec![99, 99, 99, 99]);
        assert_eq!(values(&hops.controller_plant), vec![300, 500]);
        assert_eq!(hops.controller_plant.lost, 2 + 5);
        assert_eq!(hops.controller_plant.unmatched, 1);
        assert_eq!(values(&hops.end_to_end), vec![399, 599]);
        assert_eq!(hops.end_to_end.unmatched, 1);
        assert_eq!(hops.end_to_end.lost, hops.controller_plant.lost);
    }
}
