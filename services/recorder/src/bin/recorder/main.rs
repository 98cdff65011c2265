//! The recorder node: subscribes to every topic of the run and writes one MCAP file. It speaks
//! the node protocol itself (ready, start, finished, stop) instead of stepping a `Task`,
//! because it must read every sample of every topic, not one per tick.

mod inputs;
mod status;
mod writer_thread;

use anyhow::{Context, Result, bail};
use inputs::Inputs;
use kennel_recorder::node_params::RecorderParams;
use kennel_recorder::run_info::RunInfo;
use kennel_recorder::{LOSSY_TOPICS, LossCounter, Recording, RunEnd, Sample, TopicCounts};
use kennel_runtime::alloc_count::LoopAllocations;
use kennel_runtime::{ClockMode, NodeConfig, TopicService, monotonic_ns};
use shared_types::{
    ALL_NODES, Control, ControlCommand, MotionCommand, NodeState, STOP_AT_RUN_END, topics,
};
use status::{Heartbeat, Peers, Progress};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::TrySendError;
use std::time::Duration;
use writer_thread::WriterThread;

kennel_runtime::count_allocations!();

/// Longest block while waiting for samples: bounds the latency of stop and heartbeats, and of
/// topics published without a plant tick.
const WAIT_SLICE: Duration = Duration::from_millis(2);

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

/// What the receiving loop tracks besides the samples.
struct Loop {
    loss: LossCounter,
    /// Samples the writer could not take in time (realtime only).
    dropped: TopicCounts,
    peers: Peers,
    command: Option<ControlCommand>,
    /// The orchestrator's Stop said the run reached its planned end.
    stopped_at_run_end: bool,
    node_index: u32,
    sensor_samples: u64,
    last_tick: u64,
    /// Simulated time of the newest plant tick recorded, ns.
    last_sim_time_ns: u64,
    lossless: bool,
}

impl Loop {
    fn lost(&self) -> u64 {
        let missed = self.loss.missed();
        (0..topics::ALL.len())
            .filter(|&i| !LOSSY_TOPICS.contains(&topics::ALL[i]))
            .map(|i| missed[i] + self.dropped[i])
            .sum()
    }

    /// Looks at a sample on its way to the writer; returns `false` when the writer is gone.
    fn handle(&mut self, mut sample: Sample, writer: &WriterThread) -> bool {
        self.loss.observe(&sample);
        // The orchestrator's control samples and operator commands carry no simulated time:
        // they get the last plant tick's, so a swap or a command shows where it happened on
        // the recording's timeline instead of at 0.
        match &mut sample {
            Sample::Control(Control { header, .. })
            | Sample::Motion(MotionCommand { header, .. })
                if header.sim_time_ns == 0 =>
            {
                header.sim_time_ns = self.last_sim_time_ns;
            }
            _ => {}
        }
        match &sample {
            Sample::Sensor(s) => {
                self.sensor_samples += 1;
                self.last_tick = self.last_tick.max(s.header.origin_seq);
                self.last_sim_time_ns = self.last_sim_time_ns.max(s.header.sim_time_ns);
            }
            Sample::Status(s) => self.peers.observe(s),
            Sample::Control(c) if c.target == self.node_index || c.target == ALL_NODES => {
                let command = ControlCommand::from_wire(c.command);
                if command == Some(ControlCommand::Stop) {
                    self.stopped_at_run_end = c.argument == STOP_AT_RUN_END;
                }
                self.command = command.or(self.command);
            }
            _ => {}
        }
        if self.lossless {
            // Lockstep: wait for the writer rather than lose a sample.
            writer.sender.send(sample).is_ok()
        } else {
            match writer.sender.try_send(sample) {
                Ok(()) => true,
                Err(TrySendError::Full(s)) => {
                    self.dropped[s.topic_index()] += 1;
                    true
                }
                Err(TrySendError::Disconnected(_)) => false,
            }
        }
    }
}

