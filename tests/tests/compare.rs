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
        // 3 s of the default trot at 0.4 m/s, its first second standing up: from 1 s on
        // (--from) it walks about the commanded speed.
        let x = r["final_x_m"].as_f64().expect("final_x_m");
        assert!(x > 0.2, "{r}");
        let speed = r["speed_m_s"].as_f64().expect("speed_m_s");
        // (0.35 and 0.38 m/s: the 2 s measured hold the end of the command's ramp.)
        assert!((speed - 0.4).abs() < 0.08, "speed {speed} m/s: {r}");
        for key in ["std_roll_deg", "std_pitch_deg", "std_yaw_deg"] {
            let v = r[key].as_f64().expect(key);
            assert!(v.is_finite() && v > 0.0, "{key}: {r}");
        }
        // Paper A's second measure, for the A1's 12.45 kg: tenths of a kg m/s (0.2-0.4 in
        // paper A's regions), not the momentum itself (5 kg m/s at 0.4 m/s).
        let y_momentum = r["std_y_momentum"].as_f64().expect("std_y_momentum");
        assert!((0.02..2.0).contains(&y_momentum), "{r}");
        let recording = r["recording"].as_str().expect("recording");
        assert!(std::path::Path::new(recording).exists(), "{recording}");
    }
    // The two controllers differ, so their figures do.
    assert_ne!(results[0]["std_roll_deg"], results[1]["std_roll_deg"]);
    // One plot of both variants' orientation errors beside the recordings.
    let plot = report["plot"].as_str().expect("plot");
    let svg = std::fs::read_to_string(plot).expect("the plot is written");
    // The legend's labels, each a text element's line of its own.
    for label in [
        "\nvmc\n",
        "\nzmp\n",
        "roll: true minus commanded",
        "yaw: true minus commanded",
    ] {
        assert!(svg.contains(label), "{plot} lacks {label:?}");
    }
    // The default graph has no push, so no recovery and no recovery plot.
    assert!(results.iter().all(|r| r["push"].is_null()), "{report}");
    assert!(report["recovery_plot"].is_null(), "{report}");

    let again = compare(out, "vmc,zmp");
    assert!(again.status.success(), "{}", text(&again));
    assert_eq!(
        String::from_utf8_lossy(&first.stdout),
        String::from_utf8_lossy(&again.stdout),
        "the same graph and seed must give the same report"
    );
}

/// `kennel compare` with `variants` fails with every one of `needles` in its message, before
/// any run (no recording folder).
fn assert_refused_before_running(tag: &str, variants: &str, needles: &[&str]) {
    let scratch = Scratch::new(tag);
    let out = scratch.0.join("runs");
    let run = compare(out.to_str().expect("utf-8"), variants);
    let log = text(&run);
    assert!(!run.status.success(), "{log}");
    for needle in needles {
        assert!(log.contains(needle), "lacks {needle:?}: {log}");
    }
    assert!(
        !out.exists(),
        "a recording folder was made: {}",
        out.display()
    );
}

#[test]
fn a_misspelled_variant_is_named_and_nothing_runs() {
    assert_refused_before_running(
        "compare-bad",
        "vmc,zmpp",
        &["variant \"zmpp\"", "unknown variant `zmpp`"],
    );
}

/// `stand` holds a pose and publishes no diagnostics to judge: refused before anything runs.
/// Before, every variant ran and then the comparison failed on stand's recording.
#[test]
fn a_variant_that_does_not_walk_is_refused_before_anything_runs() {
    assert_refused_before_running(
        "compare-stand",
        "stand,vmc",
        &[
            "--variants: \"stand\" only holds a pose",
            "compare walking variants",
        ],
    );
}

/// A file in the way of a run's recording that is not an earlier recording is not overwritten
/// (`kennel run --record`'s rule): refused, naming it, before anything runs. Before, compare
/// wrote its recording over it.
#[test]
fn a_file_that_is_not_a_recording_is_not_overwritten() {
    let scratch = Scratch::new("compare-overwrite");
    let out = scratch.0.join("runs");
    std::fs::create_dir_all(&out).expect("the output folder");
    let notes = scratch.write("runs/zmp.mcap", "my notes, not a recording\n");
    let run = compare(out.to_str().expect("utf-8"), "vmc,zmp");
    let log = text(&run);
    assert!(!run.status.success(), "{log}");
    assert!(
        log.contains("zmp.mcap: the file exists and is not an MCAP recording"),
        "{log}"
    );
    assert_eq!(
        std::fs::read_to_string(&notes).expect("kept"),
        "my notes, not a recording\n"
    );
    assert!(!out.join("vmc.mcap").exists(), "a run ran: {log}");
}

