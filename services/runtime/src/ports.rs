//! Input and output ports. The runtime owns them; a task holds typed handles.

use crate::endpoints::{DeliveryBound, TopicPublisher, TopicSubscriber};
use crate::{RuntimeError, SeqGaps, TaskError, TopicService};
use iceoryx2::prelude::*;
use shared_types::WireSample;
use std::any::Any;
use std::cell::Cell;
use std::marker::PhantomData;
use std::time::Duration;

/// Which tick of a producer an input must cover in lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lag {
    /// The same tick: the node waits for the producer's sample of tick `k` (critical path).
    SameTick,
    /// `n` ticks earlier: keeps a slower producer off the critical path while staying
    /// deterministic (e.g. the plant consumes the command of tick `k - 1`).
    Ticks(u64),
    /// Never waited for: the newest sample received (also in lockstep, so not deterministic
    /// unless the producer is otherwise synchronised; meant for monitoring).
    Newest,
}

/// Typed handle to an input port of the running node.
pub struct InputHandle<T> {
    pub(crate) index: usize,
    _t: PhantomData<fn() -> T>,
}

/// Typed handle to an output port of the running node.
pub struct OutputHandle<T> {
    pub(crate) index: usize,
    _t: PhantomData<fn() -> T>,
}

impl<T> InputHandle<T> {
    pub(crate) fn new(index: usize) -> Self {
        Self {
            index,
            _t: PhantomData,
        }
    }
}
impl<T> OutputHandle<T> {
    pub(crate) fn new(index: usize) -> Self {
        Self {
            index,
            _t: PhantomData,
        }
    }
}

/// Result of trying to bring an input up to a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Coverage {
    Covered,
    Missing,
}

pub(crate) struct InputPort<T: WireSample + ZeroCopySend> {
    pub(crate) topic: &'static str,
    pub(crate) lag: Lag,
    endpoint: TopicSubscriber<T>,
    current: Option<T>,
    /// Wall time (`CLOCK_MONOTONIC`, ns) at which `current` was taken from iceoryx2.
    received_wall_ns: u64,
    /// A sample already taken from iceoryx2 that belongs to a later tick than the one in use.
    ahead: Option<(T, u64)>,
    /// Selection by controller instance: only samples whose instance equals the key count;
    /// the others are dropped as they arrive (a swap's shadow controller).
    selection: Option<Selection<T>>,
    /// Every sample taken for the step, oldest first, where the task asked for them (a node
    /// slower than its producer that must not lose what falls between its steps). Its
    /// capacity is reserved at opening, so the step never allocates.
    spanned: Option<Vec<T>>,
    /// For an every-sample input, the producer's numbering: to count the samples that never
    /// reached a step (overwritten in the subscriber's buffer, or beyond the kept ones).
    gaps: Cell<SeqGaps>,
    lost: u64,
}

/// Most samples an every-sample input keeps for one step: the subscriber's buffer and the one
/// sample taken ahead.
const SPANNED_CAPACITY: usize = crate::ipc::SUBSCRIBER_BUFFER + 1;

/// Which samples of a multi-publisher topic an input takes.
pub(crate) struct Selection<T> {
    pub(crate) instance_of: fn(&T) -> u64,
    pub(crate) instance: Cell<u64>,
    /// Whether Activate switches it to the newly active instance (the plant's commands), or
    /// it keeps its instance (a new controller following the one it takes over from).
    pub(crate) follows_activation: bool,
}

impl<T: WireSample + ZeroCopySend> InputPort<T> {
    pub(crate) fn open(service: &TopicService<T>, lag: Lag) -> Result<Self, RuntimeError> {
        let endpoint = TopicSubscriber::open(service)?;
        Ok(Self {
            topic: service.name,
            lag,
            endpoint,
            current: None,
            received_wall_ns: 0,
            ahead: None,
            selection: None,
            spanned: None,
            gaps: Cell::new(SeqGaps::default()),
            lost: 0,
        })
    }

