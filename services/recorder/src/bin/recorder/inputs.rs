//! The recorder's subscriptions: one subscriber per topic of the run, drained in a loop so that
//! in lockstep no publisher is ever held back for long by the recorder.
//!
//! Only one subscriber has a wake-up listener (the plant's sensor topic, in lockstep): every
//! listener costs each publish of its topic a notification, paid on the publisher's step. In
//! realtime the recorder polls instead, well within the subscriber buffer.

use anyhow::{Result, anyhow};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use kennel_recorder::Sample;
use kennel_runtime::{ClockMode, TopicService, TopicSubscriber, alloc_count, service_name};
use shared_types::{
    Control, ControllerDiagnostics, Estimate, GroundTruth, JointCommand, MotionCommand, NodeStatus,
    SensorSample, TerrainAssessment, WireSample, topics,
};
use std::time::Duration;

/// Realtime polling period: a 1 kHz plant fills a 16-sample buffer in 16 ms.
const REALTIME_POLL: Duration = Duration::from_millis(4);

/// A subscriber without a listener.
struct Quiet<T: WireSample + ZeroCopySend> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    // Keeps the service open with the run's settings for as long as the subscriber lives.
    _service: TopicService<T>,
}

impl<T: WireSample + ZeroCopySend> Quiet<T> {
    fn open(
        node: &iceoryx2::node::Node<ipc::Service>,
        topic: topics::Topic<T>,
        clock: ClockMode,
    ) -> Result<Self> {
        // Created (or opened) the runtime's way first, so the settings and the layout check are
        // the run's; then opened plainly, which accepts those settings as they are.
        let service = TopicService::open(node, topic, clock)?;
        let subscriber = node
            .service_builder(&service_name(topic.name)?)
            .publish_subscribe::<T>()
            .open()
            .map_err(|e| anyhow!("opening topic '{}': {e:?}", topic.name))?
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("subscriber on '{}': {e:?}", topic.name))?;
        Ok(Self {
            subscriber,
            _service: service,
        })
    }

    /// Moves every waiting sample to `sink`; returns how many.
    fn drain(
        &self,
        wrap: fn(T) -> Sample,
        sink: &mut impl FnMut(Sample) -> Result<()>,
    ) -> Result<usize> {
        let mut n = 0;
        // Counted apart, as the runtime's subscribers do: a publisher that joins the run (a
        // swapped-in or restarted node) is connected inside `receive`, and iceoryx2 allocates
        // its connection state there, not the recorder's loop.
        while let Some(sample) = alloc_count::in_ipc(|| self.subscriber.receive())
            .map_err(|e| anyhow!("receiving: {e:?}"))?
        {
            sink(wrap(*sample))?;
            n += 1;
        }
        Ok(n)
    }
}

/// The plant's sensor topic: with a listener (lockstep) or quiet (realtime).
enum SensorInput {
    // Boxed: the runtime's subscriber is much larger than a plain one (allocated once).
    Waking(Box<TopicSubscriber<SensorSample>>),
    Quiet(Quiet<SensorSample>),
}

pub struct Inputs {
    sensor: SensorInput,
    ground_truth: Quiet<GroundTruth>,
    estimate: Quiet<Estimate>,
    terrain: Quiet<TerrainAssessment>,
    joint_command: Quiet<JointCommand>,
    diagnostics: Quiet<ControllerDiagnostics>,
    status: Quiet<NodeStatus>,
    control: Quiet<Control>,
    motion: Quiet<MotionCommand>,
}

impl Inputs {
    /// Subscribes to every topic in `shared_types::topics::ALL`.
    pub fn open(node: &iceoryx2::node::Node<ipc::Service>, clock: ClockMode) -> Result<Self> {
        let sensor = match clock {
            ClockMode::Lockstep => {
                let subscriber = TopicService::open(node, topics::SENSOR, clock)?.subscriber()?;
                SensorInput::Waking(Box::new(subscriber))
            }
            ClockMode::Realtime => SensorInput::Quiet(Quiet::open(node, topics::SENSOR, clock)?),
        };
        Ok(Self {
            sensor,
            ground_truth: Quiet::open(node, topics::GROUND_TRUTH, clock)?,
            estimate: Quiet::open(node, topics::ESTIMATE, clock)?,
            terrain: Quiet::open(node, topics::TERRAIN, clock)?,
            joint_command: Quiet::open(node, topics::JOINT_COMMAND, clock)?,
            diagnostics: Quiet::open(node, topics::CONTROLLER_DIAGNOSTICS, clock)?,
            status: Quiet::open(node, topics::NODE_STATUS, clock)?,
            control: Quiet::open(node, topics::CONTROL, clock)?,
            motion: Quiet::open(node, topics::MOTION_COMMAND, clock)?,
        })
    }

    /// One pass over every topic, each drained until empty. Returns the samples moved.
    pub fn drain(&self, mut sink: impl FnMut(Sample) -> Result<()>) -> Result<usize> {
        let s = &mut sink;
        let sensor = match &self.sensor {
            SensorInput::Waking(subscriber) => {
                let mut n = 0;
                while let Some(sample) = subscriber.try_receive()? {
                    s(Sample::Sensor(sample))?;
                    n += 1;
                }
                n
            }
            SensorInput::Quiet(quiet) => quiet.drain(Sample::Sensor, s)?,
        };
        Ok(sensor
            + self.ground_truth.drain(Sample::GroundTruth, s)?
            + self.estimate.drain(Sample::Estimate, s)?
            + self.terrain.drain(Sample::Terrain, s)?
            + self.joint_command.drain(Sample::JointCommand, s)?
            + self.diagnostics.drain(Sample::Diagnostics, s)?
            + self.status.drain(Sample::Status, s)?
            + self.control.drain(Sample::Control, s)?
            + self.motion.drain(Sample::Motion, s)?)
    }

    /// Lockstep: blocks until the plant publishes or `timeout` passes. Every other topic is
    /// published in response to a plant tick (or is a heartbeat), so waking on the plant's
    /// sensor samples and polling at `timeout` otherwise misses nothing. Realtime: sleeps one
    /// polling period.
    pub fn wait(&self, timeout: Duration) -> Result<()> {
        match &self.sensor {
            SensorInput::Waking(subscriber) => Ok(subscriber.wait(timeout)?),
            SensorInput::Quiet(_) => {
                std::thread::sleep(REALTIME_POLL);
                Ok(())
            }
        }
    }
}
