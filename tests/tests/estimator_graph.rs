//! The estimator as a process in a real lockstep graph: `kennel accuracy` prints paper B's
//! Table 1 for the run, and the errors stay within bounds we can defend.

use kennel_tests::{
    Scratch, TERRAIN_NODE, exclusive_cpu, kennel, read_mcap, run_recorded, script_report,
    stack_graph, text,
};
use std::path::Path;

/// `kennel accuracy GRAPH --from 2 --json`: the six rows of Table 1, and how many estimates
/// they are over.
fn table1_over(graph: &Path) -> (Vec<serde_json::Value>, u64) {
    table1_with(graph, &[])
}

/// [`table1_over`] with more arguments (`--set ...`).
fn table1_with(graph: &Path, more: &[&str]) -> (Vec<serde_json::Value>, u64) {
    let mut args = vec![
        "accuracy",
        graph.to_str().expect("utf-8"),
        "--from",
        "2",
        "--json",
    ];
    args.extend_from_slice(more);
    let out = kennel(&args);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    let rows = report["rows"].as_array().expect("rows").clone();
    assert_eq!(rows.len(), 6);
    (rows, report["samples"].as_u64().expect("samples"))
}

/// The six rows of [`table1_over`].
fn table1(graph: &Path) -> Vec<serde_json::Value> {
    table1_over(graph).0
}

/// Every row names its error in order, has max >= min, and an RMSE within its bound.
fn assert_within(rows: &[serde_json::Value], bounds: &[(&str, f64); 6]) {
    for (row, (name, bound)) in rows.iter().zip(bounds) {
        assert_eq!(row["error"], *name);
        let rmse = row["rmse"].as_f64().expect("rmse");
        assert!(
            rmse.is_finite() && rmse <= *bound,
            "{name}: RMSE {rmse} above {bound}"
        );
        assert!(row["max"].as_f64().expect("max") >= row["min"].as_f64().expect("min"));
    }
}

#[test]
fn standing_on_the_slope_the_estimate_tracks_the_truth() {
    let scratch = Scratch::new("accuracy");
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            8.0,
            3,
            "a1",
            "initial = { x = 9.0 }\n[node.params.terrain]\nscenario = \"paper-b-slope\"",
            "stand",
            "",
        ),
    );
    let (rows, samples) = table1_over(&graph);
    // Every estimate of 2-8 s, each against its own tick's truth, whichever of the two the
    // observer received first (it used to drop those that came before their truth: a
    // different few on every run, so the table changed from run to run).
    assert_eq!(samples, 6000);
    // Position: paper B's Table 1 RMSE. Attitude: standing still, the accelerometer bias
    // (0.05, -0.04, 0.08) m/s^2 in the plant's default IMU) is not separable from tilt, so roll
    // and pitch carry up to |b| / g = 0.0065 rad; yaw drifts with the gyro bias between GPS
    // fixes it cannot see. Bounds: 0.01 rad.
    let bounds = [
        ("E_X", 0.0083),
        ("E_Y", 0.0075),
        ("E_Z", 0.0127),
        ("E_roll", 0.01),
        ("E_pitch", 0.01),
        ("E_yaw", 0.01),
    ];
    assert_within(&rows, &bounds);
}

