//! `kennel command` on a running realtime graph: the controller takes the new gait period and
//! velocity while it walks (seen in its recorded diagnostics), a controller swapped in after
//! the command walks it too, and a command that cannot be done is refused with the reason.

use kennel_recorder::playback::Playback;
use kennel_tests::{
    Scratch, TERRAIN_NODE, binary, exclusive_cpu, kennel, send_signal, spawn_kennel,
    spawn_recorded, stack_graph, text, workspace_root,
};
use shared_types::{ControllerDiagnostics, topics};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Mean of `f` over the diagnostics of `instance` between `from` and `to` s of simulated time.
fn mean(
    d: &[ControllerDiagnostics],
    instance: u64,
    (from, to): (f64, f64),
    f: impl Fn(&ControllerDiagnostics) -> f64,
) -> f64 {
    let picked: Vec<f64> = d
        .iter()
        .filter(|d| d.controller_instance == instance)
        .filter(|d| (from..to).contains(&(d.header.sim_time_ns as f64 * 1e-9)))
        .map(f)
        .collect();
    assert!(
        !picked.is_empty(),
        "no diagnostics of {instance} in {from}..{to} s"
    );
    picked.iter().sum::<f64>() / picked.len() as f64
}

#[test]
fn a_running_controller_takes_a_new_gait_and_velocity_and_keeps_them_across_a_swap() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("command");
    let run_id = format!("command-{}", std::process::id());
    let graph = stack_graph(
        12.0,
        3,
        "a1",
        "",
        "vmc",
        // The terrain evaluator, for the terrain-vmc swapped in below.
        &format!("[node.params.vmc]\nvelocity = [0.4, 0.0]\n{TERRAIN_NODE}"),
    )
    .replace("clock = \"lockstep\"", "clock = \"realtime\"");
    let path = scratch.write("g.toml", &graph);
    let recording = scratch.0.join("run.mcap");
    let run = spawn_recorded(&path, &run_id, &recording);
    std::thread::sleep(Duration::from_secs(4));
    let good = kennel(&[
        "command",
        "--run-id",
        &run_id,
        "--gait-period",
        "0.35",
        "--velocity",
        "0.2,0",
    ]);
    let not_a_controller = kennel(&[
        "command",
        "--run-id",
        &run_id,
        "--node",
        "estimator",
        "--gait-period",
        "0.4",
    ]);
    std::thread::sleep(Duration::from_secs(3));
    let swap = kennel(&[
        "swap",
        "controller",
        "--to",
        "terrain-vmc",
        "--run-id",
        &run_id,
    ]);
    let out = run.wait_with_output().expect("kennel ends");
    assert!(out.status.success(), "{}", text(&out));
    assert!(good.status.success(), "{}", text(&good));
    assert!(
        text(&good).contains("gait period 0.35 s"),
        "{}",
        text(&good)
    );
    assert!(!not_a_controller.status.success());
    assert!(
        text(&not_a_controller).contains("not a controller"),
        "{}",
        text(&not_a_controller)
    );
    assert!(swap.status.success(), "{}", text(&swap));

    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let commands = playback.decode(topics::MOTION_COMMAND).expect("commands");
    // The operator's command, and the same again for the swapped-in controller.
    assert_eq!(commands.len(), 2, "{commands:?}");
    let d = playback
        .decode(topics::CONTROLLER_DIAGNOSTICS)
        .expect("diagnostics");
    let at = |d: &ControllerDiagnostics| d.header.sim_time_ns as f64 * 1e-9;
    let commanded_at = d
        .iter()
        .find(|d| (d.step_period - 0.35).abs() < 1e-9)
        .map(at)
        .expect("the controller never took the commanded period");
    let period = |d: &ControllerDiagnostics| d.step_period;
    let forward = |d: &ControllerDiagnostics| d.desired_momentum[0];
    let before = (2.0, commanded_at - 0.1);
    let after = (commanded_at + 1.5, commanded_at + 2.5);
    assert!((mean(&d, 1, before, period) - 0.45).abs() < 1e-9);
    assert!((mean(&d, 1, after, period) - 0.35).abs() < 1e-9);
    // The commanded velocity, ramped: half the momentum of 0.4 m/s.
    let ratio = mean(&d, 1, after, forward) / mean(&d, 1, before, forward);
    assert!((ratio - 0.5).abs() < 0.05, "momentum ratio {ratio}");
    // terrain-vmc shortens the commanded period by its complexity (small on flat ground, but
    // not 0: it reads the terrain evaluator's assessments) and keeps the commanded velocity.
    let end = at(d.last().expect("diagnostics"));
    let swapped = (end - 2.0, end);
    let swapped_period = mean(&d, 2, swapped, period);
    assert!(
        (0.28..0.35 - 1e-6).contains(&swapped_period),
        "{swapped_period}"
    );
    let swapped_ratio = mean(&d, 2, swapped, forward) / mean(&d, 1, before, forward);
    assert!(
        (swapped_ratio - 0.5).abs() < 0.1,
        "momentum ratio {swapped_ratio}"
    );
}

