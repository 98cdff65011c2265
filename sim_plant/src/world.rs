//! Everything of the physics world that the plant builds once at start-up from a
//! [`PlantWorldConfig`]: the terrain, the contact model with one state per foot, the
//! sensors and the push schedule.

use crate::N_FEET;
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
            sensors: Sensors::new(&cfg.sensors, sample_period)?,
            pushes: cfg.pushes.clone(),
        })
    }
}
