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

/// Runs `kennel` with `args` from `dir`: for paths relative to another directory than the
/// workspace root.
pub fn kennel_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(binary("kennel"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("running kennel")
}

/// Held by a test while it runs a realtime graph (or a lockstep one as fast as it can go), so
/// the tests of one binary, which cargo runs in parallel, do not starve each other's realtime
/// nodes on a 2-core machine: a swap test counts every tick without a command.
pub fn exclusive_cpu() -> std::sync::MutexGuard<'static, ()> {
    static CPU: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A test that failed while holding it does not make the others fail too.
    CPU.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Starts `kennel` with `args` from the workspace root, its output captured, and returns at
/// once: for tests that act on a run while it goes (`kennel swap`, `kennel command`).
pub fn spawn_kennel(args: &[&str]) -> std::process::Child {
    Command::new(binary("kennel"))
        .args(args)
        .current_dir(workspace_root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("kennel starts")
}

/// Starts `kennel run GRAPH --run-id RUN_ID --record RECORDING` and returns at once: a run that
/// a test acts on by its id while it goes and reads back afterwards.
pub fn spawn_recorded(graph: &Path, run_id: &str, recording: &Path) -> std::process::Child {
    spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--run-id",
        run_id,
        "--record",
        recording.to_str().expect("utf-8"),
    ])
}

