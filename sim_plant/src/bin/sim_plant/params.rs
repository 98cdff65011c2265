//! The plant node's graph parameters.

use anyhow::{Context, Result};
use robot_model::RobotModel;
use serde::Deserialize;
use sim_plant::contact::ContactParams;
use sim_plant::push::PushSchedule;
use sim_plant::sensors::SensorsConfig;
use sim_plant::terrain::TerrainConfig;
use sim_plant::{InitialState, PhysicsConfig, PlantWorldConfig};

/// `[node.params]` of a `sim_plant` node.
#[derive(Debug, Deserialize)]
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
            robot: "a1".into(),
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

impl PlantParams {
    pub fn load_robot(&self) -> Result<RobotModel> {
        let robot = self.robot.as_str();
        let source = if robot_model::shipped_urdf(robot).is_some() {
            format!("robots/{robot}.urdf (embedded)")
        } else {
            format!("params.robot = \"{robot}\"")
        };
        robot_model::load_robot(robot).context(source)
    }

    /// The world of this run; sensor noise is seeded by the run's seed mixed with
    /// `sensors.seed`, so a new run seed gives new noise on the same terrain.
    pub fn world_config(&self, run_seed: u64) -> PlantWorldConfig {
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
