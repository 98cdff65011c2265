//! `kennel reproduce paper-a`: paper A's experiment. The A1 walks paper A's four-region course
//! with `vmc`, `zmp` and `terrain-vmc` on the estimate; Table 1 is the mean terrain complexity
//! C_m per region (from the terrain-vmc run), Table 2 the standard deviation of the roll error
//! and of the y linear-momentum error per region and algorithm.

use super::experiment::Experiment;
use super::plots::{self, Line, Panel};
use super::seeds::Figure;
use super::series::{self, Row, RunData};
use super::stats::{FallCheck, Spread, improvement};
use super::{Finding, Reproduction};
use anyhow::Result;
use serde::Serialize;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

const GRAPH: &str = include_str!("../../../graphs/terrain-vmc-regions.toml");
pub const VARIANTS: [&str; 3] = ["vmc", "zmp", "terrain-vmc"];
const OURS: usize = 2;
/// Command speed of every variant, m/s (the graph's).
const SPEED: f64 = 0.5;
/// Simulated run length: full covers all of region 4 (which ends at 22 m), quick its start.
const DURATION_S: f64 = 70.0;
const QUICK_DURATION_S: f64 = 46.0;
/// Ticks before this are the stand-up and the speed ramp, not walking over a region, s.
const WALKING_FROM_S: f64 = 3.0;
/// x-boundaries of the regions of `paper-a-regions`, m (sim_plant's scenario).
const REGION_BANDS: [(f64, f64); 4] = [(0.0, 4.0), (4.0, 10.0), (10.0, 16.0), (16.0, 22.0)];

/// Paper A's Table 1: mean C_m per region (rows) and axis x, y, z.
const PAPER_TABLE1: [[f64; 3]; 4] = [
    [0.0239, 0.1027, 0.0064],
    [0.1129, 0.1979, 0.1227],
    [0.1964, 0.2688, 0.1922],
    [0.0385, 0.0903, 0.0239],
];
/// Paper A's Table 2 per variant (VARIANTS order): (roll, y momentum) std per region.
const PAPER_TABLE2: [[[f64; 2]; 4]; 3] = [
    [
        [0.1267, 0.2432],
        [0.1272, 0.2759],
        [0.1475, 0.3335],
        [0.0812, 0.1698],
    ],
    [
        [0.1442, 0.2773],
        [0.1337, 0.2647],
        [0.0933, 0.2216],
        [0.1092, 0.2309],
    ],
    [
        [0.1015, 0.1898],
        [0.0920, 0.1706],
        [0.0816, 0.1635],
        [0.0719, 0.1371],
    ],
];

#[derive(Debug, Serialize)]
pub struct RegionStats {
    pub region: u8,
    pub ticks: u64,
    /// Std of the roll error (true roll minus the commanded roll), rad.
    pub roll_std: f64,
    /// Std of the y linear-momentum error (true minus desired), kg m/s.
    pub y_momentum_std: f64,
}

#[derive(Debug, Serialize)]
pub struct VariantRun {
    pub variant: String,
    pub recording: String,
    pub fall: FallCheck,
    pub regions: Vec<RegionStats>,
}

#[derive(Debug, Serialize)]
pub struct RegionComplexity {
    pub region: u8,
    /// Completed gait cycles counted in the region.
    pub cycles: u64,
    pub complexity: [f64; 3],
    pub paper: [f64; 3],
}

#[derive(Debug, Serialize)]
pub struct PaperA {
    pub seed: u64,
    pub quick: bool,
    pub duration_s: f64,
    pub runs: Vec<VariantRun>,
    /// Table 1, from the terrain-vmc run.
    pub complexity: Vec<RegionComplexity>,
    /// terrain-vmc's roll-std improvement over vmc per region, ours and the paper's.
    pub roll_improvement: Vec<[f64; 2]>,
    pub findings: Vec<Finding>,
}

/// What [`experiments`] sets in each run's graph besides `experiment::SET_IN_EVERY_RUN`, which a
/// `--set` may not change.
pub const SET_HERE: &[(&[&str], &str)] = &[
    (
        &["controller", "params", "variant"],
        "it runs vmc, zmp and terrain-vmc",
    ),
    (
        &["controller", "params", "vmc", "velocity"],
        "every variant walks paper A's 0.5 m/s",
    ),
    (
        &["controller", "params", "zmp", "velocity"],
        "every variant walks paper A's 0.5 m/s",
    ),
];

