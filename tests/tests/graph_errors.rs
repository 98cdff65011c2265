//! Every bad-graph case: a clear message naming the problem, a non-zero exit, and nothing left
//! running.

use kennel_tests::{Scratch, kennel, leftover_ipc_files, processes_with, run_processes, text};

const HEADER: &str =
    "clock = \"lockstep\"\nduration_s = 0.1\ntick_rate_hz = 100.0\nready_timeout_s = 2.0\n";

/// Runs the graph on a run id of its own and, once `kennel` has ended, checks that the run
/// left nothing behind: no process of any of its nodes, no shared-memory file.
fn run_graph(tag: &str, body: &str) -> (bool, String) {
    let scratch = Scratch::new(tag);
    let path = scratch.write("graph.toml", &format!("{HEADER}{body}"));
    let run_id = format!("ge-{tag}-{}", std::process::id());
    let out = kennel(&[
        "run",
        path.to_str().expect("utf-8 path"),
        "--run-id",
        &run_id,
    ]);
    let message = text(&out);
    let processes = run_processes(&run_id);
    assert!(
        processes.is_empty(),
        "{tag}: processes {processes:?} of the run left running:\n{message}"
    );
    let files = leftover_ipc_files(&run_id);
    assert!(
        files.is_empty(),
        "{tag}: files {files:?} of the run left behind:\n{message}"
    );
    (out.status.success(), message)
}

fn assert_fails_with(tag: &str, body: &str, needles: &[&str]) {
    let (ok, message) = run_graph(tag, body);
    assert!(!ok, "expected failure for {tag}, got success:\n{message}");
    for needle in needles {
        assert!(
            message.contains(needle),
            "{tag}: message lacks {needle:?}:\n{message}"
        );
    }
}

#[test]
fn unknown_kind() {
    assert_fails_with(
        "unknown-kind",
        "[[node]]\nname = \"x\"\nkind = \"teleporter\"\nrate_hz = 100.0\n",
        &["graph.toml", "unknown kind \"teleporter\"", "known kinds"],
    );
}

#[test]
fn missing_executable() {
    assert_fails_with(
        "missing-exe",
        "[[node]]\nname = \"x\"\ncommand = [\"/nonexistent/kennel-node\"]\nrate_hz = 100.0\n",
        &[
            "graph.toml",
            "executable \"/nonexistent/kennel-node\" not found",
        ],
    );
}

#[test]
fn duplicate_names() {
    let node = "[[node]]\nname = \"twin\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\n";
    assert_fails_with(
        "duplicate",
        &format!("{node}{node}"),
        &["duplicate node name \"twin\""],
    );
}

#[test]
fn zero_rate() {
    assert_fails_with(
        "zero-rate",
        "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = 0.0\n",
        &["rate_hz = 0", "must be positive"],
    );
}

#[test]
fn negative_rate() {
    assert_fails_with(
        "negative-rate",
        "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = -50.0\n",
        &["rate_hz = -50", "must be positive"],
    );
}

#[test]
fn rate_incompatible_with_the_plant() {
    assert_fails_with(
        "odd-rate",
        "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = 30.0\n",
        &[
            "node[0] (name = \"x\")",
            "rate_hz = 30",
            "must divide the plant's rate 100 Hz",
        ],
    );
}

/// An estimator left on the default A1 while the plant simulates paper B's robot runs on the
/// wrong leg kinematics without any error of its own: the graph check refuses it.
#[test]
fn a_node_modelling_another_robot_than_the_plant() {
    assert_fails_with(
        "robot-mismatch",
        "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n[node.params]\n\
         robot = \"paper-b\"\n[[node]]\nname = \"estimator\"\nkind = \"estimator\"\nrate_hz = 100.0\n",
        &[
            "graph.toml",
            "node[1] (name = \"estimator\")",
            "params.robot = \"a1\" but the plant \"plant\" simulates \"paper-b\"",
        ],
    );
}

