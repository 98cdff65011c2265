//! `kennel accuracy [GRAPH]`: paper B's Table 1 for a run. The graph runs in lockstep while an
//! observer in this process pairs every estimate with the ground truth of the same tick and
//! accumulates the errors of X, Y, Z, roll, pitch and yaw (estimator::accuracy).

use crate::graph;
use crate::supervisor;
use anyhow::{Result, anyhow, bail};
use estimator::accuracy::{PoseSample, Table1, Table1Accumulator};
use kennel_runtime::{ClockMode, TopicService};
use shared_types::topics;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Ground-truth poses kept for pairing, by tick (the estimate of a tick follows its truth by
/// one hop, so a short ring suffices).
const RING: usize = 1024;

/// Paper B's Table 1 (RMSE column) for comparison: X, Y, Z (m), roll, pitch, yaw (rad).
pub const PAPER_B_RMSE: [f64; 6] = [0.0083, 0.0075, 0.0127, 0.0043, 0.0067, 0.0019];

pub struct AccuracyArgs<'a> {
    pub graph: Option<&'a Path>,
    pub duration: Option<f64>,
    pub seed: Option<u64>,
    /// Errors before this simulated time are not counted, s.
    pub from_s: f64,
    pub json: bool,
    /// `--set` changes to the graph.
    pub set: &'a [graph::Override],
}

pub fn run(args: AccuracyArgs<'_>) -> Result<()> {
    if let Some(d) = args.duration {
        graph::check_duration_flag(d)?;
    }
    let mut resolved = graph::load(args.graph, args.set)?;
    if resolved.graph.clock != kennel_runtime::ClockMode::Lockstep {
        errln!(
            "kennel: {} is a realtime graph; accuracy runs it in lockstep, so the same graph \
             and seed give the same table",
            resolved.source
        );
    }
    let mut g = resolved.graph.clone().into_lockstep();
    g.duration_s = graph::bounded_duration(
        "the accuracy report",
        &resolved.source,
        args.duration,
        g.duration_s,
    )?;
    if let Some(s) = args.seed {
        g.seed = s;
    }
    if !g
        .nodes
        .iter()
        .any(|n| n.kind.as_deref() == Some("estimator"))
    {
        bail!(
            "{}: the graph has no node of kind \"estimator\"",
            resolved.source
        );
    }
    if !(args.from_s >= 0.0 && args.from_s < g.duration_s) {
        bail!(
            "--from {}: must be at least 0 and before the run's end ({} s of {})",
            args.from_s,
            g.duration_s,
            resolved.source
        );
    }
    resolved = graph::revalidate(&resolved.source, &resolved.text, g)?;
    let tick_ns = (1e9 / resolved.tick_rate_hz).round() as u64;
    // The first tick at or after --from (as the reproductions count).
    let from_tick = ((args.from_s * 1e9) as u64).div_ceil(tick_ns.max(1));
    let stop = Arc::new(AtomicBool::new(false));
    let observer_stop = Arc::clone(&stop);
    let attach = move |run_id: &str, _started, _stopping| {
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let run_id = run_id.to_string();
        let handle =
            std::thread::spawn(move || observe(&run_id, from_tick, &observer_stop, &ready_tx));
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => bail!("the accuracy observer did not start"),
        }
    };
    let detach = |handle: std::thread::JoinHandle<Result<Table1Accumulator>>| {
        stop.store(true, Ordering::Relaxed);
        handle.join()
    };
    let (_summary, observed) = supervisor::run_graph(resolved, attach, detach)?;
    let accumulator = observed.map_err(|_| anyhow!("the accuracy observer panicked"))??;
    let table = accumulator.table().map_err(|e| {
        anyhow!(
            "{e}: no aligned estimate at or after --from {} s (tick {from_tick}) had its tick's \
             ground truth",
            args.from_s
        )
    })?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&json(&table))?);
    } else {
        print(&table);
    }
    Ok(())
}