/// Runs `graph` with `kennel run --record` into `recording`; panics with the log if it fails.
pub fn run_recorded(graph: &Path, recording: &Path) {
    let out = kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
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

/// Runs `kennel run ARGS`, which must succeed, and returns the plant's log line on how the
/// walk went (`sim_plant::walk_log`).
pub fn plant_walk_line(args: &[&str]) -> String {
    let out = kennel(&[&["run"], args].concat());
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    log.lines()
        .find(|l| l.starts_with("[plant] plant: the trunk went"))
        .unwrap_or_else(|| panic!("no walk line:\n{log}"))
        .to_string()
}

/// Sends `signal` to a process this test started (its kennel, or one of its run's nodes), as
/// Ctrl-C or a crash would; `Err` when it is already gone.
pub fn send_signal(pid: u32, signal: libc::c_int) -> std::io::Result<()> {
    let pid = libc::pid_t::try_from(pid).map_err(std::io::Error::other)?;
    // SAFETY: kill(2) reads no memory of ours; the tests only signal processes they started.
    if unsafe { libc::kill(pid, signal) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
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

/// Runs a graph file to its end with its summary written beside it (`g.toml` -> `g.json`):
/// the summary and kennel's output, after asserting that the run succeeded.
pub fn run_summarized(graph: &Path) -> (serde_json::Value, String) {
    let summary = graph.with_extension("json");
    let out = kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    (read_summary(&summary), text(&out))
}

/// The Python that has the reference MCAP readers: scripts/setup-python.sh creates the repo's
/// .venv and installs `mcap` and `mcap-ros2-support` the first time.
pub fn mcap_python() -> PathBuf {
    static PYTHON: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PYTHON
        .get_or_init(|| {
            let out = Command::new("bash")
                .arg(workspace_root().join("scripts/setup-python.sh"))
                .args(["mcap", "mcap-ros2-support"])
                .output()
                .expect("running scripts/setup-python.sh");
            assert!(out.status.success(), "setup-python.sh: {}", text(&out));
            workspace_root().join(".venv/bin/python")
        })
        .clone()
}

/// Reads a recording with scripts/read_mcap.py, which decodes every message with the
/// reference readers (`stream`: the non-seeking reader, for files without a summary).
pub fn read_mcap(path: &Path, stream: bool) -> serde_json::Value {
    let mut cmd = Command::new(mcap_python());
    cmd.arg(workspace_root().join("scripts/read_mcap.py"))
        .arg(path);
    if stream {
        cmd.arg("--stream");
    }
    let out = cmd.output().expect("running read_mcap.py");
    assert!(out.status.success(), "read_mcap.py: {}", text(&out));
    serde_json::from_slice(&out.stdout).expect("read_mcap.py prints JSON")
}

/// What the Python `script` (run with the MCAP readers, the recording as its argument) prints
/// about `recording`, as JSON.
pub fn script_report(script: &str, recording: &Path) -> serde_json::Value {
    let out = Command::new(mcap_python())
        .arg("-c")
        .arg(script)
        .arg(recording)
        .output()
        .expect("python runs");
    assert!(out.status.success(), "{}", text(&out));
    serde_json::from_slice(&out.stdout).expect("the script prints JSON")
}

/// Pid of a running node process of the workspace binary `name` whose node config file
/// contains `needle` (tests running at once tell their nodes apart this way).
pub fn node_pid_with_config(name: &str, needle: &str) -> Option<u32> {
    processes_with(&binary(name).display().to_string())
        .into_iter()
        .find(|pid| {
            let environ = std::fs::read(format!("/proc/{pid}/environ")).unwrap_or_default();
            String::from_utf8_lossy(&environ)
                .split('\0')
                .filter_map(|var| var.strip_prefix("KENNEL_NODE_CONFIG="))
                .any(|config| {
                    std::fs::read_to_string(config).is_ok_and(|text| text.contains(needle))
                })
        })
}

/// The run started by the `kennel` process `kennel_pid` (run ids begin with its pid in hex).
pub fn run_of(kennel_pid: u32) -> Option<String> {
    let prefix = format!("{kennel_pid:x}");
    std::fs::read_dir(std::env::temp_dir().join("kennel-runs"))
        .ok()?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .find(|id| id.starts_with(&prefix) && id.len() == prefix.len() + 4)
}

/// Live processes whose node config (`KENNEL_NODE_CONFIG`, the file the orchestrator hands
/// each node) satisfies `matches`.
fn live_node_processes(matches: impl Fn(&str) -> bool) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|entry| {
            let pid = entry.file_name().to_str()?.parse::<u32>().ok()?;
            let environ = std::fs::read(entry.path().join("environ")).ok()?;
            let found = String::from_utf8_lossy(&environ)
                .split('\0')
                .filter_map(|var| var.strip_prefix("KENNEL_NODE_CONFIG="))
                .any(&matches);
            (found && pid_alive(pid)).then_some(pid)
        })
        .collect()
}

/// Pids of the live processes of node `node` of run `run_id` (both controllers during a swap),
/// found by the config file the orchestrator handed them.
pub fn node_pids(run_id: &str, node: &str) -> Vec<u32> {
    let config = std::env::temp_dir()
        .join("kennel-runs")
        .join(run_id)
        .join(format!("{node}.toml"));
    let config = config.display().to_string();
    live_node_processes(|c| c == config)
}

/// Pid of a run's node (the first, should a swap have started a second).
pub fn node_pid(run_id: &str, node: &str) -> Option<u32> {
    node_pids(run_id, node).into_iter().next()
}

/// Pids of the live processes of any node of run `run_id`: every process the orchestrator
/// launched for the run has a node config file under the run's directory.
pub fn run_processes(run_id: &str) -> Vec<u32> {
    let dir = std::env::temp_dir().join("kennel-runs").join(run_id);
    let dir = format!("{}/", dir.display());
    live_node_processes(|c| c.starts_with(&dir))
}

/// The terrain evaluator as a graph node, at the controllers' 500 Hz: the piece of graph text
/// every test with a terrain-reading controller adds.
pub const TERRAIN_NODE: &str =
    "[[node]]\nname = \"terrain\"\nkind = \"terrain\"\nrate_hz = 500.0\n";

/// A lockstep graph of the whole stack on `robot` (the plant, the estimator and the controller
/// all model it): the plant at 1 kHz (more of its `[node.params]` given as TOML lines), the
/// estimator at 1 kHz, the controller at 500 Hz with `variant`, then `extra` (more controller
/// parameter tables and nodes).
pub fn stack_graph(
    duration_s: f64,
    seed: u64,
    robot: &str,
    plant_params: &str,
    variant: &str,
    extra: &str,
) -> String {
    format!(
        r#"clock = "lockstep"
duration_s = {duration_s}
seed = {seed}
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[node.params]
robot = "{robot}"
{plant_params}
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
[node.params]
robot = "{robot}"
[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
robot = "{robot}"
variant = "{variant}"
{extra}"#
    )
}