/// Yaw is not observable at rest: an estimator told another start heading than the plant's
/// would track a turned world, so it is refused unless its prior covers the difference.
#[test]
fn an_estimator_started_at_another_heading_than_the_plant() {
    let graph = |plant_yaw: f64, filter_init: &str| {
        format!(
            "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n\
             [node.params]\nexpect_command = false\n[node.params.initial]\nyaw = {plant_yaw:?}\n\
             [[node]]\nname = \"estimator\"\nkind = \"estimator\"\nrate_hz = 100.0\n\
             [node.params.filter.init]\n{filter_init}\n"
        )
    };
    assert_fails_with(
        "heading-mismatch",
        &graph(0.5, "yaw = 0.0"),
        &[
            "graph.toml",
            "node[1] (name = \"estimator\"): params.filter.init.yaw = 0",
            "params.initial.yaw = 0.5",
            "init.yaw_std",
        ],
    );
    let scratch = Scratch::new("heading-check");
    for (name, plant_yaw, init) in [
        ("same.toml", 0.5, "yaw = 0.5"),
        ("told.toml", 0.5, "yaw_std = 0.2"),
        ("turn.toml", std::f64::consts::TAU + 0.5, "yaw = 0.5"),
    ] {
        let path = scratch.write(name, &format!("{HEADER}{}", graph(plant_yaw, init)));
        let out = kennel(&["check", path.to_str().expect("utf-8 path")]);
        assert!(out.status.success(), "{name}: {}", text(&out));
    }
}

#[test]
fn unknown_key_names_its_line() {
    assert_fails_with(
        "unknown-key",
        "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\nrate = 5\n",
        &["graph.toml", "unknown field `rate`", "line 9"],
    );
}

#[test]
fn node_that_never_becomes_ready_is_reported_and_reaped() {
    // A program that is not a kennel node: it never reports ready.
    let marker = "31.4159";
    let body = format!(
        "[[node]]\nname = \"sleeper\"\ncommand = [\"sleep\", \"{marker}\"]\nrate_hz = 100.0\n"
    );
    let (ok, message) = run_graph("never-ready", &body);
    assert!(!ok, "{message}");
    assert!(
        message.contains("sleeper")
            && message.contains("did not become ready within ready_timeout_s = 2"),
        "{message}"
    );
    assert!(
        processes_with(&format!("sleep {marker}")).is_empty(),
        "the sleeper was left running"
    );
}

/// The sibling launched before it (a program that would wait 27 s for nothing, deaf to
/// SIGTERM, so that only kennel's reaping ends it, not the SIGTERM its death sends its nodes)
/// is reaped with the run: `run_graph` finds no process of the run once `kennel` has ended.
#[test]
fn node_that_exits_early_is_reported_with_its_output() {
    let body = "[[node]]\nname = \"sibling\"\ncommand = [\"sh\", \"-c\", \"trap '' TERM; exec sleep 27.1828\"]\nrate_hz = 100.0\n\
                [[node]]\nname = \"quitter\"\ncommand = [\"sh\", \"-c\", \"sleep 0.3; echo bad sensor config >&2; exit 3\"]\nrate_hz = 100.0\n";
    let (ok, message) = run_graph("exits-early", body);
    assert!(!ok, "{message}");
    assert!(
        message.contains("node 'quitter' exited before becoming ready"),
        "{message}"
    );
    assert!(
        message.contains("exit status: 3") && message.contains("bad sensor config"),
        "{message}"
    );
}

#[test]
fn node_with_bad_parameters_names_the_parameter() {
    let body = "[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n[node.params]\nvariant = \"teleport\"\n";
    let (ok, message) = run_graph("bad-params", body);
    assert!(!ok, "{message}");
    assert!(
        message.contains("ctl") && message.contains("teleport") && message.contains("stand"),
        "{message}"
    );
}

