//! Measured joint torque: the true (applied) torque plus white noise, as the A1 reports a
//! torque estimated from motor current.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::N_JOINTS;
use crate::error::{ConfigError, non_negative};
use crate::noise::{STREAM_TORQUE, gauss, stream};

/// Section `[sensors.joint_torque]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointTorqueConfig {
    /// Standard deviation of the white noise, N m (default 0.1, about 0.3 % of the 33.5 N m
    /// limit, the order of a current-based estimate).
    pub noise_std: f64,
}

impl Default for JointTorqueConfig {
    fn default() -> Self {
        Self { noise_std: 0.1 }
    }
}

impl JointTorqueConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("sensors.joint_torque.noise_std", self.noise_std)
    }
}

/// Torque readings of the 12 joints.
#[derive(Debug, Clone)]
pub struct JointTorqueSensor {
    noise_std: f64,
    rng: ChaCha8Rng,
}

impl JointTorqueSensor {
    pub(crate) fn new(cfg: &JointTorqueConfig, seed: u64) -> Self {
        Self {
            noise_std: cfg.noise_std,
            rng: stream(seed, STREAM_TORQUE),
        }
    }

    /// Samples the true joint torques (N m).
    pub fn sample(&mut self, tau_true: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
        tau_true.map(|t| t + gauss(&mut self.rng, self.noise_std))
    }
}
