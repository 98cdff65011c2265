//! A recorded run decoded and lined up by plant tick: every controller-diagnostics sample with
//! the ground truth, estimate and newest terrain assessment of its tick.

use super::stats::FallCheck;
use crate::graph::{self, Graph};
use anyhow::{Result, bail};
use kennel_recorder::playback::Playback;
use shared_types::{ControllerDiagnostics, Estimate, GroundTruth, TerrainAssessment, topics};
use sim_plant::walk_log::WalkLog;
use std::collections::HashMap;
use std::path::Path;

/// A recorded run's samples.
pub struct RunData {
    pub path: String,
    /// The recorded graph's source (`reproduction vmc`, or `... with --set ...` when changed).
    pub graph_source: Option<String>,
    /// The seed and the length (s) the run had (its `kennel.run` metadata).
    pub seed: Option<u64>,
    pub duration_s: Option<f64>,
    /// The graph file as it ran (the recording's attachment).
    pub graph_text: Option<String>,
    /// The run stopped before its planned length (`kennel.recording`'s `ended_early`), or the
    /// recorder did not finish the file.
    pub ended_early: bool,
    pub truth: Vec<GroundTruth>,
    pub estimates: Vec<Estimate>,
    pub terrain: Vec<TerrainAssessment>,
    pub diagnostics: Vec<ControllerDiagnostics>,
}

/// One controller tick with what happened at it.
#[derive(Clone, Copy)]
pub struct Row<'a> {
    /// Simulated time, s.
    pub t: f64,
    pub truth: &'a GroundTruth,
    pub diagnostics: &'a ControllerDiagnostics,
    /// The newest assessment published at or before this tick.
    pub terrain: Option<&'a TerrainAssessment>,
}

impl RunData {
    pub fn read(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let playback = Playback::read(&name)?;
        let data = Self {
            truth: playback.decode(topics::GROUND_TRUTH)?,
            // Before alignment an estimate is a placeholder, not a belief to score.
            estimates: playback
                .decode::<Estimate>(topics::ESTIMATE)?
                .into_iter()
                .filter(|e| e.aligned == 1)
                .collect(),
            terrain: playback.decode(topics::TERRAIN)?,
            diagnostics: playback.decode(topics::CONTROLLER_DIAGNOSTICS)?,
            graph_source: playback.graph_source.clone(),
            seed: playback.run.get("seed").and_then(|s| s.parse().ok()),
            duration_s: playback.run.get("duration_s").and_then(|s| s.parse().ok()),
            graph_text: playback.graph_text.clone(),
            ended_early: playback.recording.get("ended_early").map(String::as_str) != Some("false"),
            path: name,
        };
        if data.truth.is_empty() || data.diagnostics.is_empty() {
            bail!(
                "{}: the recording has no ground truth or no controller diagnostics",
                data.path
            );
        }
        Ok(data)
    }

    /// Every diagnostics sample whose tick has a ground truth, in tick order.
    pub fn rows(&self) -> Vec<Row<'_>> {
        let truth: HashMap<u64, &GroundTruth> = self
            .truth
            .iter()
            .map(|t| (t.header.origin_seq, t))
            .collect();
        let mut terrain = self.terrain.iter().peekable();
        let mut newest: Option<&TerrainAssessment> = None;
        let mut rows = Vec::with_capacity(self.diagnostics.len());
        for d in &self.diagnostics {
            let tick = d.header.origin_seq;
            while let Some(a) = terrain.next_if(|a| a.header.origin_seq <= tick) {
                newest = Some(a);
            }
            if let Some(t) = truth.get(&tick) {
                rows.push(Row {
                    t: d.header.sim_time_ns as f64 * 1e-9,
                    truth: t,
                    diagnostics: d,
                    terrain: newest,
                });
            }
        }
        rows
    }
}

#[cfg(test)]
impl RunData {
    /// A run of these samples alone (no estimates, no terrain, no metadata), for the
    /// analyses' tests.
    pub fn of_samples(truth: Vec<GroundTruth>, diagnostics: Vec<ControllerDiagnostics>) -> Self {
        Self {
            path: "run.mcap".into(),
            graph_source: None,
            seed: None,
            duration_s: None,
            graph_text: None,
            ended_early: false,
            truth,
            estimates: Vec::new(),
            terrain: Vec::new(),
            diagnostics,
        }
    }
}

impl RunData {
    /// Whether and when the robot fell, and how far it got (`sim_plant::walk_log`'s rule, the
    /// one the plant logs at the end of a run).
    pub fn fall_check(&self) -> FallCheck {
        let mut log = WalkLog::default();
        self.truth
            .iter()
            .for_each(|t| log.observe(t.header.sim_time_ns as f64 * 1e-9, t));
        FallCheck {
            fell_at_s: log.fell_at_s(),
            final_x_m: log.max_x_m(),
        }
    }
}

pub use robot_model::attitude::roll_pitch_yaw;

/// An angle difference wrapped to (-pi, pi].
pub fn angle_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// The total mass of the plant robot of `graph` (read from `source`), kg, for the momentum
/// errors (the recordings carry the desired momentum, not the mass the controller divided by).
pub fn robot_mass(source: &str, graph: &Graph) -> Result<f64> {
    let Some(plant) = graph
        .nodes
        .iter()
        .find(|n| n.kind.as_deref() == Some(graph::PLANT_KIND))
    else {
        bail!("{source}: the graph has no sim_plant node");
    };
    let robot = match plant.params.get("robot") {
        None => robot_model::default_robot(),
        Some(toml::Value::String(r)) => r.clone(),
        Some(other) => bail!(
            "{source}: node \"{}\": params.robot must be a string, got {other}",
            plant.name
        ),
    };
    let model = robot_model::load_robot_param(&robot)
        .map_err(|e| anyhow::anyhow!("{source}: node \"{}\": {e}", plant.name))?;
    Ok(model.total_mass())
}

impl Row<'_> {
    /// True minus desired linear momentum along world y, kg m/s, for a robot of `mass` kg:
    /// paper A's var_y is its standard deviation.
    pub fn y_momentum_error(&self, mass: f64) -> f64 {
        mass * self.truth.base_linear_velocity[1] - self.diagnostics.desired_momentum[1]
    }

    /// True orientation minus the commanded one, per roll, pitch, yaw, rad.
    pub fn orientation_error(&self) -> [f64; 3] {
        let actual = roll_pitch_yaw(&self.truth.base_orientation);
        let wanted = self.diagnostics.desired_orientation;
        std::array::from_fn(|i| angle_difference(actual[i], wanted[i]))
    }

    /// Base position along the course, m.
    pub fn x(&self) -> f64 {
        self.truth.base_position[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A shipped graph's mass (parsed only: the node executables are not beside a test).
    fn mass_of(name: &str) -> f64 {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../graphs")
            .join(name);
        let text = std::fs::read_to_string(&path).expect("a shipped graph");
        let graph: Graph = toml::from_str(&text).expect("it parses");
        robot_mass(name, &graph).expect("its robot loads")
    }

    #[test]
    fn the_mass_is_the_plant_robot_s() {
        let mass = |robot: &str| {
            robot_model::load_robot(robot)
                .expect("shipped")
                .total_mass()
        };
        let a1 = mass_of("default.toml");
        assert_eq!(a1, mass("a1"));
        // Paper A's course, whose Table 2 reproduce paper-a computes with it.
        assert_eq!(mass_of("terrain-vmc-regions.toml"), a1);
        let paper_b = mass_of("sawbc-rugged.toml");
        assert_eq!(paper_b, mass("paper-b"));
        assert_ne!(a1, paper_b);
    }
}