    /// Also keeps every sample taken for a step ([`InputPort::spanned`]).
    pub(crate) fn keep_every_sample(&mut self) {
        self.spanned = Some(Vec::with_capacity(SPANNED_CAPACITY));
    }

    /// Every sample taken for this step, oldest first (empty unless kept).
    pub(crate) fn spanned(&self) -> &[T] {
        self.spanned.as_deref().unwrap_or(&[])
    }

    /// `sample` is now the one in use.
    fn make_current(&mut self, sample: T, received_wall_ns: u64) {
        if let Some(spanned) = &mut self.spanned {
            self.lost += self.gaps.get_mut().observe(sample.header().seq);
            if spanned.len() == SPANNED_CAPACITY {
                spanned.remove(0);
                self.lost += 1;
            }
            spanned.push(sample);
        }
        self.current = Some(sample);
        self.received_wall_ns = received_wall_ns;
    }

    /// Takes only samples of controller instance `instance` (see [`Selection`]).
    pub(crate) fn select(
        &mut self,
        instance_of: fn(&T) -> u64,
        instance: u64,
        follows_activation: bool,
    ) {
        self.selection = Some(Selection {
            instance_of,
            instance: Cell::new(instance),
            follows_activation,
        });
    }

    pub(crate) fn latest(&self) -> Option<&T> {
        self.current.as_ref()
    }

    pub(crate) fn received_wall_ns(&self) -> u64 {
        self.received_wall_ns
    }

    /// Takes the next sample with the wall time it was taken at.
    fn take_one_timed(&mut self) -> Result<Option<(T, u64)>, RuntimeError> {
        Ok(self
            .take_one()?
            .map(|sample| (sample, crate::monotonic_ns())))
    }

    /// The next sample that passes the selection, if any.
    pub(crate) fn take_one(&mut self) -> Result<Option<T>, RuntimeError> {
        loop {
            let Some(sample) = self.endpoint.try_receive()? else {
                return Ok(None);
            };
            match &self.selection {
                Some(sel) if (sel.instance_of)(&sample) != sel.instance.get() => continue,
                _ => return Ok(Some(sample)),
            }
        }
    }
}

/// The runtime's view of an input, independent of its payload type.
pub(crate) trait ErasedInput {
    fn as_any(&self) -> &dyn Any;
    fn topic(&self) -> &'static str;
    fn lag(&self) -> Lag;
    /// A new step begins: the samples kept for the last one are done with.
    fn begin_step(&mut self);
    /// Lockstep: consumes samples up to the one covering `tick`.
    fn advance_to(&mut self, tick: u64) -> Result<Coverage, RuntimeError>;
    /// Realtime: consumes everything, keeping the newest.
    fn take_newest(&mut self) -> Result<(), RuntimeError>;
    /// Blocks until the producer notifies or `timeout` passes; drains the notifications.
    fn wait_event(&self, timeout: Duration) -> Result<(), RuntimeError>;
    /// Origin (plant tick, plant wall time) of the sample in use.
    fn origin(&self) -> Option<(u64, u64)>;
    /// Connects to every publisher that exists now.
    fn connect(&self) -> Result<(), RuntimeError>;
    /// Switches an input that follows activation to controller instance `instance` (no-op
    /// otherwise).
    fn activate(&self, instance: u64);
    /// Samples of an every-sample input that no step saw (0 for the others).
    fn lost(&self) -> u64;
}

