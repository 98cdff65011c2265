//! Filter configuration, read from the graph's `[node.params]` table. Every field is optional;
//! noise defaults are the simulated sensors' defaults (sim_plant/src/sensors), so a default
//! graph runs a filter whose model matches its plant.

use serde::{Deserialize, Serialize};

use crate::error::{EstimatorError, non_negative, positive};

/// Continuous-time IMU noise (Allan parameters), the sim's `[sensors.imu]` defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuNoise {
    /// m/s^2/sqrt(Hz).
    pub accel_noise_density: f64,
    /// m/s^3/sqrt(Hz).
    pub accel_bias_random_walk: f64,
    /// Extra white acceleration noise for trunk vibration the accelerometer picks up (contact
    /// and joint-servo oscillation above the sample rate, aliased), m/s^2/sqrt(Hz). Not a
    /// sensor parameter: see docs/papers-estimator.md for how it was set.
    pub accel_vibration_density: f64,
    /// rad/s/sqrt(Hz).
    pub gyro_noise_density: f64,
    /// rad/s^2/sqrt(Hz).
    pub gyro_bias_random_walk: f64,
}

impl Default for ImuNoise {
    fn default() -> Self {
        Self {
            accel_noise_density: 2.0e-3,
            accel_bias_random_walk: 3.0e-3,
            accel_vibration_density: 0.015,
            gyro_noise_density: 2.4e-4,
            gyro_bias_random_walk: 2.0e-5,
        }
    }
}

/// Leg-odometry measurement model and stance detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LegConfig {
    /// Joint-velocity noise, rad/s. Default: finite difference of 2^15-count encoders with
    /// 5e-5 rad jitter at 1 kHz (sqrt(2) * 7.5e-5 rad / 1 ms = 0.11), rounded up.
    pub joint_velocity_std: f64,
    /// Foot-point velocity noise in stance (rolling foot sphere, micro-slip), m/s.
    pub foot_velocity_std: f64,
    /// Below this normal-force reading a flagged foot is not trusted at all, N (the sim's
    /// contact threshold).
    pub force_min: f64,
    /// From this reading on a stance foot gets full weight, N.
    pub force_full: f64,
    /// Chi-square gate on the 3-dof innovation (99.9 %: 16.27).
    pub gate_chi2: f64,
}

impl Default for LegConfig {
    fn default() -> Self {
        Self {
            joint_velocity_std: 0.12,
            foot_velocity_std: 0.01,
            force_min: 15.0,
            force_full: 30.0,
            gate_chi2: 16.27,
        }
    }
}

/// GPS measurement model, the sim's `[sensors.gps]` defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsConfig {
    /// m, x and y each.
    pub horizontal_std: f64,
    /// m.
    pub vertical_std: f64,
    /// Chi-square gate on the 3-dof innovation (99.9 %: 16.27).
    pub gate_chi2: f64,
    /// After this many gated fixes in a row the next fix is accepted anyway, so a diverged
    /// filter cannot lock GPS out for ever.
    pub max_consecutive_rejections: u32,
}

impl Default for GpsConfig {
    fn default() -> Self {
        Self {
            horizontal_std: 0.02,
            vertical_std: 0.03,
            gate_chi2: 16.27,
            max_consecutive_rejections: 5,
        }
    }
}

/// Initial state and covariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitConfig {
    /// Start position when the first sample carries no GPS fix, m.
    pub position: [f64; 3],
    /// Start heading, rad (yaw is not observable from gravity).
    pub yaw: f64,
    /// Position std when started from `position`, m.
    pub position_std: f64,
    pub velocity_std: f64,
    /// Roll and pitch std after levelling from one accelerometer sample, rad.
    pub tilt_std: f64,
    pub yaw_std: f64,
    pub accel_bias_std: f64,
    pub gyro_bias_std: f64,
}

impl Default for InitConfig {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            yaw: 0.0,
            position_std: 1.0,
            velocity_std: 0.1,
            tilt_std: 0.02,
            yaw_std: 0.01,
            accel_bias_std: 0.05,
            gyro_bias_std: 0.005,
        }
    }
}

/// The whole filter configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorConfig {
    pub imu: ImuNoise,
    pub leg: LegConfig,
    pub gps: GpsConfig,
    pub init: InitConfig,
    /// Magnitude of gravity, m/s^2 (world -z).
    pub gravity: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            imu: ImuNoise::default(),
            leg: LegConfig::default(),
            gps: GpsConfig::default(),
            init: InitConfig::default(),
            gravity: 9.81,
        }
    }
}

impl EstimatorConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let i = &self.imu;
        non_negative("imu.accel_noise_density", i.accel_noise_density)?;
        non_negative("imu.accel_bias_random_walk", i.accel_bias_random_walk)?;
        non_negative("imu.accel_vibration_density", i.accel_vibration_density)?;
        non_negative("imu.gyro_noise_density", i.gyro_noise_density)?;
        non_negative("imu.gyro_bias_random_walk", i.gyro_bias_random_walk)?;
        let l = &self.leg;
        non_negative("leg.joint_velocity_std", l.joint_velocity_std)?;
        // Zero noise would make S singular for a foot at rest.
        positive("leg.foot_velocity_std", l.foot_velocity_std)?;
        non_negative("leg.force_min", l.force_min)?;
        if !(l.force_full > l.force_min && l.force_full.is_finite()) {
            return Err(EstimatorError::Config {
                field: "leg.force_full".into(),
                reason: "must be finite and above leg.force_min".into(),
            });
        }
        positive("leg.gate_chi2", l.gate_chi2)?;
        positive("gps.horizontal_std", self.gps.horizontal_std)?;
        positive("gps.vertical_std", self.gps.vertical_std)?;
        positive("gps.gate_chi2", self.gps.gate_chi2)?;
        let n = &self.init;
        for (k, v) in n.position.iter().enumerate() {
            if !v.is_finite() {
                return Err(EstimatorError::Config {
                    field: format!("init.position[{k}]"),
                    reason: "must be finite".into(),
                });
            }
        }
        if !n.yaw.is_finite() {
            return Err(EstimatorError::Config {
                field: "init.yaw".into(),
                reason: "must be finite".into(),
            });
        }
        positive("init.position_std", n.position_std)?;
        positive("init.velocity_std", n.velocity_std)?;
        positive("init.tilt_std", n.tilt_std)?;
        positive("init.yaw_std", n.yaw_std)?;
        positive("init.accel_bias_std", n.accel_bias_std)?;
        positive("init.gyro_bias_std", n.gyro_bias_std)?;
        positive("gravity", self.gravity)
    }
}