/// Paper B's experiment, closed loop: its robot trots up paper-b-slope with the SAWBC
/// controller acting on the estimate (plant, estimator, terrain evaluator and controller each
/// their own process). Starts at x = 1 m, so 15 s cover the flat and the 0.4 rad slope.
fn sawbc_slope_graph(seconds: f64) -> String {
    format!(
        r#"clock = "lockstep"
duration_s = {seconds}
seed = 2
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[node.params]
robot = "paper-b"
initial = {{ x = 1.0 }}
[node.params.terrain]
scenario = "paper-b-slope"
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
[node.params]
robot = "paper-b"
{TERRAIN_NODE}[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
variant = "sawbc"
robot = "paper-b"
[node.params.sawbc]
velocity = [0.32, 0.0]
[node.params.sawbc.qp]
mu = 0.6
"#
    )
}

#[test]
fn walking_up_the_slope_with_sawbc_the_estimate_tracks_the_truth() {
    let scratch = Scratch::new("accuracy-sawbc");
    let graph = scratch.write("g.toml", &sawbc_slope_graph(15.0));
    let rows = table1(&graph);
    // Measured on this graph (seed 2): X 0.0090, Y 0.0046, Z 0.0056 m, roll 0.0030, pitch
    // 0.0091, yaw 0.0056 rad (seeds 1 and 3: pitch 0.0095, 0.0102). Y and Z are held to paper
    // B's Table 1, the rest to about 1.5x the measured value. Pitch was 0.02 before the stance
    // windows (docs/papers.md, Estimator); wrong leg kinematics (the A1's on paper B's robot)
    // gives X 0.38 m.
    let bounds = [
        ("E_X", 0.015),
        ("E_Y", 0.0075),
        ("E_Z", 0.0127),
        ("E_roll", 0.0065),
        ("E_pitch", 0.014),
        ("E_yaw", 0.01),
    ];
    assert_within(&rows, &bounds);
}

/// An estimator at a tenth of the plant's rate propagates with the mean of the ten IMU
/// readings of each step and takes the fixes that fell between its steps
/// (`estimator::merge`, `Filter::step_merged`). Measured on the shipped rugged course (sawbc,
/// seed 1, 2-10 s): RMSE X 0.0025, Y 0.0042, Z 0.0027 m, roll 0.0006, pitch 0.0023, yaw 0.0049
/// rad (at 1 kHz: 0.0017, 0.0031, 0.0030, 0.0008, 0.0052, 0.0032); the newest reading alone
/// gave Y 0.0064, Z 0.0122 m and roll 0.0022 rad.
#[test]
fn an_estimator_at_a_tenth_of_the_plants_rate_uses_every_reading() {
    let graph = kennel_tests::workspace_root().join("graphs/sawbc-rugged.toml");
    let (rows, samples) = table1_with(
        &graph,
        &["--duration", "10", "--set", "estimator.rate_hz=100"],
    );
    assert_eq!(samples, 800, "every 100 Hz estimate of 2-10 s");
    let bounds = [
        ("E_X", 0.006),
        ("E_Y", 0.0075),
        ("E_Z", 0.005),
        ("E_roll", 0.0015),
        ("E_pitch", 0.0067),
        ("E_yaw", 0.01),
    ];
    assert_within(&rows, &bounds);
}

/// The default trot at a 0.3 s gait period: 0.139 s of stance, of which a fixed 0.08 s
/// settle left too little.
#[test]
fn a_faster_trot_keeps_enough_stance_for_leg_odometry() {
    let scratch = Scratch::new("accuracy-fast-trot");
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            20.0,
            1,
            "a1",
            "",
            "vmc",
            "[node.params.vmc]\ngait_period = 0.3\n",
        ),
    );
    let rows = table1(&graph);
    // Measured: X 0.0092 m, pitch 0.0023 rad, settling for 0.4 of the stance; with the fixed
    // 0.08 s (`settle_fraction = 1`), X 0.0174 and pitch 0.0093. The rest as on the default.
    let bounds = [
        ("E_X", 0.0135),
        ("E_Y", 0.0075),
        ("E_Z", 0.0127),
        ("E_roll", 0.0065),
        ("E_pitch", 0.004),
        ("E_yaw", 0.01),
    ];
    assert_within(&rows, &bounds);
}

