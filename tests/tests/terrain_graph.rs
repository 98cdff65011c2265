//! The terrain evaluator as a process in the full lockstep stack: it assesses every tick it is
//! due (its rate), its samples are recorded, and they decode with the reference ROS 2 readers.

use kennel_tests::{Scratch, read_mcap, run_recorded, stack_graph};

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
            "[[node]]\nname = \"terrain\"\nkind = \"terrain\"\nrate_hz = 500.0\n",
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
}
