//! Physics-world library of the `sim_plant` process, the simulator that stands in for a
//! Unitree A1: terrain scenarios, the foot contact model, sensor models, the actuators' torque disturbance and
//! scheduled pushes.
//! It has no IPC; the plant binary drives it.
//!
//! Conventions: SI units; world frame z up, x forward along the course; base frame x
//! forward, y left, z up; quaternions `[w, x, y, z]` (nalgebra's `Quaternion::new(w, x, y, z)`).
//! Everything called per simulation step (terrain queries, contact, sensor sampling, push
//! lookup) is deterministic and allocation-free.

pub mod actuator_disturbance;
pub mod config;
pub mod contact;
pub mod contact_stability;
pub mod error;
pub mod joint_stop;
pub mod node_params;
mod noise;
pub mod plant;
pub mod push;
pub mod sensors;
pub mod terrain;
pub mod walk_log;
pub mod wire;
pub mod world;

pub use config::PlantWorldConfig;
pub use contact::{ContactOutput, ContactParams, FootContact};
pub use error::ConfigError;
pub use plant::{Actuation, InitialState, PhysicsConfig, Plant, TickOutput};
pub use push::{Push, PushSchedule};
pub use sensors::{Sensors, SensorsConfig};
pub use terrain::{Scenario, Surface, Terrain, TerrainConfig};
pub use world::PlantWorld;

use nalgebra::Vector3;

/// Gravitational acceleration in the world frame, m/s^2.
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);
/// Actuated joints of the A1 (3 per leg).
pub const N_JOINTS: usize = 12;
/// Feet of the A1.
pub const N_FEET: usize = 4;
