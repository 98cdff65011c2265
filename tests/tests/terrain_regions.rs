//! Paper A's Table 1 ordering on its course: `vmc` trots the whole of `paper-a-regions` on the
//! estimate with the terrain evaluator running, the run is recorded, and
//! scripts/region_complexity.py (the user-facing tool, here with --json) gives the mean C_m per
//! region, one value per gait cycle. In every axis region 3 (high slopes) must be the most
//! complex and region 2 (moderate slopes) second, both above region 1 (flat) and region 4 (mild
//! slopes), with every value in [0, 1].

use kennel_tests::{Scratch, kennel, mcap_python, stack_graph, text, workspace_root};
use std::process::Command;

/// Mean C_m (x, y, z) and cycle count of each region 1..=4, and the robot's final x.
fn region_means(recording: &std::path::Path) -> ([[f64; 3]; 4], [u64; 4], f64) {
    let out = Command::new(mcap_python())
        .arg(workspace_root().join("scripts/region_complexity.py"))
        .arg(recording)
        .arg("--json")
        .output()
        .expect("running region_complexity.py");
    assert!(out.status.success(), "region_complexity.py: {}", text(&out));
    let json: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("region_complexity.py prints JSON");
    let mut means = [[0.0; 3]; 4];
    let mut cycles = [0; 4];
    for r in 0..4 {
        let region = &json["regions"][(r + 1).to_string()];
        cycles[r] = region["cycles"].as_u64().unwrap_or(0);
        for (axis, m) in means[r].iter_mut().enumerate() {
            *m = region["complexity"][axis]
                .as_f64()
                .unwrap_or_else(|| panic!("region {} axis {axis} in {json}", r + 1));
        }
    }
    let final_x = json["final_x"].as_f64().expect("final_x");
    (means, cycles, final_x)
}

#[test]
fn mean_complexity_per_region_is_ordered_as_in_paper_a_table_1() {
    let scratch = Scratch::new("terrain-regions");
    // 55 s at 0.5 m/s: about 20 m, past region 3's end at 16 m.
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            55.0,
            2,
            "[node.params.terrain]\nscenario = \"paper-a-regions\"",
            "vmc",
            "[[node]]\nname = \"terrain\"\nkind = \"terrain\"\nrate_hz = 500.0\n",
        ),
    );
    let recording = scratch.0.join("run.mcap");
    let out = kennel(&[
        "run",
        graph.to_str().expect("utf-8"),
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));

    let (means, cycles, final_x) = region_means(&recording);
    eprintln!("region  cycles  C_m[x]  C_m[y]  C_m[z]   (final x {final_x:.2} m)");
    for r in 0..4 {
        eprintln!(
            "{:>6}  {:>6}  {:.4}  {:.4}  {:.4}",
            r + 1,
            cycles[r],
            means[r][0],
            means[r][1],
            means[r][2]
        );
    }
    // The robot crossed region 3 and walked well into region 4 (which starts at 16 m), so
    // every region has a mean over many gait cycles (a cycle is 0.45 s, about 0.17 m).
    assert!(final_x > 17.5, "walked only to x = {final_x:.2} m");
    for (r, n) in cycles.iter().enumerate() {
        assert!(*n >= 10, "region {}: only {n} gait cycles", r + 1);
    }
    for (r, m) in means.iter().enumerate() {
        for (axis, c) in m.iter().enumerate() {
            assert!(
                (0.0..=1.0).contains(c),
                "region {} axis {axis}: C_m {c} not in [0, 1]",
                r + 1
            );
        }
    }
    let [r1, r2, r3, r4] = means;
    for axis in 0..3 {
        let name = ["x", "y", "z"][axis];
        assert!(
            r3[axis] > r2[axis],
            "{name}: region 3 {:.4} not above region 2 {:.4}",
            r3[axis],
            r2[axis]
        );
        let low = r1[axis].max(r4[axis]);
        assert!(
            r2[axis] > low,
            "{name}: region 2 {:.4} not above regions 1 and 4 ({:.4}, {:.4})",
            r2[axis],
            r1[axis],
            r4[axis]
        );
    }
}
