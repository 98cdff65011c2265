//! `kennel replay RUN.mcap --node NAME`: starts a fresh process of one node of a recorded
//! lockstep run, feeds it the recorded inputs in tick order, and compares what it publishes
//! with what the recording says it published. Lockstep nodes are deterministic, so any
//! difference (wall-clock fields aside) is reported with its topic, sequence and field.

mod robot;

use crate::graph;
use crate::supervisor;
use anyhow::{Context, Result, anyhow, bail};
use kennel_recorder::playback::Playback;
use kennel_runtime::{ClockMode, TopicPublisher, TopicService, TopicSubscriber};
use shared_types::{
    Control, ControllerDiagnostics, Estimate, GroundTruth, JointCommand, MotionCommand, NodeStatus,
    SensorSample, TerrainAssessment, WireSample, topics,
};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Differences listed before the report is cut short.
const MAX_REPORTED: usize = 10;

/// What each replayable kind publishes; everything else recorded (but the ground truth, which
/// no estimator or controller may read) is fed to it.
fn outputs_of(kind: &str) -> Option<&'static [&'static str]> {
    match kind {
        "estimator" => Some(&[topics::ESTIMATE.name]),
        "controller" => Some(&[
            topics::JOINT_COMMAND.name,
            topics::CONTROLLER_DIAGNOSTICS.name,
        ]),
        _ => None,
    }
}

/// Topics that may be fed, in the order one tick produces them.
const FEEDABLE: [&str; 5] = [
    topics::SENSOR.name,
    topics::ESTIMATE.name,
    topics::CONTROLLER_DIAGNOSTICS.name,
    topics::TERRAIN.name,
    topics::JOINT_COMMAND.name,
];

pub fn run(recording: &Path, node_name: &str) -> Result<()> {
    replay(Playback::read(&recording.display().to_string())?, node_name)
}

fn replay(playback: Playback, node_name: &str) -> Result<()> {
    let path = playback.path.clone();
    // The raw bytes below are fed and compared as this build's samples: a recording that lays
    // one out otherwise (an older kennel's, even at the same size) would be misread, and a
    // replay of the misread bytes could still come out "bit-identical".
    for topic in FEEDABLE {
        playback.check_layout(topic)?;
    }
    let text = playback
        .graph_text
        .clone()
        .ok_or_else(|| anyhow!("{path}: the recording has no graph attachment"))?;
    let source = format!("{path} (attached graph)");
    // The run's robot as it ran, not the file its path names now (moved, changed, or relative
    // to another directory); the copy is kept until the replay's run is over.
    let (text, _robot) = robot::use_recorded(&playback, &text)?;
    let recorded = graph::parse(&source, &text)?;
    let meta = |key: &str| -> Result<String> {
        playback
            .run
            .get(key)
            .cloned()
            .ok_or_else(|| anyhow!("{path}: metadata kennel.run lacks {key}"))
    };
    if meta("clock")? != "lockstep" {
        bail!(
            "{path}: a {} run cannot be replayed bit for bit; record a lockstep run",
            meta("clock")?
        );
    }
    let number = |key: &str| -> Result<f64> {
        meta(key)?
            .parse()
            .with_context(|| format!("{path}: kennel.run {key}"))
    };
    let node = recorded
        .graph
        .nodes
        .iter()
        .find(|n| n.name == node_name)
        .cloned()
        .ok_or_else(|| {
            let names: Vec<&str> = recorded
                .graph
                .nodes
                .iter()
                .map(|n| n.name.as_str())
                .collect();
            anyhow!(
                "{path}: no node '{node_name}' in the recorded graph (nodes: {})",
                names.join(", ")
            )
        })?;
    let kind = node.kind.clone().unwrap_or_default();
    let kind_outputs = outputs_of(&kind).ok_or_else(|| {
        anyhow!(
            "node '{node_name}' is of kind '{kind}': replay supports kinds estimator and controller"
        )
    })?;
    // What the recorded node published of its kind's outputs (the stand controller publishes
    // no diagnostics): each is compared.
    let outputs: Vec<&'static str> = kind_outputs
        .iter()
        .copied()
        .filter(|topic| playback.samples.contains_key(*topic))
        .collect();
    if outputs.is_empty() {
        bail!(
            "{path}: the recording has no samples of node '{node_name}''s outputs ({}) to \
             compare with",
            kind_outputs.join(", ")
        );
    }
    let tick_rate = number("tick_rate_hz")?;
    let mut g = graph::Graph {
        nodes: vec![node],
        ..recorded.graph.clone()
    }
    .into_lockstep();
    g.seed = meta("seed")?
        .parse()
        .with_context(|| format!("{path}: kennel.run seed"))?;
    g.tick_rate_hz = Some(tick_rate);
    // Up to the node's last recorded output: a run stopped early (Ctrl-C, or duration_s = 0)
    // holds fewer ticks than its graph asked for, and the node would wait for the rest.
    let recorded = recorded_ticks(&playback, outputs[0])
        .ok_or_else(|| anyhow!("{path}: the recording has no '{}' samples", outputs[0]))?;
    let graph_ticks = number("ticks")? as u64;
    let ticks = match graph_ticks {
        0 => recorded,
        all => recorded.min(all),
    };
    if ticks < graph_ticks || graph_ticks == 0 {
        outln!(
            "{path}: the run was stopped at tick {ticks}; replaying ticks 0-{}",
            ticks - 1
        );
    }
    g.duration_s = ticks as f64 / tick_rate;
    let single = graph::revalidate_fed(&source, &text, g, &FEEDABLE)?;

    let feed = feed_in_tick_order(&playback, &outputs, ticks)?;
    let feeder_outputs = outputs.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let worker_stop = Arc::clone(&stop);
    let attach = move |run_id: &str, started: Arc<AtomicBool>, _stopping| {
        let run_id = run_id.to_string();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let handle = std::thread::spawn(move || {
            feed_and_collect(
                &run_id,
                feed,
                &feeder_outputs,
                &started,
                &worker_stop,
                &ready_tx,
            )
        });
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(handle),
            Ok(Err(e)) => Err(e),
            Err(_) => bail!("the replay feeder did not start"),
        }
    };
    let detach = |handle: std::thread::JoinHandle<Result<Vec<Vec<Vec<u8>>>>>| {
        stop.store(true, Ordering::Relaxed);
        handle.join()
    };
    let (_summary, collected) = supervisor::run_graph(single, attach, detach)?;
    let replayed = collected.map_err(|_| anyhow!("the replay feeder panicked"))??;

    let mut differences = 0;
    for (topic, got) in outputs.iter().zip(&replayed) {
        let want = &playback.samples[*topic];
        differences += compare(topic, want, got)?;
    }
    if differences > 0 {
        bail!("replay of node '{node_name}' differs from the recording in {differences} sample(s)");
    }
    outln!(
        "replay of node '{node_name}': bit-identical to the recording (wall-clock fields aside)"
    );
    Ok(())
}