pub fn experiments(seed: u64, quick: bool) -> Result<Vec<Experiment>> {
    VARIANTS
        .iter()
        .map(|variant| {
            let mut e = Experiment::from_graph_text(variant, GRAPH)?;
            e.set("seed", seed as i64);
            e.set(
                "duration_s",
                if quick { QUICK_DURATION_S } else { DURATION_S },
            );
            e.set("name", format!("paper-a-{variant}"));
            e.set_param("controller", &["variant"], *variant)?;
            let table = if *variant == "zmp" { "zmp" } else { "vmc" };
            e.set_param(
                "controller",
                &[table, "velocity"],
                toml::Value::Array(vec![SPEED.into(), 0.0.into()]),
            )?;
            Ok(e)
        })
        .collect()
}

/// Total mass of the course graph's plant robot, kg: the recordings carry the desired
/// momentum, not the mass the controller divided by.
fn robot_mass() -> Result<f64> {
    let graph: crate::graph::Graph = toml::from_str(GRAPH)?;
    series::robot_mass("graphs/terrain-vmc-regions.toml", &graph)
}

fn region_stats(rows: &[Row<'_>], mass: f64) -> Vec<RegionStats> {
    let mut spreads = [[Spread::default(); 2]; 4];
    for r in rows.iter().filter(|r| r.t >= WALKING_FROM_S) {
        let region = r.truth.terrain_region as usize;
        if !(1..=4).contains(&region) {
            continue;
        }
        let s = &mut spreads[region - 1];
        s[0].push(r.orientation_error()[0]);
        s[1].push(r.y_momentum_error(mass));
    }
    spreads
        .iter()
        .enumerate()
        .map(|(i, [roll, y])| RegionStats {
            region: i as u8 + 1,
            ticks: roll.count(),
            roll_std: roll.std(),
            y_momentum_std: y.std(),
        })
        .collect()
}

/// Mean C_m per region, one value per completed gait cycle, counted in the region of the
/// cycle's middle tick (a cycle straddling a border counts where most of it was walked).
/// Cycles before `WALKING_FROM_S` (stand-up, speed ramp) are left out, as in Table 2.
fn region_complexity(data: &RunData) -> Vec<RegionComplexity> {
    let region: HashMap<u64, (u8, f64)> = data
        .truth
        .iter()
        .map(|t| {
            let time = t.header.sim_time_ns as f64 * 1e-9;
            (t.header.origin_seq, (t.terrain_region, time))
        })
        .collect();
    let mut means = [[Spread::default(); 3]; 4];
    let (mut last_cycle, mut cycle_start) = (0, 0);
    for a in &data.terrain {
        if a.gait_cycle == last_cycle {
            continue;
        }
        last_cycle = a.gait_cycle;
        let end = a.header.origin_seq;
        let middle = (cycle_start + end) / 2;
        cycle_start = end;
        if let Some(&(r @ 1..=4, time)) = region.get(&middle)
            && time >= WALKING_FROM_S
        {
            for (m, c) in means[r as usize - 1].iter_mut().zip(a.complexity) {
                m.push(c);
            }
        }
    }
    means
        .iter()
        .enumerate()
        .map(|(i, m)| RegionComplexity {
            region: i as u8 + 1,
            cycles: m[0].count(),
            complexity: m.map(|s| s.mean()),
            paper: PAPER_TABLE1[i],
        })
        .collect()
}

fn findings(runs: &[VariantRun], complexity: &[RegionComplexity]) -> Vec<Finding> {
    let mut out = Vec::new();
    for run in runs {
        out.push(Finding::new(
            format!("{} walks the course without falling", run.variant),
            run.fall.fell_at_s.is_none(),
        ));
    }
    for (metric, pick) in [
        (
            "roll",
            (|s: &RegionStats| s.roll_std) as fn(&RegionStats) -> f64,
        ),
        ("y-momentum", |s: &RegionStats| s.y_momentum_std),
    ] {
        for (baseline, run) in runs.iter().enumerate().filter(|(i, _)| *i != OURS) {
            for region in 0..4 {
                let ours = pick(&runs[OURS].regions[region]);
                out.push(Finding::new(
                    format!(
                        "terrain-vmc's {metric} deviation is below {}'s in region {}",
                        VARIANTS[baseline],
                        region + 1
                    ),
                    ours < pick(&run.regions[region]),
                ));
            }
        }
    }
    let c = |r: usize, axis: usize| complexity[r].complexity[axis];
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        out.push(Finding::new(
            format!("C_m[{name}] is ordered region 3 > region 2 > regions 1 and 4"),
            c(2, axis) > c(1, axis) && c(1, axis) > c(0, axis).max(c(3, axis)),
        ));
    }
    out
}

