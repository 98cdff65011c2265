//! Each run has an id, a directory with the nodes' config files and the owner's pid, and an
//! iceoryx2 file prefix of its own. A run whose owner died is found here and cleaned up.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Directory holding one subdirectory per live (or crashed) run.
pub fn runs_root() -> PathBuf {
    std::env::temp_dir().join("kennel-runs")
}

/// A run's directory; removed when dropped.
pub struct RunDir {
    pub id: String,
    pub path: PathBuf,
}

impl RunDir {
    pub fn create() -> Result<Self> {
        let id = new_run_id();
        let path = runs_root().join(&id);
        std::fs::create_dir_all(&path)
            .with_context(|| format!("creating run directory {}", path.display()))?;
        restrict_to_user(&path)?;
        std::fs::write(path.join("owner.pid"), std::process::id().to_string())
            .with_context(|| format!("writing {}", path.join("owner.pid").display()))?;
        Ok(Self { id, path })
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn restrict_to_user(path: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o700))
        .with_context(|| format!("restricting {}", path.display()))
}

/// Short, unique among live runs: pid and a time-derived suffix.
fn new_run_id() -> String {
    let nanos = kennel_runtime::monotonic_ns();
    format!("{:x}{:04x}", std::process::id(), (nanos >> 10) & 0xffff)
}

/// Whether a directory was created in the last few seconds.
fn recently_created(dir: &Path) -> bool {
    dir.metadata()
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|age| age < std::time::Duration::from_secs(10))
}

/// Whether a process exists.
pub fn pid_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks for existence and permission.
    unsafe { libc::kill(pid, 0) == 0 || *libc::__errno_location() == libc::EPERM }
}

/// Cleans every run whose owner is dead: its dead iceoryx2 nodes' resources, leftover files
/// with its prefix, and its directory. Returns the ids cleaned.
pub fn clean_stale_runs() -> Vec<String> {
    let mut cleaned = Vec::new();
    let Ok(entries) = std::fs::read_dir(runs_root()) else {
        return cleaned;
    };
    for entry in entries.flatten() {
        let dir = entry.path();
        let Some(id) = dir.file_name().and_then(|n| n.to_str()).map(str::to_string) else {
            continue;
        };
        let owner = std::fs::read_to_string(dir.join("owner.pid"))
            .ok()
            .and_then(|s| s.trim().parse::<i32>().ok());
        if owner.is_some_and(pid_alive) || (owner.is_none() && recently_created(&dir)) {
            // Alive, or another kennel is creating it right now (no pid written yet).
            continue;
        }
        kennel_runtime::remove_run_resources(&id);
        kennel_runtime::remove_persistent_segment(&id);
        let _ = std::fs::remove_dir_all(&dir);
        cleaned.push(id);
    }
    cleaned
}