#[test]
fn a_graph_without_an_estimator_is_refused() {
    let scratch = Scratch::new("accuracy-none");
    let graph = scratch.write(
        "g.toml",
        "clock = \"lockstep\"\nduration_s = 1.0\n[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n[node.params]\nexpect_command = false\n",
    );
    let out = kennel(&["accuracy", graph.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("no node of kind \"estimator\""),
        "{}",
        text(&out)
    );
}

/// An estimator that has not levelled itself publishes placeholders (`aligned = 0`) to keep
/// the lockstep ticks moving; nothing acts on them. Here it never aligns (no sample's specific
/// force is within 1e-12 of g): the controller only damps the joints (no torque, no position
/// gain), so the robot sinks; the recorder draws no `/odom`; and the run completes with every
/// tick's estimate recorded.
#[test]
fn an_estimate_that_is_not_aligned_is_not_acted_on() {
    let scratch = Scratch::new("unaligned");
    let graph = r#"clock = "lockstep"
duration_s = 0.5
seed = 1
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
[node.params.filter]
init = { rest_tolerance = 1e-12 }
[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
variant = "vmc"
"#;
    let path = scratch.write("g.toml", graph);
    let mcap = scratch.0.join("run.mcap");
    run_recorded(&path, &mcap);
    let rec = read_mcap(&mcap, false);
    assert_eq!(rec["errors"], serde_json::Value::Array(vec![]), "{rec}");
    let channels = &rec["channels"];
    let count = |topic: &str| {
        channels[topic]["count"]
            .as_u64()
            .unwrap_or_else(|| panic!("no channel {topic} in {channels}"))
    };
    assert_eq!(count("/kennel/ground_truth"), 500);
    assert_eq!(count("/kennel/estimate"), 500);
    assert_eq!(count("/kennel/joint_command"), 250);
    assert_eq!(count("/odom"), 0);
    let report = script_report(COMMANDS_AND_HEIGHT, &mcap);
    assert_eq!(report["max_kp"], 0.0, "{report}");
    assert_eq!(report["max_abs_tau_ff"], 0.0, "{report}");
    assert_eq!(report["min_kd"], 4.0, "{report}");
    // Standing needs the position gains or torques: 0.5 s of damping alone lets it sink.
    let (start, end) = (
        report["start_height"].as_f64().expect("height"),
        report["end_height"].as_f64().expect("height"),
    );
    assert!(end < start - 0.05, "{start} m -> {end} m");
}

/// Prints the recorded joint commands' largest kp and |tau_ff|, smallest kd, and the trunk's
/// first and last true height.
const COMMANDS_AND_HEIGHT: &str = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
kp, tau, kd, heights = 0.0, 0.0, float("inf"), []
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for _, channel, _, m in reader.iter_decoded_messages(
            topics=["/kennel/joint_command", "/kennel/ground_truth"]):
        if channel.topic == "/kennel/joint_command":
            kp = max(kp, max(m.kp))
            tau = max(tau, max(abs(t) for t in m.tau_ff))
            kd = min(kd, min(m.kd))
        else:
            heights.append(m.base_position[2])
print(json.dumps({"max_kp": kp, "max_abs_tau_ff": tau, "min_kd": kd,
                  "start_height": heights[0], "end_height": heights[-1]}))
"#;

/// In realtime the estimator stepping at the plant's own phase races it, and some steps find
/// the previous sensor sample still the newest. Its measurements are used once: the estimate
/// of a step that met a sample again is the one before it, unchanged (the leg and GPS updates
/// ran again on it before).
#[test]
fn in_realtime_a_sample_met_again_is_not_used_twice() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("repeated-sample");
    let graph = r#"clock = "realtime"
duration_s = 3.0
seed = 1
[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0
[[node]]
name = "estimator"
kind = "estimator"
rate_hz = 1000.0
phase_s = 0.0
[node.params.filter.init]
level_ground = true
"#;
    let path = scratch.write("g.toml", graph);
    let mcap = scratch.0.join("run.mcap");
    run_recorded(&path, &mcap);
    let report = script_report(REPEATED_ESTIMATES, &mcap);
    let repeated = report["repeated"].as_u64().expect("repeated");
    // Without a repeat the run shows nothing: the race happens on a few per cent of steps.
    assert!(repeated > 0, "{report}");
    assert_eq!(report["changed"], 0, "{report}");
}

/// Counts the estimates whose sensor sample (`header.origin_seq`) is the previous aligned
/// estimate's, and how many of those differ from it in any field but the header.
const REPEATED_ESTIMATES: &str = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
repeated, changed, previous, fields, first = 0, 0, None, None, None
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for _, _, _, m in reader.iter_decoded_messages(topics=["/kennel/estimate"]):
        if fields is None:
            fields = [a for a in dir(m) if not a.startswith("_") and a != "header"]
        values = [repr(getattr(m, a)) for a in fields]
        # Before the first sample the estimate is the unaligned default, stamped with the
        # node's own tick: the first aligned one may carry the same number.
        if previous is not None and previous[0] == m.header.origin_seq and previous[2]:
            repeated += 1
            if values != previous[1]:
                changed += 1
                first = first or {"origin_seq": m.header.origin_seq, "aligned": m.aligned,
                                  "fields": [a for a, u, v in zip(fields, values, previous[1]) if u != v]}
        previous = (m.header.origin_seq, values, m.aligned == 1)
print(json.dumps({"repeated": repeated, "changed": changed, "first_changed": first}))
"#;
