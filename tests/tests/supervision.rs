//! A node killed with SIGKILL mid-run is detected, the plant goes safe, the node is restarted
//! per its policy, and the run completes.

use kennel_tests::{Scratch, binary, node_pid, read_summary, run_of, text};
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
        if let Some(pid) = run_of(child.id()).and_then(|run| node_pid(&run, "controller")) {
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
