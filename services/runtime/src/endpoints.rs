//! Plain typed endpoints of a topic, for tools that are not step-driven nodes (the
//! orchestrator, the recorder, tests): receive and publish with wake-ups.

use crate::{RuntimeError, TaskError, TopicService, monotonic_ns};
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use iceoryx2::service::port_factory::publish_subscribe;
use shared_types::WireSample;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// Receives samples of one topic.
pub struct TopicSubscriber<T: WireSample + ZeroCopySend> {
    topic: &'static str,
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: WireSample + ZeroCopySend> TopicSubscriber<T> {
    pub(crate) fn open(service: &TopicService<T>) -> Result<Self, RuntimeError> {
        let subscriber = service
            .pubsub
            .subscriber_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(format!("subscriber on '{}'", service.name), e))?;
        let listener = service
            .event
            .listener_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(format!("listener on '{}'", service.name), e))?;
        Ok(Self {
            topic: service.name,
            subscriber,
            listener,
        })
    }

    /// Topic name.
    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// The oldest unread sample, copied out of shared memory.
    pub fn try_receive(&self) -> Result<Option<T>, RuntimeError> {
        // Counted apart: a publisher that joins (a swap, a restart) is connected inside
        // `receive`, and iceoryx2 allocates its connection state there.
        match crate::alloc_count::in_ipc(|| self.subscriber.receive()) {
            Ok(Some(sample)) => Ok(Some(*sample)),
            Ok(None) => Ok(None),
            Err(e) => Err(RuntimeError::ipc(
                format!("receiving on '{}'", self.topic),
                e,
            )),
        }
    }

    /// Sets up this subscriber's side of the connection to every publisher that exists now.
    pub fn connect(&self) -> Result<(), RuntimeError> {
        self.subscriber.update_connections().map_err(|e| {
            RuntimeError::ipc(format!("connecting the subscriber on '{}'", self.topic), e)
        })
    }

    /// Blocks until a publisher notifies or `timeout` passes, and clears the notifications.
    /// A signal that interrupts the wait is not an error: the caller checks its termination
    /// flag next.
    pub fn wait(&self, timeout: Duration) -> Result<(), RuntimeError> {
        match self.listener.timed_wait(|_| {}, timeout) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(RuntimeError::ipc(format!("waiting on '{}'", self.topic), e)),
        }
    }
}

/// How long a node's lossless publisher may wait for a subscriber that does not drain, and
/// the node's termination flag (SIGTERM, SIGINT), which ends the wait at once.
#[derive(Clone)]
pub(crate) struct DeliveryBound {
    pub(crate) termination: Arc<AtomicBool>,
    pub(crate) stall_timeout: Duration,
}

/// What a lossless publisher's backpressure handler saw when it gave a delivery up: which
/// subscriber port was full, for how long, and whether a termination request ended it. Written
/// inside iceoryx2's `send` (no allocation), read after it failed.
#[derive(Default)]
struct GaveUp {
    set: AtomicBool,
    receiver_hi: AtomicU64,
    receiver_lo: AtomicU64,
    waited_ns: AtomicU64,
    terminated: AtomicBool,
}

/// A lossless publisher's bounded delivery: the service (to name a subscriber's node after a
/// failed send) and what the handler saw.
struct Bounded<T: WireSample + ZeroCopySend> {
    pubsub: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    gave_up: Arc<GaveUp>,
}

/// Publishes samples of one topic and wakes its subscribers.
pub struct TopicPublisher<T: WireSample + ZeroCopySend> {
    topic: &'static str,
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: u64,
    bounded: Option<Bounded<T>>,
}

impl<T: WireSample + ZeroCopySend> TopicPublisher<T> {
    pub(crate) fn open(service: &TopicService<T>) -> Result<Self, RuntimeError> {
        Self::open_with(service, None).map(|(publisher, _)| publisher)
    }

    /// A node's publisher: on a lossless topic a delivery to a full subscriber waits (as
    /// [`TopicPublisher::open`]'s does) only until the node is told to terminate or
    /// `stall_timeout` passes, then the send fails with [`TaskError::NotDrained`] naming the
    /// subscriber's node. Without the bound iceoryx2 retried inside `send` for good: a frozen
    /// subscriber (a SIGSTOPped recorder) froze its producers, which saw neither SIGTERM (but
    /// as an `InternalError` when the signal cut iceoryx2's sleep short) nor the stall.
    pub(crate) fn open_bounded(
        service: TopicService<T>,
        bound: DeliveryBound,
    ) -> Result<Self, RuntimeError> {
        let bound = service.lossless.then_some(bound);
        let (mut publisher, gave_up) = Self::open_with(&service, bound)?;
        publisher.bounded = gave_up.map(|gave_up| Bounded {
            pubsub: service.pubsub,
            gave_up,
        });
        Ok(publisher)
    }