impl<T: WireSample + ZeroCopySend> ErasedInput for InputPort<T> {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn topic(&self) -> &'static str {
        self.topic
    }
    fn lag(&self) -> Lag {
        self.lag
    }

    fn begin_step(&mut self) {
        if let Some(spanned) = &mut self.spanned {
            spanned.clear();
        }
    }

    fn advance_to(&mut self, tick: u64) -> Result<Coverage, RuntimeError> {
        loop {
            if let Some((next, received)) = self.ahead {
                if next.header().origin_seq <= tick {
                    self.ahead = None;
                    self.make_current(next, received);
                } else {
                    break;
                }
            }
            match self.take_one_timed()? {
                Some(timed) => self.ahead = Some(timed),
                None => break,
            }
        }
        let covered = self.current.as_ref().is_some_and(|s| {
            let h = s.header();
            h.origin_seq <= tick && tick < h.origin_seq.saturating_add(h.tick_period.max(1))
        });
        Ok(if covered {
            Coverage::Covered
        } else {
            Coverage::Missing
        })
    }

    fn take_newest(&mut self) -> Result<(), RuntimeError> {
        if let Some((sample, received)) = self.ahead.take() {
            self.make_current(sample, received);
        }
        while let Some((sample, received)) = self.take_one_timed()? {
            self.make_current(sample, received);
        }
        Ok(())
    }

    fn wait_event(&self, timeout: Duration) -> Result<(), RuntimeError> {
        self.endpoint.wait(timeout)
    }

    fn connect(&self) -> Result<(), RuntimeError> {
        self.endpoint.connect()
    }

    fn activate(&self, instance: u64) {
        if let Some(sel) = &self.selection
            && sel.follows_activation
        {
            sel.instance.set(instance);
            // The new instance is another publisher, numbering its samples from its own start.
            self.gaps.set(SeqGaps::default());
        }
    }

    fn lost(&self) -> u64 {
        self.lost
    }

    fn origin(&self) -> Option<(u64, u64)> {
        self.current
            .as_ref()
            .map(|s| (s.header().origin_seq, s.header().origin_wall_ns))
    }
}

pub(crate) struct OutputPort<T: WireSample + ZeroCopySend> {
    endpoint: TopicPublisher<T>,
}

impl<T: WireSample + ZeroCopySend> OutputPort<T> {
    pub(crate) fn open(service: &TopicService<T>) -> Result<Self, RuntimeError> {
        Ok(Self {
            endpoint: TopicPublisher::open(service)?,
        })
    }

    /// A node's output: a lossless delivery waits only within `bound`
    /// ([`TopicPublisher::open_bounded`]).
    pub(crate) fn open_bounded(
        service: TopicService<T>,
        bound: DeliveryBound,
    ) -> Result<Self, RuntimeError> {
        Ok(Self {
            endpoint: TopicPublisher::open_bounded(service, bound)?,
        })
    }

    /// Stamps the header from the step, sends, and wakes the subscribers. Returns the publish
    /// time.
    pub(crate) fn send(&mut self, mut sample: T, stamp: Stamp) -> Result<u64, TaskError> {
        let header = sample.header_mut();
        header.origin_seq = stamp.origin_seq;
        header.origin_wall_ns = stamp.origin_wall_ns;
        header.tick_period = stamp.tick_period;
        header.sim_time_ns = stamp.sim_time_ns;
        self.endpoint
            .publish_stamped(sample, stamp.origin_at_publish)
            .map(|(_, published)| published)
    }
}

/// Header fields the runtime fills for every output of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stamp {
    pub(crate) origin_seq: u64,
    pub(crate) origin_wall_ns: u64,
    pub(crate) tick_period: u64,
    pub(crate) sim_time_ns: u64,
    /// The step has no origin of its inputs' (the plant): its origin wall time is when it
    /// publishes its first sample of the step, the instant the measurement exists.
    pub(crate) origin_at_publish: bool,
}

pub(crate) trait ErasedOutput {
    fn as_any_mut(&mut self) -> &mut dyn Any;
    /// Connects to every subscriber that exists now.
    fn connect(&self) -> Result<(), RuntimeError>;
}

impl<T: WireSample + ZeroCopySend> ErasedOutput for OutputPort<T> {
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn connect(&self) -> Result<(), RuntimeError> {
        self.endpoint.connect()
    }
}