/// The tables and findings from the runs of [`experiments`], in their order.
pub fn analyse(seed: u64, quick: bool, recordings: &[RunData]) -> Result<PaperA> {
    let mass = robot_mass()?;
    let mut runs = Vec::new();
    let mut complexity = Vec::new();
    for (variant, data) in VARIANTS.iter().zip(recordings) {
        let rows = data.rows();
        runs.push(VariantRun {
            variant: variant.to_string(),
            recording: data.path.clone(),
            fall: data.fall_check(),
            regions: region_stats(&rows, mass),
        });
        if *variant == VARIANTS[OURS] {
            complexity = region_complexity(data);
        }
    }
    let roll_improvement = (0..4)
        .map(|r| {
            let ours = improvement(runs[0].regions[r].roll_std, runs[OURS].regions[r].roll_std);
            let paper = improvement(PAPER_TABLE2[0][r][0], PAPER_TABLE2[OURS][r][0]);
            [ours, paper]
        })
        .collect();
    let findings = findings(&runs, &complexity);
    Ok(PaperA {
        seed,
        quick,
        duration_s: if quick { QUICK_DURATION_S } else { DURATION_S },
        runs,
        complexity,
        roll_improvement,
        findings,
    })
}

impl Reproduction for PaperA {
    fn findings(&self) -> &[Finding] {
        &self.findings
    }

    /// terrain-vmc's roll improvement over vmc per region, %.
    fn figures(&self) -> Vec<Figure> {
        self.roll_improvement
            .iter()
            .enumerate()
            .map(|(i, [ours, paper])| Figure {
                name: format!(
                    "terrain-vmc's roll improvement over vmc, region {} (%)",
                    i + 1
                ),
                ours: 100.0 * ours,
                paper: 100.0 * paper,
            })
            .collect()
    }

    fn markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Paper A on `paper-a-regions` (seed {}, {} s{})\n",
            self.seed,
            self.duration_s,
            if self.quick { ", quick" } else { "" }
        );
        md.push_str("| variant | fell | reached x (m) |\n|---|---|---|\n");
        for r in &self.runs {
            let fell = r
                .fall
                .fell_at_s
                .map_or("no".into(), |t| format!("at {t:.1} s"));
            let _ = writeln!(md, "| {} | {fell} | {:.1} |", r.variant, r.fall.final_x_m);
        }
        md.push_str(
            "\n## Table 1: mean C_m per region (terrain-vmc run)\n\n\
             | region | cycles | C_m x | C_m y | C_m z | paper x | paper y | paper z |\n\
             |---|---|---|---|---|---|---|---|\n",
        );
        for c in &self.complexity {
            let _ = writeln!(
                md,
                "| {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                c.region,
                c.cycles,
                c.complexity[0],
                c.complexity[1],
                c.complexity[2],
                c.paper[0],
                c.paper[1],
                c.paper[2]
            );
        }
        md.push_str(
            "\n## Table 2: std of the roll error (rad) and the y momentum error (kg m/s)\n\n\
             | algorithm | R1 roll | R1 y | R2 roll | R2 y | R3 roll | R3 y | R4 roll | R4 y |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
        for (run, paper) in self.runs.iter().zip(PAPER_TABLE2) {
            let _ = write!(md, "| {} |", run.variant);
            for s in &run.regions {
                let _ = write!(md, " {:.4} | {:.4} |", s.roll_std, s.y_momentum_std);
            }
            let _ = write!(md, "\n| paper: {} |", run.variant);
            for [roll, y] in paper {
                let _ = write!(md, " {roll:.4} | {y:.4} |");
            }
            md.push('\n');
        }
        md.push_str(
            "\n## terrain-vmc's roll-deviation improvement over vmc\n\n\
             | region | ours | paper |\n|---|---|---|\n",
        );
        for (i, [ours, paper]) in self.roll_improvement.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | {:.0} % | {:.0} % |",
                i + 1,
                100.0 * ours,
                100.0 * paper
            );
        }
        md.push_str(&super::findings_markdown(&self.findings));
        md
    }
}