/// The ticks a replay of the node publishing `output` covers: through the last recorded
/// sample's (a node slower than the plant stands for several ticks with each).
fn recorded_ticks(playback: &Playback, output: &str) -> Option<u64> {
    let last = header_of(playback.samples.get(output)?.last()?)?;
    Some(last.origin_seq + last.tick_period.max(1))
}

/// The recorded inputs of the replayed node for ticks before `ticks`, merged by tick and
/// pipeline order, so that it never waits for a sample queued behind another.
fn feed_in_tick_order(
    playback: &Playback,
    outputs: &[&str],
    ticks: u64,
) -> Result<Vec<(usize, Vec<u8>)>> {
    let mut feed = Vec::new();
    for (rank, topic) in FEEDABLE.iter().enumerate() {
        if outputs.contains(topic) {
            continue;
        }
        for bytes in playback.samples.get(*topic).into_iter().flatten() {
            let header = header_of(bytes)
                .ok_or_else(|| anyhow!("a recorded '{topic}' sample is too short"))?;
            if header.origin_seq < ticks {
                feed.push((header.origin_seq, rank, bytes.clone()));
            }
        }
    }
    feed.sort_by_key(|(tick, rank, _)| (*tick, *rank));
    Ok(feed
        .into_iter()
        .map(|(_, rank, bytes)| (rank, bytes))
        .collect())
}

fn header_of(bytes: &[u8]) -> Option<shared_types::Header> {
    from_bytes::<shared_types::Header>(bytes.get(..size_of::<shared_types::Header>())?)
}

/// A wire value from its bytes.
fn from_bytes<T: Copy>(bytes: &[u8]) -> Option<T> {
    (bytes.len() == size_of::<T>()).then(|| {
        // SAFETY: the length matches, and wire types are padding-free plain numbers for which
        // every bit pattern is a valid value.
        unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) }
    })
}

fn as_bytes<T: Copy>(value: &T) -> &[u8] {
    // SAFETY: wire types are padding-free, so every byte is initialized.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) }
}

trait RawPublisher {
    fn connect(&self) -> Result<()>;
    fn publish_raw(&mut self, bytes: &[u8]) -> Result<()>;
}

impl<T: WireSample + iceoryx2::prelude::ZeroCopySend> RawPublisher for TopicPublisher<T> {
    fn connect(&self) -> Result<()> {
        Ok(TopicPublisher::connect(self)?)
    }
    fn publish_raw(&mut self, bytes: &[u8]) -> Result<()> {
        let sample: T = from_bytes(bytes)
            .ok_or_else(|| anyhow!("a recorded '{}' sample has the wrong size", self.topic()))?;
        self.publish(sample)?;
        Ok(())
    }
}

