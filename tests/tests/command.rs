//! `kennel command` on a running realtime graph: the controller takes the new gait period and
//! velocity while it walks (seen in its recorded diagnostics), a controller swapped in after
//! the command walks it too, and a command that cannot be done is refused with the reason.

use kennel_recorder::playback::Playback;
use kennel_tests::{
    Scratch, TERRAIN_NODE, binary, exclusive_cpu, kennel, send_signal, spawn_recorded, stack_graph,
    text, workspace_root,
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
