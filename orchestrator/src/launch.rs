//! Starting node processes: each gets its config file, its own process group (so Ctrl-C
//! reaches only the orchestrator, which stops the nodes in order), forwarded output, and
//! SIGTERM from the kernel should the orchestrator die without stopping it.

use crate::graph::{ResolvedGraph, ResolvedNode};
use anyhow::{Context, Result};
use kennel_runtime::{CONFIG_ENV, NodeConfig};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Lines of a node's output kept for error reports.
const TAIL_LINES: usize = 8;
/// How long an error report waits for a failing node's last words (its exit, and its pipes
/// read to the end).
const OUTPUT_GRACE: Duration = Duration::from_secs(1);

/// A launched node process.
pub struct NodeProcess {
    pub node: ResolvedNode,
    pub child: Child,
    pub tail: Arc<Mutex<VecDeque<String>>>,
    pub exit: Option<std::process::ExitStatus>,
    /// Why kennel killed it itself (a stall), for the error its exit becomes.
    pub killed_for: Option<String>,
    /// The threads forwarding its stdout and stderr; each ends when its pipe closes.
    forwarders: Vec<JoinHandle<()>>,
}

impl NodeProcess {
    pub fn name(&self) -> &str {
        &self.node.spec.name
    }

    /// The last lines the node printed, for error messages. A failing node says why as it
    /// exits, and its failed status or its exit can come before its forwarders have read that
    /// line: so this first waits (up to `OUTPUT_GRACE`) for the node to exit and its pipes to
    /// be read to the end.
    pub fn last_output(&mut self) -> String {
        let deadline = Instant::now() + OUTPUT_GRACE;
        while (self.poll_exit().is_none() || !self.forwarders.iter().all(|f| f.is_finished()))
            && Instant::now() < deadline
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        let tail = self
            .tail
            .lock()
            .map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n  "))
            .unwrap_or_default();
        if tail.is_empty() {
            "(no output)".into()
        } else {
            tail
        }
    }

    /// Polls for exit without blocking.
    pub fn poll_exit(&mut self) -> Option<std::process::ExitStatus> {
        if self.exit.is_none() {
            self.exit = self.child.try_wait().ok().flatten();
        }
        self.exit
    }
}

/// Writes the node's config and starts its process.
pub fn spawn(
    graph: &ResolvedGraph,
    node: &ResolvedNode,
    run_id: &str,
    run_dir: &Path,
) -> Result<NodeProcess> {
    let g = &graph.graph;
    let config = NodeConfig {
        run_id: run_id.to_string(),
        node_name: node.spec.name.clone(),
        node_index: node.index,
        clock: g.clock,
        rate_hz: node.spec.rate_hz,
        plant_rate_hz: graph.tick_rate_hz,
        ticks: graph.ticks(),
        seed: g.seed,
        wait: g.wait,
        heartbeat_s: g.heartbeat_s,
        stall_timeout_s: g.stall_timeout_s,
        phase_s: node.phase_s,
        params: node.spec.params.clone(),
    };
    let config_path = run_dir.join(format!("{}.toml", node.spec.name));
    let text = toml::to_string(&config)
        .with_context(|| format!("serializing the config of node '{}'", node.spec.name))?;
    std::fs::write(&config_path, text)
        .with_context(|| format!("writing {}", config_path.display()))?;
    let mut command = Command::new(&node.program);
    command
        .args(&node.args)
        .env(CONFIG_ENV, &config_path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    let orchestrator = std::process::id();
    // SAFETY: between fork and exec the closure calls only prctl and getppid, which are
    // async-signal-safe, and allocates nothing.
    unsafe {
        command.pre_exec(move || {
            // Killed (SIGKILL, the OOM killer) or its terminal gone, the orchestrator cannot stop
            // its nodes: the kernel sends each SIGTERM instead, which ends it as a stop does (a
            // recorder finalizes its file). The signal follows the thread that spawned the node:
            // the supervisor's, which outlives its nodes.
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The orchestrator died before the prctl: the signal will never come.
            if libc::getppid() as u32 != orchestrator {
                return Err(std::io::Error::other("the orchestrator is gone"));
            }
            Ok(())
        });
    }
    let mut child = command.spawn().with_context(|| {
        format!(
            "node '{}': starting {}",
            node.spec.name,
            node.program.display()
        )
    })?;
    let tail = Arc::new(Mutex::new(VecDeque::new()));
    let mut forwarders = Vec::new();
    if let Some(out) = child.stdout.take() {
        forwarders.push(forward(out, node.spec.name.clone(), Arc::clone(&tail)));
    }
    if let Some(err) = child.stderr.take() {
        forwarders.push(forward(err, node.spec.name.clone(), Arc::clone(&tail)));
    }
    Ok(NodeProcess {
        node: node.clone(),
        child,
        tail,
        exit: None,
        killed_for: None,
        forwarders,
    })
}

fn forward(
    stream: impl std::io::Read + Send + 'static,
    name: String,
    tail: Arc<Mutex<VecDeque<String>>>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            errln!("[{name}] {line}");
            if let Ok(mut t) = tail.lock() {
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            }
        }
    })
}
