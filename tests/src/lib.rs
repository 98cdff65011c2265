//! Helpers for the integration tests: find the built binaries, run `kennel`, write graphs,
//! and check that a run left no process and no shared memory behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The cargo target profile directory holding `kennel`, the node binaries and the examples.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test>-<hash>
    exe.parent()
        .and_then(Path::parent)
        .expect("target profile dir")
        .to_path_buf()
}

/// Path of a workspace binary; panics with a hint when it was not built.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.exists(),
        "{} not built: run `cargo build --workspace --examples` first",
        path.display()
    );
    path
}

/// Path of a built example of the workspace.
pub fn example(name: &str) -> PathBuf {
    binary(&format!("examples/{name}"))
}

/// The workspace root (for graphs/ and robots/).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

/// Runs `kennel` with `args` from the workspace root.
pub fn kennel(args: &[&str]) -> Output {
    Command::new(binary("kennel"))
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("running kennel")
}

/// A scratch directory removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("kennel-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        Self(dir)
    }

    /// Writes a file into the scratch dir and returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, text).expect("writing scratch file");
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Both output streams as one string, for assertions on messages.
pub fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// Whether a process is alive (a zombie counts as gone).
pub fn pid_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .unwrap_or("")
            .trim_start()
            .starts_with('Z'),
        Err(_) => false,
    }
}

/// Processes whose command line contains `marker`.
pub fn processes_with(marker: &str) -> Vec<u32> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return found;
    };
    for entry in entries.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        if cmdline.contains(marker) && pid_alive(pid) {
            found.push(pid);
        }
    }
    found
}

/// iceoryx2 files of a run (they carry the run's prefix) still on the machine.
pub fn leftover_ipc_files(run_id: &str) -> Vec<PathBuf> {
    let prefix = format!("kennel_{run_id}_");
    let mut found = Vec::new();
    for root in [Path::new("/dev/shm"), Path::new("/tmp/iceoryx2")] {
        collect(root, &prefix, &mut found, 4);
    }
    found
}

fn collect(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>, depth: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with(prefix))
        {
            found.push(path.clone());
        }
        if depth > 0 && path.is_dir() {
            collect(&path, prefix, found, depth - 1);
        }
    }
}

/// Reads the `--summary-json` file of a run.
pub fn read_summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("summary json written");
    serde_json::from_str(&text).expect("summary json parses")
}