/// `--out` naming a file is refused as such, before anything runs (it said "File exists").
#[test]
fn an_out_that_is_a_file_is_refused_as_one() {
    let scratch = Scratch::new("compare-out-file");
    let file = scratch.write("runs", "a file\n");
    let run = compare(file.to_str().expect("utf-8"), "vmc");
    let log = text(&run);
    assert!(!run.status.success(), "{log}");
    assert!(log.contains("that is a file, not a folder"), "{log}");
}

/// A realtime graph with restart policies and a live swap is compared in lockstep, the
/// policies and the swap dropped (each run is one variant from start to end).
#[test]
fn a_realtime_graph_with_restart_policies_and_a_swap_is_compared_in_lockstep() {
    let scratch = Scratch::new("compare-realtime");
    let graph = format!(
        "{}[[swap]]\nnode = \"controller\"\nto = \"vmc\"\nat_s = 1.0\n",
        include_str!("../../graphs/trot-realtime.toml")
    );
    let path = scratch.write("rt.toml", &graph);
    let out = scratch.0.join("runs");
    let run = kennel(&[
        "compare",
        path.to_str().expect("utf-8"),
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

/// The default graph with a 30 N lateral push at 3 s.
fn push_graph() -> String {
    let graph = include_str!("../../graphs/default.toml").replace(
        "kind = \"sim_plant\"\nrate_hz = 1000.0\n",
        "kind = \"sim_plant\"\nrate_hz = 1000.0\n[[node.params.pushes]]\nstart = 3.0\n\
         duration = 0.2\nforce = [0.0, 30.0, 0.0]\n",
    );
    assert!(
        graph.contains("pushes"),
        "the default graph's plant block moved"
    );
    graph
}

/// `kennel compare --json` of [`push_graph`] in `scratch`, `duration` s long; it must succeed.
fn compare_pushed(scratch: &Scratch, variants: &str, duration: &str) -> std::process::Output {
    let path = scratch.write("push.toml", &push_graph());
    let out = scratch.0.join("runs");
    let run = kennel(&[
        "compare",
        path.to_str().expect("utf-8"),
        "--variants",
        variants,
        "--duration",
        duration,
        "--out",
        out.to_str().expect("utf-8"),
        "--json",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    run
}

/// A robot the push knocks over has no return: its trace ends at the fall, and the table says
/// `fell`. Before, the wrapped roll error of a trunk rolling through ±π averaged to about 0 over
/// a gait cycle, and a fallen vmc showed a first return at 0.827 s and a settled +0.0006 rad.
#[test]
fn a_robot_the_push_knocks_over_has_no_return() {
    let scratch = Scratch::new("compare-fall");
    let path = scratch.write(
        "push.toml",
        &push_graph().replace("force = [0.0, 30.0, 0.0]", "force = [0.0, 300.0, 0.0]"),
    );
    let out = scratch.0.join("runs");
    let run = kennel(&[
        "compare",
        path.to_str().expect("utf-8"),
        "--variants",
        "vmc",
        "--duration",
        "7",
        "--out",
        out.to_str().expect("utf-8"),
        "--json",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    let vmc = &report["results"][0];
    let fell = vmc["fell_at_s"].as_f64().expect("the push knocks it over");
    let push = &vmc["push"];
    assert!(
        fell < push["push_at_s"].as_f64().expect("push") + 3.0,
        "{vmc}"
    );
    for figure in ["recovery_s", "first_return_s", "settled_roll_error_rad"] {
        assert!(push[figure].is_null(), "{figure}: {vmc}");
    }
}

/// A graph with a push: each variant's recovery from it is measured (paper B's measure: the
/// roll error's gait-cycle mean back within 0.02 rad), from the push the recording shows.
#[test]
fn a_graph_with_a_push_reports_each_variant_s_recovery() {
    let scratch = Scratch::new("compare-push");
    let run = compare_pushed(&scratch, "vmc,zmp", "7");
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    let results = report["results"].as_array().expect("results");
    for r in results {
        let push = &r["push"];
        let at = push["push_at_s"].as_f64().expect("push_at_s");
        // The plant's first tick with the force on is the one ending 1 ms after its start.
        assert!((at - 3.0).abs() < 2e-3, "{r}");
        let recovery = push["recovery_s"].as_f64().expect("recovered");
        assert!(recovery > 0.0 && recovery < 3.0, "{r}");
        // Recovered, so settled inside the band, and back in it no later than settled.
        let settled = push["settled_roll_error_rad"].as_f64().expect("settled");
        assert!(settled.abs() < 0.02, "{r}");
        let first_return = push["first_return_s"].as_f64().expect("returned");
        assert!((0.0..=recovery).contains(&first_return), "{r}");
    }
    assert_ne!(
        results[0]["push"]["recovery_s"],
        results[1]["push"]["recovery_s"]
    );
    // The first variant's speed-up over the second, paper B's figure, from those recoveries.
    let recovery = |i: usize| {
        results[i]["push"]["recovery_s"]
            .as_f64()
            .expect("recovered")
    };
    let speedup = &report["recovery_speedup"][0];
    assert_eq!(speedup["variant"], "vmc", "{report}");
    assert_eq!(speedup["over"], "zmp", "{report}");
    assert_eq!(speedup["seeds"], 1, "{report}");
    let percent = speedup["percent"]["mean"].as_f64().expect("percent");
    let expected = 100.0 * (recovery(1) - recovery(0)) / recovery(1);
    assert!((percent - expected).abs() < 1e-9, "{speedup}");
    assert!(
        report["recovery_speedup"]
            .as_array()
            .is_some_and(|s| s.len() == 1)
    );
    // The recovery close up: each variant's legend carries the recovery the report gives,
    // and the first return when an overshoot delayed the recovery.
    let plot = report["recovery_plot"].as_str().expect("recovery_plot");
    let svg = std::fs::read_to_string(plot).expect("the recovery plot is written");
    for (i, variant) in ["vmc", "zmp"].iter().enumerate() {
        let first_return = results[i]["push"]["first_return_s"]
            .as_f64()
            .expect("returned");
        let label = if first_return == recovery(i) {
            format!("\n{variant}: {:.3} s\n", recovery(i))
        } else {
            format!(
                "\n{variant}: {:.3} s (first back at {first_return:.3} s)\n",
                recovery(i)
            )
        };
        assert!(svg.contains(&label), "{plot} lacks {label:?}");
    }
    assert!(
        svg.contains("roll error after the push, its gait-cycle mean"),
        "{plot}"
    );
}

/// A run that ends inside the push's 3 s recovery window is told so before it runs, and its
/// recovery is none (cut), not judged on the part it has.
#[test]
fn a_run_shorter_than_the_recovery_window_says_so_and_has_no_recovery() {
    let scratch = Scratch::new("compare-push-cut");
    let run = compare_pushed(&scratch, "zmp", "4.5");
    let log = String::from_utf8_lossy(&run.stderr);
    assert!(
        log.contains("the first push starts at 3.000 s and the run lasts 4.5 s: its recovery cannot be judged (cut); --duration 6.00 or more"),
        "{log}"
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    let push = &report["results"][0]["push"];
    assert_eq!(push["window_observed"], false, "{push}");
    assert!(push["recovery_s"].is_null(), "{push}");
    assert!(push["settled_roll_error_rad"].is_null(), "NaN: {push}");
}

/// A variant that reads the terrain evaluator, in a graph without one, is refused before any
/// variant runs (in lockstep it would wait for the assessment forever).
#[test]
fn a_variant_the_graph_cannot_feed_is_refused_before_anything_runs() {
    assert_refused_before_running(
        "compare-terrain",
        "vmc,terrain-vmc",
        &["variant = \"terrain-vmc\"", "'terrain'"],
    );
}

fn compare_seeds(out: &str, seeds: &str) -> std::process::Output {
    kennel(&[
        "compare",
        "--variants",
        "vmc,zmp",
        "--duration",
        "3",
        "--from",
        "1",
        "--seed",
        seeds,
        "--out",
        out,
        "--json",
    ])
}

/// Several seeds: one comparison per seed, each the same as that seed run alone, recorded in
/// its own folder, and every figure's spread over the seeds made of the seeds' own figures.
#[test]
fn several_seeds_give_one_comparison_each_and_their_spread() {
    let scratch = Scratch::new("compare-seeds");
    let out = scratch.0.join("runs");
    let run = compare_seeds(out.to_str().expect("utf-8"), "1,2");
    assert!(run.status.success(), "{}", text(&run));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    assert_eq!(report["seeds"], serde_json::json!([1, 2]));
    let per_seed = report["per_seed"].as_array().expect("per_seed");
    assert_eq!(per_seed.len(), 2);
    for (report, seed) in per_seed.iter().zip([1, 2]) {
        assert_eq!(report["seed"], seed);
        for (r, variant) in report["results"]
            .as_array()
            .expect("results")
            .iter()
            .zip(["vmc", "zmp"])
        {
            assert_eq!(r["variant"], variant);
            let recording = out.join(format!("seed-{seed}/{variant}.mcap"));
            assert_eq!(r["recording"].as_str(), recording.to_str(), "{r}");
            assert!(recording.exists(), "{}", recording.display());
        }
    }
    let roll = |seed: usize, variant: usize| {
        per_seed[seed]["results"][variant]["std_roll_deg"]
            .as_f64()
            .expect("std_roll_deg")
    };
    // The seed reaches the sensor noise, so the two seeds' walks differ.
    assert_ne!(roll(0, 0), roll(1, 0));
    let over = report["over_seeds"].as_array().expect("over_seeds");
    for (variant, spread) in over.iter().enumerate() {
        assert_eq!(spread["falls"], 0, "{spread}");
        assert!(spread["recovery_s"].is_null(), "no push: {spread}");
        assert!(spread["first_return_s"].is_null(), "no push: {spread}");
        assert_eq!(report["recovery_speedup"], serde_json::json!([]), "no push");
        let y_momentum = |seed: usize| {
            per_seed[seed]["results"][variant]["std_y_momentum"]
                .as_f64()
                .expect("std_y_momentum")
        };
        let mean = spread["std_y_momentum"]["mean"].as_f64().expect("mean");
        assert!(
            (mean - (y_momentum(0) + y_momentum(1)) / 2.0).abs() < 1e-12,
            "{spread}"
        );
        let s = &spread["std_roll_deg"];
        let (a, b) = (roll(0, variant), roll(1, variant));
        let mean = s["mean"].as_f64().expect("mean");
        assert!((mean - (a + b) / 2.0).abs() < 1e-12, "{s}");
        assert_eq!(s["min"].as_f64(), Some(a.min(b)), "{s}");
        assert_eq!(s["max"].as_f64(), Some(a.max(b)), "{s}");
        // Two seeds: t(1) = 12.706 times the standard error |a - b| / 2.
        let ci95 = s["ci95"].as_f64().expect("ci95");
        assert!((ci95 - 12.706 * (a - b).abs() / 2.0).abs() < 1e-9, "{s}");
    }

    // Seed 2 alone gives seed 2's comparison above.
    let alone = scratch.0.join("alone");
    let run = compare_seeds(alone.to_str().expect("utf-8"), "2");
    assert!(run.status.success(), "{}", text(&run));
    let single: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    for variant in 0..2 {
        assert_eq!(
            single["results"][variant]["std_roll_deg"].as_f64(),
            Some(roll(1, variant))
        );
    }
}

#[test]
fn a_seed_given_twice_is_refused_before_anything_runs() {
    let scratch = Scratch::new("compare-seed-twice");
    let out = scratch.0.join("runs");
    let run = compare_seeds(out.to_str().expect("utf-8"), "3,1,3");
    let log = text(&run);
    assert!(!run.status.success(), "{log}");
    assert!(log.contains("--seed: seed 3 is given twice"), "{log}");
    assert!(!out.exists(), "a recording folder was made");
}

/// `--push-spread`: each seed meets the push at its own phase of the given cycle (seed 1 at the
/// graph's time, seed 2 0.618 of the cycle later), and a graph without a push is refused.
#[test]
fn push_spread_moves_each_seed_s_push_by_its_phase_of_the_cycle() {
    let scratch = Scratch::new("compare-push-spread");
    let path = scratch.write("push.toml", &push_graph());
    let out = scratch.0.join("runs");
    let run = kennel(&[
        "compare",
        path.to_str().expect("utf-8"),
        "--variants",
        "zmp",
        "--duration",
        "6.5",
        "--seed",
        "1,2",
        "--push-spread",
        "0.4",
        "--out",
        out.to_str().expect("utf-8"),
        "--json",
    ]);
    assert!(run.status.success(), "{}", text(&run));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON");
    let push_at = |seed: usize| {
        report["per_seed"][seed]["results"][0]["push"]["push_at_s"]
            .as_f64()
            .expect("push_at_s")
    };
    // The push starts at the tick the graph (and the seed's phase) names; 0.618 * 0.4 s is
    // 0.247 s to the millisecond.
    assert!((push_at(0) - 3.0).abs() < 1e-6, "{report}");
    assert!((push_at(1) - 3.247).abs() < 1e-6, "{report}");
    // Over the seeds, the first return's mean is that of the seeds' own.
    let first_return = |seed: usize| {
        report["per_seed"][seed]["results"][0]["push"]["first_return_s"]
            .as_f64()
            .expect("returned")
    };
    let mean = report["over_seeds"][0]["first_return_s"]["mean"]
        .as_f64()
        .expect("first_return_s over the seeds");
    assert!(
        (mean - (first_return(0) + first_return(1)) / 2.0).abs() < 1e-12,
        "{report}"
    );

    let run = kennel(&[
        "compare",
        "--variants",
        "zmp",
        "--duration",
        "2",
        "--from",
        "1",
        "--push-spread",
        "0.4",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let log = text(&run);
    assert!(!run.status.success(), "{log}");
    assert!(
        log.contains("--push-spread 0.4: the plant has no [[node.params.pushes]]"),
        "{log}"
    );
}

/// Each variant reads its own table of `[node.params]`, so `kennel compare` writes the graph's
/// own variant's walk into every compared variant's table: zmp walks the vmc table's 0.55 m/s,
/// not its own default (0.4 m/s). A table that asks for another walk is refused before any
/// run, and `--velocity` commands every variant alike.
#[test]
fn every_variant_walks_the_command_of_the_graph_s_own_variant() {
    let scratch = Scratch::new("compare-walk");
    let graph = include_str!("../../graphs/default.toml").replace(
        "variant = \"vmc\"\n",
        "variant = \"vmc\"\n[node.params.vmc]\nvelocity = [0.55, 0.0]\n",
    );
    assert!(
        graph.contains("0.55"),
        "the default graph's controller block moved"
    );
    let path = scratch.write("walk.toml", &graph);
    let out = scratch.0.join("runs");
    let run = |graph: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "compare",
            graph.to_str().expect("utf-8"),
            "--variants",
            "vmc,zmp",
            "--duration",
            "5",
            "--from",
            "3",
            "--out",
            out.to_str().expect("utf-8"),
            "--json",
        ];
        args.extend(extra);
        kennel(&args)
    };
    let speeds = |out: &std::process::Output| -> (serde_json::Value, Vec<f64>) {
        assert!(out.status.success(), "{}", text(out));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let speeds = report["results"]
            .as_array()
            .expect("results")
            .iter()
            .map(|r| r["speed_m_s"].as_f64().expect("speed_m_s"))
            .collect();
        (report["commanded"].clone(), speeds)
    };

    let (commanded, speed) = speeds(&run(&path, &[]));
    assert_eq!(commanded["velocity"], serde_json::json!([0.55, 0.0]));
    for v in &speed {
        assert!(
            (v - 0.55).abs() < 0.06,
            "{speed:?}: zmp walks the graph's 0.55 m/s too"
        );
    }

    let (commanded, speed) = speeds(&run(&path, &["--velocity", "0.3,0"]));
    assert_eq!(commanded["velocity"], serde_json::json!([0.3, 0.0]));
    for v in &speed {
        assert!((v - 0.3).abs() < 0.04, "{speed:?}");
    }

    let conflicting = scratch.write(
        "conflict.toml",
        &format!("{graph}[node.params.zmp]\nvelocity = [0.2, 0.0]\n"),
    );
    std::fs::remove_dir_all(&out).expect("clean the runs");
    let refused = run(&conflicting, &[]);
    let log = text(&refused);
    assert!(!refused.status.success(), "{log}");
    for needle in ["conflict.toml", "[node.params.zmp] velocity", "--velocity"] {
        assert!(log.contains(needle), "lacks {needle:?}: {log}");
    }
    assert!(!out.exists(), "a recording folder was made");

    // The bound `kennel command` applies to an operator's velocity (it was not checked).
    let too_fast = run(&path, &["--velocity", "100,0"]);
    let log = text(&too_fast);
    assert!(!too_fast.status.success(), "{log}");
    assert!(
        log.contains(
            "--velocity: parameter `velocity`: [100, 0] m/s: the speed must be at most 1.5 m/s"
        ),
        "{log}"
    );
    assert!(!out.exists(), "a recording folder was made");
}
