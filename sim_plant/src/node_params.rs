//! The plant node's graph parameters, parsed and built here, so that the node and
//! `kennel check` take the same path.

use robot_model::RobotParamError;
use serde::Deserialize;
use thiserror::Error;

use crate::config::PlantWorldConfig;
use crate::contact::ContactParams;
use crate::error::ConfigError;
use crate::plant::{InitialState, PhysicsConfig, Plant};
use crate::push::PushSchedule;
use crate::sensors::SensorsConfig;
use crate::terrain::TerrainConfig;

/// `[node.params]` of a `sim_plant` node.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// `a1`, `paper-b` (the robots shipped in robots/) or a URDF path.
    pub robot: String,
    /// Whether a controller commands the plant (false: the robot is unactuated).
    pub expect_command: bool,
    /// Only commands of this controller instance are applied.
    pub active_instance: u64,
    /// Realtime: a command older than this is stale and the plant goes safe, s.
    pub command_deadline_s: f64,
    pub physics: PhysicsConfig,
    pub initial: InitialState,
    pub terrain: TerrainConfig,
    pub contact: ContactParams,
    pub sensors: SensorsConfig,
    pub pushes: PushSchedule,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            robot: robot_model::default_robot(),
            expect_command: true,
            active_instance: 1,
            command_deadline_s: 0.01,
            physics: PhysicsConfig::default(),
            initial: InitialState::default(),
            terrain: TerrainConfig::default(),
            contact: ContactParams::default(),
            sensors: SensorsConfig::default(),
            pushes: PushSchedule::default(),
        }
    }
}

/// A node parameter the plant cannot use, named by its place in `[node.params]`.
#[derive(Debug, Error)]
pub enum NodeParamsError {
    #[error(transparent)]
    Robot(#[from] RobotParamError),
    #[error("params.{0}")]
    Invalid(#[from] ConfigError),
}

impl PlantParams {
    /// The plant of a run with ticks of `tick_dt` s and seed `run_seed`, exactly as the node
    /// starts it.
    pub fn build(&self, tick_dt: f64, run_seed: u64) -> Result<Plant, NodeParamsError> {
        if !(self.command_deadline_s > 0.0 && self.command_deadline_s.is_finite()) {
            return Err(ConfigError::NotPositive {
                field: "command_deadline_s".into(),
                value: self.command_deadline_s,
            }
            .into());
        }
        let model = robot_model::load_robot_param(&self.robot)?;
        let world = self.world_config(run_seed);
        Plant::new(model, &world, self.physics.clone(), &self.initial, tick_dt)
            .map_err(|e| match e {
                // The robot's own limits are the file's: name it, as the loader's errors do.
                ConfigError::Invalid { field, reason } if field == "robot" => {
                    ConfigError::Invalid {
                        field: format!("robot = {:?}", self.robot),
                        reason,
                    }
                }
                e => e,
            })
            .map_err(Into::into)
    }

    /// The world of this run; sensor noise is seeded by the run's seed mixed with
    /// `sensors.seed`, so a new run seed gives new noise on the same terrain.
    fn world_config(&self, run_seed: u64) -> PlantWorldConfig {
        let mut sensors = self.sensors.clone();
        sensors.seed ^= run_seed;
        PlantWorldConfig {
            terrain: self.terrain.clone(),
            contact: self.contact,
            sensors,
            pushes: self.pushes.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn build(text: &str) -> String {
        let params: PlantParams = toml::from_str(text).expect("parses");
        params
            .build(1e-3, 1)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    }

    #[test]
    fn the_defaults_build_and_a_bad_value_is_named_by_its_path() {
        assert_eq!(build(""), "");
        let dt = build("[physics]\ndt = 0.0003\n");
        assert!(dt.starts_with("params.physics.dt"), "{dt}");
        let deadline = build("command_deadline_s = -1.0\n");
        assert!(
            deadline.starts_with("params.command_deadline_s"),
            "{deadline}"
        );
        let armature = build("[physics]\narmature = -1.0\n");
        assert!(
            armature.starts_with("params.physics.armature"),
            "{armature}"
        );
        let disturbance =
            build("[physics.actuator_disturbance]\nsigma = 0.1\ncorrelation_s = 0.0\n");
        assert!(
            disturbance.starts_with("params.physics.actuator_disturbance.correlation_s"),
            "{disturbance}"
        );
        let robot = build("robot = \"/nowhere/dog.urdf\"\n");
        assert!(robot.starts_with("params.robot"), "{robot}");
        // A limit the plant cannot drive with names the file, not only the robot inside it.
        let dir = std::env::temp_dir().join(format!("kennel-node-params-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let urdf = dir.join("weak.urdf");
        let a1 = robot_model::shipped_urdf(&robot_model::default_robot()).expect("the A1");
        std::fs::write(&urdf, a1.replacen("effort=\"33.5\"", "effort=\"0\"", 1))
            .expect("URDF written");
        let weak = build(&format!("robot = {:?}\n", urdf.display().to_string()));
        std::fs::remove_dir_all(&dir).expect("scratch removed");
        assert!(
            weak.starts_with(&format!(
                "params.robot = {:?}: joint ",
                urdf.display().to_string()
            )) && weak.contains("<limit effort> is 0 N m"),
            "{weak}"
        );
    }
}