    fn open_with(
        service: &TopicService<T>,
        bound: Option<DeliveryBound>,
    ) -> Result<(Self, Option<Arc<GaveUp>>), RuntimeError> {
        // Lossless topics keep every sample: a slow subscriber holds the publisher back.
        let backpressure = if service.lossless {
            BackpressureStrategy::RetryUntilDelivered
        } else {
            BackpressureStrategy::DiscardData
        };
        let mut builder = service
            .pubsub
            .publisher_builder()
            .backpressure_strategy(backpressure);
        let mut gave_up = None;
        if let Some(bound) = bound {
            let seen = Arc::new(GaveUp::default());
            gave_up = Some(Arc::clone(&seen));
            // Called by iceoryx2 on every retry of a delivery to a full subscriber (nothing
            // else: a delivery that fits never calls it), so a run that never blocks sends
            // exactly as before.
            builder = builder.set_backpressure_handler(move |info: &BackpressureInfo| {
                let terminated = bound.termination.load(Ordering::Relaxed);
                if !terminated && info.elapsed_time < bound.stall_timeout {
                    return BackpressureAction::Retry;
                }
                seen.receiver_hi
                    .store((info.receiver_port_id >> 64) as u64, Ordering::Relaxed);
                seen.receiver_lo
                    .store(info.receiver_port_id as u64, Ordering::Relaxed);
                seen.waited_ns.store(
                    u64::try_from(info.elapsed_time.as_nanos()).unwrap_or(u64::MAX),
                    Ordering::Relaxed,
                );
                seen.terminated.store(terminated, Ordering::Relaxed);
                seen.set.store(true, Ordering::Release);
                BackpressureAction::DiscardDataAndFail
            });
        }
        let publisher = builder
            .create()
            .map_err(|e| RuntimeError::ipc(format!("publisher on '{}'", service.name), e))?;
        let notifier = service
            .event
            .notifier_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(format!("notifier on '{}'", service.name), e))?;
        let publisher = Self {
            topic: service.name,
            publisher,
            notifier,
            seq: 0,
            bounded: None,
        };
        Ok((publisher, gave_up))
    }

    /// Topic name.
    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// Sets up this publisher's side of the connection to every subscriber that exists now.
    pub fn connect(&self) -> Result<(), RuntimeError> {
        self.publisher.update_connections().map_err(|e| {
            RuntimeError::ipc(format!("connecting the publisher on '{}'", self.topic), e)
        })
    }

    /// Sends `sample` with its header's `seq` and `publish_wall_ns` stamped; the other header
    /// fields are the caller's. Returns the number of subscribers reached.
    pub fn publish(&mut self, sample: T) -> Result<usize, TaskError> {
        self.publish_stamped(sample, false)
            .map(|(reached, _)| reached)
    }

    /// As [`TopicPublisher::publish`]; with `originates` the header's `origin_wall_ns` is the
    /// publish time too. Returns the subscribers reached and the publish time.
    pub(crate) fn publish_stamped(
        &mut self,
        mut sample: T,
        originates: bool,
    ) -> Result<(usize, u64), TaskError> {
        let header = sample.header_mut();
        header.seq = self.seq;
        let published = monotonic_ns();
        header.publish_wall_ns = published;
        if originates {
            header.origin_wall_ns = published;
        }
        let topic = self.topic;
        let publish_err = |e: &dyn std::fmt::Debug| TaskError::Publish {
            topic,
            detail: format!("{e:?}"),
        };
        // iceoryx2 0.10 heap-allocates one small shared-state `Arc` per loan; counted apart so
        // a task's own allocations stay visible.
        let reached = crate::alloc_count::in_ipc(|| {
            let loaned = self.publisher.loan_uninit().map_err(|e| publish_err(&e))?;
            let reached = loaned
                .write_payload(sample)
                .send()
                .map_err(|e| self.not_drained().unwrap_or_else(|| publish_err(&e)))?;
            self.notifier.notify().map_err(|e| publish_err(&e))?;
            Ok(reached)
        })?;
        self.seq += 1;
        Ok((reached, published))
    }

    /// After a failed send: the handler gave a blocked delivery up. Names the subscriber's
    /// node (off the step's path: the node fails with it).
    fn not_drained(&self) -> Option<TaskError> {
        let bounded = self.bounded.as_ref()?;
        let seen = &bounded.gave_up;
        if !seen.set.swap(false, Ordering::Acquire) {
            return None;
        }
        let receiver = (u128::from(seen.receiver_hi.load(Ordering::Relaxed)) << 64)
            | u128::from(seen.receiver_lo.load(Ordering::Relaxed));
        let mut node_id = None;
        bounded.pubsub.dynamic_config().list_subscribers(|details| {
            if details.subscriber_id.value() == receiver {
                node_id = Some(details.node_id);
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        });
        let mut subscriber = None;
        if let Some(node_id) = node_id {
            let _ = bounded.pubsub.nodes(|state| {
                let details = match &state {
                    NodeState::Alive(view) if view.id() == &node_id => view.details(),
                    NodeState::Dead(view) if view.id() == &node_id => view.details(),
                    _ => return CallbackProgression::Continue,
                };
                subscriber = details.as_ref().map(|d| d.name().as_str().to_string());
                CallbackProgression::Stop
            });
        }
        Some(TaskError::NotDrained {
            topic: self.topic,
            subscriber: subscriber.unwrap_or_else(|| format!("port {receiver:032x}")),
            waited_s: seen.waited_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            terminated: seen.terminated.load(Ordering::Relaxed),
        })
    }
}
