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
mod seq_gaps;
pub use seq_gaps::SeqGaps;
mod signals;
mod stats;
pub use stats::LoopStats;
mod task;

pub use cleanup::{
    leftover_files, remove_all_run_files, remove_persistent_segment, remove_run_resources,
    run_file_prefix,
};
pub use clock::monotonic_ns;
pub use config::{CONFIG_ENV, ClockMode, NodeConfig, WaitMode};
pub use endpoints::{TopicPublisher, TopicSubscriber};
pub use error::{NOT_DRAINING, RuntimeError, TaskError};
pub use ipc::{
    MAX_NODE_NAME_LEN, SUBSCRIBER_BUFFER, TopicService, open_iceoryx_node, run_config, service_name,
};
pub use node::Node;
pub use permissions::{NOT_OWNER_BITS, restrict_new_files, restrict_run_files};
pub use ports::{InputHandle, Lag, OutputHandle};
pub use task::{StepContext, Task};

/// Exit code for a node's `main`: prints the error chain (no backtrace noise) to stderr, where
/// the orchestrator shows it next to the node's name.
pub fn exit_code<E>(result: Result<(), E>) -> std::process::ExitCode
where
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(e.into().as_ref()));
            std::process::ExitCode::FAILURE
        }
    }
}

/// An error and its causes on one line, `a: b: c`, each cause's text once: a cause whose text
/// the message already ends with (thiserror's `"{path}: {source}"`) is not repeated.
pub fn error_chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let said = c.to_string();
        if !text.ends_with(&said) {
            text.push_str(": ");
            text.push_str(&said);
        }
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    #[derive(Debug, thiserror::Error)]
    #[error("reading {path}: {source}")]
    struct Said {
        path: &'static str,
        source: std::io::Error,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("node config")]
    struct Unsaid {
        #[source]
        source: Said,
    }

    #[test]
    fn each_cause_is_said_once() {
        let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let said = Said {
            path: "a.toml",
            source: io(),
        };
        assert_eq!(error_chain(&said), "reading a.toml: no such file");
        let wrapped = Unsaid {
            source: Said {
                path: "a.toml",
                source: io(),
            },
        };
        assert_eq!(
            error_chain(&wrapped),
            "node config: reading a.toml: no such file"
        );
    }
}