/// `kennel check` builds every built-in node from its params with the node's own code: what a
/// node would refuse at its start is refused for the graph file, naming the node and the
/// field, before anything is launched. So is a swap to a variant that would not start.
#[test]
fn kennel_check_refuses_bad_node_parameters_naming_node_and_field() {
    let plant = "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n";
    let cases: [(&str, String, &[&str]); 19] = [
        (
            "plant-dt",
            format!("{plant}[node.params.physics]\ndt = 0.003\n"),
            &[
                "node[0] (name = \"plant\")",
                "params.physics.dt",
                "whole number of substeps",
            ],
        ),
        // The heading check ran first and printed a prior of -1 rad as its bound.
        (
            "estimator-negative-prior",
            format!(
                "{plant}[[node]]\nname = \"est\"\nkind = \"estimator\"\nrate_hz = 100.0\n\
                 [node.params.filter.init]\nyaw_std = -1.0\n"
            ),
            &[
                "node[1] (name = \"est\")",
                "init.yaw_std",
                "must be positive and finite",
            ],
        ),
        (
            "estimator-typo",
            format!(
                "{plant}[[node]]\nname = \"est\"\nkind = \"estimator\"\nrate_hz = 100.0\n\
                 [node.params.filter.gps]\ngate_chi = 3.0\n"
            ),
            &["node[1] (name = \"est\")", "unknown field `gate_chi`"],
        ),
        (
            "terrain-range",
            format!(
                "{plant}[[node]]\nname = \"ter\"\nkind = \"terrain\"\nrate_hz = 100.0\n\
                 [node.params.complexity]\nmomentum_window = 0\n"
            ),
            &["node[1] (name = \"ter\")", "momentum_window"],
        ),
        (
            "controller-range",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"zmp\"\n[node.params.zmp]\nmu = -0.5\n"
            ),
            &["node[1] (name = \"ctl\")", "params.zmp", "mu"],
        ),
        // A limit used as clamp(-x, x) panicked the controller at its first walking tick.
        (
            "vmc-negative-limit",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\n\
                 acc_limit = [-1.0, -1.0, -1.0]\n"
            ),
            &["params.vmc", "parameter `acc_limit`", "must be >= 0"],
        ),
        (
            "zmp-negative-limit",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"zmp\"\n[node.params.zmp]\npos_error_limit = -0.1\n"
            ),
            &["params.zmp", "parameter `pos_error_limit`", "must be >= 0"],
        ),
        // A NaN or negative height, inertia or gain passed the check, and the robot fell.
        (
            "vmc-nan-height",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\nbody_height = nan\n"
            ),
            &["params.vmc", "parameter `body_height`", "must be > 0"],
        ),
        (
            "vmc-negative-inertia",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\n\
                 inertia = [-1.0, -1.0, -1.0]\n"
            ),
            &["params.vmc", "parameter `inertia`", "must be > 0"],
        ),
        (
            "vmc-no-acceleration",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\nmax_accel = 0.0\n"
            ),
            &["params.vmc", "parameter `max_accel`", "must be > 0"],
        ),
        (
            "zmp-negative-gain",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"zmp\"\n[node.params.zmp]\nkp_height = -5.0\n"
            ),
            &["params.zmp", "parameter `kp_height`", "must be >= 0"],
        ),
        // A timing the gait can run but the robot cannot walk (0.8 s fell at 3.7 s).
        (
            "vmc-unwalkable-period",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\ngait_period = 0.8\n"
            ),
            &[
                "params.vmc",
                "parameter `gait_period`",
                "0.8 s is outside 0.25 .. 0.7 s",
            ],
        ),
        // The stand's table was not checked at all: a NaN gain made every command one the
        // plant rejects, and a pose past a joint stop pushed the legs into it; both fell.
        (
            "stand-nan-gain",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"stand\"\n[node.params.stand]\nkd = [8.0, nan, 15.0]\n"
            ),
            &["params.stand", "parameter `kd`", "must be finite"],
        ),
        (
            "stand-pose-past-a-stop",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"stand\"\n[node.params.stand]\npose = [0.0, 5.0, -1.6]\n"
            ),
            &[
                "params.stand",
                "parameter `pose`",
                "5 rad is outside joint",
                "thigh",
            ],
        ),
        (
            "stand-course",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"stand\"\n\
                 [node.params.course]\nwaypoints = [[0.0, 0.0], [1.0, 0.0]]\n"
            ),
            &["params.course", "stand holds a pose and follows no course"],
        ),
        // The graph's walk is held to what `kennel command` accepts.
        (
            "vmc-too-fast",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.vmc]\nyaw_rate = 50.0\n"
            ),
            &["params.vmc", "parameter `yaw_rate`", "within ±2 rad/s"],
        ),
        // Kennel's own: a graph-set instance stamped commands the plant ignored (a stall).
        (
            "controller-instance",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\ninstance = 3\n"
            ),
            &["params.instance", "set by kennel itself"],
        ),
        (
            "swap-target",
            format!(
                "{plant}[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                 [node.params]\nvariant = \"vmc\"\n[node.params.zmp]\nmu = -0.5\n\
                 [[swap]]\nnode = \"ctl\"\nto = \"zmp\"\nat_s = 0.05\nshadow_s = 0.01\n"
            ),
            &[
                "node[1] (name = \"ctl\")",
                "swap at 0.05 s to \"zmp\"",
                "params.zmp",
            ],
        ),
        (
            "recorder-level",
            format!(
                "{plant}[[node]]\nname = \"rec\"\nkind = \"recorder\"\nrate_hz = 100.0\n\
                 [node.params]\npath = \"run.mcap\"\ncompression_level = 40\n"
            ),
            &["node[1] (name = \"rec\")", "params.compression_level"],
        ),
    ];
    for (tag, body, needles) in cases {
        let scratch = Scratch::new(tag);
        // The swap needs a realtime clock; the others are checked the same in either.
        let header = HEADER.replace("lockstep", "realtime");
        let path = scratch.write("graph.toml", &format!("{header}{body}"));
        let out = kennel(&["check", path.to_str().expect("utf-8 path")]);
        let message = text(&out);
        assert!(!out.status.success(), "{tag}: accepted:\n{message}");
        for needle in needles.iter().chain(&["graph.toml"]) {
            assert!(
                message.contains(needle),
                "{tag}: lacks {needle:?}:\n{message}"
            );
        }
    }
}

