//! The physics world's configuration, read by the plant node from the graph's TOML
//! parameters table:
//!
//! ```toml
//! [terrain]
//! scenario = "paper-b-slope"
//!
//! [contact]
//! normal_stiffness = 5.0e4
//!
//! [sensors]
//! seed = 42
//! [sensors.gps]
//! dropouts = [{ start = 20.0, duration = 5.0 }]
//!
//! [[pushes]]
//! start = 10.0
//! duration = 0.2
//! force = [0.0, 100.0, 0.0]
//! ```
//!
//! Every section and field is optional (defaults documented on each type); unknown fields
//! are rejected by serde with their name; [`PlantWorldConfig::validate`] then checks ranges
//! and names the field by its dotted path.

use serde::{Deserialize, Serialize};

use crate::contact::ContactParams;
use crate::error::ConfigError;
use crate::push::PushSchedule;
use crate::sensors::SensorsConfig;
use crate::terrain::TerrainConfig;

/// Terrain, contact, sensors and pushes of one simulated run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantWorldConfig {
    pub terrain: TerrainConfig,
    pub contact: ContactParams,
    pub sensors: SensorsConfig,
    pub pushes: PushSchedule,
}

impl PlantWorldConfig {
    /// Checks every section; the first error found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.terrain.validate()?;
        self.contact.validate()?;
        self.sensors.validate()?;
        self.pushes.validate()
    }
}
