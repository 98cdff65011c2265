//! Removing what a run left behind. iceoryx2 files of a run carry its prefix
//! ([`run_file_prefix`]), so they can be found and removed once its processes are gone.

use iceoryx2::prelude::*;
use std::path::{Path, PathBuf};

/// The iceoryx2 file prefix of a run.
pub fn run_file_prefix(run_id: &str) -> String {
    format!("kennel_{run_id}_")
}

/// Removes what dead nodes of a run left behind, through iceoryx2's own cleanup first.
pub fn remove_run_resources(run_id: &str) {
    if let Ok(config) = crate::run_config(run_id) {
        let _ = iceoryx2::node::Node::<ipc::Service>::list(&config, |state| {
            if let NodeState::Dead(view) = state {
                let _ = view.try_remove_stale_resources();
            }
            CallbackProgression::Continue
        });
    }
}

/// iceoryx2 keeps one small management segment per file prefix alive by design; with a
/// prefix per run it is ours to remove once every process of the run is gone.
const PERSISTENT_SUFFIX: &str = ".global_mgmt";

/// Removes the run's persistent iceoryx2 management segment (call after every node exited).
pub fn remove_persistent_segment(run_id: &str) {
    for path in leftover_files(run_id) {
        if path.to_string_lossy().ends_with(PERSISTENT_SUFFIX) {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Removes every file of a run that is gone for good (its kennel dead, its lock free): what
/// iceoryx2's own cleanup of dead nodes leaves (a node killed before it was fully up leaves
/// its node monitor and service tags), and the directories that held only those.
pub fn remove_all_run_files(run_id: &str) {
    for path in leftover_files(run_id) {
        if path.is_dir() {
            let _ = std::fs::remove_dir_all(&path);
        } else {
            let _ = std::fs::remove_file(&path);
        }
        // iceoryx2 keeps a node's service tags in `nodes/<node id>/`: an emptied one goes too
        // (remove_dir refuses a directory that still holds anything). No other directory.
        if let Some(parent) = path.parent()
            && parent.parent().and_then(Path::file_name) == Some("nodes".as_ref())
        {
            let _ = std::fs::remove_dir(parent);
        }
    }
}

/// Files of a run still present: iceoryx2 files carry the run's prefix in their names.
pub fn leftover_files(run_id: &str) -> Vec<PathBuf> {
    let prefix = run_file_prefix(run_id);
    let mut found = Vec::new();
    let Ok(config) = crate::run_config(run_id) else {
        return found;
    };
    let root = PathBuf::from(config.global.root_path().to_string());
    for dir in [PathBuf::from("/dev/shm"), root] {
        collect_with_prefix(&dir, &prefix, &mut found, 3);
    }
    found
}

fn collect_with_prefix(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>, depth: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let named = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with(prefix));
        if named {
            found.push(path.clone());
        }
        if depth > 0 && path.is_dir() {
            collect_with_prefix(&path, prefix, found, depth - 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a node killed during its start leaves (files the iceoryx2 cleanup of dead nodes
    /// does not reach, seen after a Ctrl-C in a run's first 0.1 s) is removed, with the node
    /// directory it emptied; another run's files and the roots stay.
    #[test]
    fn every_file_of_a_gone_run_is_removed_and_nothing_else() {
        let run = format!("cleanuptest{}", std::process::id());
        let other = format!("cleanupother{}", std::process::id());
        let config = crate::run_config(&run).expect("config");
        let root = PathBuf::from(config.global.root_path().to_string());
        let node_dir = root
            .join("nodes")
            .join(format!("testnode{}", std::process::id()));
        std::fs::create_dir_all(&node_dir).expect("node dir");
        let files = [
            root.join("nodes")
                .join(format!("{}1.node_monitor", run_file_prefix(&run))),
            node_dir.join(format!("{}2.service_tag", run_file_prefix(&run))),
            PathBuf::from("/dev/shm").join(format!("{}3.data", run_file_prefix(&run))),
        ];
        let kept = PathBuf::from("/dev/shm").join(format!("{}4.data", run_file_prefix(&other)));
        for f in files.iter().chain([&kept]) {
            std::fs::write(f, b"x").expect("file");
        }
        remove_all_run_files(&run);
        for f in &files {
            assert!(!f.exists(), "{} is left", f.display());
        }
        assert!(!node_dir.exists(), "the emptied node directory is left");
        assert!(kept.exists() && root.join("nodes").exists());
        std::fs::remove_file(&kept).expect("cleaned");
    }
}
