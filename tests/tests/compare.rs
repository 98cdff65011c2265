//! `kennel compare` runs one graph per variant in lockstep, records each, and judges each from
//! the ground truth; the same seed gives the same report, and a bad variant runs nothing.

use kennel_tests::{Scratch, kennel, text};

fn compare(out: &str, variants: &str) -> std::process::Output {
    kennel(&[
        "compare",
        "--variants",
        variants,
        "--duration",
        "3",
        "--from",
        "1",
        "--out",
        out,
        "--json",
    ])
}

#[test]
fn two_variants_walk_the_same_run_and_the_report_repeats_to_the_bit() {
    let scratch = Scratch::new("compare");
    let out = scratch.0.join("runs");
    let out = out.to_str().expect("utf-8");
    let first = compare(out, "vmc,zmp");
    assert!(first.status.success(), "{}", text(&first));
    let report: serde_json::Value =
        serde_json::from_slice(&first.stdout).expect("stdout is one JSON document");
    let results = report["results"].as_array().expect("results");
    let names: Vec<&str> = results
        .iter()
        .map(|r| r["variant"].as_str().expect("variant"))
        .collect();
    assert_eq!(names, ["vmc", "zmp"]);
    for r in results {
        assert!(r["fell_at_s"].is_null(), "{r}");
        // 3 s of the default trot at 0.5 m/s, its first second standing up.
        let x = r["final_x_m"].as_f64().expect("final_x_m");
        assert!(x > 0.2, "{r}");
        for key in ["std_roll_deg", "std_pitch_deg", "std_yaw_deg"] {
            let v = r[key].as_f64().expect(key);
            assert!(v.is_finite() && v > 0.0, "{key}: {r}");
        }
        let recording = r["recording"].as_str().expect("recording");
        assert!(std::path::Path::new(recording).exists(), "{recording}");
    }
    // The two controllers differ, so their figures do.
    assert_ne!(results[0]["std_roll_deg"], results[1]["std_roll_deg"]);

    let again = compare(out, "vmc,zmp");
    assert!(again.status.success(), "{}", text(&again));
    assert_eq!(
        String::from_utf8_lossy(&first.stdout),
        String::from_utf8_lossy(&again.stdout),
        "the same graph and seed must give the same report"
    );
}

#[test]
fn a_misspelled_variant_is_named_and_nothing_runs() {
    let scratch = Scratch::new("compare-bad");
    let out = scratch.0.join("runs");
    let bad = compare(out.to_str().expect("utf-8"), "vmc,zmpp");
    let log = text(&bad);
    assert!(!bad.status.success(), "{log}");
    assert!(
        log.contains("variant \"zmpp\"") && log.contains("unknown variant `zmpp`"),
        "{log}"
    );
    assert!(
        !out.exists(),
        "a recording folder was made: {}",
        out.display()
    );
}

/// A realtime graph with restart policies is compared in lockstep, the policies dropped.
#[test]
fn a_realtime_graph_with_restart_policies_is_compared_in_lockstep() {
    let scratch = Scratch::new("compare-realtime");
    let out = scratch.0.join("runs");
    let run = kennel(&[
        "compare",
        "graphs/trot-realtime.toml",
        "--variants",
        "zmp",
        "--duration",
        "2",
        "--from",
        "1",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let log = text(&run);
    assert!(run.status.success(), "{log}");
    assert!(log.contains("in lockstep") && log.contains("zmp"), "{log}");
}