fn run() -> Result<()> {
    let termination = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&termination))?;
    signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&termination))?;
    let config = NodeConfig::from_env()?;
    let params: RecorderParams = config.params()?;
    let (path, options) = params.build(&config.run_id)?;
    let info = RunInfo {
        run_id: config.run_id.clone(),
        clock: format!("{:?}", config.clock).to_lowercase(),
        seed: config.seed,
        tick_rate_hz: config.plant_rate_hz,
        ticks: config.ticks,
        graph_source: params.graph_source.clone(),
        graph_text: params.graph_text.clone(),
    };

    let iceoryx = kennel_runtime::open_iceoryx_node(&config.run_id, &config.node_name)?;
    let inputs = Inputs::open(&iceoryx, config.clock)?;
    let status_tx = TopicService::open(&iceoryx, topics::NODE_STATUS, config.clock)?.publisher()?;
    let mut heartbeat = Heartbeat::new(status_tx, &config);
    let (recording, warnings) = Recording::create(&path, &options, &info)
        .with_context(|| format!("creating the recording {path}"))?;
    for w in warnings {
        eprintln!("recorder: warning: {w}");
    }
    let writer = WriterThread::spawn(recording).context("starting the writer thread")?;

    let lockstep = config.clock == ClockMode::Lockstep;
    let node_count = info.node_count();
    let mut state = Loop {
        loss: LossCounter::default(),
        dropped: [0; topics::ALL.len()],
        peers: Peers::new(node_count, config.node_index),
        command: None,
        stopped_at_run_end: false,
        node_index: config.node_index,
        sensor_samples: 0,
        last_tick: 0,
        last_sim_time_ns: 0,
        lossless: lockstep,
    };
    // Lockstep and bounded: report Finished once every other node has, after a last drain.
    let finishes = lockstep && config.ticks > 0;
    let tick_ns = config.tick_ns();
    let mut phase = NodeState::Ready;
    // The receiving loop's own allocations: the writer thread's MCAP encoding and compression
    // are not in them (it may allocate; the loop must not).
    let mut allocations_at_start = LoopAllocations::default();
    let progress =
        |state: &Loop, allocations_at_start: LoopAllocations, phase: NodeState| Progress {
            ticks: state.sensor_samples,
            last_tick: state.last_tick,
            tick_ns,
            lost: state.lost(),
            allocations: if phase == NodeState::Ready {
                LoopAllocations::default()
            } else {
                LoopAllocations::since(allocations_at_start)
            },
        };
    // Ready is said only once the recorder is connected to every publisher of the run (see
    // below); the orchestrator starts the run after every node said it.
    let mut announced = false;
    let outcome: Result<()> = loop {
        let started = monotonic_ns();
        let mut writer_gone = false;
        // A failed receive ends the loop, not the process: the recording is finished below.
        let moved = match inputs.drain(|sample| {
            writer_gone |= !state.handle(sample, &writer);
            Ok(())
        }) {
            Ok(moved) => moved,
            Err(e) => break Err(e),
        };
        if phase != NodeState::Ready && moved > 0 {
            heartbeat.loop_stats.record(monotonic_ns() - started);
        }
        if writer_gone {
            break Ok(());
        }
        match state.command.take() {
            Some(ControlCommand::Stop) => break Ok(()),
            Some(ControlCommand::Connect) if phase == NodeState::Ready => {
                // Every port of the run exists now: a receive pass connects to them all.
                if let Err(e) = inputs.drain(|sample| {
                    state.handle(sample, &writer);
                    Ok(())
                }) {
                    break Err(e);
                }
                heartbeat.publish(
                    NodeState::Connected,
                    &progress(&state, LoopAllocations::default(), phase),
                );
            }
            Some(ControlCommand::Start) if phase == NodeState::Ready => {
                phase = NodeState::Running;
                heartbeat.start_clock();
                // Running from the Start on (see kennel_runtime's Node::run), before the loop's
                // allocations are counted.
                heartbeat.publish(phase, &progress(&state, LoopAllocations::now(), phase));
                allocations_at_start = LoopAllocations::now();
            }
            _ => {}
        }
        if termination.load(Ordering::Relaxed) {
            break Ok(());
        }
        if finishes && phase == NodeState::Running && state.peers.all_others_done() {
            // Everything the others published is queued now; take it before saying so.
            if let Err(e) = inputs.drain(|sample| {
                state.handle(sample, &writer);
                Ok(())
            }) {
                break Err(e);
            }
            phase = NodeState::Finished;
            heartbeat.publish(phase, &progress(&state, allocations_at_start, phase));
        }
        if !announced && (state.peers.all_others_seen() || node_count == 0) {
            // iceoryx2 connects a subscriber to a publisher on its next receive after the
            // publisher appeared; until then a lockstep publisher drops what exceeds the
            // subscriber's buffer instead of waiting. Every node has its publishers open before
            // it reports, so one more pass now connects them all before any sample flows.
            if let Err(e) = inputs.drain(|sample| {
                state.handle(sample, &writer);
                Ok(())
            }) {
                break Err(e);
            }
            heartbeat.publish(phase, &progress(&state, LoopAllocations::default(), phase));
            announced = true;
        }
        if announced {
            heartbeat.if_due(phase, &progress(&state, allocations_at_start, phase));
        }
        if moved == 0
            && let Err(e) = inputs.wait(WAIT_SLICE)
            && !termination.load(Ordering::Relaxed)
        {
            // A signal interrupts the wait; only then is the error no reason to stop unfinished.
            break Err(e);
        }
    };
    // Stopped (or interrupted, or failed): whatever is still queued belongs to the run, and the
    // file is finished whatever ended the loop, so what was recorded stays readable.
    let last_drain = inputs.drain(|sample| {
        state.handle(sample, &writer);
        Ok(())
    });
    let outcome = outcome.and(last_drain.map(|_| ()));
    let final_progress = progress(&state, allocations_at_start, phase);
    let recording = match writer.join() {
        Ok(r) => r,
        Err(e) => {
            heartbeat.publish(NodeState::Failed, &final_progress);
            return Err(e.context(format!("writing {path}")));
        }
    };
    let received = recording.received();
    let messages = recording.messages();
    let missed = state.loss.missed();
    let plant_ticks = if state.sensor_samples > 0 {
        state.last_tick + 1
    } else {
        0
    };
    let end = RunEnd {
        plant_ticks,
        reached_planned_end: state.stopped_at_run_end,
    };
    if let Err(e) = recording.finish(&missed, &state.dropped, end) {
        heartbeat.publish(NodeState::Failed, &final_progress);
        bail!("finishing {path}: {e}");
    }
    report(&path, messages, &received, &missed, &state.dropped);
    if let Err(e) = outcome {
        heartbeat.publish(NodeState::Failed, &final_progress);
        return Err(e.context(format!(
            "{path} is finished with what was received until then"
        )));
    }
    heartbeat.publish(NodeState::Stopped, &final_progress);
    Ok(())
}

/// One line for the run's log; losses on the data topics get a line each.
fn report(
    path: &str,
    messages: u64,
    received: &TopicCounts,
    missed: &TopicCounts,
    dropped: &TopicCounts,
) {
    eprintln!(
        "recorder: wrote {messages} messages ({} samples) to {path}",
        received.iter().sum::<u64>()
    );
    for (i, topic) in topics::ALL.iter().enumerate() {
        let lost = missed[i] + dropped[i];
        if lost > 0 {
            let why = if LOSSY_TOPICS.contains(topic) {
                "lossy by design"
            } else {
                "could not keep up"
            };
            eprintln!(
                "recorder: {topic}: {lost} samples not recorded ({} overwritten before read, {} dropped while the writer was behind; {why})",
                missed[i], dropped[i]
            );
        }
    }
}
