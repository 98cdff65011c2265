//! A run's shared-memory resources are its user's alone. iceoryx2 0.10 has no option for the
//! modes it creates files with (only the `dev_permissions` feature, which opens them up) and
//! sets them explicitly, whatever the umask: the runtime narrows the umask for everything else
//! and then the modes of the run's files iceoryx2 left open to group or others.

use crate::RuntimeError;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// Mode bits no file of a run may carry: every group and other permission.
pub const NOT_OWNER_BITS: u32 = 0o077;

/// Makes every file and directory this process creates from now on owner-only (umask 077 on
/// top of the inherited one). Process-wide, and inherited by child processes; call it before
/// any iceoryx2 resource exists.
pub fn restrict_new_files() {
    // SAFETY: umask(2) only swaps the process's file mode creation mask; it cannot fail.
    unsafe {
        let old = libc::umask(NOT_OWNER_BITS as libc::mode_t);
        libc::umask(old | NOT_OWNER_BITS as libc::mode_t);
    }
}

/// Narrows what iceoryx2 made accessible beyond the owner among the run's files: its
/// management segment (mode 0666 on purpose, `enable_global_access`, for cross-user domains)
/// and the directories holding the run's files under iceoryx2's root (0750), both set
/// explicitly whatever the umask. Files still being created (owner-only until final) are
/// left alone. Fails when such a file belongs to another user: the run is not ours.
pub fn restrict_run_files(run_id: &str) -> Result<(), RuntimeError> {
    let root = crate::run_config(run_id)
        .ok()
        .map(|c| PathBuf::from(c.global.root_path().to_string()));
    let mut paths: Vec<PathBuf> = Vec::new();
    for file in crate::leftover_files(run_id) {
        // The directories from the file up to iceoryx2's root: names of the run's files
        // (service hashes, node ids) are the run's too.
        if let Some(root) = &root {
            let mut dir = file.parent();
            while let Some(d) = dir.filter(|d| d.starts_with(root)) {
                if !paths.iter().any(|p| p == d) {
                    paths.push(d.to_path_buf());
                }
                dir = d.parent();
            }
        }
        paths.push(file);
    }
    for path in paths {
        restrict(&path)?;
    }
    Ok(())
}

fn restrict(path: &Path) -> Result<(), RuntimeError> {
    let err = |source| RuntimeError::Permissions {
        path: path.display().to_string(),
        source,
    };
    let meta = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        // Removed meanwhile (a node exited): nothing left to protect.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(err(e)),
    };
    if meta.mode() & NOT_OWNER_BITS == 0 || meta.file_type().is_symlink() {
        return Ok(());
    }
    // SAFETY: geteuid(2) cannot fail.
    if meta.uid() != unsafe { libc::geteuid() } {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::PermissionDenied,
            format!("it belongs to uid {}, not to this user", meta.uid()),
        )));
    }
    let mode = meta.mode() & 0o700;
    match std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(err(e)),
        _ => Ok(()),
    }
}
