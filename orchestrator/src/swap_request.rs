//! `kennel swap`: asks the kennel that runs a graph to swap a controller. The request is a
//! file in the run's directory (owner-only, like the rest of the run); the supervisor picks it
//! up between ticks of its watch loop, performs the swap and writes the outcome beside it.

use crate::graph::Swap;
use crate::run_dir::runs_root;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const PREFIX: &str = "swap-request-";
const RESULT_SUFFIX: &str = ".result";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    node: String,
    to: String,
    shadow_s: f64,
}

/// Files of pending requests in a run directory, oldest first.
pub fn pending(run_dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(run_dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(PREFIX) && n.ends_with(".toml"))
        })
        .collect();
    files.sort();
    files
}

/// Reads a request (and removes it) as a swap due now.
pub fn take(path: &Path) -> Result<Swap> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()));
    let _ = std::fs::remove_file(path);
    let request: Request =
        toml::from_str(&text?).with_context(|| format!("swap request {}", path.display()))?;
    Ok(Swap {
        node: request.node,
        to: request.to,
        at_s: 0.0,
        shadow_s: request.shadow_s,
    })
}

/// Writes the outcome the waiting `kennel swap` prints.
pub fn answer(request: &Path, outcome: &str) {
    let mut path = request.as_os_str().to_owned();
    path.push(RESULT_SUFFIX);
    let _ = std::fs::write(PathBuf::from(path), outcome);
}

/// The `kennel swap` command: files the request and waits for the outcome.
pub fn request(run_id: &str, node: &str, to: &str, shadow_s: f64, timeout: Duration) -> Result<()> {
    let dir = runs_root().join(run_id);
    if !dir.is_dir() {
        bail!("no run '{run_id}' on this machine (start it with `kennel run --run-id {run_id}`)");
    }
    if !(shadow_s >= 0.0 && shadow_s.is_finite()) {
        bail!("--shadow-s {shadow_s}: must be >= 0");
    }
    let body = toml::to_string(&Request {
        node: node.into(),
        to: to.into(),
        shadow_s,
    })?;
    let name = format!(
        "{PREFIX}{}-{}",
        kennel_runtime::monotonic_ns(),
        std::process::id()
    );
    let tmp = dir.join(format!("{name}.tmp"));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&tmp, body).with_context(|| format!("writing {}", tmp.display()))?;
    // Renamed into place, so the supervisor never reads a half-written request.
    std::fs::rename(&tmp, &file).with_context(|| format!("filing {}", file.display()))?;
    let result = dir.join(format!("{name}.toml{RESULT_SUFFIX}"));
    let deadline = Instant::now() + timeout;
    loop {
        if let Ok(outcome) = std::fs::read_to_string(&result) {
            let _ = std::fs::remove_file(&result);
            return match outcome.strip_prefix("error: ") {
                Some(e) => bail!("run '{run_id}': {e}"),
                None => {
                    println!("{outcome}");
                    Ok(())
                }
            };
        }
        if Instant::now() > deadline {
            let _ = std::fs::remove_file(&file);
            bail!("run '{run_id}' did not answer the swap request within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
