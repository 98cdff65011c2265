//! `kennel reproduce paper-a|paper-b --quick`: every run is recorded, the tables are written as
//! markdown and JSON and the plots as SVG, and the papers' findings that our simulator bears out
//! hold. The ones it does not (docs/results.md says why) are named here and not asserted; the
//! test fails if one of them stops being reported.

use kennel_tests::{Scratch, kennel, text};
use std::path::Path;

/// Runs a quick reproduction into a scratch folder and returns its tables.json.
fn reproduce(paper: &str, scratch: &Scratch) -> serde_json::Value {
    let out_dir = scratch.0.join("results");
    let out_arg = out_dir.to_str().expect("utf-8");
    let out = kennel(&["reproduce", paper, "--quick", "--out", out_arg]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    eprintln!("{}", String::from_utf8_lossy(&out.stdout));
    check_results(&out_dir)
}

/// The tables.json of a results folder, after checking its tables, plots and recordings.
fn check_results(out_dir: &Path) -> serde_json::Value {
    let md = std::fs::read_to_string(out_dir.join("tables.md")).expect("tables.md");
    assert!(md.contains("Table 2"), "{md}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("tables.json")).expect("tables.json"))
            .expect("tables.json is JSON");
    let entries = std::fs::read_dir(out_dir).expect("results folder");
    let files: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    for f in files
        .iter()
        .filter(|f| f.ends_with(".svg") || f.ends_with(".mcap"))
    {
        let size = std::fs::metadata(out_dir.join(f)).map_or(0, |m| m.len());
        assert!(size > 1000, "{f} is only {size} bytes");
    }
    assert!(
        files.iter().any(|f| f.ends_with(".svg")),
        "no plots: {files:?}"
    );
    json
}

/// Asserts every finding holds but those in `not_reproduced`, which must still be reported
/// (whether they hold or not: they are not asserted).
fn check_findings(json: &serde_json::Value, not_reproduced: &[&str]) {
    let findings = json["findings"].as_array().expect("findings");
    assert!(!findings.is_empty());
    for f in findings {
        let claim = f["claim"].as_str().expect("claim");
        let holds = f["holds"].as_bool().expect("holds");
        if !not_reproduced.contains(&claim) {
            assert!(holds, "does not hold: {claim}\n{json:#}");
        }
    }
    for claim in not_reproduced {
        assert!(
            findings.iter().any(|f| f["claim"] == *claim),
            "finding {claim} is no longer reported"
        );
    }
}

fn recording_exists(dir: &Path, name: &str) -> bool {
    dir.join("results").join(format!("{name}.mcap")).exists()
}

#[test]
fn paper_a_quick_reproduction_bears_out_its_findings() {
    let scratch = Scratch::new("reproduce-a");
    let json = reproduce("paper-a", &scratch);
    for variant in ["vmc", "zmp", "terrain-vmc"] {
        assert!(recording_exists(&scratch.0, variant), "{variant}.mcap");
    }
    // Every region was walked, and every C_m is a fraction.
    for region in json["complexity"].as_array().expect("complexity") {
        assert!(region["cycles"].as_u64().expect("cycles") >= 5, "{region}");
        for c in region["complexity"].as_array().expect("values") {
            let c = c.as_f64().expect("C_m");
            assert!((0.0..=1.0).contains(&c), "{region}");
        }
    }
    check_findings(&json, &PAPER_A_NOT_REPRODUCED);
    // Analysed again, the recordings must be of the run asked for: their tables would be
    // titled with the seed and length given, and land in that seed's place in a document.
    let out_dir = scratch.0.join("results");
    let out_arg = out_dir.to_str().expect("utf-8");
    let again = kennel(&[
        "reproduce",
        "paper-a",
        "--from-recordings",
        "--quick",
        "--out",
        out_arg,
    ]);
    assert!(again.status.success(), "{}", text(&again));
    // Another run's recording in terrain-vmc's place is refused, naming where the graphs
    // differ, instead of being analysed as terrain-vmc.
    std::fs::copy(out_dir.join("vmc.mcap"), out_dir.join("terrain-vmc.mcap")).expect("copy");
    for (args, says) in [
        (vec!["--quick", "--seed", "7"], "not the seed 7 asked for"),
        (vec![], "--quick must be given as it was"),
        (
            vec!["--quick"],
            "terrain-vmc.mcap: not a recording of this build's `terrain-vmc` run: its graph \
             differs at `",
        ),
    ] {
        let mut all = vec![
            "reproduce",
            "paper-a",
            "--from-recordings",
            "--out",
            out_arg,
        ];
        all.extend(args);
        let out = kennel(&all);
        let log = text(&out);
        assert!(!out.status.success(), "accepted: {log}");
        assert!(log.contains(says) && log.contains(".mcap"), "{log}");
    }
}

/// Paper A's claims not asserted (docs/results.md, seeds 1-24). On flat ground (region 1)
/// terrain-vmc holds the roll better than our `zmp` baseline on 12 of 24 seeds (0.0029 rad
/// both on the mean), and in region 4 on 22 of 24 (0.0039 against 0.0045). Asserted:
/// terrain-vmc below vmc in every region (region 1: 23 of 24, the others 24 of 24) and below
/// zmp in regions 2 and 3, the y-momentum findings and C_m's order on every axis (24 of 24).
const PAPER_A_NOT_REPRODUCED: [&str; 2] = [
    "terrain-vmc's roll deviation is below zmp's in region 1",
    "terrain-vmc's roll deviation is below zmp's in region 4",
];

/// A results document with hand-written prose around paper B's blocks.
const RESULTS_DOC: &str = "# Results\n\nProse before.\n\n\
<!-- kennel reproduce paper-b summary -->\nstale\n<!-- end kennel reproduce -->\n\n\
Prose between.\n\n\
<!-- kennel reproduce paper-b seed 3 -->\nstale\n<!-- end kennel reproduce -->\n\n\
Prose after.\n";

/// Paper B over two seeds: each seed's tables in `seed-<N>/`, their spread in summary.json,
/// and both written into a results document between its markers (`--results-doc`).
#[test]
fn paper_b_quick_reproduction_over_two_seeds_bears_out_its_findings() {
    let scratch = Scratch::new("reproduce-b");
    let out_dir = scratch.0.join("results");
    let out_arg = out_dir.to_str().expect("utf-8");
    std::fs::create_dir_all(scratch.0.join("doc")).expect("doc dir");
    let doc = scratch.write("doc/results.md", RESULTS_DOC);
    let out = kennel(&[
        "reproduce",
        "paper-b",
        "--quick",
        "--seed",
        "2,3",
        "--out",
        out_arg,
        "--results-doc",
        doc.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let written = std::fs::read_to_string(&doc).expect("results doc");
    assert!(!written.contains("stale"), "{written}");
    for prose in ["Prose before.", "Prose between.", "Prose after."] {
        assert!(written.contains(prose), "{written}");
    }
    assert!(
        written.contains("| figure | seed 2 | seed 3 |"),
        "{written}"
    );
    assert!(written.contains("## Paper B (seed 3, quick)"), "{written}");
    assert!(
        written.contains("](results/paper-b/orientation.svg)"),
        "{written}"
    );
    assert!(
        written.contains("](results/paper-b/stiffness.svg)"),
        "{written}"
    );
    assert!(
        written.contains("](results/paper-b/recovery.svg)"),
        "{written}"
    );
    let plot = doc
        .parent()
        .expect("dir")
        .join("results/paper-b/orientation.svg");
    assert!(plot.exists(), "{}", plot.display());
    for seed in [2, 3] {
        let dir = out_dir.join(format!("seed-{seed}"));
        let json = check_results(&dir);
        assert_eq!(json["seed"], seed);
        for name in ["erkf-slope", "rugged-sawbc", "rugged-hp", "rugged-sp"] {
            assert!(
                dir.join(format!("{name}.mcap")).exists(),
                "seed {seed}: {name}.mcap"
            );
        }
        let rows = json["table1"].as_array().expect("table1");
        assert_eq!(rows.len(), 6);
        check_findings(&json, &PAPER_B_NOT_REPRODUCED);
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).expect("summary.json"))
            .expect("summary.json is JSON");
    assert_eq!(summary["seeds"], serde_json::json!([2, 3]));
    let figures = summary["figures"].as_array().expect("figures");
    // σ roll / pitch / yaw, recovery, first return and settled roll error of three variants,
    // sawbc's recovery and first-return speed-ups over sp and hp, and six ErKF RMSEs.
    assert_eq!(figures.len(), 28, "{summary:#}");
    let figure = |name: &str| {
        figures
            .iter()
            .find(|f| f["name"] == name)
            .unwrap_or_else(|| panic!("no figure {name}: {summary:#}"))
    };
    for ((other, paper_percent), (speedup, time)) in
        [("sp", 32.8), ("hp", 49.8)].into_iter().flat_map(|o| {
            [
                (o, ("recovery", "recovery")),
                (o, ("first-return", "first return")),
            ]
        })
    {
        let speedup = figure(&format!("sawbc's {speedup} speed-up over {other} (%)"));
        let paper = speedup["paper"].as_f64().expect("paper speed-up");
        assert!((paper - paper_percent).abs() < 0.1, "{speedup}");
        for seed in 0..2 {
            let recovery = |v: &str| figure(&format!("{v} {time} (s)"))["per_seed"][seed].as_f64();
            let expected = match (recovery("sawbc"), recovery(other)) {
                (Some(ours), Some(theirs)) => Some(100.0 * (theirs - ours) / theirs),
                _ => None,
            };
            let got = speedup["per_seed"][seed].as_f64();
            match (expected, got) {
                (Some(e), Some(g)) => assert!((e - g).abs() < 1e-9, "{speedup}"),
                (None, None) => {}
                _ => panic!("speed-up and recoveries disagree: {speedup}"),
            }
        }
    }
    // Where each return settles, a few millirad off the commanded roll on either side: well
    // inside the band once recovered (paper B gives no such figure). The first return comes
    // no later than the settling, which an overshoot can only delay.
    for v in ["sawbc", "hp", "sp"] {
        for seed in 0..2 {
            let time = |t: &str| figure(&format!("{v} {t} (s)"))["per_seed"][seed].as_f64();
            if let (Some(settling), first) = (time("recovery"), time("first return")) {
                let first = first.expect("a settled run has returned");
                assert!(
                    first <= settling,
                    "{v}, seed {}: {first} > {settling}",
                    seed + 2
                );
            }
        }
        let settled = figure(&format!("{v} settled roll error (rad)"));
        assert!(settled["paper"].is_null(), "{settled}");
        for seed in 0..2 {
            let e = settled["per_seed"][seed]
                .as_f64()
                .expect("the runs outlast the window");
            assert!(e.abs() < 0.02, "{settled}");
        }
    }
    for f in figures {
        assert_eq!(f["per_seed"].as_array().map(Vec::len), Some(2), "{f}");
        if let (Some(min), Some(mean), Some(max)) =
            (f["min"].as_f64(), f["mean"].as_f64(), f["max"].as_f64())
        {
            assert!(min <= mean && mean <= max, "{f}");
        }
    }
    for f in summary["findings"].as_array().expect("findings") {
        assert_eq!(f["of"], 2, "{f}");
        assert!(f["holds_in"].as_u64().expect("holds_in") <= 2, "{f}");
    }
    let md = std::fs::read_to_string(out_dir.join("summary.md")).expect("summary.md");
    assert!(md.contains("seed 2 | seed 3 |"), "{md}");
}

/// Paper B's claims not asserted (docs/results.md, seeds 1-24). On the estimate, on rugged
/// ground, the fixed high stiffness (hp) holds the trunk best in roll and pitch on every seed
/// and in yaw on 23 of 24. sawbc's roll deviation is below sp's on 20 of 24 seeds and its yaw
/// deviation on 21 of 24: too thin to assert on two. sawbc recovers from the push faster than
/// hp on 12 of 24 seeds (each seed pushes at its own phase of the gait cycle), 6 % on the mean;
/// on seeds 2 and 3 of the full runs it is 0.5 % and 8 % behind it. Asserted: sawbc has a
/// lower pitch deviation than sp (24 of 24), and recovers faster than sp on the test's seeds 2
/// and 3 (by 32.3 % and 32.1 % in the full runs; it does on 19 of 24 seeds, and sp is first
/// at five phases near the start of the gait cycle).
const PAPER_B_NOT_REPRODUCED: [&str; 6] = [
    "sawbc's roll deviation is below hp's",
    "sawbc's pitch deviation is below hp's",
    "sawbc's yaw deviation is below hp's",
    "sawbc recovers from the push faster than hp",
    "sawbc's roll deviation is below sp's",
    "sawbc's yaw deviation is below sp's",
];
