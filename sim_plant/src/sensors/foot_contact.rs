//! Foot contact sensor: a noisy reading of each foot's true normal force, and a contact
//! flag from thresholding that reading (so noise near the threshold makes the flag chatter,
//! as a real foot sensor does). The reading is not clamped: noise can make it negative.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::N_FEET;
use crate::error::{ConfigError, non_negative};
use crate::noise::{STREAM_FOOT_CONTACT, gauss, stream};

/// Section `[sensors.foot_contact]`.
///
/// Defaults: threshold 15 N, half the 30 N a standing A1 puts on each foot and a quarter of a
/// trotting stance foot's 61 N; force noise 2 N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FootContactConfig {
    /// A foot is reported in contact when its force reading exceeds this, N.
    pub threshold: f64,
    /// Standard deviation of the white noise on the force reading, N.
    pub force_noise_std: f64,
}

impl Default for FootContactConfig {
    fn default() -> Self {
        Self {
            threshold: 15.0,
            force_noise_std: 2.0,
        }
    }
}

impl FootContactConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("sensors.foot_contact.threshold", self.threshold)?;
        non_negative("sensors.foot_contact.force_noise_std", self.force_noise_std)
    }
}

/// One reading of the four feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootContactSample {
    /// Normal force reading, N.
    pub force: [f64; N_FEET],
    /// `force > threshold`.
    pub contact: [bool; N_FEET],
}

/// The four foot sensors.
#[derive(Debug, Clone)]
pub struct FootContactSensor {
    threshold: f64,
    noise_std: f64,
    rng: ChaCha8Rng,
}

impl FootContactSensor {
    pub(crate) fn new(cfg: &FootContactConfig, seed: u64) -> Self {
        Self {
            threshold: cfg.threshold,
            noise_std: cfg.force_noise_std,
            rng: stream(seed, STREAM_FOOT_CONTACT),
        }
    }

    /// Samples from the true normal force magnitude of each foot (N).
    pub fn sample(&mut self, normal_force: &[f64; N_FEET]) -> FootContactSample {
        let force = normal_force.map(|f| f + gauss(&mut self.rng, self.noise_std));
        FootContactSample {
            force,
            contact: force.map(|f| f > self.threshold),
        }
    }
}
