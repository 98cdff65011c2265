//! A node killed with SIGKILL mid-run is detected, the plant goes safe, the node is restarted
//! per its policy, and the run completes.

use kennel_tests::{Scratch, binary, processes_with, read_summary, text};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid timespec; CLOCK_MONOTONIC exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Pid of the node whose config file is `<run dir>/<node>.toml` for a run started by us.
fn node_pid(node: &str, run_dirs_before: &[String]) -> Option<u32> {
    let root = std::env::temp_dir().join("kennel-runs");
    let runs: Vec<String> = std::fs::read_dir(&root)
        .ok()?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    let run = runs.into_iter().find(|r| !run_dirs_before.contains(r))?;
    let config = root.join(run).join(format!("{node}.toml"));
    let marker = format!("KENNEL_NODE_CONFIG={}", config.display());
    processes_with("").into_iter().find(|pid| {
        std::fs::read(format!("/proc/{pid}/environ")).is_ok_and(|env| {
            String::from_utf8_lossy(&env)
                .split('\0')
                .any(|v| v == marker)
        })
    })
}

#[test]
fn a_killed_controller_is_detected_restarted_and_the_run_completes() {
    let scratch = Scratch::new("supervision");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 3.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\nrestart = { limit = 2, backoff_s = 0.05 }\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let summary = scratch.0.join("s.json");
    let before: Vec<String> = std::fs::read_dir(std::env::temp_dir().join("kennel-runs"))
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    let child = Command::new(binary("kennel"))
        .args([
            "run",
            graph.to_str().expect("utf-8"),
            "--summary-json",
            summary.to_str().expect("utf-8"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("kennel run");
    let deadline = Instant::now() + Duration::from_secs(10);
    let pid = loop {
        if let Some(pid) = node_pid("controller", &before) {
            break pid;
        }
        assert!(Instant::now() < deadline, "controller never started");
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_millis(1000));
    let killed_ns = monotonic_ns();
    // SAFETY: SIGKILL to the controller process this test's run started.
    assert_eq!(unsafe { libc::kill(pid as i32, libc::SIGKILL) }, 0);
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    let detected_ns: u64 = log
        .lines()
        .find_map(|l| {
            l.split("detected at ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no detection line in:\n{log}"));
    let detection_ms = (detected_ns - killed_ns) as f64 * 1e-6;
    eprintln!("detection {detection_ms:.2} ms after SIGKILL");
    // kennel polls child exits every millisecond (three controller periods are 12 ms); the
    // bound here only rules out a broken detection path (heartbeats alone would take 100 ms
    // and more), not scheduling noise on a loaded machine. The figure is printed above.
    assert!(
        detection_ms < 500.0,
        "detected {detection_ms:.2} ms after the kill"
    );
    assert!(log.contains("restarted and running"), "{log}");
    let s = read_summary(&summary);
    let controller = &s["nodes"][1];
    assert_eq!(controller["restarts"], 1, "{controller}");
    assert_eq!(controller["final_state"], "stopped", "{controller}");
    let plant = &s["nodes"][0];
    assert!(
        plant["fault_events"].as_u64().expect("faults") >= 1,
        "the plant must have gone safe: {plant}"
    );
    assert_eq!(plant["final_state"], "stopped");
}