trait RawSubscriber {
    fn connect(&self) -> Result<()>;
    fn drain_into(&self, out: &mut Vec<Vec<u8>>) -> Result<()>;
}

impl<T: WireSample + iceoryx2::prelude::ZeroCopySend> RawSubscriber for TopicSubscriber<T> {
    fn connect(&self) -> Result<()> {
        Ok(TopicSubscriber::connect(self)?)
    }
    fn drain_into(&self, out: &mut Vec<Vec<u8>>) -> Result<()> {
        while let Some(sample) = self.try_receive()? {
            out.push(as_bytes(&sample).to_vec());
        }
        Ok(())
    }
}

/// Runs `$body` with `$T` bound to the payload type of the topic named `$name`.
macro_rules! with_topic_type {
    ($name:expr, $T:ident => $body:expr) => {
        match $name {
            n if n == topics::SENSOR.name => {
                type $T = SensorSample;
                $body
            }
            n if n == topics::GROUND_TRUTH.name => {
                type $T = GroundTruth;
                $body
            }
            n if n == topics::ESTIMATE.name => {
                type $T = Estimate;
                $body
            }
            n if n == topics::TERRAIN.name => {
                type $T = TerrainAssessment;
                $body
            }
            n if n == topics::JOINT_COMMAND.name => {
                type $T = JointCommand;
                $body
            }
            n if n == topics::CONTROLLER_DIAGNOSTICS.name => {
                type $T = ControllerDiagnostics;
                $body
            }
            n if n == topics::NODE_STATUS.name => {
                type $T = NodeStatus;
                $body
            }
            n if n == topics::CONTROL.name => {
                type $T = Control;
                $body
            }
            n if n == topics::MOTION_COMMAND.name => {
                type $T = MotionCommand;
                $body
            }
            other => Err(anyhow!("unknown topic '{other}'")),
        }
    };
}

fn open_publisher(
    node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
    name: &str,
) -> Result<Box<dyn RawPublisher>> {
    with_topic_type!(name, T => {
        let p: Box<dyn RawPublisher> = Box::new(TopicService::open(node, topics::Topic::<T>::new(topic_name(name)), ClockMode::Lockstep)?.publisher()?);
        Ok(p)
    })
}

fn open_subscriber(
    node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
    name: &str,
) -> Result<Box<dyn RawSubscriber>> {
    with_topic_type!(name, T => {
        let s: Box<dyn RawSubscriber> = Box::new(TopicService::open(node, topics::Topic::<T>::new(topic_name(name)), ClockMode::Lockstep)?.subscriber()?);
        Ok(s)
    })
}

/// The `'static` name of a topic (service names are built from the registry's constants).
fn topic_name(name: &str) -> &'static str {
    topics::ALL
        .iter()
        .copied()
        .find(|t| *t == name)
        .unwrap_or("unknown")
}

