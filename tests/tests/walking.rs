//! The whole stack in lockstep, each part its own process: the plant, the estimator, the
//! terrain evaluator, and a controller acting on the estimate (never the ground truth). The robot must trot at
//! least 10 m without falling: trunk above 60 % of its standing height, roll and pitch within
//! 0.6 rad at all times (judged from the ground truth by examples/truth_monitor.rs).

use kennel_tests::{Scratch, TERRAIN_NODE, example, kennel, plant_walk_line, stack_graph, text};

/// Trunk height above the terrain of the A1 standing in its stand pose (feet just touching).
const STANDING_HEIGHT: f64 = 0.28;

/// Paper B's slope needs the QP's friction coefficient raised to 0.6 for its 0.8 ground
/// (tan 0.4 rad = 0.42 > the default 0.4), and is climbed at 0.3 m/s.
const SLOPE_PARAMS: &str =
    "[node.params.vmc]\nvelocity = [0.3, 0.0]\n[node.params.vmc.qp]\nmu = 0.6\n";

fn trot(
    robot: &str,
    scenario: &str,
    variant: &str,
    controller_params: &str,
    seconds: f64,
) -> (f64, f64, f64, f64) {
    let scratch = Scratch::new(&format!("walk-{variant}-{scenario}"));
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            seconds,
            2,
            robot,
            &format!("[node.params.terrain]\nscenario = \"{scenario}\""),
            variant,
            &format!(
                "{controller_params}\n{TERRAIN_NODE}\
                 [[node]]\nname = \"monitor\"\ncommand = [\"{}\"]\nrate_hz = 100.0\n",
                example("truth_monitor").display()
            ),
        ),
    );
    let out = kennel(&["run", graph.to_str().expect("utf-8")]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    let line = log
        .lines()
        .find(|l| l.contains("truth distance="))
        .unwrap_or_else(|| panic!("no monitor line:\n{log}"));
    let value = |key: &str| -> f64 {
        line.split(&format!("{key}="))
            .nth(1)
            .and_then(|v| v.split(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {line}"))
    };
    eprintln!("{scenario}: {line}");
    (
        value("distance"),
        value("min_height"),
        value("max_roll"),
        value("max_pitch"),
    )
}

fn assert_walked(
    scenario: &str,
    variant: &str,
    controller_params: &str,
    seconds: f64,
    metres: f64,
) {
    assert_walked_on("a1", scenario, variant, controller_params, seconds, metres);
}

fn assert_walked_on(
    robot: &str,
    scenario: &str,
    variant: &str,
    controller_params: &str,
    seconds: f64,
    metres: f64,
) {
    let (distance, min_height, max_roll, max_pitch) =
        trot(robot, scenario, variant, controller_params, seconds);
    assert!(
        distance >= metres,
        "{variant} on {scenario}: trotted only {distance:.2} m"
    );
    assert!(
        min_height > 0.6 * STANDING_HEIGHT,
        "{scenario}: trunk down to {min_height:.3} m"
    );
    assert!(
        max_roll < 0.6 && max_pitch < 0.6,
        "{scenario}: roll {max_roll:.3}, pitch {max_pitch:.3}"
    );
}

#[test]
fn vmc_trots_ten_metres_on_flat_ground_on_the_estimate() {
    assert_walked("flat", "vmc", "", 30.0, 10.0);
}

/// The whole course: its four regions end at 16 m.
#[test]
fn vmc_trots_the_whole_paper_a_regions_course_on_the_estimate() {
    assert_walked("paper-a-regions", "vmc", "", 55.0, 17.0);
}

#[test]
fn vmc_climbs_the_whole_paper_b_slope_on_the_estimate() {
    assert_walked("paper-b-slope", "vmc", SLOPE_PARAMS, 55.0, 13.0);
}

#[test]
fn terrain_vmc_trots_ten_metres_on_flat_ground_on_the_estimate() {
    assert_walked("flat", "terrain-vmc", "", 30.0, 10.0);
}

#[test]
fn terrain_vmc_trots_the_whole_paper_a_regions_course_on_the_estimate() {
    assert_walked("paper-a-regions", "terrain-vmc", "", 60.0, 17.0);
}

#[test]
fn terrain_vmc_climbs_the_whole_paper_b_slope_on_the_estimate() {
    assert_walked("paper-b-slope", "terrain-vmc", SLOPE_PARAMS, 60.0, 13.0);
}

#[test]
fn zmp_trots_ten_metres_on_flat_ground_on_the_estimate() {
    assert_walked("flat", "zmp", "", 30.0, 10.0);
}

#[test]
fn zmp_trots_the_whole_paper_a_regions_course_on_the_estimate() {
    assert_walked("paper-a-regions", "zmp", "", 50.0, 17.0);
}

/// zmp's friction pyramid (mu 0.55, about the ground plane) already holds on the slope.
#[test]
fn zmp_climbs_the_whole_paper_b_slope_on_the_estimate() {
    assert_walked("paper-b-slope", "zmp", "", 40.0, 13.0);
}

/// Paper B's variants on paper B's robot (the plant, the estimator and the controller).
fn paper_b(variant: &str, scenario: &str, speed: f64, extra: &str, seconds: f64, metres: f64) {
    let params = format!("[node.params.sawbc]\nvelocity = [{speed}, 0.0]\n{extra}");
    assert_walked_on("paper-b", scenario, variant, &params, seconds, metres);
}

const PAPER_B_SLOPE: &str = "[node.params.sawbc.qp]\nmu = 0.6\n";

#[test]
fn sawbc_hp_sp_trot_ten_metres_on_flat_ground_on_the_estimate() {
    for variant in ["sawbc", "hp", "sp"] {
        paper_b(variant, "flat", 0.45, "", 30.0, 10.0);
    }
}

#[test]
fn sawbc_hp_sp_trot_over_paper_a_regions_on_the_estimate() {
    for variant in ["sawbc", "hp", "sp"] {
        paper_b(variant, "paper-a-regions", 0.45, "", 30.0, 10.0);
    }
}

/// Slopes end at 12 m; 0.32 m/s with the QP's friction at 0.6 for the course's 0.8 ground.
#[test]
fn sawbc_hp_sp_climb_the_whole_paper_b_slope_on_the_estimate() {
    for variant in ["sawbc", "hp", "sp"] {
        paper_b(variant, "paper-b-slope", 0.32, PAPER_B_SLOPE, 55.0, 12.5);
    }
}

/// The main job's log says the robot walked: the default graph's plant logs how far the trunk
/// went and that it did not fall (`sim_plant::walk_log`).
#[test]
fn the_default_graph_s_plant_logs_a_walk_without_a_fall() {
    let line = plant_walk_line(&["--duration", "6"]);
    assert!(line.contains("did not fall"), "{line}");
    let metres: f64 = line
        .split("went ")
        .nth(1)
        .and_then(|v| v.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no distance in {line}"));
    // 0.4 m/s for the 4-5 s after the stand-up and the speed ramp.
    assert!((1.0..3.0).contains(&metres), "{line}");
}