/// A command during a swap's shadow is walked at once by the controller that drives, and by
/// the one in shadow, which walks it on after the switch-over. Until 2026-12-25 it waited for
/// the shadow's end: with a 4 s shadow the robot walked the old speed 4 s longer.
#[test]
fn a_command_during_a_swap_shadow_is_walked_at_once() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("command-shadow");
    let run_id = format!("command-shadow-{}", std::process::id());
    let graph = stack_graph(
        12.0,
        3,
        "a1",
        "",
        "vmc",
        "[node.params.vmc]\nvelocity = [0.4, 0.0]\n[node.params.zmp]\nvelocity = [0.4, 0.0]\n",
    )
    .replace("clock = \"lockstep\"", "clock = \"realtime\"");
    let path = scratch.write("g.toml", &graph);
    let recording = scratch.0.join("run.mcap");
    let run = spawn_recorded(&path, &run_id, &recording);
    std::thread::sleep(Duration::from_secs(3));
    let swap = spawn_kennel(&[
        "swap",
        "controller",
        "--to",
        "zmp",
        "--run-id",
        &run_id,
        "--shadow-s",
        "4",
    ]);
    // Well inside the shadow: the new process starts in well under a second.
    std::thread::sleep(Duration::from_millis(1500));
    let slower = kennel(&["command", "--run-id", &run_id, "--velocity", "0.2,0"]);
    let swap = swap.wait_with_output().expect("kennel swap ends");
    let out = run.wait_with_output().expect("kennel ends");
    assert!(out.status.success(), "{}", text(&out));
    assert!(swap.status.success(), "{}", text(&swap));
    assert!(slower.status.success(), "{}", text(&slower));
    assert!(
        text(&slower).contains(" and "),
        "both processes: {}",
        text(&slower)
    );

    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let commands = playback.decode(topics::MOTION_COMMAND).expect("commands");
    let mut targets: Vec<u32> = commands.iter().map(|c| c.target).collect();
    targets.sort_unstable();
    targets.dedup();
    assert_eq!(
        targets.len(),
        2,
        "one command to each process: {commands:?}"
    );
    let d = playback
        .decode(topics::CONTROLLER_DIAGNOSTICS)
        .expect("diagnostics");
    let at = |d: &ControllerDiagnostics| d.header.sim_time_ns as f64 * 1e-9;
    let forward = |d: &ControllerDiagnostics| d.desired_momentum[0];
    let old_end = d
        .iter()
        .filter(|d| d.controller_instance == 1)
        .map(at)
        .fold(0.0, f64::max);
    let before = mean(&d, 1, (2.0, 3.0), forward);
    // The old controller slows down while it still drives: it was in charge for about 2.5 s
    // after the command, and its ramp is done well within that.
    let slowed_at = d
        .iter()
        .filter(|d| d.controller_instance == 1 && at(d) > 3.0)
        .find(|d| forward(d) < 0.9 * before)
        .map(at)
        .expect("the driving controller never took the command");
    assert!(
        slowed_at < old_end - 1.5,
        "slowed at {slowed_at} s, drove until {old_end} s"
    );
    let ratio = mean(&d, 1, (old_end - 1.0, old_end), forward) / before;
    assert!(
        (ratio - 0.5).abs() < 0.05,
        "old controller's momentum ratio {ratio}"
    );
    let end = at(d.last().expect("diagnostics"));
    let ratio = mean(&d, 2, (end - 2.0, end), forward) / before;
    assert!(
        (ratio - 0.5).abs() < 0.1,
        "new controller's momentum ratio {ratio}"
    );
}

#[test]
fn a_command_is_refused_in_lockstep_and_when_it_cannot_be_walked() {
    let _cpu = exclusive_cpu();
    // Checked before any run is asked: no run needed.
    let impossible = kennel(&["command", "--run-id", "nope", "--duty-factor", "1.5"]);
    assert!(!impossible.status.success());
    assert!(
        text(&impossible).contains("duty_factor"),
        "{}",
        text(&impossible)
    );
    let empty = kennel(&["command", "--run-id", "nope"]);
    assert!(!empty.status.success());
    assert!(
        text(&empty).contains("nothing to command"),
        "{}",
        text(&empty)
    );
    let missing = kennel(&["command", "--run-id", "no-such-run", "--gait-period", "0.4"]);
    assert!(
        text(&missing).contains("no run 'no-such-run'"),
        "{}",
        text(&missing)
    );

    let scratch = Scratch::new("command-lockstep");
    let run_id = format!("command-ls-{}", std::process::id());
    let path = scratch.write("g.toml", &stack_graph(0.0, 1, "a1", "", "vmc", ""));
    let mut run = Command::new(binary("kennel"))
        .args(["run", path.to_str().expect("utf-8"), "--run-id", &run_id])
        .current_dir(workspace_root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("kennel starts");
    std::thread::sleep(Duration::from_secs(2));
    let refused = kennel(&["command", "--run-id", &run_id, "--gait-period", "0.4"]);
    // SIGINT: the unbounded lockstep run stops in order.
    send_signal(run.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
    let status = run.wait().expect("kennel ends");
    assert!(status.success());
    assert!(!refused.status.success());
    assert!(text(&refused).contains("realtime"), "{}", text(&refused));
}

/// A run id that is not one is refused at once, before it names a directory: `..` used to
/// file the request in the runs' parent and wait 20 s for an answer that could not come.
#[test]
fn a_request_to_a_run_id_that_is_not_one_is_refused_at_once() {
    for id in ["..", ".", "a/b"] {
        for args in [
            vec!["command", "--run-id", id, "--velocity", "0.1,0"],
            vec!["swap", "controller", "--to", "zmp", "--run-id", id],
        ] {
            let out = kennel(&args);
            assert!(!out.status.success(), "{args:?}: {}", text(&out));
            assert!(
                text(&out).contains(&format!("invalid run id '{id}'")),
                "{args:?}: {}",
                text(&out)
            );
        }
    }
}
