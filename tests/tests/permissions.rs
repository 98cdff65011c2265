//! A run's shared-memory resources are its user's alone, nothing of it listens on a network,
//! and a run belongs to one `kennel`: a second one on the same run id refuses and leaves the
//! first alone.

use kennel_tests::{
    Scratch, binary, example, leftover_ipc_files, node_pid, pid_alive, read_summary, run_of,
    send_signal, text,
};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Group and other permission bits.
const NOT_OWNER: u32 = 0o077;

fn runs_root() -> PathBuf {
    std::env::temp_dir().join("kennel-runs")
}

fn euid() -> u32 {
    // SAFETY: geteuid(2) cannot fail.
    unsafe { libc::geteuid() }
}

/// Children of `parent` (the node processes of a kennel).
fn children_of(parent: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
                // Fields after the command name: state, ppid, ...
                stat.rsplit(')')
                    .next()
                    .and_then(|rest| rest.split_whitespace().nth(1))
                    .is_some_and(|ppid| ppid == parent.to_string())
            })
        })
        .collect()
}

/// Socket inodes a process has open.
fn socket_inodes(pid: u32) -> Vec<u64> {
    let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) else {
        return Vec::new();
    };
    fds.flatten()
        .filter_map(|fd| std::fs::read_link(fd.path()).ok())
        .filter_map(|target| {
            target
                .to_str()?
                .strip_prefix("socket:[")?
                .strip_suffix(']')?
                .parse()
                .ok()
        })
        .collect()
}

/// Inodes of every IPv4 / IPv6 TCP, UDP and raw socket on the machine, with the table each
/// is in.
fn inet_socket_inodes() -> Vec<(u64, &'static str)> {
    let mut found = Vec::new();
    for table in [
        "tcp", "tcp6", "udp", "udp6", "udplite", "udplite6", "raw", "raw6",
    ] {
        let Ok(text) = std::fs::read_to_string(format!("/proc/net/{table}")) else {
            continue;
        };
        for line in text.lines().skip(1) {
            // sl local rem st tx:rx tr:tm retr uid timeout inode ...
            if let Some(inode) = line.split_whitespace().nth(9).and_then(|s| s.parse().ok()) {
                found.push((inode, table));
            }
        }
    }
    found
}

/// The directories under /tmp/iceoryx2 holding the run's files, up to the root, and the
/// run's own directory with what it holds.
fn run_dirs_and_files(run_id: &str, ipc_files: &[PathBuf]) -> Vec<PathBuf> {
    let mut paths = Vec::new();
    let iox_root = Path::new("/tmp/iceoryx2");
    for file in ipc_files {
        let mut dir = file.parent();
        while let Some(d) = dir {
            if !d.starts_with(iox_root) {
                break;
            }
            if !paths.contains(&d.to_path_buf()) {
                paths.push(d.to_path_buf());
            }
            dir = d.parent();
        }
    }
    let run_dir = runs_root().join(run_id);
    paths.push(run_dir.clone());
    if let Ok(entries) = std::fs::read_dir(&run_dir) {
        paths.extend(entries.flatten().map(|e| e.path()));
    }
    paths
}