/// The plots of paper A's figures 1-3 and the step period.
pub fn plot(out: &Path, data: &[RunData]) -> Result<Vec<std::path::PathBuf>> {
    let rows: Vec<Vec<Row<'_>>> = data.iter().map(RunData::rows).collect();
    let ours = &rows[OURS];
    let bands: Vec<(f64, f64, String)> = REGION_BANDS
        .iter()
        .enumerate()
        .map(|(i, (a, b))| (*a, *b, format!("region {}", i + 1)))
        .collect();
    let thin = 10;
    let mut written = Vec::new();
    let mut write = |name: &str, panels: &[Panel<'_>]| -> Result<()> {
        let path = out.join(name);
        plots::write_svg(&path, panels)?;
        written.push(path);
        Ok(())
    };

    let axis_lines = |f: &dyn Fn(&Row<'_>) -> Option<[f64; 3]>, x: &dyn Fn(&Row<'_>) -> f64| {
        ["x", "y", "z"]
            .iter()
            .enumerate()
            .map(|(a, name)| {
                let points = ours
                    .iter()
                    .filter_map(|r| f(r).map(|v| (x(r), v[a])))
                    .step_by(thin)
                    .collect();
                Line::new(*name, points)
            })
            .collect::<Vec<_>>()
    };
    write(
        "complexity.svg",
        &[Panel {
            title: "terrain-vmc: terrain complexity C_m along the course".into(),
            x_label: "x (m)",
            y_label: "C_m",
            lines: axis_lines(&|r| r.terrain.map(|a| a.complexity), &|r| r.x()),
            bands: &bands,
            ..Default::default()
        }],
    )?;
    write(
        "disturbance_compensation.svg",
        &[Panel {
            title: "terrain-vmc: disturbance compensation F_c".into(),
            x_label: "t (s)",
            y_label: "F_c (N)",
            lines: axis_lines(&|r| Some(r.diagnostics.disturbance_force), &|r| r.t),
            bands: &[],
            ..Default::default()
        }],
    )?;
    let vmc_vs_ours = |f: &dyn Fn(&Row<'_>) -> Option<f64>| -> Vec<Line> {
        [0, OURS]
            .iter()
            .map(|&v| {
                let points = rows[v]
                    .iter()
                    .filter_map(|r| f(r).map(|y| (r.t, y)))
                    .step_by(thin / 2)
                    .collect();
                Line::new(VARIANTS[v], points)
            })
            .collect()
    };
    let stance_force = |axis: usize| {
        move |r: &Row<'_>| (r.diagnostics.stance[0] == 1).then_some(r.diagnostics.foot_force[axis])
    };
    let panels: Vec<Panel<'_>> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(axis, name)| Panel {
            title: format!("front-right stance force {name}: vmc against terrain-vmc"),
            x_label: "t (s)",
            y_label: "force (N)",
            lines: vmc_vs_ours(&stance_force(axis)),
            bands: &[],
            ..Default::default()
        })
        .collect();
    write("stance_forces.svg", &panels)?;
    let mass = robot_mass()?;
    let velocity_lines = |v: usize| {
        let desired = rows[v]
            .iter()
            .map(|r| (r.x(), r.diagnostics.desired_momentum[0] / mass));
        let actual = rows[v]
            .iter()
            .map(|r| (r.x(), r.truth.base_linear_velocity[0]));
        vec![
            Line::new("desired", plots::thin(desired, thin)),
            Line::new("actual (ground truth)", plots::thin(actual, thin)),
        ]
    };
    let velocity_panels: Vec<Panel<'_>> = [0, OURS]
        .iter()
        .map(|&v| Panel {
            title: format!("{}: desired and actual forward velocity", VARIANTS[v]),
            x_label: "x (m)",
            y_label: "v_x (m/s)",
            lines: velocity_lines(v),
            bands: &bands,
            ..Default::default()
        })
        .collect();
    write("velocity.svg", &velocity_panels)?;
    let period_lines = [0, OURS]
        .iter()
        .map(|&v| {
            // A standing controller reports no period (0).
            let points = rows[v]
                .iter()
                .filter(|r| r.diagnostics.step_period > 0.0)
                .map(|r| (r.x(), r.diagnostics.step_period));
            Line::new(VARIANTS[v], plots::thin(points, thin))
        })
        .collect();
    write(
        "step_period.svg",
        &[Panel {
            title: "step period T_c along the course".into(),
            x_label: "x (m)",
            y_label: "T_c (s)",
            lines: period_lines,
            bands: &bands,
            ..Default::default()
        }],
    )?;
    Ok(written)
}
