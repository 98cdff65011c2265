//! The terrain evaluator as a process in the full lockstep stack: it assesses every tick it is
//! due (its rate), its samples are recorded, and they decode with the reference ROS 2 readers.

use kennel_recorder::playback::Playback;
use kennel_tests::{
    Scratch, TERRAIN_NODE, exclusive_cpu, kennel, read_mcap, run_recorded, spawn_recorded,
    stack_graph, text,
};
use shared_types::{ControllerDiagnostics, TerrainAssessment, topics};
use std::time::Duration;

#[test]
fn the_terrain_evaluator_runs_in_the_stack_and_its_assessments_are_recorded() {
    let scratch = Scratch::new("terrain-graph");
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            4.0,
            1,
            "a1",
            "[node.params.terrain]\nscenario = \"paper-a-regions\"",
            "vmc",
            TERRAIN_NODE,
        ),
    );
    let recording = scratch.0.join("run.mcap");
    run_recorded(&graph, &recording);
    let read = read_mcap(&recording, false);
    assert_eq!(
        read["errors"].as_array().map_or(0, Vec::len),
        0,
        "{}",
        read["errors"]
    );
    let terrain = &read["channels"]["/kennel/terrain"];
    assert_eq!(terrain["count"], 2000, "{terrain}");
    assert_eq!(terrain["schema"], "kennel_msgs/msg/TerrainAssessment");
    assert_eq!(
        read["channels"]["/kennel/controller_diagnostics"]["count"],
        2000
    );
    // What was recorded is an assessment of the walk, not a constant: a gait cycle is scored
    // after another, and every axis of C_m is read above zero from the walk's sway.
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let assessments = playback.decode(topics::TERRAIN).expect("assessments");
    let cycles = assessments.last().expect("assessments").gait_cycle;
    assert!(cycles >= 4, "{cycles} gait cycles scored in 4 s");
    for axis in 0..3 {
        let most = assessments
            .iter()
            .map(|a| a.complexity[axis])
            .fold(0.0, f64::max);
        assert!(most > 0.005, "axis {axis}: C_m at most {most} in 4 s");
    }
}

/// Mean C_m per axis over the gait cycles that end between `from` and `to` s.
fn mean_complexity(assessments: &[TerrainAssessment], (from, to): (f64, f64)) -> [f64; 3] {
    let mut sum = [0.0; 3];
    let mut cycles = 0;
    let mut last_cycle = 0;
    for a in assessments {
        let t = a.header.sim_time_ns as f64 * 1e-9;
        if a.gait_cycle != last_cycle && (from..to).contains(&t) {
            for (s, c) in sum.iter_mut().zip(a.complexity) {
                *s += c;
            }
            cycles += 1;
        }
        last_cycle = a.gait_cycle;
    }
    assert!(cycles >= 10, "{cycles} cycles in {from}..{to} s");
    sum.map(|s| s / cycles as f64)
}

/// On flat ground paper A's complexity is the same whenever it is read: the first steps out of
/// the stand, planned in the speed ramp, are no minimum that the steady walk is scored against
/// for the next normalization window (until 2026-12-23 they made C_m[y] 0.11 for the first
/// 9 s of walking and 0.02 after it).
#[test]
fn flat_ground_scores_alike_at_the_start_of_a_walk_and_later() {
    let scratch = Scratch::new("terrain-flat");
    let graph = scratch.write(
        "g.toml",
        &stack_graph(24.0, 2, "a1", "", "vmc", TERRAIN_NODE),
    );
    let recording = scratch.0.join("run.mcap");
    run_recorded(&graph, &recording);
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let assessments = playback.decode(topics::TERRAIN).expect("assessments");
    let early = mean_complexity(&assessments, (3.0, 10.0));
    let late = mean_complexity(&assessments, (14.0, 24.0));
    for axis in 0..3 {
        // Alike, and not alike by being nothing: a walk's sway is scored on flat ground too.
        assert!(
            early[axis] > 0.005 && late[axis] > 0.005,
            "axis {axis}: C_m {early:?} in 3-10 s, {late:?} in 14-24 s"
        );
        assert!(
            (early[axis] - late[axis]).abs() < 0.03 && early[axis] < 0.05,
            "axis {axis}: C_m {early:?} in 3-10 s, {late:?} in 14-24 s"
        );
    }
}

/// A commanded speed-up on flat ground is a new walk, with more sway: it is scored against
/// itself after its start-up, not against the slower walk before it (which made C_m (0.12,
/// 0.10, 0.09) for the 9 s after a command from 0.25 to 0.5 m/s, against 0.01-0.03 before).
#[test]
fn a_commanded_speed_up_on_flat_ground_is_not_scored_as_terrain() {
    let _cpu = exclusive_cpu();
    let scratch = Scratch::new("terrain-command");
    let run_id = format!("terrain-command-{}", std::process::id());
    let graph = stack_graph(
        16.0,
        1,
        "a1",
        "",
        "vmc",
        &format!("[node.params.vmc]\nvelocity = [0.25, 0.0]\n{TERRAIN_NODE}"),
    )
    .replace("clock = \"lockstep\"", "clock = \"realtime\"");
    let path = scratch.write("g.toml", &graph);
    let recording = scratch.0.join("run.mcap");
    let run = spawn_recorded(&path, &run_id, &recording);
    std::thread::sleep(Duration::from_secs(5));
    let faster = kennel(&["command", "--run-id", &run_id, "--velocity", "0.5,0"]);
    let out = run.wait_with_output().expect("kennel ends");
    assert!(out.status.success(), "{}", text(&out));
    assert!(faster.status.success(), "{}", text(&faster));
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    // The operator's command carries no sim time: it took effect where the controller's
    // desired forward momentum starts its ramp up from the slow walk's.
    let diagnostics = playback
        .decode(topics::CONTROLLER_DIAGNOSTICS)
        .expect("diagnostics");
    let at = |d: &ControllerDiagnostics| d.header.sim_time_ns as f64 * 1e-9;
    let slow = diagnostics
        .iter()
        .find(|d| at(d) >= 3.0)
        .expect("diagnostics at 3 s")
        .desired_momentum[0];
    let commanded_at = diagnostics
        .iter()
        .find(|d| at(d) > 3.0 && d.desired_momentum[0] > 1.1 * slow)
        .map(at)
        .expect("the command never took effect");
    let assessments = playback.decode(topics::TERRAIN).expect("assessments");
    let after = mean_complexity(&assessments, (commanded_at, commanded_at + 9.0));
    // On the mean over the axes: a realtime walk's own scatter puts one axis's 9 s mean up to
    // 0.067 now and then (14 runs on 2026-12-25, old and new binaries alike: axis means
    // 0.009-0.067, their mean over the axes 0.018-0.049), while scored against the slow
    // walk the speed-up read (0.12, 0.10, 0.09), 0.10 over the axes.
    let over_axes = after.iter().sum::<f64>() / 3.0;
    assert!(
        over_axes < 0.07,
        "C_m {after:?} in the 9 s after the command at {commanded_at:.2} s"
    );
}
