//! Plain typed endpoints of a topic, for tools that are not step-driven nodes (the
//! orchestrator, the recorder, tests): receive and publish with wake-ups.

use crate::{RuntimeError, TaskError, TopicService, monotonic_ns};
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use shared_types::WireSample;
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

/// Publishes samples of one topic and wakes its subscribers.
pub struct TopicPublisher<T: WireSample + ZeroCopySend> {
    topic: &'static str,
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: u64,
}

impl<T: WireSample + ZeroCopySend> TopicPublisher<T> {
    pub(crate) fn open(service: &TopicService<T>) -> Result<Self, RuntimeError> {
        // Lossless topics keep every sample: a slow subscriber holds the publisher back.
        let backpressure = if service.lossless {
            BackpressureStrategy::RetryUntilDelivered
        } else {
            BackpressureStrategy::DiscardData
        };
        let publisher = service
            .pubsub
            .publisher_builder()
            .backpressure_strategy(backpressure)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("publisher on '{}'", service.name), e))?;
        let notifier = service
            .event
            .notifier_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(format!("notifier on '{}'", service.name), e))?;
        Ok(Self {
            topic: service.name,
            publisher,
            notifier,
            seq: 0,
        })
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
                .map_err(|e| publish_err(&e))?;
            self.notifier.notify().map_err(|e| publish_err(&e))?;
            Ok(reached)
        })?;
        self.seq += 1;
        Ok((reached, published))
    }
}