fn wait_for(what: &str, timeout: Duration, mut found: impl FnMut() -> bool) {
    let deadline = Instant::now() + timeout;
    while !found() {
        assert!(Instant::now() < deadline, "{what}: timed out");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn sigint(child: &Child) {
    send_signal(child.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
}

#[test]
fn a_live_runs_files_are_owner_only_and_nothing_listens_on_a_network() {
    let scratch = Scratch::new("permissions");
    let graph = kennel_tests::workspace_root().join("graphs/stand.toml");
    let recording = scratch.0.join("r.mcap");
    let summary = scratch.0.join("s.json");
    // A file, not a pipe: nobody reads while the run goes on.
    let log_path = scratch.0.join("kennel.log");
    let log = std::fs::File::create(&log_path).expect("log file");
    let mut child = Command::new(binary("kennel"))
        .args([
            "run",
            graph.to_str().expect("utf-8"),
            "--duration",
            "0",
            "--record",
            recording.to_str().expect("utf-8"),
            "--summary-json",
            summary.to_str().expect("utf-8"),
        ])
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("kennel run");
    let mut run = None;
    wait_for("the run's nodes", Duration::from_secs(20), || {
        run = run_of(child.id()).filter(|id| {
            ["plant", "estimator", "controller", "recorder"]
                .iter()
                .all(|n| node_pid(id, n).is_some())
        });
        run.is_some()
    });
    let run_id = run.expect("run id");
    // Every service is created once the nodes connected and started stepping.
    std::thread::sleep(Duration::from_millis(800));

    let ipc_files = leftover_ipc_files(&run_id);
    let shm = ipc_files
        .iter()
        .filter(|p| p.starts_with("/dev/shm"))
        .count();
    assert!(
        shm > 0 && ipc_files.len() > shm,
        "expected the run's files in /dev/shm and /tmp/iceoryx2: {ipc_files:?}"
    );
    let mut checked = Vec::new();
    for path in ipc_files
        .iter()
        .cloned()
        .chain(run_dirs_and_files(&run_id, &ipc_files))
    {
        // A node may remove a file of its own meanwhile; the rest must be owner-only.
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let mode = meta.mode() & 0o7777;
        assert_eq!(meta.uid(), euid(), "{} is not ours", path.display());
        assert_eq!(
            mode & NOT_OWNER,
            0,
            "{} has mode {mode:o}: group or other may access it",
            path.display()
        );
        checked.push(format!("{mode:04o} {}", path.display()));
    }
    assert!(
        checked.iter().any(|c| c.contains(".global_mgmt")),
        "the management segment iceoryx2 makes 0666 was not among {checked:#?}"
    );
    eprintln!("checked {} paths:\n{}", checked.len(), checked.join("\n"));

    let mut pids = children_of(child.id());
    pids.push(child.id());
    assert!(pids.len() >= 5, "kennel and its four nodes: {pids:?}");
    let inet = inet_socket_inodes();
    for &pid in &pids {
        for inode in socket_inodes(pid) {
            if let Some((_, table)) = inet.iter().find(|(i, _)| *i == inode) {
                panic!("process {pid} of run {run_id} has a network socket (/proc/net/{table})");
            }
        }
    }

    sigint(&child);
    let status = child.wait().expect("kennel exits");
    let stderr = std::fs::read_to_string(&log_path).unwrap_or_default();
    assert!(status.success(), "kennel exited with {status}: {stderr}");
    assert!(leftover_ipc_files(&run_id).is_empty());
    assert!(
        read_summary(&summary)["nodes"]
            .as_array()
            .is_some_and(|n| n.len() == 4)
    );
}

/// A realtime graph of one user node (no plant needed): it steps at its rate without input.
fn realtime_graph(duration_s: f64) -> String {
    format!(
        "clock = \"realtime\"\nduration_s = {duration_s}\ntick_rate_hz = 100.0\n\
         [[node]]\nname = \"imu\"\ncommand = [\"{}\"]\nrate_hz = 50.0\n",
        example("imu_average").display()
    )
}

fn run_with_id(graph: &Path, run_id: &str, extra: &[&str]) -> Command {
    let mut cmd = Command::new(binary("kennel"));
    cmd.args(["run", graph.to_str().expect("utf-8"), "--run-id", run_id])
        .args(extra);
    cmd
}

#[test]
fn a_second_kennel_on_the_same_run_refuses_and_leaves_the_first_alone() {
    let scratch = Scratch::new("same-run");
    let run_id = format!("same-{}", std::process::id());
    let graph = scratch.write("g.toml", &realtime_graph(3.0));
    let summary = scratch.0.join("s.json");
    let first = run_with_id(
        &graph,
        &run_id,
        &["--summary-json", summary.to_str().expect("utf-8")],
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .expect("first kennel");
    wait_for("the first run's node", Duration::from_secs(20), || {
        node_pid(&run_id, "imu").is_some()
    });
    std::thread::sleep(Duration::from_millis(300));
    let before = leftover_ipc_files(&run_id);
    assert!(!before.is_empty(), "the first run has no files yet");
    let lock = runs_root().join(&run_id).join("owner.lock");
    let lock_mode = std::fs::metadata(&lock).expect("lock file").mode() & 0o7777;
    assert_eq!(lock_mode & NOT_OWNER, 0, "lock file mode {lock_mode:o}");

    let second = run_with_id(&graph, &run_id, &[])
        .output()
        .expect("second kennel");
    let log = text(&second);
    assert!(!second.status.success(), "the second kennel ran: {log}");
    assert!(
        log.contains(&format!("run '{run_id}'")) && log.contains(&format!("pid {}", first.id())),
        "the error names neither the run nor its holder: {log}"
    );
    assert!(!log.contains("cleaned resources"), "{log}");
    // Nothing of the first run was removed, and it is still running.
    let gone: Vec<&PathBuf> = before.iter().filter(|p| !p.exists()).collect();
    assert!(gone.is_empty(), "the second kennel removed {gone:?}");
    assert!(
        lock.exists(),
        "the second kennel removed the run's directory"
    );
    assert!(pid_alive(first.id()), "the first kennel died");

    let first = first.wait_with_output().expect("first kennel finishes");
    assert!(first.status.success(), "{}", text(&first));
    let s = read_summary(&summary);
    assert_eq!(s["run_id"], run_id.as_str());
    let node = &s["nodes"][0];
    assert_eq!(node["final_state"], "stopped", "{node}");
    // 3 s at 50 Hz: the run went on undisturbed to its end (a loaded machine starts it late).
    let steps = node["steps"].as_u64().expect("steps");
    assert!((90..=160).contains(&steps), "{steps} steps: {node}");
    assert!(leftover_ipc_files(&run_id).is_empty());

    // Once the owner is gone the id is free again.
    let short = scratch.write("short.toml", &realtime_graph(0.2));
    let again = run_with_id(&short, &run_id, &[]).output().expect("again");
    assert!(again.status.success(), "{}", text(&again));
}

#[test]
fn a_crashed_owner_frees_its_run_and_the_next_owner_cleans_it() {
    let scratch = Scratch::new("crashed-owner");
    let run_id = format!("crash-{}", std::process::id());
    let long = scratch.write("long.toml", &realtime_graph(60.0));
    let mut victim = run_with_id(&long, &run_id, &[])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("kennel");
    let mut node = None;
    wait_for("the victim's node", Duration::from_secs(20), || {
        node = node_pid(&run_id, "imu");
        node.is_some()
    });
    let node = node.expect("node pid");
    std::thread::sleep(Duration::from_millis(300));
    victim.kill().expect("kill kennel");
    victim.wait().expect("reap kennel");
    // The node may have gone with its parent already (it is told of the death by signal).
    let _ = send_signal(node, libc::SIGKILL);
    wait_for("the node's death", Duration::from_secs(5), || {
        !pid_alive(node)
    });
    assert!(!leftover_ipc_files(&run_id).is_empty());

    let short = scratch.write("short.toml", &realtime_graph(0.2));
    let out = run_with_id(&short, &run_id, &[]).output().expect("run");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains(&format!("cleaned resources left by crashed run {run_id}")),
        "{log}"
    );
    assert!(leftover_ipc_files(&run_id).is_empty());
}

#[test]
fn a_run_id_that_could_clash_with_another_runs_files_is_refused() {
    let scratch = Scratch::new("bad-run-id");
    let graph = scratch.write("g.toml", &realtime_graph(0.2));
    for bad in ["a_b", "../x", "", "x.y"] {
        let out = run_with_id(&graph, bad, &[]).output().expect("kennel");
        assert!(!out.status.success(), "run id '{bad}' was accepted");
        assert!(text(&out).contains("invalid run id"), "{}", text(&out));
    }
}