#[test]
fn graph_without_a_clock() {
    let body = "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\n";
    let scratch = Scratch::new("no-clock");
    let path = scratch.write(
        "graph.toml",
        &format!("clock = \"lockstep\"\nduration_s = 1.0\n{body}"),
    );
    let out = kennel(&["run", path.to_str().expect("utf-8 path")]);
    assert!(!out.status.success());
    assert!(text(&out).contains("no clock"), "{}", text(&out));
}

/// A built-in node that needs a topic no node publishes is refused by `kennel check` (and so
/// before any run launches), naming the node, the topic and the kind to add, instead of
/// stalling at the first tick (lockstep) or running as something else (realtime).
#[test]
fn kennel_check_refuses_an_input_without_a_producer() {
    let node = |name: &str, kind: &str, params: &str| {
        format!("[[node]]\nname = \"{name}\"\nkind = \"{kind}\"\nrate_hz = 100.0\n{params}")
    };
    let plant = node("plant", "sim_plant", "");
    let estimator = node("est", "estimator", "");
    let controller = |variant: &str| {
        node(
            "ctl",
            "controller",
            &format!("[node.params]\nvariant = \"{variant}\"\n"),
        )
    };
    let cases: [(&str, String, &[&str]); 3] = [
        (
            "no-terrain",
            format!("{plant}{estimator}{}", controller("terrain-vmc")),
            &[
                "node[2] (name = \"ctl\", variant = \"terrain-vmc\")",
                "'terrain'",
                "kind \"terrain\"",
            ],
        ),
        (
            "no-estimator",
            format!("{plant}{}", controller("vmc")),
            &[
                "node[1] (name = \"ctl\"",
                "'estimate'",
                "kind \"estimator\"",
            ],
        ),
        (
            "no-controller",
            format!("{plant}{estimator}"),
            &[
                "node[0] (name = \"plant\")",
                "'joint_command'",
                "expect_command = false",
            ],
        ),
    ];
    for (tag, body, needles) in cases {
        let scratch = Scratch::new(tag);
        let path = scratch.write("graph.toml", &format!("{HEADER}{body}"));
        let out = kennel(&["check", path.to_str().expect("utf-8 path")]);
        let message = text(&out);
        assert!(!out.status.success(), "{tag}: accepted:\n{message}");
        for needle in needles
            .iter()
            .chain(&["graph.toml", "no node of the graph publishes"])
        {
            assert!(
                message.contains(needle),
                "{tag}: lacks {needle:?}:\n{message}"
            );
        }
        // In realtime nothing would stall, but the node would run as something else than the
        // graph says, so it is refused too; only the plant may run without a command (it
        // holds its safe damping until one comes).
        let realtime = scratch.write(
            "rt.toml",
            &format!("{}{body}", HEADER.replace("lockstep", "realtime")),
        );
        let out = kennel(&["check", realtime.to_str().expect("utf-8 path")]);
        let message = text(&out);
        if tag == "no-controller" {
            assert!(out.status.success(), "{tag} in realtime: {message}");
            continue;
        }
        assert!(
            !out.status.success(),
            "{tag} in realtime: accepted:\n{message}"
        );
        for needle in needles
            .iter()
            .chain(&["rt.toml", "in realtime it would run without it"])
        {
            assert!(
                message.contains(needle),
                "{tag} in realtime: lacks {needle:?}:\n{message}"
            );
        }
    }
    // A graph swap to a variant whose input nobody publishes is refused the same way, naming
    // the swap (the graph's own variant has all it reads).
    let scratch = Scratch::new("swap-to-terrain-vmc");
    let body = format!(
        "{}{plant}{estimator}{}[[swap]]\nnode = \"ctl\"\nto = \"terrain-vmc\"\nat_s = 0.05\nshadow_s = 0.01\n",
        HEADER.replace("lockstep", "realtime"),
        controller("vmc")
    );
    let path = scratch.write("graph.toml", &body);
    let out = kennel(&["check", path.to_str().expect("utf-8 path")]);
    let message = text(&out);
    assert!(!out.status.success(), "accepted:\n{message}");
    for needle in [
        "node[2] (name = \"ctl\", variant = \"vmc\"): its swap at 0.05 s to \"terrain-vmc\"",
        "'terrain'",
        "kind \"terrain\"",
    ] {
        assert!(message.contains(needle), "lacks {needle:?}:\n{message}");
    }
}