fn feed_and_collect(
    run_id: &str,
    feed: Vec<(usize, Vec<u8>)>,
    outputs: &[&str],
    started: &AtomicBool,
    stop: &AtomicBool,
    ready: &std::sync::mpsc::Sender<Result<()>>,
) -> Result<Vec<Vec<Vec<u8>>>> {
    let setup = || -> Result<_> {
        let node = kennel_runtime::open_iceoryx_node(run_id, "kennel-replay")?;
        let publishers = FEEDABLE
            .iter()
            .map(|t| open_publisher(&node, t))
            .collect::<Result<Vec<_>>>()?;
        let subscribers = outputs
            .iter()
            .map(|t| open_subscriber(&node, t))
            .collect::<Result<Vec<_>>>()?;
        Ok((node, publishers, subscribers))
    };
    let (_node, mut publishers, subscribers) = match setup() {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow!("replay feeder: {e:#}")));
            bail!("replay feeder setup failed");
        }
    };
    while !started.load(Ordering::Relaxed) {
        if stop.load(Ordering::Relaxed) {
            return Ok(vec![Vec::new(); outputs.len()]);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // The node's ports are connected on its side; set up ours before the first sample.
    for p in &publishers {
        p.connect()?;
    }
    for s in &subscribers {
        s.connect()?;
    }
    let mut collected = vec![Vec::new(); outputs.len()];
    for (rank, bytes) in &feed {
        publishers[*rank].publish_raw(bytes)?;
        // Drain after every input so neither side can fill the other's queue and block.
        for (s, out) in subscribers.iter().zip(&mut collected) {
            s.drain_into(out)?;
        }
    }
    while !stop.load(Ordering::Relaxed) {
        for (s, out) in subscribers.iter().zip(&mut collected) {
            s.drain_into(out)?;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    for (s, out) in subscribers.iter().zip(&mut collected) {
        s.drain_into(out)?;
    }
    Ok(collected)
}

/// Compares recorded and replayed samples of one topic; prints the differences, returns
/// their count.
fn compare(topic: &str, want: &[Vec<u8>], got: &[Vec<u8>]) -> Result<usize> {
    let mut differing = 0;
    if want.len() != got.len() {
        outln!(
            "{topic}: {} samples recorded, {} replayed",
            want.len(),
            got.len()
        );
        differing += want.len().abs_diff(got.len());
    }
    for (i, (w, g)) in want.iter().zip(got).enumerate() {
        let fields = with_topic_type!(topic, T => differing_fields::<T>(w, g))?;
        if fields.is_empty() {
            continue;
        }
        differing += 1;
        if differing <= MAX_REPORTED {
            let tick = header_of(w).map_or(0, |h| h.origin_seq);
            outln!(
                "{topic}: sample {i} (seq {i}, tick {tick}) differs in {}",
                fields.join(", ")
            );
        }
    }
    if differing == 0 {
        outln!("{topic}: {} samples, bit-identical", want.len());
    } else if differing > MAX_REPORTED {
        outln!("{topic}: ... {} more", differing - MAX_REPORTED);
    }
    Ok(differing)
}

fn differing_fields<T: WireSample>(want: &[u8], got: &[u8]) -> Result<Vec<&'static str>> {
    let mut w: T =
        from_bytes(want).ok_or_else(|| anyhow!("a recorded sample has the wrong size"))?;
    let mut g: T =
        from_bytes(got).ok_or_else(|| anyhow!("a replayed sample has the wrong size"))?;
    w.clear_wall_times();
    g.clear_wall_times();
    let (wb, gb) = (as_bytes(&w), as_bytes(&g));
    Ok(T::FIELDS
        .iter()
        .filter(|(_, at, len)| wb[*at..at + len] != gb[*at..at + len])
        .map(|(name, _, _)| *name)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recording whose schema lays a topic out otherwise than this build is refused naming
    /// the topic, before a node is started or a byte fed. Before, its raw bytes were fed and
    /// compared as this build's samples.
    #[test]
    fn a_recording_with_another_layout_is_refused_naming_the_topic() {
        use kennel_recorder::run_info::RunInfo;
        use kennel_recorder::{Recording, RecordingOptions, Sample};
        let dir = std::env::temp_dir().join(format!("kennel-replay-layout-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("run.mcap").display().to_string();
        let (mut recording, _) =
            Recording::create(&path, &RecordingOptions::default(), &RunInfo::default())
                .expect("create");
        for seq in 0..3u64 {
            let mut d = ControllerDiagnostics::default();
            d.header.origin_seq = seq;
            recording.write(&Sample::Diagnostics(d)).expect("write");
        }
        recording
            .finish(&[0; 9], &[0; 9], kennel_recorder::RunEnd::default())
            .expect("finish");
        let mut playback = Playback::read(&path).expect("read");
        let name = topics::CONTROLLER_DIAGNOSTICS.name;
        let schema = playback.schemas.get_mut(name).expect("its schema");
        // Another layout of the same size: two fields in another order.
        let (a, b) = (
            "float64[3] disturbance_force\n",
            "float64[3] desired_orientation\n",
        );
        assert!(schema.contains(a) && schema.contains(b), "{schema}");
        *schema = schema.replace(a, "@").replace(b, a).replace('@', b);
        let e = format!("{:#}", replay(playback, "controller").expect_err("refused"));
        assert!(
            e.contains("run.mcap") && e.contains(name) && e.contains("another layout"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_differing_field_is_named_and_wall_times_are_ignored() {
        let a = Estimate {
            position: [1.0, 2.0, 3.0],
            ..Estimate::default()
        };
        let mut b = a;
        b.header.publish_wall_ns = 99;
        assert!(
            differing_fields::<Estimate>(as_bytes(&a), as_bytes(&b))
                .expect("sizes")
                .is_empty()
        );
        b.velocity[1] = 0.5;
        b.header.origin_seq = 7;
        let fields = differing_fields::<Estimate>(as_bytes(&a), as_bytes(&b)).expect("sizes");
        assert_eq!(fields, ["header", "velocity"]);
        assert_eq!(
            compare(
                "estimate",
                &[as_bytes(&a).to_vec()],
                &[as_bytes(&b).to_vec()]
            )
            .expect("compare"),
            1
        );
        assert_eq!(
            compare("estimate", &[as_bytes(&a).to_vec()], &[]).expect("compare"),
            1
        );
    }
}
