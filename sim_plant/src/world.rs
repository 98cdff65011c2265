//! Everything of the physics world that the plant builds once at start-up from a
//! [`PlantWorldConfig`]: the terrain, the contact model with one state per foot (and per
//! corner of the trunk), the sensors and the push schedule.

use crate::N_FEET;

/// Corners of the trunk's collision box.
pub const TRUNK_CORNERS: usize = 8;
use crate::config::PlantWorldConfig;
use crate::contact::{ContactParams, FootContact};
use crate::error::ConfigError;
use crate::push::PushSchedule;
use crate::sensors::Sensors;
use crate::terrain::Terrain;

/// The built world; fields are public so the plant can borrow them independently.
#[derive(Debug, Clone)]
pub struct PlantWorld {
    pub terrain: Terrain,
    pub contact: ContactParams,
    /// Contact state of each foot, in the plant's leg order.
    pub feet: [FootContact; N_FEET],
    /// Contact state of each corner of the trunk's collision box (robot_model's order).
    pub trunk: [FootContact; TRUNK_CORNERS],
    pub sensors: Sensors,
    pub pushes: PushSchedule,
}

impl PlantWorld {
    /// Validates `cfg` and builds the world for sensors sampled every `sample_period` s.
    pub fn new(cfg: &PlantWorldConfig, sample_period: f64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            terrain: Terrain::new(&cfg.terrain)?,
            contact: cfg.contact,
            feet: [FootContact::new(); N_FEET],
            trunk: [FootContact::new(); TRUNK_CORNERS],
            sensors: Sensors::new(&cfg.sensors, sample_period)?,
            pushes: cfg.pushes.clone(),
        })
    }
}