#[test]
fn a_lockstep_input_nobody_publishes_is_reported_as_a_stall() {
    // The IMU averager waits for sensor samples, but the graph has no plant.
    let body = format!(
        "stall_timeout_s = 1.0\n[[node]]\nname = \"imu\"\ncommand = [\"{}\"]\nrate_hz = 100.0\n",
        kennel_tests::example("imu_average").display()
    );
    let (ok, message) = run_graph("stall", &body);
    assert!(!ok, "{message}");
    assert!(
        message.contains("imu")
            && message.contains("'sensor'")
            && message.contains("lockstep stall"),
        "{message}"
    );
}

#[test]
fn restart_policies_are_checked() {
    let plant = "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\nrestart = { limit = 1 }\n";
    assert_fails_with(
        "restart-plant",
        plant,
        &["field restart", "the plant cannot be restarted"],
    );
    let lockstep = "[[node]]\nname = \"x\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\nrestart = { limit = 1 }\n";
    assert_fails_with("restart-lockstep", lockstep, &["field restart", "realtime"]);
}

/// The graphs the project ships are what users start from: each must pass `kennel check`
/// (its structure and every built-in node's parameters as the node builds them).
#[test]
fn every_shipped_graph_passes_kennel_check() {
    let dir = kennel_tests::workspace_root().join("graphs");
    let mut graphs: Vec<_> = std::fs::read_dir(&dir)
        .expect("graphs/")
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|ext| ext == "toml"))
        .collect();
    graphs.sort();
    assert!(graphs.len() >= 6, "{graphs:?}");
    for graph in &graphs {
        let out = kennel(&["check", graph.to_str().expect("utf-8 path")]);
        let message = text(&out);
        assert!(out.status.success(), "{}:\n{message}", graph.display());
        assert!(
            message.contains(": ok ("),
            "{}:\n{message}",
            graph.display()
        );
    }
}

