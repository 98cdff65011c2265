//! Live controller swap in a realtime process graph: ten swaps round paper A's three
//! controllers, `vmc` -> `terrain-vmc` -> `zmp` -> `vmc` ..., while trotting (the graph's
//! `[[swap]]` schedule). Each swap launches a new controller
//! process that takes over the running one's gait phase, forces and velocity, runs in shadow,
//! and becomes the plant's command source at a tick boundary; the old process then stops. The
//! robot must keep trotting (judged from the ground truth), and the recording
//! (scripts/swap_report.py) must show every swap as an event, no more ticks without a command
//! around the switch-overs than a loaded machine's deadline misses put there by chance, and
//! torque steps at the switch-overs no larger than the gait's own.

use kennel_tests::{
    Scratch, TERRAIN_NODE, example, exclusive_cpu, kennel, leftover_ipc_files, mcap_python,
    node_pids, read_summary, run_recorded, script_report, send_signal, spawn_kennel, text,
    workspace_root,
};
use std::process::Command;
use std::time::Duration;

fn graph(swaps: usize) -> String {
    let mut g = format!(
        r#"clock = "realtime"
duration_s = {duration}
seed = 3
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
{TERRAIN_NODE}[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
variant = "vmc"
[node.params.vmc]
velocity = [0.4, 0.0]
[[node]]
name = "monitor"
command = ["{monitor}"]
rate_hz = 100.0
"#,
        duration = 3.0 + 0.8 * swaps as f64,
        monitor = example("truth_monitor").display()
    );
    for i in 0..swaps {
        let to = ["terrain-vmc", "zmp", "vmc"][i % 3];
        g += &format!(
            "[[swap]]\nnode = \"controller\"\nto = \"{to}\"\nat_s = {:.1}\n",
            2.0 + 0.8 * i as f64
        );
    }
    g
}

fn monitor_value(log: &str, key: &str) -> f64 {
    let line = log
        .lines()
        .find(|l| l.contains("truth distance="))
        .unwrap_or_else(|| panic!("no monitor line:\n{log}"));
    line.split(&format!("{key}="))
        .nth(1)
        .and_then(|v| v.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{key} in {line}"))
}

/// The smallest k with P(X <= k) >= p for X ~ Poisson(mean).
fn poisson_quantile(mean: f64, p: f64) -> u32 {
    let (mut k, mut term) = (0, (-mean).exp());
    let mut cumulative = term;
    while cumulative < p {
        k += 1;
        term *= mean / k as f64;
        cumulative += term;
    }
    k
}

#[test]
fn poisson_quantiles_are_the_textbook_ones() {
    assert_eq!(poisson_quantile(0.0, 0.999), 0);
    assert_eq!(poisson_quantile(0.25, 0.999), 3);
    assert_eq!(poisson_quantile(1.0, 0.999), 5);
    assert_eq!(poisson_quantile(3.0, 0.95), 6);
}

#[test]
fn ten_live_swaps_round_vmc_terrain_vmc_and_zmp_while_trotting() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap");
    let path = scratch.write("g.toml", &graph(10));
    let summary_path = scratch.0.join("summary.json");
    let recording = scratch.0.join("run.mcap");
    let out = kennel(&[
        "run",
        path.to_str().expect("utf-8"),
        "--summary-json",
        summary_path.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    let swaps: Vec<&str> = log.lines().filter(|l| l.contains("kennel: swap")).collect();
    for line in &swaps {
        eprintln!("{line}");
    }
    assert_eq!(swaps.len(), 10, "{log}");
    assert!(swaps[9].contains("(instance 11)"), "{}", swaps[9]);
    let distance = monitor_value(&log, "distance");
    let min_height = monitor_value(&log, "min_height");
    let (roll, pitch) = (
        monitor_value(&log, "max_roll"),
        monitor_value(&log, "max_pitch"),
    );
    eprintln!(
        "distance {distance:.2} m, min height {min_height:.3} m, roll {roll:.3}, pitch {pitch:.3}"
    );
    assert!(distance > 2.0, "kept trotting: {distance:.2} m");
    assert!(min_height > 0.6 * 0.28 && roll < 0.6 && pitch < 0.6);
    let report = Command::new(mcap_python())
        .arg(workspace_root().join("scripts/swap_report.py"))
        .arg(&recording)
        .output()
        .expect("swap_report.py runs");
    assert!(report.status.success(), "{}", text(&report));
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).expect("JSON");
    eprintln!("swap report: {report}");
    assert_eq!(report["activations"], 10, "every swap is in the recording");
    assert_eq!(
        report["switches"], 10,
        "the plant took each new controller's commands"
    );
    // Ticks without a command are realtime deadline misses on a loaded machine, and come in
    // bursts (one scheduling hiccup misses a few ticks in a row). A swap that dropped commands
    // would miss at (nearly) every one of the 10 switch-overs; a background miss lands in a
    // switch's window (±20 ticks) only as often as the windows' share of the run. So the
    // switches with a miss nearby may not exceed what that share predicts from the misses
    // elsewhere, at a false-alarm rate of 0.1 % (Poisson), and at least one.
    let count = |key: &str| {
        report[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key}: {report}"))
    };
    let switches_hit = count("switches_with_ticks_without_command");
    let background = count("ticks_without_command") - count("ticks_without_command_at_switches");
    let window_share = (count("ticks_near_switches") / count("ticks")).min(0.5);
    let expected = background * window_share / (1.0 - window_share);
    // One hiccup can land on one switch even when nothing misses elsewhere (seen once in CI:
    // a 9-tick gap at one of the 10 switches, no miss in the rest of the run); a swap that
    // drops commands does so at nearly every switch. So one switch is always allowed.
    let bound = poisson_quantile(expected, 0.999).max(1) as f64;
    assert!(
        switches_hit <= bound,
        "{switches_hit} switches with ticks without a command, at most {bound} expected from \
         the {background} misses elsewhere: {report}"
    );
    let at_switch = report["max_torque_step_at_switch"]
        .as_f64()
        .expect("number");
    let elsewhere = report["max_torque_step_elsewhere"]
        .as_f64()
        .expect("number");
    assert!(
        at_switch <= elsewhere,
        "torque step at a switch {at_switch:.2} N m > the gait's own {elsewhere:.2} N m"
    );
    let summary = read_summary(&summary_path);
    let nodes = summary["nodes"].as_array().expect("nodes");
    // Eleven controller processes ran; all but the last were stopped by their swap.
    let controllers: Vec<_> = nodes.iter().filter(|n| n["name"] == "controller").collect();
    assert_eq!(controllers.len(), 11);
    assert!(
        controllers.iter().all(|c| c["final_state"] == "stopped"),
        "{controllers:?}"
    );
    // Each row says which instance it was, and the table names them apart.
    let instances: Vec<u64> = controllers
        .iter()
        .map(|c| c["instance"].as_u64().expect("an instance"))
        .collect();
    assert_eq!(instances, (1..=11).collect::<Vec<u64>>());
    assert!(
        log.contains("\ncontroller#11 ") && log.contains("\ncontroller#1 "),
        "{log}"
    );
    assert_eq!(nodes[0]["instance"], serde_json::Value::Null, "the plant");
    // Eleven processes joining the run leave the other nodes' step loops allocation-free:
    // connecting to them is iceoryx2's work, counted apart (`ipc_allocations`).
    // The recorder's receiving loop too: it connects to every new controller's publishers.
    for name in ["plant", "estimator", "terrain", "recorder"] {
        let node = nodes.iter().find(|n| n["name"] == name).expect(name);
        assert_eq!(node["step_allocations"], 0, "{node}");
    }
}

#[test]
fn a_swap_in_a_lockstep_graph_is_refused_naming_the_field() {
    let scratch = Scratch::new("swap-lockstep");
    let text_graph = graph(1).replace("clock = \"realtime\"", "clock = \"lockstep\"");
    let path = scratch.write("g.toml", &text_graph);
    let out = kennel(&["check", path.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let log = text(&out);
    assert!(log.contains("swap[0]") && log.contains("realtime"), "{log}");
}

/// [`graph`] without swaps, without the terrain evaluator and the monitor, `duration_s` long:
/// only built-in nodes, so the graph is checked for producers (what an external node
/// publishes is not known) and terrain-vmc's input has none. The robot's survival across
/// swaps is ten_live_swaps' to show, with the monitor.
fn built_in_nodes_only(duration_s: u32) -> String {
    let graph = graph(0).replace("duration_s = 3", &format!("duration_s = {duration_s}"));
    let graph = graph
        .split("[[node]]\nname = \"monitor\"")
        .next()
        .expect("the graph")
        .replace(TERRAIN_NODE, "");
    assert!(!graph.contains("kind = \"terrain\"") && !graph.contains("command"));
    graph
}

/// `kennel swap` on a running graph: a good request is done and answered with its report; a
/// request for a variant that does not exist is refused with the controller's own error, one
/// for a variant whose input no node publishes (terrain-vmc in a graph without a terrain
/// evaluator) with the topic and the kind to add, and the run goes on with the old controller.
#[test]
fn kennel_swap_acts_on_a_running_graph_and_a_bad_request_leaves_it_running() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-cli");
    let run_id = format!("swapcli-{}", std::process::id());
    let path = scratch.write("g.toml", &built_in_nodes_only(8));
    let summary_path = scratch.0.join("summary.json");
    let run = spawn_kennel(&[
        "run",
        path.to_str().expect("utf-8"),
        "--run-id",
        &run_id,
        "--summary-json",
        summary_path.to_str().expect("utf-8"),
    ]);
    std::thread::sleep(Duration::from_secs(3));
    let unfed = kennel(&[
        "swap",
        "controller",
        "--to",
        "terrain-vmc",
        "--run-id",
        &run_id,
    ]);
    let good = kennel(&["swap", "controller", "--to", "zmp", "--run-id", &run_id]);
    let bad = kennel(&[
        "swap",
        "controller",
        "--to",
        "no-such-variant",
        "--run-id",
        &run_id,
    ]);
    let missing = kennel(&[
        "swap",
        "controller",
        "--to",
        "vmc",
        "--run-id",
        "no-such-run",
    ]);
    let out = run.wait_with_output().expect("kennel ends");
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(good.status.success(), "{}", text(&good));
    assert!(text(&good).contains("(instance 2)"), "{}", text(&good));
    assert!(!unfed.status.success(), "{}", text(&unfed));
    for needle in ["terrain-vmc", "'terrain'", "kind \"terrain\""] {
        assert!(text(&unfed).contains(needle), "{}", text(&unfed));
    }
    // Each refusal gives its reason, not only the input it refuses.
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("unknown variant `no-such-variant`"),
        "{}",
        text(&bad)
    );
    assert!(!missing.status.success());
    assert!(
        text(&missing).contains("no run 'no-such-run' on this machine"),
        "{}",
        text(&missing)
    );
    // The refused variant was checked before a process was launched for it: no controller
    // process started with it and died of its params.
    assert!(!log.contains("invalid parameters"), "{log}");
}

/// After the shadow the new controller walks its own gait: ten ticks after the old one's
/// diagnostics stop it leaves the old gait period for its own (docs/architecture.md, Live
/// controller swap, step 5). Activate, which switches every input selected by controller
/// instance to the new one, used to switch the new controller's own hand-over input too: it
/// then took over from itself every tick and kept the old period for good.
#[test]
fn after_a_swap_the_new_controller_walks_its_own_gait_period() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-period");
    let graph = r#"clock = "realtime"
duration_s = 4.0
seed = 2
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
variant = "vmc"
[node.params.vmc]
velocity = [0.3, 0.0]
gait_period = 0.45
[node.params.zmp]
velocity = [0.3, 0.0]
gait_period = 0.4
[[swap]]
node = "controller"
to = "zmp"
at_s = 1.5
"#;
    let path = scratch.write("g.toml", graph);
    let recording = scratch.0.join("run.mcap");
    run_recorded(&path, &recording);
    // The new controller's (instance 2) step period from 1 s after the swap's start: the
    // shadow (0.3 s) and the old process's stop are over by then.
    let script = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
periods, activations = [], []
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    topics = ["/kennel/controller_diagnostics", "/kennel/control"]
    for _, channel, msg, m in reader.iter_decoded_messages(topics=topics):
        if channel.topic == "/kennel/control":
            if m.command == 4:  # Activate
                activations.append(msg.log_time)
        elif m.controller_instance == 2 and msg.log_time >= 2_500_000_000:
            periods.append(m.step_period)
print(json.dumps({"n": len(periods), "min": min(periods), "max": max(periods),
                  "activations": activations}))
"#;
    let report = script_report(script, &recording);
    eprintln!("new controller's step period from 2.5 s: {report}");
    assert!(report["n"].as_u64().expect("n") > 500, "{report}");
    for key in ["min", "max"] {
        let period = report[key].as_f64().expect("period");
        assert!(
            (period - 0.4).abs() < 1e-9,
            "{key} step period {period}: {report}"
        );
    }
    // The switch-over is on the recording's timeline where it happened: after the swap's
    // start at 1.5 s and its 0.3 s shadow (it was at 0 until the recorder stamped it).
    let activations = report["activations"].as_array().expect("activations");
    assert_eq!(activations.len(), 1, "{report}");
    let at_s = activations[0].as_f64().expect("log time") * 1e-9;
    assert!((1.8..2.5).contains(&at_s), "Activate at {at_s} s: {report}");
}

/// The new controller dying in its shadow fails the swap, not the run: the request is answered
/// with the reason, the old controller walks on, and the run ends well. Before, the dead
/// process stayed in the run's list and the next check of the nodes ended the run with it.
#[test]
fn a_new_controller_that_dies_in_its_shadow_fails_the_swap_not_the_run() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-shadow-death");
    let run_id = format!("swapdeath-{}", std::process::id());
    let path = scratch.write("g.toml", &built_in_nodes_only(6));
    let recording = scratch.0.join("run.mcap");
    let run = spawn_kennel(&[
        "run",
        path.to_str().expect("utf-8"),
        "--run-id",
        &run_id,
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    std::thread::sleep(Duration::from_secs(2));
    let old = node_pids(&run_id, "controller");
    assert_eq!(old.len(), 1, "{old:?}");
    let swap = spawn_kennel(&[
        "swap",
        "controller",
        "--to",
        "zmp",
        "--shadow-s",
        "2.0",
        "--run-id",
        &run_id,
    ]);
    let deadline = std::time::Instant::now() + Duration::from_secs(5);
    let new = loop {
        if let Some(&pid) = node_pids(&run_id, "controller")
            .iter()
            .find(|p| !old.contains(p))
        {
            break pid;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no swapped-in controller"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    std::thread::sleep(Duration::from_millis(300));
    send_signal(new, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let answer = swap.wait_with_output().expect("kennel swap ends");
    std::thread::sleep(Duration::from_millis(500));
    let controllers = node_pids(&run_id, "controller");
    let out = run.wait_with_output().expect("kennel run ends");
    let log = text(&out);
    assert!(!answer.status.success(), "{}", text(&answer));
    assert!(
        text(&answer).contains("the new controller exited in its shadow"),
        "{}",
        text(&answer)
    );
    assert_eq!(controllers, old, "only the old controller runs on: {log}");
    assert!(out.status.success(), "{log}");
    assert!(log.contains("did not fall"), "{log}");
    // The plant was driven by the old controller (instance 1) to the end: every command of
    // the run's last 2 s is its.
    let playback = kennel_recorder::playback::Playback::read(recording.to_str().expect("utf-8"))
        .expect("recording");
    let commands = playback
        .decode(shared_types::topics::JOINT_COMMAND)
        .expect("joint commands");
    let late: Vec<u64> = commands
        .iter()
        .filter(|c| c.header.sim_time_ns >= 4_000_000_000)
        .map(|c| c.controller_instance)
        .collect();
    assert!(
        late.len() > 100,
        "{} commands in the last 2 s: {log}",
        late.len()
    );
    assert!(
        late.iter().all(|&i| i == 1),
        "commands of instances {:?} in the last 2 s: {log}",
        late.iter().collect::<std::collections::BTreeSet<_>>()
    );
}

/// Another node dying during a shadow gives the swap up and removes its new process; the
/// death is then handled as at any time (here the estimator's restart policy), and the run
/// walks on with its one controller. Before, the swap's error left the new process running
/// beside the old one until the run's end, and the next swap took over from it.
#[test]
fn a_node_that_dies_during_a_shadow_gives_the_swap_up_and_leaves_one_controller() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-other-death");
    let run_id = format!("swapother-{}", std::process::id());
    let graph = built_in_nodes_only(9).replace(
        "name = \"estimator\"\nkind = \"estimator\"\nrate_hz = 1000.0\n",
        "name = \"estimator\"\nkind = \"estimator\"\nrate_hz = 1000.0\n\
         restart = { limit = 1, backoff_s = 0.05 }\n",
    );
    assert!(graph.contains("restart ="), "{graph}");
    let path = scratch.write("g.toml", &graph);
    let run = spawn_kennel(&["run", path.to_str().expect("utf-8"), "--run-id", &run_id]);
    std::thread::sleep(Duration::from_secs(2));
    let old = node_pids(&run_id, "controller");
    assert_eq!(old.len(), 1, "{old:?}");
    let swap = spawn_kennel(&[
        "swap",
        "controller",
        "--to",
        "zmp",
        "--shadow-s",
        "4.0",
        "--run-id",
        &run_id,
    ]);
    let deadline = std::time::Instant::now() + Duration::from_secs(5);
    while node_pids(&run_id, "controller").len() < 2 {
        assert!(
            std::time::Instant::now() < deadline,
            "no swapped-in controller"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Well inside the shadow, past the new process's start (a loaded machine can take most of
    // a second for it).
    std::thread::sleep(Duration::from_millis(1500));
    let estimator = node_pids(&run_id, "estimator");
    assert_eq!(estimator.len(), 1, "{estimator:?}");
    send_signal(estimator[0], libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let answer = swap.wait_with_output().expect("kennel swap ends");
    std::thread::sleep(Duration::from_millis(500));
    let controllers = node_pids(&run_id, "controller");
    let out = run.wait_with_output().expect("kennel run ends");
    let log = text(&out);
    assert!(!answer.status.success(), "{}", text(&answer));
    assert!(
        text(&answer).contains("given up: node 'estimator' exited during its shadow"),
        "{}",
        text(&answer)
    );
    assert_eq!(controllers, old, "only the old controller runs on: {log}");
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("node 'estimator' restarted and running"),
        "{log}"
    );
    assert!(log.contains("did not fall"), "{log}");
}

/// A walking controller swapped in after a stand takes the robot over from it and walks. A
/// stand published no diagnostics, so the new process waited for them for good and sent no
/// command, and kennel stopped the stand: the robot fell with every swap reported done.
#[test]
fn a_walking_controller_swapped_in_after_a_stand_walks() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-from-stand");
    let run_id = format!("swapstand-{}", std::process::id());
    let graph = built_in_nodes_only(10)
        + "[[swap]]\nnode = \"controller\"\nto = \"stand\"\nat_s = 2.0\n\
           [[swap]]\nnode = \"controller\"\nto = \"zmp\"\nat_s = 5.0\n";
    let path = scratch.write("g.toml", &graph);
    let recording = scratch.0.join("run.mcap");
    let out = kennel(&[
        "run",
        path.to_str().expect("utf-8"),
        "--run-id",
        &run_id,
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("did not fall"), "{log}");
    let playback = kennel_recorder::playback::Playback::read(recording.to_str().expect("utf-8"))
        .expect("recording");
    let commands = playback
        .decode(shared_types::topics::JOINT_COMMAND)
        .expect("joint commands");
    let last = commands.last().expect("commands");
    assert_eq!(last.controller_instance, 3, "zmp drives at the end");
    let zmp_from = commands
        .iter()
        .find(|c| c.controller_instance == 3)
        .map(|c| c.header.sim_time_ns as f64 * 1e-9)
        .expect("zmp commanded");
    // It walked: the trunk moved on after zmp took over from the stand.
    let truth = playback
        .decode(shared_types::topics::GROUND_TRUTH)
        .expect("truth");
    let x_at = |t: f64| {
        truth
            .iter()
            .find(|g| g.header.sim_time_ns as f64 * 1e-9 >= t)
            .map_or(f64::NAN, |g| g.base_position[0])
    };
    let end = truth.last().expect("truth").header.sim_time_ns as f64 * 1e-9;
    let walked = x_at(end) - x_at(zmp_from + 0.5);
    assert!(
        walked > 0.3,
        "zmp walked {walked} m from {zmp_from} s to {end} s: {log}"
    );
}

/// A shadow is watched like the rest of the run: one longer than the run has left is refused
/// at once, and a Ctrl-C during one ends the run in order, with the swap abandoned and the
/// old controller still in charge. Before, the shadow's loop saw neither the run's end nor
/// the interrupt: a 30 s shadow held a 4 s run for 31.6 s, and the swap went through after it.
#[test]
fn a_swap_shadow_neither_outlasts_the_run_nor_holds_off_a_ctrl_c() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-shadow-end");
    let run_id = format!("swapend-{}", std::process::id());
    let path = scratch.write("g.toml", &built_in_nodes_only(8));
    let run = spawn_kennel(&["run", path.to_str().expect("utf-8"), "--run-id", &run_id]);
    std::thread::sleep(Duration::from_secs(2));
    let swap = |shadow_s: &str| {
        spawn_kennel(&[
            "swap",
            "controller",
            "--to",
            "zmp",
            "--shadow-s",
            shadow_s,
            "--run-id",
            &run_id,
        ])
    };
    let too_long = swap("30").wait_with_output().expect("kennel swap ends");
    assert!(!too_long.status.success(), "{}", text(&too_long));
    assert!(
        text(&too_long).contains("outlasts the run"),
        "{}",
        text(&too_long)
    );
    let interrupted = swap("4");
    std::thread::sleep(Duration::from_secs(1));
    send_signal(run.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
    let answer = interrupted.wait_with_output().expect("kennel swap ends");
    let out = run.wait_with_output().expect("kennel run ends");
    let log = text(&out);
    assert!(!answer.status.success(), "{}", text(&answer));
    assert!(
        text(&answer).contains("abandoned: the run was interrupted during its shadow"),
        "{}",
        text(&answer)
    );
    assert!(
        log.contains("abandoned: the run was interrupted during its shadow"),
        "{log}"
    );
    assert!(!log.contains("swap 'controller' -> zmp"), "{log}");
    assert!(out.status.success(), "{log}");
    assert!(log.contains(" ticks, interrupted, "), "{log}");
}

/// A swap the graph schedules is one the user asked for: a run that reaches its end before
/// the new controller has started and run its shadow did not do what its graph says, and
/// fails, naming the swap, with its summary printed and nothing left behind. Before, the swap
/// was abandoned with a line on stderr and the run exited 0. The shadow ends 1 ms before the
/// run does, so `kennel check` accepts it; no process starts in 1 ms.
#[test]
fn a_scheduled_swap_the_run_ends_before_fails_the_run() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-at-the-end");
    let run_id = format!("swaplate-{}", std::process::id());
    let graph = built_in_nodes_only(3)
        + "[[swap]]\nnode = \"controller\"\nto = \"zmp\"\nat_s = 2.7\nshadow_s = 0.299\n";
    let path = scratch.write("g.toml", &graph);
    let checked = kennel(&["check", path.to_str().expect("utf-8")]);
    assert!(checked.status.success(), "{}", text(&checked));
    let out = kennel(&["run", path.to_str().expect("utf-8"), "--run-id", &run_id]);
    let log = text(&out);
    assert_eq!(out.status.code(), Some(1), "{log}");
    assert!(
        log.contains("swap[0] of 'controller' to zmp at 2.7 s was abandoned")
            && log.contains("before the new controller had started and run its shadow"),
        "{log}"
    );
    assert!(log.contains("failed"), "the summary is printed: {log}");
    assert!(!log.contains("swap 'controller' -> zmp"), "{log}");
    // The failure is said once: not also as a requested swap's "abandoned" line.
    assert!(!log.contains("abandoned: the run ended"), "{log}");
    assert!(leftover_ipc_files(&run_id).is_empty(), "{log}");
}

/// A shadow no swap could have is refused, not a panic: `kennel swap` refuses it before it
/// files anything, and a request file with one (written by something else) is answered with
/// the reason while the run walks on and takes a good swap after it. Before, both the
/// command and (in a run without a deadline) the running kennel panicked on `--shadow-s 1e300`,
/// the run died and left its shared memory behind.
#[test]
fn an_unreasonable_shadow_is_refused_and_the_run_walks_on() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("swap-huge-shadow");
    let run_id = format!("swaphuge-{}", std::process::id());
    let path = scratch.write("g.toml", &built_in_nodes_only(8));
    // No deadline: the supervisor's refusal of a shadow that outlasts the run does not apply.
    let mut run = Interrupted(Some(spawn_kennel(&[
        "run",
        path.to_str().expect("utf-8"),
        "--duration",
        "0",
        "--run-id",
        &run_id,
    ])));
    std::thread::sleep(Duration::from_secs(2));
    let swap = |shadow_s: &str| {
        kennel(&[
            "swap",
            "controller",
            "--to",
            "zmp",
            "--shadow-s",
            shadow_s,
            "--run-id",
            &run_id,
        ])
    };
    let refused = swap("1e300");
    assert!(!refused.status.success(), "{}", text(&refused));
    assert!(
        text(&refused).contains("--shadow-s 1e300: must be >= 0 and at most 600 s"),
        "{}",
        text(&refused)
    );
    assert!(!text(&refused).contains("panicked"), "{}", text(&refused));
    // The same request filed by hand reaches the supervisor.
    let dir = std::env::temp_dir().join("kennel-runs").join(&run_id);
    let request = dir.join("swap-request-0-test.toml");
    std::fs::write(
        dir.join("swap-request-0-test.tmp"),
        "node = \"controller\"\nto = \"zmp\"\nshadow_s = 1e300\n",
    )
    .expect("writing a request");
    std::fs::rename(dir.join("swap-request-0-test.tmp"), &request).expect("filing it");
    let result = dir.join("swap-request-0-test.toml.result");
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let answer = loop {
        if let Ok(answer) = std::fs::read_to_string(&result) {
            break answer;
        }
        assert!(std::time::Instant::now() < deadline, "no answer");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(
        answer.starts_with("error: ") && answer.contains("at most 600 s"),
        "{answer}"
    );
    let good = swap("0.3");
    assert!(good.status.success(), "{}", text(&good));
    let out = run.end();
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(!log.contains("panicked"), "{log}");
    assert!(kennel_tests::leftover_ipc_files(&run_id).is_empty());
}

/// An unbounded run that is interrupted when the test is done with it, also when it fails.
struct Interrupted(Option<std::process::Child>);

impl Interrupted {
    fn end(&mut self) -> std::process::Output {
        let run = self.0.take().expect("a run");
        send_signal(run.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
        run.wait_with_output().expect("kennel run ends")
    }
}

impl Drop for Interrupted {
    fn drop(&mut self) {
        if self.0.is_some() {
            let _ = self.end();
        }
    }
}
