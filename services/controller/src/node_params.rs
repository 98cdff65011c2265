//! A controller node's `[node.params]`: the variant, the instance id and one table per variant.
//! Parsed and built here, so that the node and `kennel check` take the same path: a graph the
//! check accepts is one the node starts with.

use crate::whole_body::WholeBody;
use robot_model::RobotParamError;
use serde::{Deserialize, Serialize};
use shared_types::topics;
use thiserror::Error;

use crate::course::{CourseFollower, CourseParams};
use crate::error::ControllerError;
use crate::resume::ControllerResume;
use crate::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use crate::stand::{Stand, StandParams};
use crate::variant::Variant;
use crate::vmc::Vmc;
use crate::vmc_params::VmcParams;
use crate::zmp::Zmp;
use crate::zmp_params::ZmpParams;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeParams {
    pub variant: Variant,
    /// Id this instance stamps on its commands (the plant accepts only the active one).
    #[serde(default = "default_instance")]
    pub instance: u64,
    /// Set by the orchestrator for a live swap: the instance this one takes over from (its
    /// newest diagnostics give the gait phase, forces and commanded velocity).
    #[serde(default)]
    pub takeover_from: Option<u64>,
    /// Set by the orchestrator for a restart: the dead predecessor's last diagnostics (its
    /// gait, forces and commanded velocity), taken over as in a swap.
    #[serde(default)]
    pub resume: Option<ControllerResume>,
    /// Robot model: "a1", "paper-b" (embedded URDFs) or a URDF path. Must match the plant's.
    #[serde(default = "robot_model::default_robot")]
    pub robot: String,
    /// Walk a path from its start to its end instead of the variant's fixed velocity command.
    #[serde(default)]
    pub course: Option<CourseParams>,
    #[serde(default)]
    pub stand: StandParams,
    #[serde(default)]
    pub vmc: VmcParams,
    #[serde(default)]
    pub zmp: ZmpParams,
    /// Shared by `sawbc`, `hp` and `sp` (they differ only in the stiffness mode).
    #[serde(default)]
    pub sawbc: SawbcParams,
}

fn default_instance() -> u64 {
    1
}

/// A node parameter that does not build, named by its place in `[node.params]`.
#[derive(Debug, Error)]
pub enum NodeParamsError {
    #[error(transparent)]
    Robot(#[from] RobotParamError),
    #[error("params.{table}: {source}")]
    Invalid {
        table: &'static str,
        source: ControllerError,
    },
}

/// The controller a node runs, built from its parameters (boxed: the walking variants are
/// kilobytes, built once at the start).
pub enum Built {
    Stand(Stand),
    Vmc(Box<Vmc>),
    Zmp(Box<Zmp>),
    Sawbc(Box<Sawbc>),
}

/// What a walking variant is told to walk, from its table: body velocity (forward, left) in the
/// heading frame, m/s, and yaw rate, rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WalkCommand {
    pub velocity: [f64; 2],
    pub yaw_rate: f64,
}

impl NodeParams {
    /// The walk the variant is commanded by its table (`None` for `stand`, which does not
    /// walk); a `course`, when given, sets the velocity instead while the node runs.
    pub fn walk_command(&self) -> Option<WalkCommand> {
        let (velocity, yaw_rate) = match self.variant {
            Variant::Stand => return None,
            Variant::Vmc | Variant::TerrainVmc => (self.vmc.velocity, self.vmc.yaw_rate),
            Variant::Zmp => (self.zmp.velocity, self.zmp.yaw_rate),
            Variant::Sawbc | Variant::Hp | Variant::Sp => {
                (self.sawbc.velocity, self.sawbc.yaw_rate)
            }
        };
        Some(WalkCommand { velocity, yaw_rate })
    }

    /// Builds the variant and its course follower, exactly as the node starts them.
    pub fn build(&self) -> Result<(Built, Option<CourseFollower>), NodeParamsError> {
        let invalid = |table| move |source| NodeParamsError::Invalid { table, source };
        let table = self.variant.params_table();
        if self.variant == Variant::Stand && self.course.is_some() {
            return Err(invalid("course")(ControllerError::Param {
                field: "course",
                reason: "stand holds a pose and follows no course (a walking variant does)".into(),
            }));
        }
        let course = self
            .course
            .clone()
            .map(CourseFollower::new)
            .transpose()
            .map_err(invalid("course"))?;
        let built = match self.variant {
            Variant::Stand => Built::Stand(
                Stand::new(
                    self.stand.clone(),
                    &robot_model::load_robot_param(&self.robot)?,
                )
                .map_err(invalid(table))?,
            ),
            Variant::Vmc => Built::Vmc(Box::new(
                Vmc::new(robot_model::load_robot_param(&self.robot)?, self.vmc)
                    .map_err(invalid(table))?,
            )),
            Variant::TerrainVmc => Built::Vmc(Box::new(
                Vmc::terrain_aware(robot_model::load_robot_param(&self.robot)?, self.vmc)
                    .map_err(invalid(table))?,
            )),
            Variant::Zmp => Built::Zmp(Box::new(
                Zmp::new(robot_model::load_robot_param(&self.robot)?, self.zmp)
                    .map_err(invalid(table))?,
            )),
            Variant::Sawbc | Variant::Hp | Variant::Sp => {
                let mode = match self.variant {
                    Variant::Hp => StiffnessMode::FixedHigh,
                    Variant::Sp => StiffnessMode::FixedSoft,
                    _ => StiffnessMode::Adaptive,
                };
                let model = robot_model::load_robot_param(&self.robot)?;
                Built::Sawbc(Box::new(
                    Sawbc::new(model, self.sawbc, mode).map_err(invalid(table))?,
                ))
            }
        };
        Ok((built, course))
    }
}

