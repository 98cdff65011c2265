//! Each run has an id, a directory with the nodes' config files and the owner's lock, and an
//! iceoryx2 file prefix of its own. The owner holds an advisory lock (flock(2)) on the run's
//! lock file for its whole life, so a crashed owner frees it automatically: a second `kennel`
//! on the same run id refuses, and a run whose lock is free is found here and cleaned up.

use anyhow::{Context, Result, bail};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The run's lock file: flock(2)-ed by the owner for the run's life, and holding its pid.
const LOCK_FILE: &str = "owner.lock";
/// The owner's pid alone, as kennels before the lock wrote it (and read it: they clean a run
/// whose pid is dead, so it is still written).
const LEGACY_PID_FILE: &str = "owner.pid";
/// Longest a run id given by the user may be (it goes into every iceoryx2 file name).
const MAX_RUN_ID_LEN: usize = 32;
/// How long to retry a lock held by a process that is not (or no longer) a live owner: a
/// kennel that just locked and has not written its pid yet, or one cleaning a dead run.
const LOCK_SETTLE: Duration = Duration::from_secs(2);

/// Directory holding one subdirectory per live (or crashed) run.
pub fn runs_root() -> PathBuf {
    std::env::temp_dir().join("kennel-runs")
}

/// A run's directory; removed when dropped. The lock is released after the removal.
pub struct RunDir {
    pub id: String,
    pub path: PathBuf,
    _lock: File,
}

impl RunDir {
    /// Takes the run `requested` (a new id without it) for this process, or refuses when a
    /// live kennel holds it; nothing of that run is touched then.
    pub fn create(requested: Option<&str>) -> Result<Self> {
        let id = match requested {
            Some(id) => {
                check_run_id(id)?;
                id.to_string()
            }
            None => new_run_id(),
        };
        let path = runs_root().join(&id);
        let lock = lock_run(&id, &path)?;
        Ok(Self {
            id,
            path,
            _lock: lock,
        })
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// A run id given by the user: letters, digits and '-'. No '_', since iceoryx2 files are
/// found by the prefix `kennel_<id>_`, which must not be the prefix of another run's; no '.'
/// or '/', since it names a directory.
pub fn check_run_id(id: &str) -> Result<()> {
    let ok = !id.is_empty()
        && id.len() <= MAX_RUN_ID_LEN
        && id.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-');
    if !ok {
        bail!("invalid run id '{id}': use 1 to {MAX_RUN_ID_LEN} letters, digits or '-'");
    }
    Ok(())
}

/// Creates the run's directory and locks its lock file, retrying while the lock is held by
/// something that is not a live owner.
fn lock_run(id: &str, dir: &Path) -> Result<File> {
    let lock_path = dir.join(LOCK_FILE);
    let settle = Instant::now() + LOCK_SETTLE;
    loop {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating run directory {}", dir.display()))?;
        restrict_to_user(dir)?;
        let mut file = open_lock(&lock_path)?;
        match file.try_lock() {
            Ok(()) => {
                // The previous owner or a cleaner may have removed the directory between our
                // open and our lock: then we hold a lock nobody else can see; start over.
                if !is_same_file(&file, &lock_path) {
                    continue;
                }
                let pid = std::process::id().to_string();
                file.set_len(0)
                    .and_then(|()| file.write_all(pid.as_bytes()))
                    .with_context(|| format!("writing {}", lock_path.display()))?;
                // For kennels built before the lock, which judge a run by this pid alone.
                let legacy = dir.join(LEGACY_PID_FILE);
                std::fs::write(&legacy, &pid)
                    .with_context(|| format!("writing {}", legacy.display()))?;
                return Ok(file);
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = read_pid(&mut file).filter(|&pid| pid_alive(pid));
                match holder {
                    Some(pid) => bail!(
                        "run '{id}' is already in use by kennel (pid {pid}); \
                         stop it or choose another --run-id"
                    ),
                    None if Instant::now() >= settle => bail!(
                        "run '{id}' is locked ({}) by a process that is not a live kennel",
                        lock_path.display()
                    ),
                    None => std::thread::sleep(Duration::from_millis(20)),
                }
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("locking {}", lock_path.display()));
            }
        }
    }
}

fn open_lock(path: &Path) -> Result<File> {
    OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .mode(0o600)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))
}

/// Whether `file` is still the file at `path` (not unlinked, not replaced).
fn is_same_file(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// The owner's pid written in a lock file, if any.
fn read_pid(file: &mut File) -> Option<i32> {
    let mut text = String::new();
    file.rewind().ok()?;
    file.read_to_string(&mut text).ok()?;
    text.trim().parse().ok()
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

/// Cleans every run whose lock is free (its owner died): its dead iceoryx2 nodes' resources,
/// leftover files with its prefix, and its directory. Runs whose lock is held are left alone.
/// Returns the ids cleaned.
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
        let lock_path = dir.join(LOCK_FILE);
        let mut file = match OpenOptions::new().read(true).write(true).open(&lock_path) {
            Ok(file) => file,
            // No lock file: a kennel is creating the run right now, one died doing so, or
            // one built before the lock owns it (judged by its pid, as it would judge ours).
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let owner = std::fs::read_to_string(dir.join(LEGACY_PID_FILE))
                    .ok()
                    .and_then(|s| s.trim().parse::<i32>().ok());
                if owner.is_some_and(pid_alive) || recently_created(&dir) {
                    continue;
                }
                clean_run(&id, &dir);
                cleaned.push(id);
                continue;
            }
            Err(_) => continue,
        };
        // Held: a live owner. Free but no pid yet: an owner that has just locked it.
        if file.try_lock().is_err()
            || !is_same_file(&file, &lock_path)
            || (read_pid(&mut file).is_none() && recently_created(&dir))
        {
            continue;
        }
        // Cleaned while holding the lock, so no kennel takes the run meanwhile.
        clean_run(&id, &dir);
        cleaned.push(id);
    }
    cleaned
}

fn clean_run(id: &str, dir: &Path) {
    kennel_runtime::remove_run_resources(id);
    kennel_runtime::remove_persistent_segment(id);
    // What iceoryx2's cleanup of dead nodes does not reach (a node killed during its start).
    kennel_runtime::remove_all_run_files(id);
    let _ = std::fs::remove_dir_all(dir);
}
