//! The one place that turns a [`Topic`] into iceoryx2 services, so every process of a run opens
//! them with the same settings and the same layout-version attribute.

use crate::{ClockMode, RuntimeError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use shared_types::WireSample;
use shared_types::topics::{self, Topic};

/// Subscribers per topic: the consumers, a recorder, and a second controller during a swap.
const MAX_SUBSCRIBERS: usize = 16;
/// Publishers per topic: two controllers during a swap; every node on the status topic.
const MAX_PUBLISHERS: usize = 32;
/// Samples a subscriber can hold unread. In lockstep a producer waits for room, so a node must
/// take its inputs at least every this many of their samples: a slower one filled a buffer
/// while it waited for another input (or after its last step) and the run stalled. The graph
/// check refuses such a node.
pub const SUBSCRIBER_BUFFER: usize = 32;
/// Nodes that may open one service.
const MAX_NODES: usize = 40;
/// Longest node name a process can open its iceoryx2 node with ([`open_iceoryx_node`] names it
/// after the graph's node): iceoryx2's own limit.
pub const MAX_NODE_NAME_LEN: usize = iceoryx2::constants::MAX_NODE_NAME_LENGTH;
/// Topics whose samples may be dropped even in lockstep.
const MONITORING: [&str; 2] = [topics::NODE_STATUS.name, topics::CONTROL.name];

/// The iceoryx2 config of a run: a file prefix of its own, so two runs never see each other
/// and everything a run leaves behind can be found and removed.
pub fn run_config(run_id: &str) -> Result<Config, RuntimeError> {
    // Defaults, not a config file: every process of a run must agree on the settings.
    let mut config = Config::default();
    let prefix = crate::run_file_prefix(run_id);
    config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| {
        RuntimeError::ipc(format!("run id '{run_id}' is not a valid file prefix"), e)
    })?;
    Ok(config)
}

/// Opens this process's iceoryx2 node for a run, with iceoryx2's signal handling off (the
/// runtime owns SIGINT / SIGTERM). Sets the process umask to owner-only
/// ([`crate::restrict_new_files`]).
pub fn open_iceoryx_node(
    run_id: &str,
    node_name: &str,
) -> Result<iceoryx2::node::Node<ipc::Service>, RuntimeError> {
    // Every process of a run opens its node here first: from now on what it creates is
    // owner-only.
    crate::restrict_new_files();
    let config = run_config(run_id)?;
    let name = NodeName::new(node_name)
        .map_err(|e| RuntimeError::ipc(format!("node name '{node_name}'"), e))?;
    let node = NodeBuilder::new()
        .name(&name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| RuntimeError::ipc(format!("creating node '{node_name}'"), e))?;
    // The node's own directory and, for the first process of a run, its management segment.
    crate::restrict_run_files(run_id)?;
    Ok(node)
}

/// iceoryx2 service name of a topic within a run.
pub fn service_name(topic: &str) -> Result<ServiceName, RuntimeError> {
    ServiceName::new(&format!("kennel/{topic}"))
        .map_err(|e| RuntimeError::ipc(format!("service name for '{topic}'"), e))
}

/// The pub-sub service of a topic and its companion event service (wake-ups).
pub struct TopicService<T: WireSample + ZeroCopySend> {
    pub(crate) name: &'static str,
    pub(crate) pubsub: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    pub(crate) event: event::PortFactory<ipc::Service>,
    pub(crate) lossless: bool,
}

impl<T: WireSample + ZeroCopySend> TopicService<T> {
    /// Opens (or creates) the services of `topic`. Lockstep services never overwrite a sample
    /// a subscriber has not read; realtime services keep the newest.
    pub fn open(
        node: &iceoryx2::node::Node<ipc::Service>,
        topic: Topic<T>,
        clock: ClockMode,
    ) -> Result<Self, RuntimeError> {
        let name = service_name(topic.name)?;
        let layout = layout_verifier::<T>()?;
        // Heartbeats and control never hold a node back, whatever the clock.
        let lossless = clock == ClockMode::Lockstep && !MONITORING.contains(&topic.name);
        let pubsub = node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(0)
            .enable_safe_overflow(!lossless)
            .open_or_create_with_attributes(&layout)
            .map_err(|e| {
                use iceoryx2::service::builder::publish_subscribe::{
                    PublishSubscribeOpenError as Open, PublishSubscribeOpenOrCreateError as E,
                };
                match e {
                    E::PublishSubscribeOpenError(
                        Open::IncompatibleAttributes | Open::IncompatibleTypes,
                    ) => RuntimeError::LayoutMismatch {
                        topic: topic.name.into(),
                        type_name: T::TYPE_NAME,
                    },
                    other => RuntimeError::ipc(format!("opening topic '{}'", topic.name), other),
                }
            })?;
        let event = node
            .service_builder(&name)
            .event()
            .max_notifiers(MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| {
                RuntimeError::ipc(format!("opening event of topic '{}'", topic.name), e)
            })?;
        Ok(Self {
            name: topic.name,
            pubsub,
            event,
            lossless,
        })
    }

    /// Topic name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// A plain subscriber on this topic.
    pub fn subscriber(&self) -> Result<crate::TopicSubscriber<T>, RuntimeError> {
        crate::TopicSubscriber::open(self)
    }

    /// A plain publisher on this topic.
    pub fn publisher(&self) -> Result<crate::TopicPublisher<T>, RuntimeError> {
        crate::TopicPublisher::open(self)
    }
}

/// The layout version as a service attribute: a process built with another layout of `T`
/// cannot open the service.
fn layout_verifier<T: WireSample>() -> Result<AttributeVerifier, RuntimeError> {
    let key = "kennel_layout";
    let value = format!("{}:{:016x}", T::TYPE_NAME, T::LAYOUT_HASH);
    let attr_err = |e| RuntimeError::ipc("defining the layout attribute", e);
    AttributeVerifier::new()
        .require(
            &key.try_into()
                .map_err(|e| RuntimeError::ipc("attribute key", e))?,
            &value
                .as_str()
                .try_into()
                .map_err(|e| RuntimeError::ipc("attribute value", e))?,
        )
        .map_err(attr_err)
}
