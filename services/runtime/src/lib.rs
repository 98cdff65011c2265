//! The node runtime every kennel process uses: it opens the run's iceoryx2 services, steps a
//! [`Task`] at the rate the orchestrator gives it in one of two clock modes, publishes a
//! heartbeat with loop statistics, and shuts down cleanly on SIGINT / SIGTERM or the
//! orchestrator's stop.
//!
//! - **lockstep**: simulated time. A node acts on plant ticks `k` that are multiples of its rate
//!   divisor; it steps once every required input covers tick `k - lag`. Deterministic and as
//!   fast as the graph can go. Publishers wait for slow subscribers instead of dropping.
//! - **realtime**: wall-clock paced on an absolute schedule (`clock_nanosleep` until each
//!   step is due); a node uses the newest input it has, and overwritten samples are dropped.

pub mod alloc_count;
mod cleanup;
mod clock;
mod config;
mod endpoints;
mod error;
mod ipc;
mod node;
mod pacer;
mod permissions;
mod ports;
mod signals;
mod stats;
mod task;

pub use cleanup::{
    leftover_files, remove_persistent_segment, remove_run_resources, run_file_prefix,
};
pub use clock::monotonic_ns;
pub use config::{CONFIG_ENV, ClockMode, NodeConfig, WaitMode};
pub use endpoints::{TopicPublisher, TopicSubscriber};
pub use error::{RuntimeError, TaskError};
pub use ipc::{TopicService, open_iceoryx_node, run_config, service_name};
pub use node::Node;
pub use permissions::{NOT_OWNER_BITS, restrict_new_files, restrict_run_files};
pub use ports::{InputHandle, Lag, OutputHandle};
pub use task::{StepContext, Task};

/// Exit code for a node's `main`: prints the error chain (no backtrace noise) to stderr, where
/// the orchestrator shows it next to the node's name.
pub fn exit_code<E: std::fmt::Display>(result: Result<(), E>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