/// `--record` or `--summary-json` pointed at the graph file would have replaced it with the
/// recording (a typo away from `--record g.mcap`): refused, and the file is left as it was.
#[test]
fn an_output_onto_the_graph_file_is_refused_and_the_graph_kept() {
    let scratch = Scratch::new("output-onto-graph");
    let body = "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n";
    let graph = format!("{HEADER}{body}");
    let path = scratch.write("graph.toml", &graph);
    let path = path.to_str().expect("utf-8 path");
    for flag in ["--record", "--summary-json"] {
        let out = kennel(&["run", path, flag, path]);
        assert!(!out.status.success(), "{flag}: {}", text(&out));
        assert!(
            text(&out).contains(&format!("{flag} {path}: that is the graph file being run")),
            "{}",
            text(&out)
        );
        assert_eq!(std::fs::read_to_string(path).expect("the graph"), graph);
    }
}

/// A graph's recorder node writes a file as `--record` does, so its `params.path` is held to
/// the same rules: not the graph file (`kennel check` and `kennel run` refuse it, naming the
/// node and the field), and not the file `--summary-json` writes. Before, `kennel check`
/// said ok, a run replaced the graph with the recording, and `--summary-json` onto the
/// recorder's file replaced the recording with the summary, both exiting 0.
#[test]
fn a_recorder_nodes_path_is_kept_from_the_graph_file_and_the_summary() {
    let scratch = Scratch::new("recorder-node-path");
    let graph_path = scratch.0.join("graph.toml");
    let recording = scratch.0.join("run.mcap");
    let body = |path: &std::path::Path| {
        format!(
            "{HEADER}[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n\
             [node.params]\nexpect_command = false\n\
             [[node]]\nname = \"rec\"\nkind = \"recorder\"\nrate_hz = 100.0\n\
             [node.params]\npath = \"{}\"\n",
            path.display()
        )
    };
    let onto_itself = body(&graph_path);
    std::fs::write(&graph_path, &onto_itself).expect("graph");
    let g = graph_path.to_str().expect("utf-8 path");
    for command in [vec!["check", g], vec!["run", g]] {
        let out = kennel(&command);
        let log = text(&out);
        assert!(!out.status.success(), "{command:?}: {log}");
        assert!(
            log.contains("node[1] (name = \"rec\"): field params.path")
                && log.contains("that is the graph file being run"),
            "{command:?}: {log}"
        );
        assert_eq!(
            std::fs::read_to_string(&graph_path).expect("graph"),
            onto_itself
        );
    }
    std::fs::write(&graph_path, body(&recording)).expect("graph");
    let out = kennel(&["run", g, "--record", recording.to_str().expect("utf-8")]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("--record") && text(&out).contains("node[1] (name = \"rec\")"),
        "{}",
        text(&out)
    );
    let out = kennel(&[
        "run",
        g,
        "--summary-json",
        recording.to_str().expect("utf-8"),
    ]);
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains("--summary-json")
            && log.contains("node[1] (name = \"rec\"): field params.path writes that file"),
        "{log}"
    );
    assert!(!recording.exists(), "nothing ran");
}

/// `--record` over an existing file that is not a recording (a graph, a typo away) is
/// refused naming the path, and the file is kept; an earlier recording is overwritten, as a
/// rerun expects. `--summary-json` over a recording or a graph is refused likewise. Before,
/// `kennel run --record graphs/stand.toml` replaced the repo's graph with a recording.
#[test]
fn an_output_over_a_file_of_another_kind_is_refused_and_the_file_kept() {
    let scratch = Scratch::new("output-over-other");
    let body = "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 100.0\n\
                [node.params]\nexpect_command = false\n";
    let path = scratch.write("graph.toml", &format!("{HEADER}{body}"));
    let g = path.to_str().expect("utf-8 path");
    let other = "clock = \"lockstep\"\n# someone's graph\n";
    let other_graph = scratch.write("stand.toml", other);
    let og = other_graph.to_str().expect("utf-8 path");
    let out = kennel(&["run", g, "--record", og]);
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains(&format!(
            "--record {og}: the file exists and is not an MCAP recording"
        )),
        "{log}"
    );
    assert_eq!(std::fs::read_to_string(&other_graph).expect("kept"), other);
    let out = kennel(&["run", g, "--summary-json", og]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("is not JSON"), "{}", text(&out));
    assert_eq!(std::fs::read_to_string(&other_graph).expect("kept"), other);
    // A rerun overwrites its own earlier outputs.
    let recording = scratch.0.join("run.mcap");
    let summary = scratch.0.join("summary.json");
    let args = [
        "run",
        g,
        "--record",
        recording.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ];
    for _ in 0..2 {
        let out = kennel(&args);
        assert!(out.status.success(), "{}", text(&out));
    }
    let out = kennel(&[
        "run",
        g,
        "--summary-json",
        recording.to_str().expect("utf-8"),
    ]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("is an MCAP recording"),
        "{}",
        text(&out)
    );
}

