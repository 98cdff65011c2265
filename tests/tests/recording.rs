//! Recording a run into MCAP: the file is read back with the reference Python readers
//! (`mcap`, `mcap-ros2-support`), every message of every channel decodes, and in lockstep the
//! counts match the rates and the duration exactly. A recorder stopped by SIGINT finalizes the
//! file; one killed with SIGKILL leaves its complete chunks readable.

use kennel_tests::{
    Scratch, binary, kennel, mcap_python, node_pid_with_config, read_mcap, read_summary,
    run_recorded, script_report, send_signal, text, workspace_root,
};
use serde_json::Value;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const TICK_NS: u64 = 1_000_000;

/// The graph of these tests: the plant at 1 kHz and the stand controller at 500 Hz (own file,
/// so the default graph can change without changing the expected counts).
fn graph(scratch: &Scratch, clock: &str) -> String {
    let text = format!(
        "name = \"recording-test\"\nclock = \"{clock}\"\nduration_s = 1.0\nseed = 1\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n\
         [node.params]\nvariant = \"stand\"\n"
    );
    let path = scratch.write("graph.toml", &text);
    path.to_str().expect("utf-8").to_string()
}

fn count(channels: &Value, topic: &str) -> u64 {
    channels[topic]["count"]
        .as_u64()
        .unwrap_or_else(|| panic!("no channel {topic} in {channels}"))
}

/// A topic recorded without a gap from tick 0: `count` samples every `period_ns`, the last
/// at `(count - 1) * period_ns`.
fn assert_contiguous(channels: &Value, topic: &str, period_ns: u64) -> u64 {
    let n = count(channels, topic);
    assert!(n > 0, "{topic}: no messages");
    assert_eq!(channels[topic]["first"], 0, "{topic}");
    let last = channels[topic]["last"].as_u64().expect("last");
    assert_eq!(
        last,
        (n - 1) * period_ns,
        "{topic}: {n} messages end at {last} ns"
    );
    n
}