fn observe(
    run_id: &str,
    from_tick: u64,
    stop: &AtomicBool,
    ready: &std::sync::mpsc::Sender<Result<()>>,
) -> Result<Table1Accumulator> {
    let setup = || -> Result<_> {
        let node = kennel_runtime::open_iceoryx_node(run_id, "kennel-accuracy")?;
        let truth =
            TopicService::open(&node, topics::GROUND_TRUTH, ClockMode::Lockstep)?.subscriber()?;
        let estimate =
            TopicService::open(&node, topics::ESTIMATE, ClockMode::Lockstep)?.subscriber()?;
        Ok((node, truth, estimate))
    };
    let (_node, truth_rx, estimate_rx) = match setup() {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow!("accuracy observer: {e:#}")));
            bail!("observer setup failed");
        }
    };
    let mut pairing = Pairing::new(from_tick);
    // Lockstep topics are lossless: this loop must keep draining or it holds the plant back.
    while !stop.load(Ordering::Relaxed) {
        estimate_rx.wait(Duration::from_millis(1))?;
        pairing.drain(&truth_rx, &estimate_rx)?;
    }
    // The nodes have stopped: what they published last is still in the buffers.
    pairing.drain(&truth_rx, &estimate_rx)?;
    Ok(pairing.accumulator)
}

/// Pairs each estimate with the ground truth of its tick, whichever of the two arrives first,
/// so the table does not depend on how the processes were scheduled (an estimate taken
/// before its truth arrived used to be dropped, a different few on every run).
struct Pairing {
    from_tick: u64,
    /// Ground-truth poses by tick (`tick % RING`), with the tick each slot holds (`u64::MAX`:
    /// none yet); a slot that holds a later tick lost the earlier one.
    truth_ticks: Vec<u64>,
    truth: Vec<PoseSample>,
    /// Estimates waiting for their truth, oldest first (ticks rise).
    waiting: std::collections::VecDeque<(u64, PoseSample)>,
    accumulator: Table1Accumulator,
}

impl Pairing {
    fn new(from_tick: u64) -> Self {
        let identity = PoseSample {
            position: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        };
        Self {
            from_tick,
            truth_ticks: vec![u64::MAX; RING],
            truth: vec![identity; RING],
            waiting: std::collections::VecDeque::with_capacity(RING),
            accumulator: Table1Accumulator::default(),
        }
    }

    fn drain(
        &mut self,
        truth_rx: &kennel_runtime::TopicSubscriber<shared_types::GroundTruth>,
        estimate_rx: &kennel_runtime::TopicSubscriber<shared_types::Estimate>,
    ) -> Result<()> {
        while let Some(t) = truth_rx.try_receive()? {
            let i = (t.header.origin_seq % RING as u64) as usize;
            self.truth_ticks[i] = t.header.origin_seq;
            self.truth[i] = PoseSample {
                position: t.base_position,
                orientation: t.base_orientation,
            };
        }
        while let Some(e) = estimate_rx.try_receive()? {
            if e.header.origin_seq >= self.from_tick && e.aligned == 1 {
                let pose = PoseSample {
                    position: e.position,
                    orientation: e.orientation,
                };
                self.waiting.push_back((e.header.origin_seq, pose));
            }
        }
        while let Some(&(tick, estimate)) = self.waiting.front() {
            let i = (tick % RING as u64) as usize;
            let held = self.truth_ticks[i];
            if held == u64::MAX || held < tick {
                break; // its truth is still on the way
            }
            self.waiting.pop_front();
            if held == tick {
                self.accumulator.add(&estimate, &self.truth[i])?;
            }
        }
        Ok(())
    }
}

fn print(table: &Table1) {
    outln!(
        "{:<8} {:<4} {:>10} {:>10} {:>10} {:>10} {:>13}",
        "error",
        "unit",
        "max",
        "min",
        "mean",
        "RMSE",
        "paper B RMSE"
    );
    for ((name, unit, s), paper) in table.rows().iter().zip(PAPER_B_RMSE) {
        outln!(
            "{:<8} {:<4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>13.4}",
            name,
            unit,
            s.max,
            s.min,
            s.mean,
            s.rmse,
            paper
        );
    }
    outln!(
        "over {} estimates, each against the ground truth of its tick",
        table.samples
    );
}

