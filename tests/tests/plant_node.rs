//! The plant as a process: safe mode without commands, and clear errors for bad parameters.

use kennel_tests::{Scratch, kennel, plant_walk_line, run_summarized, text};

fn plant_graph(clock: &str, params: &str) -> String {
    format!(
        "clock = \"{clock}\"\nduration_s = 0.5\nready_timeout_s = 5.0\n\
         [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 500.0\n[node.params]\n{params}\n"
    )
}

#[test]
fn without_a_controller_the_realtime_plant_goes_safe_and_counts_it() {
    let scratch = Scratch::new("plant-safe");
    let graph = scratch.write("g.toml", &plant_graph("realtime", ""));
    let (s, _) = run_summarized(&graph);
    let plant = &s["nodes"][0];
    assert_eq!(plant["final_state"], "stopped");
    assert_eq!(
        plant["fault_events"], 1,
        "one entry into safe mode: {plant}"
    );
    assert!(plant["steps"].as_u64().expect("steps") > 100, "{plant}");
}

#[test]
fn an_unactuated_lockstep_plant_runs_without_waiting_for_commands() {
    let scratch = Scratch::new("plant-free");
    let graph = scratch.write("g.toml", &plant_graph("lockstep", "expect_command = false"));
    let (summary, _) = run_summarized(&graph);
    assert_eq!(summary["nodes"][0]["steps"], 250);
}

/// How the robot walked was only in the plant's log line, which a script had to parse: the
/// summary JSON has the plant's report. Here a robot left without torques collapses.
#[test]
fn the_summary_json_says_how_the_robot_walked() {
    let scratch = Scratch::new("plant-walk-report");
    let collapsing = plant_graph("lockstep", "expect_command = false")
        .replace("duration_s = 0.5", "duration_s = 2.0");
    let graph = scratch.write("g.toml", &collapsing);
    let (summary, log) = run_summarized(&graph);
    let walk = &summary["walk"];
    let fell = walk["fell_at_s"].as_f64().expect("a fall");
    assert!((0.0..2.0).contains(&fell), "{walk}");
    assert!(
        (walk["duration_s"].as_f64().expect("duration") - 2.0).abs() < 0.01,
        "{walk}"
    );
    // The log line says the same fall.
    assert!(log.contains(&format!("FELL at {fell:.3} s")), "{log}");
}

#[test]
fn an_unknown_terrain_scenario_is_named() {
    let scratch = Scratch::new("plant-terrain");
    let graph = scratch.write(
        "g.toml",
        &plant_graph("lockstep", "[node.params.terrain]\nscenario = \"moon\""),
    );
    let out = kennel(&["run", graph.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(
        t.contains("plant") && t.contains("moon") && t.contains("paper-b-slope"),
        "{t}"
    );
}

#[test]
fn a_missing_urdf_is_named() {
    let scratch = Scratch::new("plant-urdf");
    let graph = scratch.write(
        "g.toml",
        &plant_graph("lockstep", "robot = \"/nonexistent/dog.urdf\""),
    );
    let out = kennel(&["run", graph.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let t = text(&out);
    assert!(t.contains("/nonexistent/dog.urdf"), "{t}");
}

/// The plant's log line says how the walk went: an unactuated A1 folds up and falls.
#[test]
fn the_plant_logs_that_an_unactuated_robot_fell() {
    let scratch = Scratch::new("plant-fell");
    let graph = plant_graph("lockstep", "expect_command = false")
        .replace("duration_s = 0.5", "duration_s = 2.0");
    let graph = scratch.write("g.toml", &graph);
    let line = plant_walk_line(&[graph.to_str().expect("utf-8")]);
    assert!(line.contains("FELL at"), "{line}");
}

/// A contact spring far too stiff for the 0.5 ms step blows the integration up at the first
/// touch: the plant ends the run saying so, and kennel's error carries the plant's reason
/// (its failed status used to come before the line saying why: "(no output)").
#[test]
fn a_diverging_simulation_ends_the_run_with_the_plants_reason() {
    let scratch = Scratch::new("plant-diverged");
    let graph = scratch.write(
        "g.toml",
        &plant_graph(
            "lockstep",
            // A spring too stiff for the step is refused before the run; a drive disturbance
            // of 1e300 N m is not, and blows the state up at once.
            "expect_command = false\n[node.params.physics.actuator_disturbance]\n\
             sigma = 1e300\ncorrelation_s = 0.01",
        ),
    );
    let out = kennel(&["run", graph.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let t = text(&out);
    let error = t
        .lines()
        .find(|l| l.starts_with("kennel: error:"))
        .unwrap_or_else(|| panic!("no error line:\n{t}"));
    assert!(
        error.contains("node 'plant' failed") && error.contains("the simulation diverged at t ="),
        "{t}"
    );
}