/// A negative or non-finite `--duration` is refused naming the flag and its value, by every
/// command that takes one, before anything runs. Before, accuracy, latency --graph and compare
/// called a negative one missing ("needs a bounded run"), and NaN blamed duration_s.
#[test]
fn a_bad_duration_flag_is_named_as_the_flag_by_every_command() {
    let scratch = Scratch::new("duration-flag");
    let out_dir = scratch.0.join("compare");
    let out_dir = out_dir.to_str().expect("utf-8");
    let stand = "graphs/stand.toml";
    for given in ["-1", "NaN", "inf"] {
        let duration = format!("--duration={given}");
        let commands: [Vec<&str>; 4] = [
            vec!["run", stand, &duration],
            vec!["accuracy", stand, &duration],
            vec!["latency", "--graph", stand, &duration],
            vec![
                "compare",
                stand,
                "--variants",
                "vmc",
                &duration,
                "--out",
                out_dir,
            ],
        ];
        for args in commands {
            let out = kennel(&args);
            let message = text(&out);
            assert!(!out.status.success(), "{args:?}: {message}");
            assert!(
                message.contains(&format!("--duration {given}: must be zero or positive")),
                "{args:?}: {message}"
            );
        }
    }
    assert!(!scratch.0.join("compare").exists(), "compare wrote nothing");
    // A 0 given to a command that needs a bounded run names the flag too, not the file.
    for args in [
        vec!["accuracy", stand, "--duration", "0"],
        vec!["latency", "--graph", stand, "--duration", "0"],
        vec![
            "compare",
            stand,
            "--variants",
            "vmc",
            "--duration",
            "0",
            "--out",
            out_dir,
        ],
    ] {
        let out = kennel(&args);
        let message = text(&out);
        assert!(!out.status.success(), "{args:?}: {message}");
        assert!(
            message.contains("--duration 0: ") && message.contains("needs a bounded run"),
            "{args:?}: {message}"
        );
    }
}

/// A controller's table of another variant is not read: the shipped regions graph run as zmp
/// walked zmp's default 0.4 m/s, not the 0.5 m/s of its `[node.params.vmc]`. `check` and `run`
/// say so (a note, not an error: such a table configures a variant `kennel swap` may switch to);
/// the graph's own variant and a graph swap's are not named.
#[test]
fn another_variants_table_is_noted_by_check() {
    let zmp = kennel(&[
        "check",
        "graphs/terrain-vmc-regions.toml",
        "--set",
        "controller.params.variant=zmp",
    ]);
    assert!(zmp.status.success(), "{}", text(&zmp));
    assert!(
        String::from_utf8_lossy(&zmp.stderr).contains(
            "note: node 'controller': params.vmc is not read by variant zmp (only by vmc and \
             terrain-vmc"
        ),
        "{}",
        text(&zmp)
    );
    let own = kennel(&["check", "graphs/terrain-vmc-regions.toml"]);
    assert!(own.status.success(), "{}", text(&own));
    assert!(!text(&own).contains("note:"), "{}", text(&own));
}

/// A stall timeout shorter than two heartbeats killed every healthy node of the run.
#[test]
fn a_stall_timeout_under_two_heartbeats_is_refused() {
    let out = kennel(&[
        "check",
        "graphs/trot-realtime.toml",
        "--set",
        "stall_timeout_s=0.15",
    ]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("stall_timeout_s = 0.15 s: must be at least twice heartbeat_s = 0.1 s"),
        "{}",
        text(&out)
    );
}