fn json(table: &Table1) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = table
        .rows()
        .iter()
        .zip(PAPER_B_RMSE)
        .map(|((name, unit, s), paper)| {
            serde_json::json!({"error": name, "unit": unit, "max": s.max, "min": s.min, "mean": s.mean, "rmse": s.rmse, "paper_b_rmse": paper})
        })
        .collect();
    serde_json::json!({ "rows": rows, "samples": table.samples })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::{Estimate, GroundTruth};

    /// Tick `tick`'s true pose: distinct on every tick, in position and in yaw.
    fn truth_pose(tick: u64) -> PoseSample {
        let t = tick as f64;
        let yaw = 0.02 * t;
        PoseSample {
            position: [0.1 * t, -0.05 * t, 0.3 + 0.01 * t],
            orientation: [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()],
        }
    }

    /// Tick `tick`'s estimate: its truth off by (1, 2, 3) mm and 4 mrad of yaw.
    fn estimate_pose(tick: u64) -> PoseSample {
        let t = truth_pose(tick);
        let yaw = 0.02 * tick as f64 + 0.004;
        PoseSample {
            position: [
                t.position[0] + 0.001,
                t.position[1] + 0.002,
                t.position[2] + 0.003,
            ],
            orientation: [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()],
        }
    }

    /// Every estimate is paired with the ground truth of its own tick, whether it arrives
    /// before its truth, after it, or in a batch with others; those before `from_tick` and
    /// the unaligned are left out. Each tick has a pose of its own, so an estimate paired with
    /// a neighbouring tick's truth (an off-by-one) is off by 0.1 m in x, not by 1 mm.
    #[test]
    fn each_estimate_is_paired_with_the_ground_truth_of_its_tick() {
        let run_id = format!("accpair{:x}", std::process::id());
        let node = kennel_runtime::open_iceoryx_node(&run_id, "accuracy-test").expect("node");
        let truth_topic =
            TopicService::open(&node, topics::GROUND_TRUTH, ClockMode::Lockstep).expect("truth");
        let estimate_topic =
            TopicService::open(&node, topics::ESTIMATE, ClockMode::Lockstep).expect("estimate");
        let (truth_rx, estimate_rx) = (
            truth_topic.subscriber().expect("subscriber"),
            estimate_topic.subscriber().expect("subscriber"),
        );
        let (mut truth_tx, mut estimate_tx) = (
            truth_topic.publisher().expect("publisher"),
            estimate_topic.publisher().expect("publisher"),
        );
        for connect in [
            truth_rx.connect(),
            estimate_rx.connect(),
            truth_tx.connect(),
            estimate_tx.connect(),
        ] {
            connect.expect("connected");
        }
        let mut send_truth = |tick: u64| {
            let p = truth_pose(tick);
            let mut t = GroundTruth::default();
            t.header.origin_seq = tick;
            t.base_position = p.position;
            t.base_orientation = p.orientation;
            truth_tx.publish(t).expect("truth published");
        };
        let mut send_estimate = |tick: u64, aligned: u8| {
            let p = estimate_pose(tick);
            let mut e = Estimate::default();
            e.header.origin_seq = tick;
            e.position = p.position;
            e.orientation = p.orientation;
            e.aligned = aligned;
            estimate_tx.publish(e).expect("estimate published");
        };
        let mut pairing = Pairing::new(2);
        // Ticks 0-9 one by one: an even tick's estimate before its truth, an odd one's after.
        for tick in 0..10 {
            if tick % 2 == 0 {
                send_estimate(tick, 1);
                pairing.drain(&truth_rx, &estimate_rx).expect("drained");
                send_truth(tick);
            } else {
                send_truth(tick);
                pairing.drain(&truth_rx, &estimate_rx).expect("drained");
                send_estimate(tick, 1);
            }
            pairing.drain(&truth_rx, &estimate_rx).expect("drained");
        }
        // Ticks 10-15 in one batch, the estimates first; tick 12's is not aligned yet.
        for tick in 10..16 {
            send_estimate(tick, u8::from(tick != 12));
        }
        for tick in 10..16 {
            send_truth(tick);
        }
        pairing.drain(&truth_rx, &estimate_rx).expect("drained");

        let table = pairing.accumulator.table().expect("pairs");
        // Ticks 2-15 but 12.
        assert_eq!(table.samples, 13, "{table:?}");
        for (row, want) in [
            (table.x, 0.001),
            (table.y, 0.002),
            (table.z, 0.003),
            (table.roll, 0.0),
            (table.pitch, 0.0),
            (table.yaw, 0.004),
        ] {
            assert!(
                (row.max - want).abs() < 1e-9 && (row.min - want).abs() < 1e-9,
                "{row:?}, every pair's error {want}: {table:?}"
            );
        }
        drop((truth_rx, estimate_rx, truth_tx, estimate_tx));
        drop((truth_topic, estimate_topic, node));
        kennel_runtime::remove_run_resources(&run_id);
        kennel_runtime::remove_persistent_segment(&run_id);
        kennel_runtime::remove_all_run_files(&run_id);
    }
}
