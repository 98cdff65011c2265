use thiserror::Error;

/// Errors of the runtime itself: configuration, IPC setup, waiting, publishing.
#[derive(Debug, Error)]
pub enum RuntimeError {
    #[error(
        "environment variable {var} is not set: this program is a kennel node; start it with `kennel run`"
    )]
    MissingConfig { var: &'static str },
    #[error("cannot read node config {path}: {source}")]
    ReadConfig {
        path: String,
        source: std::io::Error,
    },
    #[error("invalid node config {path}: {message}")]
    InvalidConfig { path: String, message: String },
    #[error("invalid parameters of node '{node}': {message}")]
    InvalidParams { node: String, message: String },
    #[error("iceoryx2: {what}: {detail}")]
    Ipc { what: String, detail: String },
    #[error("cannot make {path} owner-only: {source}")]
    Permissions {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "topic '{topic}' was created by a process with another layout of {type_name} \
         (layout version mismatch): rebuild every node of the graph from the same sources"
    )]
    LayoutMismatch {
        topic: String,
        type_name: &'static str,
    },
    #[error(
        "waited {waited_s:.1} s for '{topic}' to cover tick {tick} (lockstep stall); is its producer in the graph?"
    )]
    Stall {
        topic: String,
        tick: u64,
        waited_s: f64,
    },
    #[error("task failed at tick {tick}: {source}")]
    Task { tick: u64, source: TaskError },
}

/// What a node's error says of a subscriber that held a lossless publish back
/// ([`TaskError::NotDrained`]); the orchestrator looks for it to name the stuck node.
pub const NOT_DRAINING: &str = "has not drained its buffer";

/// An error a task's step reports; the node stops and reports it.
#[derive(Debug, Error)]
pub enum TaskError {
    #[error("publishing on '{topic}' failed: {detail}")]
    Publish { topic: &'static str, detail: String },
    /// A lossless publish gave up on a subscriber whose buffer stayed full: that subscriber's
    /// node stopped reading (frozen, stuck), not this one.
    #[error(
        "{}",
        if *terminated {
            format!("publishing on '{topic}' was given up on termination: subscriber node '{subscriber}' {NOT_DRAINING} for {waited_s:.1} s")
        } else {
            format!("publishing on '{topic}' failed: subscriber node '{subscriber}' {NOT_DRAINING} for {waited_s:.1} s (lockstep stall): it stopped reading")
        }
    )]
    NotDrained {
        topic: &'static str,
        subscriber: String,
        waited_s: f64,
        terminated: bool,
    },
    #[error("{0}")]
    Other(String),
}

impl RuntimeError {
    pub(crate) fn ipc(what: impl Into<String>, detail: impl std::fmt::Debug) -> Self {
        Self::Ipc {
            what: what.into(),
            detail: format!("{detail:?}"),
        }
    }
}
