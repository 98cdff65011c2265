//! The estimator as a process in a real lockstep graph: `kennel accuracy` prints paper B's
//! Table 1 for the run, and the errors stay within bounds we can defend.

use kennel_tests::{Scratch, kennel, stack_graph, text};

#[test]
fn standing_on_the_slope_the_estimate_tracks_the_truth() {
    let scratch = Scratch::new("accuracy");
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            8.0,
            3,
            "initial = { x = 9.0 }\n[node.params.terrain]\nscenario = \"paper-b-slope\"",
            "stand",
            "",
        ),
    );
    let out = kennel(&[
        "accuracy",
        graph.to_str().expect("utf-8"),
        "--from",
        "2",
        "--json",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    let rows = report["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 6);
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
    for (row, (name, bound)) in rows.iter().zip(bounds) {
        assert_eq!(row["error"], name);
        let rmse = row["rmse"].as_f64().expect("rmse");
        assert!(
            rmse.is_finite() && rmse <= bound,
            "{name}: RMSE {rmse} above {bound}"
        );
        assert!(row["max"].as_f64().expect("max") >= row["min"].as_f64().expect("min"));
    }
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