impl Built {
    /// Topics the node waits for at every tick in lockstep (its same-tick and lagged inputs, as
    /// `bin/controller.rs` wires them): a graph without a producer of one would stall.
    pub fn waits_for(&self) -> Vec<&'static str> {
        let uses_terrain = match self {
            Built::Stand(_) => return vec![topics::SENSOR.name],
            Built::Vmc(c) => c.uses_terrain(),
            Built::Zmp(c) => c.uses_terrain(),
            Built::Sawbc(c) => c.uses_terrain(),
        };
        let mut topics = vec![topics::ESTIMATE.name, topics::SENSOR.name];
        if uses_terrain {
            topics.push(topics::TERRAIN.name);
        }
        topics
    }

    /// Topics the node publishes.
    pub fn publishes(&self) -> &'static [&'static str] {
        &[
            topics::JOINT_COMMAND.name,
            topics::CONTROLLER_DIAGNOSTICS.name,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vmc_params_parse_with_defaults_and_reject_unknown_fields() {
        let text = "variant = \"vmc\"\n[vmc]\nvelocity = [0.3, 0.0]\n[vmc.qp]\nmu = 0.5\n";
        let params: NodeParams = toml::from_str(text).expect("parses");
        assert_eq!(params.variant, Variant::Vmc);
        assert_eq!(params.vmc.velocity, [0.3, 0.0]);
        assert_eq!(params.vmc.qp.mu, 0.5);
        assert_eq!(
            params.vmc.gait_period, 0.45,
            "unset fields keep unitree_guide's values"
        );
        assert_eq!(params.robot, "a1");
        assert!(params.build().is_ok());
        let typo = "variant = \"vmc\"\n[vmc]\ngait_perid = 0.4\n";
        let err = toml::from_str::<NodeParams>(typo)
            .err()
            .map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("gait_perid")));
        let stand: NodeParams = toml::from_str("variant = \"stand\"").expect("stand still parses");
        assert_eq!(stand.variant, Variant::Stand);
        let tv: NodeParams =
            toml::from_str("variant = \"terrain-vmc\"\n[vmc.terrain]\nmax_complexity = 0.4\n")
                .expect("terrain-vmc parses");
        assert_eq!(tv.variant, Variant::TerrainVmc);
        assert_eq!(tv.vmc.terrain.max_complexity, 0.4);
    }

    /// The topics `kennel check` looks for producers of: every walking variant waits for the
    /// estimate and the sensors, the terrain-aware ones also for the assessment.
    #[test]
    fn each_variant_says_what_it_waits_for() {
        let waits = |variant: &str| {
            let params: NodeParams =
                toml::from_str(&format!("variant = \"{variant}\"")).expect("parses");
            let (built, _) = params.build().expect("builds");
            (built.waits_for(), built.publishes().to_vec())
        };
        let (stand, stand_out) = waits("stand");
        assert_eq!(stand, ["sensor"]);
        assert_eq!(stand_out, ["joint_command", "controller_diagnostics"]);
        for variant in ["vmc", "zmp"] {
            assert_eq!(waits(variant).0, ["estimate", "sensor"], "{variant}");
        }
        for variant in ["terrain-vmc", "sawbc", "hp", "sp"] {
            assert_eq!(
                waits(variant).0,
                ["estimate", "sensor", "terrain"],
                "{variant}"
            );
            assert_eq!(
                waits(variant).1,
                ["joint_command", "controller_diagnostics"],
                "{variant}"
            );
        }
    }

    /// What parses but does not build is named by its table: the value a node would refuse
    /// at its start.
    #[test]
    fn a_value_out_of_range_or_a_missing_robot_is_named() {
        let bad = |text: &str| {
            let params: NodeParams = toml::from_str(text).expect("parses");
            params
                .build()
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        let zmp = bad("variant = \"zmp\"\n[zmp]\nmu = -1.0\n");
        assert!(
            zmp.starts_with("params.zmp: ") && zmp.contains("mu"),
            "{zmp}"
        );
        let robot = bad("variant = \"vmc\"\nrobot = \"/nowhere/dog.urdf\"\n");
        assert!(
            robot.contains("params.robot = \"/nowhere/dog.urdf\""),
            "{robot}"
        );
        let hp = bad("variant = \"hp\"\nrobot = \"paper-b\"\n[sawbc]\nbody_height = -1.0\n");
        assert!(hp.starts_with("params.sawbc: "), "{hp}");
    }
}
