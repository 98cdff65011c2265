//! Runs do not see each other, and a crashed run's shared memory is cleaned by the next one.

use kennel_tests::{
    Scratch, binary, example, leftover_ipc_files, node_pid, pid_alive, read_summary, run_of,
    send_signal, text,
};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A realtime graph of one user node (no plant needed): it steps at its rate without input.
fn realtime_graph(duration_s: f64) -> String {
    format!(
        "clock = \"realtime\"\nduration_s = {duration_s}\ntick_rate_hz = 100.0\n\
         [[node]]\nname = \"imu\"\ncommand = [\"{}\"]\nrate_hz = 50.0\n",
        example("imu_average").display()
    )
}

#[test]
fn two_runs_at_once_do_not_see_each_other() {
    let scratch = Scratch::new("two-runs");
    let graph = scratch.write("g.toml", &realtime_graph(1.0));
    let spawn = |summary: &str| {
        Command::new(binary("kennel"))
            .args([
                "run",
                graph.to_str().expect("utf-8"),
                "--summary-json",
                summary,
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn kennel")
    };
    let a_path = scratch.0.join("a.json");
    let b_path = scratch.0.join("b.json");
    let a = spawn(a_path.to_str().expect("utf-8"));
    let b = spawn(b_path.to_str().expect("utf-8"));
    let a = a.wait_with_output().expect("run a");
    let b = b.wait_with_output().expect("run b");
    assert!(a.status.success(), "{}", text(&a));
    assert!(b.status.success(), "{}", text(&b));
    let (a, b) = (read_summary(&a_path), read_summary(&b_path));
    assert_ne!(a["run_id"], b["run_id"]);
    for s in [&a, &b] {
        // Each run's node saw only its own orchestrator: it ran about a second (20 to 55 steps
        // at 50 Hz: a loaded machine starts it late) and stopped.
        let node = &s["nodes"][0];
        assert_eq!(node["final_state"], "stopped", "{s}");
        let steps = node["steps"].as_u64().expect("steps");
        assert!(
            (20..=55).contains(&steps),
            "realtime 50 Hz for 1 s took {steps} steps"
        );
        assert!(leftover_ipc_files(s["run_id"].as_str().expect("id")).is_empty());
    }
}

#[test]
fn a_crashed_run_is_cleaned_by_the_next_run() {
    let scratch = Scratch::new("crash");
    let long = scratch.write("long.toml", &realtime_graph(60.0));
    let mut victim = Command::new(binary("kennel"))
        .args(["run", long.to_str().expect("utf-8")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn kennel");
    // Wait until its node runs, then kill the orchestrator and its node as a crash would.
    let deadline = Instant::now() + Duration::from_secs(20);
    let (run_id, node) = loop {
        if let Some(id) = run_of(victim.id())
            && let Some(pid) = node_pid(&id, "imu")
        {
            std::thread::sleep(Duration::from_millis(300));
            break (id, pid);
        }
        assert!(Instant::now() < deadline, "the run did not start");
        std::thread::sleep(Duration::from_millis(50));
    };
    // Kill the orchestrator and its node as a crash would.
    victim.kill().expect("kill kennel");
    victim.wait().expect("reap kennel");
    // The node may have gone with its parent already (it is told of the death by signal).
    let _ = send_signal(node, libc::SIGKILL);
    while pid_alive(node) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        !leftover_ipc_files(&run_id).is_empty(),
        "a SIGKILLed run should leave files to clean"
    );

    let short = scratch.write("short.toml", &realtime_graph(0.2));
    let out = Command::new(binary("kennel"))
        .args(["run", short.to_str().expect("utf-8")])
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains(&format!("cleaned resources left by crashed run {run_id}")),
        "{}",
        text(&out)
    );
    assert!(
        leftover_ipc_files(&run_id).is_empty(),
        "left: {:?}",
        leftover_ipc_files(&run_id)
    );
}

#[test]
fn ctrl_c_stops_an_unbounded_lockstep_run_in_order_and_cleanly() {
    let scratch = Scratch::new("ctrl-c");
    let graph = kennel_tests::workspace_root().join("graphs/stand.toml");
    let summary = scratch.0.join("s.json");
    let mut child = Command::new(binary("kennel"))
        .args([
            "run",
            graph.to_str().expect("utf-8"),
            "--duration",
            "0",
            "--summary-json",
            summary.to_str().expect("utf-8"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("kennel run");
    let deadline = Instant::now() + Duration::from_secs(20);
    while run_of(child.id())
        .and_then(|run| node_pid(&run, "controller"))
        .is_none()
    {
        assert!(Instant::now() < deadline, "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(500));
    send_signal(child.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
    let status = child.wait().expect("kennel exits");
    assert!(status.success(), "kennel exited with {status}");
    let s = read_summary(&summary);
    for node in s["nodes"].as_array().expect("nodes") {
        // Stopped by its Stop command: not failed, not killed after the grace period.
        assert_eq!(node["final_state"], "stopped", "{node}");
        assert_eq!(node["exit_code"], 0, "{node}");
        assert!(node["steps"].as_u64().expect("steps") > 0, "{node}");
    }
    assert!(leftover_ipc_files(s["run_id"].as_str().expect("id")).is_empty());
}