fn spawn_kennel(args: &[&str]) -> Child {
    Command::new(binary("kennel"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn kennel")
}

fn wait_for_size(path: &Path, bytes: u64, kennel: &mut Child) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(path).map_or(0, |m| m.len()) < bytes {
        assert!(
            kennel.try_wait().expect("poll kennel").is_none(),
            "kennel exited before the recording grew"
        );
        assert!(Instant::now() < deadline, "the recording did not grow");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn wait_with_timeout(mut child: Child, timeout: Duration) -> std::process::Output {
    let deadline = Instant::now() + timeout;
    while child.try_wait().expect("poll").is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("kennel did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("kennel output")
}

#[test]
fn a_lockstep_recording_decodes_and_its_counts_match_the_rates_exactly() {
    let scratch = Scratch::new("record-lockstep");
    let mcap = scratch.0.join("run.mcap");
    let summary = scratch.0.join("summary.json");
    let graph = graph(&scratch, "lockstep");
    let out = kennel(&[
        "run",
        &graph,
        "--duration",
        "1",
        "--record",
        mcap.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], Value::Array(vec![]), "decode errors: {rec}");
    let ch = &rec["channels"];
    // Plant at 1 kHz, controller at 500 Hz, 1 s of simulated time.
    for topic in [
        "/kennel/sensor",
        "/kennel/ground_truth",
        "/imu",
        "/joint_states",
        "/ground_truth/joint_states",
        "/ground_truth/odom",
        "/ground_truth/rpy",
        "/tf",
        "/foot_force/FR",
        "/foot_force/FL",
        "/foot_force/RR",
        "/foot_force/RL",
    ] {
        assert_eq!(assert_contiguous(ch, topic, TICK_NS), 1000, "{topic}");
    }
    // The stand publishes its diagnostics with each command (standing, no gait).
    for topic in ["/kennel/joint_command", "/kennel/controller_diagnostics"] {
        assert_eq!(assert_contiguous(ch, topic, 2 * TICK_NS), 500, "{topic}");
    }
    // No estimator or terrain evaluator in this graph: channels, no messages.
    for topic in ["/kennel/estimate", "/kennel/terrain", "/odom", "/rpy"] {
        assert_eq!(count(ch, topic), 0, "{topic}");
    }
    assert!(count(ch, "/kennel/node_status") >= 3, "{ch}");
    assert!(count(ch, "/kennel/control") >= 1, "{ch}");
    assert_eq!(
        ch["/kennel/sensor"]["schema"],
        "kennel_msgs/msg/SensorSample"
    );
    assert_eq!(ch["/tf"]["schema"], "tf2_msgs/msg/TFMessage");
    assert_eq!(count(ch, "/tf_static"), 1, "the feet, once");
    // The URDF, once, for a viewer's URDF layer (read_mcap.py parses it as one).
    assert_eq!(count(ch, "/robot_description"), 1, "{ch}");
    assert_eq!(ch["/robot_description"]["schema"], "std_msgs/msg/String");
    assert_eq!(
        ch["/robot_description"]["first"], ch["/kennel/ground_truth"]["first"],
        "written at the first ground-truth sample"
    );
    // The contact forces drawn in 3D at every tenth tick.
    assert_eq!(count(ch, "/foot_forces"), 100);

    // The transform tree puts every foot where the plant had it: chained from `world` through
    // the trunk and each leg's joints (scripts/tf_feet.py, as a URDF viewer chains them).
    let tf = script_json("tf_feet.py", &mcap);
    assert_eq!(tf["compared"], 1000, "{tf}");
    let error = tf["max_foot_error_m"].as_f64().expect("number");
    assert!(error < 1e-9, "feet {error} m from the ground truth: {tf}");
    assert_eq!(
        tf["static_frames"],
        serde_json::json!(["FL_foot", "FR_foot", "RL_foot", "RR_foot"])
    );
    for leg in ["FR", "FL", "RR", "RL"] {
        for link in ["hip", "thigh", "calf"] {
            let frame = format!("{leg}_{link}");
            let frames = tf["frames"].as_array().expect("frames");
            assert!(frames.iter().any(|f| *f == *frame), "{frame}: {tf}");
        }
    }

    let meta = &rec["metadata"];
    assert_eq!(meta["kennel.run"]["clock"], "lockstep");
    assert_eq!(meta["kennel.run"]["seed"], "1");
    assert_eq!(meta["kennel.run"]["ticks"], "1000");
    assert!(meta["kennel.run"]["kennel_version"].is_string());
    // The tests run in the checkout the recorder was built from (scripts/test.sh builds
    // first), so it names its commit; a clean tree's exactly (as in CI's fresh clone).
    let git = |args: &[&str]| {
        let out = Command::new("git").args(args).output().expect("git");
        assert!(out.status.success(), "git {args:?}");
        String::from_utf8(out.stdout)
            .expect("utf-8")
            .trim()
            .to_string()
    };
    let head = git(&["rev-parse", "HEAD"]);
    let clean = git(&["status", "--porcelain", "--untracked-files=no"]).is_empty();
    let commit = meta["kennel.run"]["kennel_commit"]
        .as_str()
        .expect("kennel_commit");
    if clean {
        assert_eq!(commit, head, "a clean checkout's build");
    } else {
        assert!(
            commit == head || commit == format!("{head}-dirty"),
            "kennel_commit {commit} is not HEAD {head}"
        );
    }
    assert!(meta["kennel.graph"]["node.plant"].is_string(), "{meta}");
    assert_eq!(meta["kennel.seeds"]["run"], "1");
    assert_eq!(meta["kennel.recording"]["complete"], "true", "{meta}");
    assert_eq!(meta["kennel.recording"]["received.sensor"], "1000");
    // It ran its planned length, and the file holds every tick of it.
    assert_eq!(meta["kennel.recording"]["ticks_recorded"], "1000", "{meta}");
    assert_eq!(meta["kennel.recording"]["ended_early"], "false", "{meta}");
    let attachments = rec["attachments"].to_string();
    assert!(
        attachments.contains("graph.toml") && attachments.contains("a1.urdf"),
        "{attachments}"
    );

    // The recorder is a node of the run: stopped cleanly, after recording every tick.
    let summary = read_summary(&summary);
    let recorder = summary["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["name"] == "recorder")
        .expect("recorder in the summary");
    assert_eq!(recorder["final_state"], "stopped", "{summary}");
    assert_eq!(recorder["steps"], 1000);
    assert_eq!(recorder["fault_events"], 0);
    // Its receiving loop hands samples to the writer thread without allocating; the writer's
    // encoding and compression are not the loop's.
    assert_eq!(recorder["step_allocations"], 0, "{recorder}");
    // Its loop time is its passes that moved samples, measured like every node's.
    let ns = |key: &str| recorder[key].as_u64().expect(key);
    assert!(
        0 < ns("loop_p50_ns") && ns("loop_p50_ns") <= ns("loop_p99_ns"),
        "{recorder}"
    );
    assert!(ns("loop_p99_ns") <= ns("loop_max_ns"), "{recorder}");
}

/// The terrain, drawn once as a mesh on `/terrain`, is the ground the plant walked on: under
/// a robot standing on rough ground 5 m along the course, the mesh's height (interpolated as
/// a viewer draws it) is the plant's `terrain_height` there. Level ground gets no mesh. A
/// push is drawn on `/push` while it acts.
#[test]
fn the_terrain_mesh_is_the_plant_s_ground_and_a_push_an_arrow() {
    let scratch = Scratch::new("record-terrain");
    let graph = scratch.write(
        "rugged.toml",
        "name = \"terrain-test\"\nclock = \"lockstep\"\nduration_s = 1.0\nseed = 1\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
         [node.params.terrain]\nscenario = \"random-rugged\"\nseed = 3\n\
         [node.params.initial]\nx = 5.0\ny = 0.4\n\
         [[node.params.pushes]]\nstart = 0.3\nduration = 0.1\nforce = [0.0, 30.0, 0.0]\n\
         [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n\
         [node.params]\nvariant = \"stand\"\n",
    );
    let mcap = scratch.0.join("run.mcap");
    run_recorded(&graph, &mcap);
    let mesh = script_json("terrain_marker.py", &mcap);
    assert_eq!(mesh["terrain_messages"], 1, "{mesh}");
    // A triangle list in the world frame, one colour per point.
    assert_eq!(mesh["type"], 11, "{mesh}");
    assert_eq!(mesh["frame_id"], "world", "{mesh}");
    assert_eq!(mesh["points"], mesh["colors"], "{mesh}");
    // random-rugged has no end: 12 m of it from the robot's start at 5 m, and a metre before
    // the origin and after; 1.5 m either side of the start's 0.4 m and of y = 0.
    let range = |key: &str| {
        let r = mesh[key].as_array().expect("range");
        [r[0].as_f64().expect("min"), r[1].as_f64().expect("max")]
    };
    let [x_min, x_max] = range("x_range");
    assert!(
        (x_min + 1.0).abs() < 1e-9 && (x_max - 18.0).abs() < 1e-9,
        "{mesh}"
    );
    let [y_min, y_max] = range("y_range");
    assert!(
        (y_min + 1.5).abs() < 1e-9 && (y_max - 1.9).abs() < 1e-9,
        "{mesh}"
    );
    let z = |k: usize| mesh["z_range"][k].as_f64().expect("z");
    assert!(z(1) - z(0) > 0.03, "rough, not level: {mesh}");
    assert_eq!(mesh["compared"], 100, "{mesh}");
    let error = mesh["max_height_error_m"].as_f64().expect("number");
    assert!(
        error < 1e-3,
        "the mesh is {error} m off the plant's ground: {mesh}"
    );

    // The push, as an arrow at each of its 100 ticks and one delete after it; every marker
    // decodes with the reference reader.
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], Value::Array(vec![]), "decode errors: {rec}");
    assert_eq!(count(&rec["channels"], "/push"), 101, "{rec}");

    // The plain recording graph is level and unpushed: no mesh, no arrow.
    let rec = read_mcap(&record_level(&scratch), false);
    assert!(rec["channels"]["/terrain"].is_null(), "{rec}");
    assert_eq!(count(&rec["channels"], "/push"), 0, "{rec}");
}

/// Every topic the shipped Foxglove layout names is a channel of a recording of the full stack
/// (plant on paper A's course with a push, estimator, terrain evaluator, terrain-vmc), and
/// every field it plots resolves to a number in a decoded message: a renamed field or topic
/// breaks this test, not a user's layout.
#[test]
fn the_foxglove_layout_names_only_topics_and_fields_a_recording_has() {
    let scratch = Scratch::new("record-layout");
    let node = |name: &str, kind: &str, rate: &str| {
        format!("[[node]]\nname = \"{name}\"\nkind = \"{kind}\"\nrate_hz = {rate}\n")
    };
    let graph = scratch.write(
        "stack.toml",
        &format!(
            "name = \"layout-test\"\nclock = \"lockstep\"\nduration_s = 2.0\nseed = 1\n\
             {}[node.params.terrain]\nscenario = \"paper-a-regions\"\n\
             [[node.params.pushes]]\nstart = 1.0\nduration = 0.1\nforce = [0.0, 30.0, 0.0]\n\
             {}[node.params.filter.init]\nlevel_ground = true\n{}{}\
             [node.params]\nvariant = \"terrain-vmc\"\n",
            node("plant", "sim_plant", "1000.0"),
            node("estimator", "estimator", "1000.0"),
            node("terrain", "terrain", "500.0"),
            node("controller", "controller", "500.0"),
        ),
    );
    let mcap = scratch.0.join("run.mcap");
    run_recorded(&graph, &mcap);
    let out = Command::new(mcap_python())
        .arg(workspace_root().join("scripts/layout_paths.py"))
        .arg(workspace_root().join("docs/foxglove-layout.json"))
        .arg(&mcap)
        .output()
        .expect("layout_paths.py runs");
    assert!(out.status.success(), "{}", text(&out));
    let checked: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(checked["missing"], Value::Array(vec![]), "{checked}");
    // The layout does name what it is for (the check would pass on an empty one).
    let names = |key: &str| checked[key].as_array().map_or(0, Vec::len);
    assert!(names("topics") >= 7 && names("paths") >= 20, "{checked}");
}

fn record_level(scratch: &Scratch) -> std::path::PathBuf {
    let mcap = scratch.0.join("level.mcap");
    run_recorded(Path::new(&graph(scratch, "lockstep")), &mcap);
    mcap
}

/// What `scripts/<script>` prints about the recording `mcap`, run with the reference readers.
fn script_json(script: &str, mcap: &Path) -> Value {
    let out = Command::new(mcap_python())
        .arg(workspace_root().join("scripts").join(script))
        .arg(mcap)
        .output()
        .unwrap_or_else(|e| panic!("{script} does not run: {e}"));
    assert!(out.status.success(), "{}", text(&out));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn kennel_inspect_shows_topics_counts_rates_duration_and_metadata() {
    let scratch = Scratch::new("record-inspect");
    let mcap = scratch.0.join("run.mcap");
    let graph = graph(&scratch, "lockstep");
    let out = kennel(&[
        "run",
        &graph,
        "--duration",
        "0.5",
        "--seed",
        "42",
        "--record",
        mcap.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let out = kennel(&["inspect", mcap.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", text(&out));
    let report = text(&out);
    assert!(report.contains("duration 0.500 s"), "{report}");
    let line = |topic: &str| {
        report
            .lines()
            .find(|l| l.starts_with(&format!("{topic} ")))
            .unwrap_or_else(|| panic!("no line for {topic}:\n{report}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        line("/kennel/sensor")[1..],
        ["kennel_msgs/msg/SensorSample", "500", "1000.0"]
    );
    assert_eq!(line("/kennel/joint_command")[2..], ["250", "500.0"]);
    assert_eq!(line("/tf")[2..], ["500", "1000.0"]);
    // Written once: a count, and no rate.
    assert_eq!(line("/tf_static")[2..], ["1", "–"]);
    assert!(
        report.contains("ticks: 500 recorded of 500 planned\n"),
        "{report}"
    );
    for needle in [
        "metadata kennel.run:",
        "  seed = 42",
        "  clock = lockstep",
        "metadata kennel.recording:",
        "  complete = true",
        "attachment a1.urdf",
    ] {
        assert!(report.contains(needle), "lacks {needle:?}:\n{report}");
    }
    assert!(!report.contains("incomplete"), "{report}");

    // `--seed` and `--duration` are in the recorded graph, so running the attached file
    // reproduces this run, and its source says they changed the file.
    let meta = &read_mcap(&mcap, false)["metadata"];
    let recorded = &meta["kennel.graph"];
    assert_eq!(recorded["seed"], "42", "{recorded}");
    assert_eq!(recorded["duration_s"], "0.5", "{recorded}");
    assert_eq!(
        recorded["source"],
        format!("{graph} with --duration 0.5 --seed 42").as_str(),
        "{recorded}"
    );
    let attached = attached_graph(&mcap);
    assert_eq!(attached["seed"], 42, "{attached}");
    assert_eq!(attached["duration_s"], 0.5, "{attached}");
    assert_eq!(attached["name"], "recording-test", "the rest kept");

    // The same file with one chunk not as written (its CRC changed) is damaged: said, and
    // exit 1; a file cut short by a killed recorder is not (exit 0, the test below).
    let script = r#"
import json, sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    print(json.dumps({"chunk": make_reader(f).get_summary().chunk_indexes[0].chunk_start_offset}))
"#;
    let chunk = script_report(script, &mcap)["chunk"]
        .as_u64()
        .expect("offset") as usize;
    let mut bytes = std::fs::read(&mcap).expect("the recording");
    // After the chunk's opcode, length and three u64 fields: its records' CRC.
    bytes[chunk + 1 + 8 + 24] ^= 0x01;
    let damaged = scratch.0.join("damaged.mcap");
    std::fs::write(&damaged, &bytes).expect("write");
    let out = kennel(&["inspect", damaged.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let report = text(&out);
    assert!(
        report.contains("damaged file: Chunk CRC failed")
            && report.contains("damaged.mcap: damaged")
            && report.contains("chunks in the file, not all intact"),
        "{report}"
    );
}

/// The graph file attached to a recording, parsed (as JSON).
fn attached_graph(mcap: &Path) -> Value {
    let script = "import sys, json, tomllib\n\
                  from mcap.reader import make_reader\n\
                  with open(sys.argv[1], 'rb') as f:\n\
                  \x20   a = [a for a in make_reader(f).iter_attachments()\n\
                  \x20        if a.media_type == 'application/toml']\n\
                  print(json.dumps(tomllib.loads(a[0].data.decode())))\n";
    kennel_tests::script_report(script, mcap)
}

/// Records a lockstep run of `duration` s (0: unbounded) and stops it with SIGINT, as Ctrl-C
/// would, once the file has grown; the run must end cleanly. Returns the recording's path (in
/// the scratch directory, kept while it lives).
fn record_until_ctrl_c(tag: &str, duration: &str) -> (Scratch, std::path::PathBuf) {
    let scratch = Scratch::new(tag);
    let mcap = scratch.0.join("run.mcap");
    let graph = graph(&scratch, "lockstep");
    let mcap_str = mcap.to_str().expect("utf-8");
    let mut child = spawn_kennel(&["run", &graph, "--duration", duration, "--record", mcap_str]);
    wait_for_size(&mcap, 300_000, &mut child);
    send_signal(child.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
    let out = wait_with_timeout(child, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
    (scratch, mcap)
}

/// A bounded run stopped by Ctrl-C: its recording says how many plant ticks it holds and
/// that the run ended before its planned length (which `kennel.run` keeps, as planned), and
/// it is not complete; `kennel inspect` says so.
#[test]
fn an_interrupted_run_s_recording_says_it_ended_early() {
    let (_scratch, mcap) = record_until_ctrl_c("record-early", "600");
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], Value::Array(vec![]), "{rec}");
    let ticks = assert_contiguous(&rec["channels"], "/kennel/sensor", TICK_NS);
    assert!((100..600_000).contains(&ticks), "{ticks}");
    let meta = &rec["metadata"];
    assert_eq!(meta["kennel.run"]["ticks"], "600000", "planned: {meta}");
    assert_eq!(meta["kennel.run"]["duration_s"], "600", "planned: {meta}");
    let recording = &meta["kennel.recording"];
    assert_eq!(
        recording["ticks_recorded"],
        ticks.to_string().as_str(),
        "{recording}"
    );
    assert_eq!(recording["ended_early"], "true", "{recording}");
    assert_eq!(recording["complete"], "false", "{recording}");
    let out = kennel(&["inspect", mcap.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", text(&out));
    let report = text(&out);
    assert!(
        report.contains(&format!(
            "ticks: {ticks} recorded of 600000 planned: the run ended early\n"
        )),
        "{report}"
    );
}

#[test]
fn sigint_finalizes_the_recording_with_every_sample() {
    // Unbounded lockstep: runs until interrupted.
    let (_scratch, mcap) = record_until_ctrl_c("record-sigint", "0");
    // The footer and summary are there: the indexed reader needs them.
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], Value::Array(vec![]), "{rec}");
    assert_eq!(rec["truncated"], Value::Null);
    let ch = &rec["channels"];
    let ticks = assert_contiguous(ch, "/kennel/sensor", TICK_NS);
    assert!(ticks > 100, "{ticks}");
    assert_eq!(
        assert_contiguous(ch, "/kennel/ground_truth", TICK_NS),
        ticks
    );
    assert_eq!(assert_contiguous(ch, "/tf", TICK_NS), ticks);
    // The controller's commands of every even tick the plant reached.
    let commands = assert_contiguous(ch, "/kennel/joint_command", 2 * TICK_NS);
    assert!(
        commands.abs_diff(ticks.div_ceil(2)) <= 1,
        "{commands} vs {ticks}"
    );
    // Unbounded: stopped by Ctrl-C is how it was meant to end.
    let recording = &rec["metadata"]["kennel.recording"];
    assert_eq!(recording["complete"], "true", "{recording}");
    assert_eq!(recording["ended_early"], "false", "{recording}");
    assert_eq!(
        recording["ticks_recorded"],
        ticks.to_string().as_str(),
        "{recording}"
    );
    assert_eq!(rec["metadata"]["kennel.run"]["ticks"], "0", "until Ctrl-C");
}

#[test]
fn a_recorder_killed_with_sigkill_leaves_its_complete_chunks_readable() {
    let scratch = Scratch::new("record-sigkill");
    let mcap = scratch.0.join("run.mcap");
    let mcap_str = mcap.to_str().expect("utf-8");
    let graph = graph(&scratch, "lockstep");
    let mut child = spawn_kennel(&["run", &graph, "--duration", "0", "--record", mcap_str]);
    wait_for_size(&mcap, 500_000, &mut child);
    let pid = node_pid_with_config("recorder", mcap_str).expect("the recorder process");
    send_signal(pid, libc::SIGKILL).expect("SIGKILL to a process of this test's run");
    let out = wait_with_timeout(child, Duration::from_secs(60));
    assert!(!out.status.success(), "a killed node fails the run");
    assert!(text(&out).contains("recorder"), "{}", text(&out));

    let rec = read_mcap(&mcap, true);
    assert_eq!(rec["errors"], Value::Array(vec![]), "{rec}");
    assert!(rec["chunks"].as_u64().expect("chunks") >= 2, "{rec}");
    let ch = &rec["channels"];
    // Complete chunks hold a gap-free prefix of the run.
    let ticks = assert_contiguous(ch, "/kennel/sensor", TICK_NS);
    assert!(ticks > 100, "{ticks}");
    // Topics are drained in turns of up to a subscriber buffer (16) each, so the cut between
    // two chunks can fall between a tick's sensor and ground-truth samples.
    let gt = assert_contiguous(ch, "/kennel/ground_truth", TICK_NS);
    assert!(gt.abs_diff(ticks) <= 32, "{gt} vs {ticks}");
    assert_contiguous(ch, "/tf", TICK_NS);
    // The metadata and attachments written ahead of the messages are there too.
    assert_eq!(rec["metadata"]["kennel.run"]["clock"], "lockstep");
    assert!(rec["attachments"].to_string().contains("a1.urdf"));

    let out = kennel(&["inspect", mcap_str]);
    assert!(out.status.success(), "{}", text(&out));
    let report = text(&out);
    assert!(report.contains("incomplete file"), "{report}");
    assert!(report.contains("/kennel/sensor"), "{report}");
}

#[test]
fn a_realtime_recording_says_what_it_could_not_keep() {
    let scratch = Scratch::new("record-realtime");
    let graph = graph(&scratch, "realtime");
    let mcap = scratch.0.join("run.mcap");
    let out = kennel(&[
        "run",
        &graph,
        "--duration",
        "1",
        "--record",
        mcap.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], Value::Array(vec![]), "{rec}");
    let ch = &rec["channels"];
    let sensor = count(ch, "/kennel/sensor");
    // How many ticks a loaded machine manages in 1 s varies; more than real time never.
    assert!(
        (100..=1100).contains(&sensor),
        "{sensor} sensor samples in 1 s at 1 kHz"
    );
    let recording = &rec["metadata"]["kennel.recording"];
    let missed: u64 = recording["missed.sensor"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .expect("missed.sensor");
    let dropped: u64 = recording["dropped.sensor"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .expect("dropped.sensor");
    assert_eq!(
        recording["received.sensor"],
        sensor.to_string().as_str(),
        "{recording}"
    );
    // The run went its planned second; the file says whether it is complete, and it is
    // exactly when nothing was lost.
    assert_eq!(recording["ended_early"], "false", "{recording}");
    assert_eq!(
        recording["complete"],
        (missed + dropped == 0).to_string().as_str()
    );
    // Every plant tick between the first and the last recorded sample is in the file or
    // counted as lost; a complete file has every one of them.
    let first = ch["/kennel/sensor"]["first"].as_u64().expect("first");
    let last = ch["/kennel/sensor"]["last"].as_u64().expect("last");
    let ticks = (last - first) / TICK_NS + 1;
    assert!(sensor <= ticks, "{sensor} samples in {ticks} ticks");
    assert!(
        ticks <= sensor + missed + dropped,
        "{ticks} ticks, {recording}"
    );
    if missed + dropped == 0 {
        assert_eq!(ticks, sensor, "{recording}");
    }
}

/// `kennel run ... | head -1` closed kennel's output after a line, and the next write panicked
/// it (exit 101). A closed output now drops what kennel says; the run goes on to its end, the
/// recording is finished and the summary written.
#[test]
fn a_closed_output_does_not_end_the_run() {
    let scratch = Scratch::new("rec-closed-output");
    let graph = graph(&scratch, "lockstep");
    let mcap = scratch.0.join("run.mcap");
    let summary = scratch.0.join("s.json");
    let mut child = spawn_kennel(&[
        "run",
        &graph,
        "--record",
        mcap.to_str().expect("utf-8"),
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    drop(child.stdout.take());
    drop(child.stderr.take());
    let out = wait_with_timeout(child, Duration::from_secs(60));
    assert!(out.status.success(), "{:?}", out.status);
    assert_eq!(read_summary(&summary)["failed"], false);
    let meta = &read_mcap(&mcap, false)["metadata"];
    assert_eq!(meta["kennel.recording"]["complete"], "true", "{meta}");
    assert_eq!(meta["kennel.recording"]["ended_early"], "false", "{meta}");
}
