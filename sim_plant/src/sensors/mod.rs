//! Sensor models of the simulated A1, each seeded and deterministic: IMU, joint encoders,
//! measured joint torque, foot contact and GPS. [`Sensors`] builds them all from one
//! [`SensorsConfig`]; each model draws from its own random stream of the config's seed.
//! Sampling never allocates.

mod encoders;
mod foot_contact;
mod gps;
mod imu;
mod joint_torque;

pub use encoders::{EncoderConfig, EncoderSample, JointEncoders};
pub use foot_contact::{FootContactConfig, FootContactSample, FootContactSensor};
pub use gps::{Dropout, Gps, GpsConfig, GpsSample};
pub use imu::{Imu, ImuConfig, ImuSample};
pub use joint_torque::{JointTorqueConfig, JointTorqueSensor};

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, positive};

/// Section `[sensors]` of [`crate::PlantWorldConfig`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    /// Seed of all sensor noise.
    pub seed: u64,
    pub imu: ImuConfig,
    pub encoders: EncoderConfig,
    pub joint_torque: JointTorqueConfig,
    pub foot_contact: FootContactConfig,
    pub gps: GpsConfig,
}

impl SensorsConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.imu.validate()?;
        self.encoders.validate()?;
        self.joint_torque.validate()?;
        self.foot_contact.validate()?;
        self.gps.validate()
    }
}

/// All sensors of the robot.
#[derive(Debug, Clone)]
pub struct Sensors {
    pub imu: Imu,
    pub encoders: JointEncoders,
    pub joint_torque: JointTorqueSensor,
    pub foot_contact: FootContactSensor,
    pub gps: Gps,
}

impl Sensors {
    /// Builds the sensors for a sample period `sample_period` (s; the plant's tick, e.g.
    /// 0.002 at 500 Hz) at which `imu` and `encoders` must then be sampled.
    pub fn new(cfg: &SensorsConfig, sample_period: f64) -> Result<Self, ConfigError> {
        cfg.validate()?;
        positive("sample_period", sample_period)?;
        Ok(Self {
            imu: Imu::new(&cfg.imu, cfg.seed, sample_period),
            encoders: JointEncoders::new(&cfg.encoders, cfg.seed, sample_period),
            joint_torque: JointTorqueSensor::new(&cfg.joint_torque, cfg.seed),
            foot_contact: FootContactSensor::new(&cfg.foot_contact, cfg.seed),
            gps: Gps::new(&cfg.gps, cfg.seed),
        })
    }
}

#[cfg(test)]
mod tests;
