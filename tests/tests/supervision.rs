//! A node killed with SIGKILL mid-run is detected, the plant goes safe, the node is restarted
//! per its policy, and the run completes. A restarted estimator resumes from its
//! predecessor's last estimate, so the robot walks on.

use kennel_recorder::playback::Playback;
use kennel_tests::{
    Scratch, TERRAIN_NODE, exclusive_cpu, leftover_ipc_files, node_pid, pid_alive, read_mcap,
    read_summary, run_of, send_signal, spawn_kennel, text,
};
use shared_types::{Estimate, GroundTruth, TerrainAssessment, topics};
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
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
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
    send_signal(pid, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    let detected_ns: u64 = log
        .lines()
        .find_map(|l| {
            l.split("detected at ")
                .nth(1)?
                .split(" s into the run (")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no detection line in:\n{log}"));
    // The detection says when in the run it was too: about a second after the start (the
    // kill), before the run's 3 s end.
    let detected_run_s: f64 = log
        .lines()
        .find_map(|l| {
            l.split("detected at ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no run time in the detection line:\n{log}"));
    assert!(
        (0.5..3.0).contains(&detected_run_s),
        "detected {detected_run_s} s into the run:\n{log}"
    );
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
    // The printed table says so too, in its restarts column (the second to last).
    assert!(log.contains(" restarts "), "{log}");
    let row: Vec<&str> = log
        .lines()
        .find(|l| l.starts_with("controller "))
        .unwrap_or_else(|| panic!("no controller row: {log}"))
        .split_whitespace()
        .collect();
    assert_eq!(row[row.len() - 2], "1", "{row:?}");
    let plant = &s["nodes"][0];
    assert!(
        plant["fault_events"].as_u64().expect("faults") >= 1,
        "the plant must have gone safe: {plant}"
    );
    assert_eq!(plant["final_state"], "stopped");
}

/// Pid of `node` of the run of kennel `kennel_pid` other than `not`, waiting for it.
fn wait_node_pid(kennel_pid: u32, node: &str, not: Option<u32>) -> u32 {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(pid) = run_of(kennel_pid).and_then(|run| node_pid(&run, node))
            && Some(pid) != not
        {
            return pid;
        }
        assert!(Instant::now() < deadline, "{node} never (re)started");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for `node` of kennel's run, lets it run for `after`, and sends it `signal`: its pid.
fn signal_node(kennel_pid: u32, node: &str, after: Duration, signal: libc::c_int) -> u32 {
    let pid = wait_node_pid(kennel_pid, node, None);
    std::thread::sleep(after);
    send_signal(pid, signal).expect("a signal to a node of this test's run");
    pid
}

/// Every restartable kind in turn: the estimator, the terrain evaluator and the controller of
/// a walking stack are SIGKILLed one after the other; each is detected and restarted, and the
/// run completes. The plant is the robot: it cannot be restarted, and killing it ends the run
/// with an error naming it, every other process reaped.
#[test]
fn each_node_kind_killed_in_turn_is_restarted_and_a_killed_plant_ends_the_run() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("supervision-kinds");
    let restart = "restart = { limit = 2, backoff_s = 0.05 }";
    let graph = scratch.write(
        "g.toml",
        &format!(
            "clock = \"realtime\"\nduration_s = 5.0\n\
             [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
             [[node]]\nname = \"estimator\"\nkind = \"estimator\"\nrate_hz = 1000.0\n{restart}\n\
             {TERRAIN_NODE}{restart}\n\
             [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n{restart}\n\
             [node.params]\nvariant = \"terrain-vmc\"\n"
        ),
    );
    let summary = scratch.0.join("s.json");
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    for node in ["estimator", "terrain", "controller"] {
        let pid = signal_node(child.id(), node, Duration::from_millis(800), libc::SIGKILL);
        wait_node_pid(child.id(), node, Some(pid));
    }
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    for line in log.lines().filter(|l| l.contains("restarted and running")) {
        eprintln!("{line}");
    }
    let s = read_summary(&summary);
    for (i, node) in ["estimator", "terrain", "controller"].iter().enumerate() {
        let n = &s["nodes"][i + 1];
        assert_eq!(n["name"], *node);
        assert_eq!(n["restarts"], 1, "{n}");
        assert_eq!(n["final_state"], "stopped", "{n}");
        assert!(
            log.contains(&format!("node '{node}' restarted and running")),
            "{log}"
        );
    }
    assert!(s["nodes"][0]["fault_events"].as_u64().expect("faults") >= 1);

    // The plant: killed, the run ends with an error that names it, nothing is left running.
    let child = spawn_kennel(&["run", graph.to_str().expect("utf-8")]);
    let kennel_pid = child.id();
    let plant = wait_node_pid(kennel_pid, "plant", None);
    let others: Vec<u32> = ["estimator", "terrain", "controller"]
        .iter()
        .map(|n| wait_node_pid(kennel_pid, n, None))
        .collect();
    std::thread::sleep(Duration::from_millis(500));
    send_signal(plant, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(
        !out.status.success(),
        "a dead plant must end the run:\n{log}"
    );
    assert!(log.contains("node 'plant'"), "{log}");
    for pid in others {
        assert!(
            !std::path::Path::new(&format!("/proc/{pid}")).exists(),
            "pid {pid} survived the run"
        );
    }
}

fn roll(q: &[f64; 4]) -> f64 {
    let [w, x, y, z] = *q;
    (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y))
}

/// The shipped realtime trot: its estimator, then its controller, is SIGKILLed while the
/// robot walks. The restarted estimator takes the last estimate kennel kept, so the estimate
/// goes on without a jump (its error against the ground truth stays); the restarted controller takes over the last gait kennel kept, as
/// in a swap. The robot neither falls nor stops. (Cold, a restarted estimator took the
/// configured start point and jumped 2.3 m at the first GPS fix, and the controller's
/// footholds with it; a restarted controller stood up from the walking pose, legs mid-stride.
/// Either way the robot fell.)
#[test]
fn an_estimator_or_controller_killed_mid_walk_takes_over_and_the_robot_walks_on() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("supervision-resume");
    let recording = scratch.0.join("run.mcap");
    let graph = kennel_tests::workspace_root().join("graphs/trot-realtime.toml");
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--duration",
        "9",
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    // Walking by the first kill: the stand and the speed ramp take 1.5 s.
    for (node, after_ms) in [("estimator", 3500), ("controller", 2500)] {
        let pid = signal_node(
            child.id(),
            node,
            Duration::from_millis(after_ms),
            libc::SIGKILL,
        );
        wait_node_pid(child.id(), node, Some(pid));
    }
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    for said in [
        "node 'estimator' resumes from its last estimate",
        "estimator: resumed from the estimate of",
        "node 'controller' takes over its last gait",
        "controller: resumed the gait of instance 1",
    ] {
        assert!(log.contains(said), "no \"{said}\" in\n{log}");
    }

    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let estimates: Vec<Estimate> = playback.decode(topics::ESTIMATE).expect("estimates");
    let truth: Vec<GroundTruth> = playback.decode(topics::GROUND_TRUTH).expect("ground truth");
    let aligned: Vec<&Estimate> = estimates.iter().filter(|e| e.aligned == 1).collect();
    let at = |ns: u64| ns as f64 * 1e-9;
    // The restart shows as the largest gap in the estimates (a realtime restart: 0.1-0.2 s,
    // longer on a loaded machine).
    let (before, after) = aligned
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by(|a, b| {
            let gap = |(x, y): &(&Estimate, &Estimate)| y.header.sim_time_ns - x.header.sim_time_ns;
            gap(a).cmp(&gap(b))
        })
        .expect("estimates");
    let gap = at(after.header.sim_time_ns) - at(before.header.sim_time_ns);
    // Across it the estimate's error against the ground truth grows by a few centimetres
    // only, however long the gap (a cold start jumped 2.3 m). Judged against the truth, not
    // against v dt, which the trot's velocity swing over the gap moves by as much.
    let error = |e: &Estimate| {
        let t = truth
            .iter()
            .min_by_key(|g| g.header.sim_time_ns.abs_diff(e.header.sim_time_ns))
            .expect("ground truth");
        (0..3)
            .map(|k| (e.position[k] - t.base_position[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let error_before = error(before);
    let error_after = aligned
        .iter()
        .filter(|e| {
            let t = at(e.header.sim_time_ns) - at(after.header.sim_time_ns);
            (0.0..0.5).contains(&t)
        })
        .map(|e| error(e))
        .fold(0.0f64, f64::max);
    eprintln!(
        "restart gap {gap:.3} s, position error {error_before:.4} m before, at most \
         {error_after:.4} m in the 0.5 s after"
    );
    assert!(
        gap > 0.03,
        "no restart in the estimates: largest gap {gap} s"
    );
    assert!(
        error_after < error_before + 0.05,
        "the estimate jumped: its error grew from {error_before} m to {error_after} m"
    );

    // About 2.5 m in the 8 s after the stand; a fallen robot rolls in place.
    assert_walked_on(&playback, 0.2, 2.2);
}

/// Neither fell (trunk below `min_height` m or rolled past 0.3 rad) after the first second nor
/// stopped: walked at least `min_walked` m forward.
fn assert_walked_on(playback: &Playback, min_height: f64, min_walked: f64) {
    let truth: Vec<GroundTruth> = playback.decode(topics::GROUND_TRUTH).expect("ground truth");
    let walking: Vec<&GroundTruth> = truth
        .iter()
        .filter(|g| g.header.sim_time_ns as f64 * 1e-9 > 1.0)
        .collect();
    for g in &walking {
        let t = g.header.sim_time_ns as f64 * 1e-9;
        assert!(
            g.base_position[2] > min_height && roll(&g.base_orientation).abs() < 0.3,
            "the robot fell at {t:.3} s: height {:.3} m, roll {:.3} rad",
            g.base_position[2],
            roll(&g.base_orientation)
        );
    }
    let (first, last) = (walking.first().expect("ran"), walking.last().expect("ran"));
    let walked = last.base_position[0] - first.base_position[0];
    eprintln!("walked {walked:.2} m");
    assert!(walked > min_walked, "walked only {walked:.2} m");
}

/// The same for paper B's robot under sawbc: its controller, killed mid-walk, takes over the
/// last gait. (Cold, it stood up from the walking pose and tipped over: roll 0.48 rad 4 s later.)
#[test]
fn a_killed_sawbc_takes_over_its_gait_and_paper_bs_robot_walks_on() {
    // Paper B's robot stands 0.27 m high and walks 0.4 m/s: about 2 m in the 6 s after the
    // stand.
    killed_controller_walks_on("supervision-sawbc", "paper-b", "sawbc", 0.18, 1.5);
}

/// And for paper A's zmp baseline on the A1, which could not take over before 2026-12-20 and
/// started from a stand, mid-stride.
#[test]
fn a_killed_zmp_takes_over_its_gait_and_the_a1_walks_on() {
    killed_controller_walks_on("supervision-zmp", "a1", "zmp", 0.2, 1.5);
}

/// Runs `variant` on `robot` in realtime for 7 s, kills its controller 3.5 s after it started,
/// and asserts that the restarted process resumed the gait and the robot walked on.
fn killed_controller_walks_on(
    tag: &str,
    robot: &str,
    variant: &str,
    min_height: f64,
    min_walked: f64,
) {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new(tag);
    let recording = scratch.0.join("run.mcap");
    let graph = scratch.write(
        "g.toml",
        &format!(
            "clock = \"realtime\"\nduration_s = 7.0\n\
             [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
             [node.params]\nrobot = \"{robot}\"\n\
             [[node]]\nname = \"estimator\"\nkind = \"estimator\"\nrate_hz = 1000.0\n\
             [node.params]\nrobot = \"{robot}\"\n\
             {TERRAIN_NODE}\
             [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n\
             restart = {{ limit = 2, backoff_s = 0.05 }}\n\
             [node.params]\nvariant = \"{variant}\"\nrobot = \"{robot}\"\n"
        ),
    );
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    signal_node(
        child.id(),
        "controller",
        Duration::from_millis(3500),
        libc::SIGKILL,
    );
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("controller: resumed the gait of instance 1"),
        "{log}"
    );
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    assert_walked_on(&playback, min_height, min_walked);
}

/// kennel killed outright (SIGKILL, the OOM killer) cannot stop its nodes: the kernel sends
/// each SIGTERM, so none outlives it, and the recorder still finalizes its file. Before, the
/// nodes of an unbounded realtime run went on for good, the recording without its summary.
#[test]
fn the_nodes_end_when_kennel_is_killed_and_the_recording_is_finalized() {
    let scratch = Scratch::new("supervision-orphans");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 0.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let recording = scratch.0.join("run.mcap");
    let mut child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    let pids: Vec<u32> = ["plant", "controller", "recorder"]
        .iter()
        .map(|node| wait_node_pid(child.id(), node, None))
        .collect();
    std::thread::sleep(Duration::from_millis(1000));
    send_signal(child.id(), libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let _ = child.wait();
    let deadline = Instant::now() + Duration::from_secs(10);
    while pids.iter().any(|&pid| pid_alive(pid)) {
        assert!(
            Instant::now() < deadline,
            "nodes outlived kennel by 10 s: {:?}",
            pids.iter().filter(|&&p| pid_alive(p)).collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The seeking reader needs the summary section the recorder writes as it finishes.
    let decoded = read_mcap(&recording, false);
    let truth = &decoded["channels"]["/kennel/ground_truth"]["count"];
    eprintln!("ground-truth samples recorded: {truth}");
    assert!(truth.as_u64().expect("a count") > 100, "{decoded}");
    assert_eq!(decoded["errors"], serde_json::json!([]), "{decoded}");
}

/// After a swap the robot walks on controller instance 2. A node restarted then must follow
/// it: the restarted controller (it took over from instance 1, which is gone) resumes its own
/// gait, and the restarted terrain evaluator, whose input starts on instance 1, is told the
/// active one. Before, the controller waited for instance 1's diagnostics and never published
/// a command, and the evaluator never assessed again.
#[test]
fn after_a_swap_a_restarted_controller_and_terrain_node_follow_the_active_instance() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("supervision-after-swap");
    let recording = scratch.0.join("run.mcap");
    let graph = scratch.write(
        "g.toml",
        &format!(
            "clock = \"realtime\"\nduration_s = 8.0\n\
             [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
             [[node]]\nname = \"estimator\"\nkind = \"estimator\"\nrate_hz = 1000.0\n\
             {TERRAIN_NODE}restart = {{ limit = 2, backoff_s = 0.05 }}\n\
             [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n\
             restart = {{ limit = 2, backoff_s = 0.05 }}\n\
             [node.params]\nvariant = \"vmc\"\n\
             [node.params.vmc]\nvelocity = [0.3, 0.0]\n\
             [[swap]]\nnode = \"controller\"\nto = \"terrain-vmc\"\nat_s = 1.5\n"
        ),
    );
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    let first = wait_node_pid(child.id(), "controller", None);
    // The swap at 1.5 s and its shadow are over by 3 s.
    std::thread::sleep(Duration::from_millis(3000));
    let swapped_in = wait_node_pid(child.id(), "controller", Some(first));
    send_signal(swapped_in, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    wait_node_pid(child.id(), "controller", Some(swapped_in));
    std::thread::sleep(Duration::from_millis(1000));
    let terrain = wait_node_pid(child.id(), "terrain", None);
    send_signal(terrain, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    wait_node_pid(child.id(), "terrain", Some(terrain));
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("(instance 2)"), "no swap in\n{log}");
    assert!(
        log.contains("controller: resumed the gait of instance 2"),
        "{log}"
    );

    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let truth: Vec<GroundTruth> = playback.decode(topics::GROUND_TRUTH).expect("ground truth");
    // The last 2 s: the restarted controller drives the robot.
    let end = truth.last().expect("ground truth").header.sim_time_ns;
    let last: Vec<&GroundTruth> = truth
        .iter()
        .filter(|g| g.header.sim_time_ns + 2_000_000_000 >= end)
        .collect();
    let commanded = last
        .iter()
        .filter(|g| g.applied_command_seq != u64::MAX)
        .count();
    eprintln!(
        "{commanded} of {} ticks of the last 2 s commanded",
        last.len()
    );
    assert!(
        commanded * 10 >= last.len() * 9,
        "{commanded} of {}",
        last.len()
    );
    // The restarted evaluator goes on assessing gait cycles of the active controller.
    let assessments: Vec<TerrainAssessment> = playback.decode(topics::TERRAIN).expect("terrain");
    let cycles: std::collections::BTreeSet<u64> = assessments
        .iter()
        .filter(|a| a.header.sim_time_ns + 1_500_000_000 >= end)
        .map(|a| a.gait_cycle)
        .collect();
    eprintln!("gait cycles assessed in the last 1.5 s: {cycles:?}");
    assert!(cycles.len() >= 2, "{cycles:?}");
    assert_walked_on(&playback, 0.2, 1.5);
}

/// A node stuck in its step (here SIGSTOPped) is alive, so no exit shows it: it sends no more
/// heartbeats, and after `stall_timeout_s` kennel kills it, and its restart policy brings it
/// back. Before, nothing noticed it, and the robot's commands stopped for good.
#[test]
fn a_node_that_stops_sending_heartbeats_is_killed_and_restarted() {
    let scratch = Scratch::new("supervision-silent");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 4.0\nstall_timeout_s = 1.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\n\
         restart = { limit = 1, backoff_s = 0.05 }\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let summary = scratch.0.join("s.json");
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    let pid = signal_node(
        child.id(),
        "controller",
        Duration::from_millis(800),
        libc::SIGSTOP,
    );
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("node 'controller' sent no heartbeat for"),
        "{log}"
    );
    assert!(log.contains("restarted and running"), "{log}");
    let s = read_summary(&summary);
    assert_eq!(s["nodes"][1]["restarts"], 1, "{}", s["nodes"][1]);
    assert!(
        !pid_alive(pid),
        "the stopped controller {pid} is still there"
    );
}

/// A node that hangs right after its Start, before its first Running heartbeat, is killed for
/// the stall and restarted too. A node said Running only with its first heartbeat,
/// `heartbeat_s` after Connected, and kennel's stall check counted only Running and Finished
/// nodes: one stopped in that window kept reading `connected`, was never killed and its
/// restart policy never fired; the run ran on without it and ended with "node(s) controller
/// did not stop and were killed". Now a node says Running as it takes its Start, and every
/// started node that has not reported its end may not go silent for `stall_timeout_s`.
#[test]
fn a_node_that_hangs_right_after_its_start_is_killed_and_restarted() {
    let scratch = Scratch::new("supervision-silent-start");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 8.0\nheartbeat_s = 2.0\nstall_timeout_s = 4.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\n\
         restart = { limit = 1, backoff_s = 0.05 }\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let summary = scratch.0.join("s.json");
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    // Launch to Start takes a few hundred milliseconds: this lands well inside the 2 s before
    // the first heartbeat after Connected.
    let pid = signal_node(
        child.id(),
        "controller",
        Duration::from_millis(600),
        libc::SIGSTOP,
    );
    let stopped = Instant::now();
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    let silent_s: f64 = log
        .lines()
        .find_map(|l| {
            l.split("node 'controller' sent no heartbeat for ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("the stopped controller was not killed for the stall:\n{log}"));
    // Silent since its last heartbeat, at most one heartbeat_s before the SIGSTOP.
    assert!(
        (4.0..6.5).contains(&silent_s),
        "silent {silent_s} s:\n{log}"
    );
    assert!(log.contains("restarted and running"), "{log}");
    let s = read_summary(&summary);
    assert_eq!(s["nodes"][1]["restarts"], 1, "{}", s["nodes"][1]);
    assert_eq!(s["nodes"][1]["final_state"], "stopped", "{}", s["nodes"][1]);
    assert!(
        !pid_alive(pid),
        "the stopped controller {pid} is still there"
    );
    eprintln!(
        "run ended {:.1} s after the SIGSTOP",
        stopped.elapsed().as_secs_f64()
    );
}

/// A lockstep subscriber that stops draining (here the recorder, SIGSTOPped) holds its
/// producers back inside their publish. Before, iceoryx2 retried there for good: the
/// publishers saw neither Stop nor the stall, the run's error named a node that was only held
/// back (the controller's "waited 2.0 s for 'estimate'", or the blocked plant killed for its
/// silence), SIGTERM came through only as `InternalError` from iceoryx2's cut-short sleep, and
/// the teardown took 17 s. Now the blocked publish gives up with an error naming the topic
/// and the subscriber's node, the run's error names the recorder, and the run ends at once.
#[test]
fn a_lockstep_subscriber_that_stops_draining_is_named_and_the_run_ends_fast() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("supervision-undrained");
    let recording = scratch.0.join("r.mcap");
    let child = spawn_kennel(&[
        "run",
        "graphs/default.toml",
        "--duration",
        "60",
        "--set",
        "stall_timeout_s=2",
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    let pid = signal_node(
        child.id(),
        "recorder",
        Duration::from_millis(500),
        libc::SIGSTOP,
    );
    let stopped = Instant::now();
    let out = child.wait_with_output().expect("kennel finishes");
    let took = stopped.elapsed();
    let log = text(&out);
    assert_eq!(out.status.code(), Some(1), "{log}");
    let error = log
        .split("kennel: error: ")
        .nth(1)
        .unwrap_or_else(|| panic!("no error:\n{log}"));
    assert!(
        error.starts_with("node 'recorder'") || error.contains("subscriber node 'recorder'"),
        "the run's error does not name the recorder: {error}\n{log}"
    );
    assert!(
        log.contains("subscriber node 'recorder' has not drained its buffer for"),
        "{log}"
    );
    assert!(!log.contains("InternalError"), "{log}");
    // 2 s of stall timeout, the failures gathered, the rest stopped: not 3 s of stop grace
    // per held-back node.
    assert!(
        took < Duration::from_secs(6),
        "the run ended {:.1} s after the SIGSTOP:\n{log}",
        took.as_secs_f64()
    );
    assert!(!pid_alive(pid), "the stopped recorder {pid} is still there");
}

/// Without a restart policy the stalled node's kill ends the run, and the error says kennel
/// killed it and why. It said "exited while connecting (signal: 9)" when another node's
/// restart noticed the death, as if the node had died by itself.
#[test]
fn a_node_kennel_kills_for_a_stall_is_named_so_in_the_error() {
    let scratch = Scratch::new("supervision-stall-error");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 4.0\nstall_timeout_s = 1.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let child = spawn_kennel(&["run", graph.to_str().expect("utf-8")]);
    let pid = signal_node(
        child.id(),
        "controller",
        Duration::from_millis(800),
        libc::SIGSTOP,
    );
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert_eq!(out.status.code(), Some(1), "{log}");
    assert!(
        log.contains("node 'controller' was killed by kennel: it sent no heartbeat for"),
        "{log}"
    );
    assert!(
        !pid_alive(pid),
        "the stopped controller {pid} is still there"
    );
}

/// A run that fails still prints its per-node summary and writes `--summary-json`, with the
/// failure in it (`failed`, `error`) and how each node ended (the killed one `killed`), then
/// exits non-zero with the error; the recording is finished. Before, a failed run dropped its
/// summary: no table and no JSON, exactly when they are most useful.
#[test]
fn a_failed_run_still_prints_and_writes_its_summary() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("failed-summary");
    let graph = scratch.write(
        "g.toml",
        "clock = \"realtime\"\nduration_s = 20.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 250.0\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let summary = scratch.0.join("f.json");
    let recording = scratch.0.join("f.mcap");
    let child = spawn_kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    signal_node(
        child.id(),
        "controller",
        Duration::from_millis(1000),
        libc::SIGKILL,
    );
    let out = child.wait_with_output().expect("kennel finishes");
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    assert!(log.contains("kennel: error:"), "{log}");
    assert!(
        log.contains(" ticks, failed, "),
        "the table's first line: {log}"
    );
    assert!(log.contains("\ncontroller "), "the table's rows: {log}");
    let s = read_summary(&summary);
    assert_eq!(s["failed"], true, "{s}");
    assert!(
        s["error"]
            .as_str()
            .is_some_and(|e| e.contains("controller")),
        "{s}"
    );
    let controller = &s["nodes"][1];
    assert_eq!(controller["name"], "controller");
    assert_eq!(controller["final_state"], "killed", "{controller}");
    assert_eq!(s["nodes"][0]["final_state"], "stopped", "{s}");
    let recorded = Playback::read(recording.to_str().expect("utf-8")).expect("a finished file");
    assert!(
        !recorded.recording.is_empty(),
        "the recorder finished the file"
    );
}

/// A Ctrl-C in `kennel run`'s first milliseconds, before its supervisor was set up, killed
/// kennel (SIGINT's default action): a 0-byte summary, the run's directory and its first
/// iceoryx2 files were left behind. Now it ends the run in order at any moment.
#[test]
fn a_ctrl_c_in_the_first_milliseconds_ends_the_run_in_order() {
    let _cpu = exclusive_cpu();
    for delay_ms in [2, 10, 30, 80] {
        let scratch = Scratch::new(&format!("early-signal-{delay_ms}"));
        let run_id = format!("early{delay_ms}-{}", std::process::id());
        let recording = scratch.0.join("run.mcap");
        let summary = scratch.0.join("summary.json");
        let child = spawn_kennel(&[
            "run",
            "graphs/stand.toml",
            "--run-id",
            &run_id,
            "--record",
            recording.to_str().expect("utf-8"),
            "--summary-json",
            summary.to_str().expect("utf-8"),
        ]);
        std::thread::sleep(Duration::from_millis(delay_ms));
        send_signal(child.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
        // A signal before kennel's main (a loaded machine can take that long to start it)
        // still kills it, with nothing made yet: the run's files are what is judged.
        let out = child.wait_with_output().expect("kennel ends");
        eprintln!("{delay_ms} ms: {:?}", out.status);
        assert!(
            leftover_ipc_files(&run_id).is_empty(),
            "{delay_ms} ms: {:?}",
            leftover_ipc_files(&run_id)
        );
        let run_dir = std::env::temp_dir().join("kennel-runs").join(&run_id);
        assert!(
            !run_dir.exists(),
            "{delay_ms} ms: {} is left",
            run_dir.display()
        );
        // An empty file was all a killed kennel left of its summary.
        if summary.exists() {
            read_summary(&summary);
        }
    }
}
