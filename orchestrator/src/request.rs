//! Requests to the kennel that runs a graph (`kennel swap`, `kennel command`): a file in the
//! run's directory (owner-only, like the rest of the run). The supervisor picks requests up
//! between ticks of its watch loop, performs them and writes the outcome beside each; the
//! requesting command waits for it.

use crate::run_dir::runs_root;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const RESULT_SUFFIX: &str = ".result";

/// One kind of request: its file-name prefix and what it is called in messages.
#[derive(Clone, Copy)]
pub struct Kind {
    pub prefix: &'static str,
    pub what: &'static str,
}

pub const SWAP: Kind = Kind {
    prefix: "swap-request-",
    what: "swap",
};
pub const COMMAND: Kind = Kind {
    prefix: "command-request-",
    what: "command",
};

/// Files of pending requests of `kind` in a run directory, oldest first.
pub fn pending(run_dir: &Path, kind: Kind) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(run_dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(kind.prefix) && n.ends_with(".toml"))
        })
        .collect();
    files.sort();
    files
}

/// Reads a request (and removes it).
pub fn take<R: DeserializeOwned>(path: &Path, kind: Kind) -> Result<R> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()));
    let _ = std::fs::remove_file(path);
    toml::from_str(&text?).with_context(|| format!("{} request {}", kind.what, path.display()))
}

/// Writes the outcome the waiting command prints; `Err` is reported as its failure.
pub fn answer(request: &Path, outcome: Result<String, String>) {
    let mut path = request.as_os_str().to_owned();
    path.push(RESULT_SUFFIX);
    let text = match outcome {
        Ok(report) => report,
        Err(reason) => format!("error: {reason}"),
    };
    let _ = std::fs::write(PathBuf::from(path), text);
}

/// Files `request` with the run `run_id` and waits up to `timeout` for the outcome, which it
/// prints.
pub fn file_and_wait(
    run_id: &str,
    kind: Kind,
    request: &impl Serialize,
    timeout: Duration,
) -> Result<()> {
    // Before it names a directory: `..` would file the request in the runs' parent.
    crate::run_dir::check_run_id(run_id)?;
    let dir = runs_root().join(run_id);
    if !dir.is_dir() {
        bail!("no run '{run_id}' on this machine (start it with `kennel run --run-id {run_id}`)");
    }
    let body = toml::to_string(request)?;
    let name = format!(
        "{}{}-{}",
        kind.prefix,
        kennel_runtime::monotonic_ns(),
        std::process::id()
    );
    let tmp = dir.join(format!("{name}.tmp"));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&tmp, body).with_context(|| format!("writing {}", tmp.display()))?;
    // Renamed into place, so the supervisor never reads a half-written request.
    std::fs::rename(&tmp, &file).with_context(|| format!("filing {}", file.display()))?;
    let result = dir.join(format!("{name}.toml{RESULT_SUFFIX}"));
    // No deadline for a timeout past what `Instant` holds, rather than a panic.
    let deadline = Instant::now().checked_add(timeout);
    loop {
        if let Ok(outcome) = std::fs::read_to_string(&result) {
            let _ = std::fs::remove_file(&result);
            return match outcome.strip_prefix("error: ") {
                Some(e) => bail!("run '{run_id}': {e}"),
                None => {
                    outln!("{outcome}");
                    Ok(())
                }
            };
        }
        if deadline.is_some_and(|d| Instant::now() > d) {
            let _ = std::fs::remove_file(&file);
            bail!(
                "run '{run_id}' did not answer the {} request within {timeout:?}",
                kind.what
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
