//! IMU model: accelerometer (specific force) and gyroscope in the base frame, each with
//! white noise and a random-walk bias.
//!
//! Discretization at sample period `dt` (Allan-variance parameters, continuous time):
//! - white noise per sample: `sigma_d = noise_density / sqrt(dt)`;
//! - bias per sample: `b += N(0, random_walk^2 dt)`, advanced before the sample is taken.

use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::GRAVITY;
use crate::error::{ConfigError, finite3, non_negative};
use crate::noise::{STREAM_IMU, gauss3, stream};

/// IMU noise parameters, section `[sensors.imu]`.
///
/// Defaults are a BMI088-class MEMS IMU (the class used on small quadrupeds): datasheet
/// noise densities 175 ug/sqrt(Hz) and 0.014 deg/s/sqrt(Hz), rounded up to allow for
/// vibration; bias random walks of the EuRoC (ADIS16448) calibration, a common reference;
/// initial biases a plausible residual after factory calibration. At 500 Hz this gives a
/// per-sample sigma of 0.045 m/s^2 and 0.0054 rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuConfig {
    /// Accelerometer white-noise density, m/s^2/sqrt(Hz).
    pub accel_noise_density: f64,
    /// Accelerometer bias random walk, m/s^3/sqrt(Hz).
    pub accel_bias_random_walk: f64,
    /// Accelerometer bias at t = 0, base frame, m/s^2.
    pub accel_initial_bias: [f64; 3],
    /// Gyroscope white-noise density, rad/s/sqrt(Hz).
    pub gyro_noise_density: f64,
    /// Gyroscope bias random walk, rad/s^2/sqrt(Hz).
    pub gyro_bias_random_walk: f64,
    /// Gyroscope bias at t = 0, base frame, rad/s.
    pub gyro_initial_bias: [f64; 3],
}

impl Default for ImuConfig {
    fn default() -> Self {
        Self {
            accel_noise_density: 2.0e-3,
            accel_bias_random_walk: 3.0e-3,
            accel_initial_bias: [0.05, -0.04, 0.08],
            gyro_noise_density: 2.4e-4,
            gyro_bias_random_walk: 2.0e-5,
            gyro_initial_bias: [0.002, -0.0015, 0.001],
        }
    }
}

impl ImuConfig {
    /// No noise and no bias: the IMU reports the truth.
    pub fn ideal() -> Self {
        Self {
            accel_noise_density: 0.0,
            accel_bias_random_walk: 0.0,
            accel_initial_bias: [0.0; 3],
            gyro_noise_density: 0.0,
            gyro_bias_random_walk: 0.0,
            gyro_initial_bias: [0.0; 3],
        }
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = "sensors.imu";
        non_negative(
            &format!("{p}.accel_noise_density"),
            self.accel_noise_density,
        )?;
        non_negative(
            &format!("{p}.accel_bias_random_walk"),
            self.accel_bias_random_walk,
        )?;
        finite3(&format!("{p}.accel_initial_bias"), &self.accel_initial_bias)?;
        non_negative(&format!("{p}.gyro_noise_density"), self.gyro_noise_density)?;
        non_negative(
            &format!("{p}.gyro_bias_random_walk"),
            self.gyro_bias_random_walk,
        )?;
        finite3(&format!("{p}.gyro_initial_bias"), &self.gyro_initial_bias)?;
        Ok(())
    }
}

/// One IMU reading, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Specific force `R^T (a_world - g) + bias + noise`, m/s^2 (standing still: +9.81 z).
    pub accel: Vector3<f64>,
    /// Angular rate `omega_base + bias + noise`, rad/s.
    pub gyro: Vector3<f64>,
}

/// A seeded IMU with its current biases.
#[derive(Debug, Clone)]
pub struct Imu {
    accel_sigma: f64,
    accel_bias_step: f64,
    gyro_sigma: f64,
    gyro_bias_step: f64,
    accel_bias: Vector3<f64>,
    gyro_bias: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Imu {
    /// An IMU sampled every `dt` seconds (validated by the caller: finite, > 0).
    pub(crate) fn new(cfg: &ImuConfig, seed: u64, dt: f64) -> Self {
        Self {
            accel_sigma: cfg.accel_noise_density / dt.sqrt(),
            accel_bias_step: cfg.accel_bias_random_walk * dt.sqrt(),
            gyro_sigma: cfg.gyro_noise_density / dt.sqrt(),
            gyro_bias_step: cfg.gyro_bias_random_walk * dt.sqrt(),
            accel_bias: Vector3::from(cfg.accel_initial_bias),
            gyro_bias: Vector3::from(cfg.gyro_initial_bias),
            rng: stream(seed, STREAM_IMU),
        }
    }

    /// Takes one sample from the true base orientation (`world_from_base`), the base's
    /// linear acceleration in the world frame and its angular velocity in the base frame.
    pub fn sample(
        &mut self,
        world_from_base: &UnitQuaternion<f64>,
        accel_world: &Vector3<f64>,
        omega_base: &Vector3<f64>,
    ) -> ImuSample {
        self.accel_bias += gauss3(&mut self.rng, self.accel_bias_step);
        self.gyro_bias += gauss3(&mut self.rng, self.gyro_bias_step);
        let specific_force = world_from_base.inverse_transform_vector(&(accel_world - GRAVITY));
        ImuSample {
            accel: specific_force + self.accel_bias + gauss3(&mut self.rng, self.accel_sigma),
            gyro: omega_base + self.gyro_bias + gauss3(&mut self.rng, self.gyro_sigma),
        }
    }

    /// Current accelerometer bias (ground truth for estimator evaluation), m/s^2.
    pub fn accel_bias(&self) -> Vector3<f64> {
        self.accel_bias
    }

    /// Current gyroscope bias (ground truth for estimator evaluation), rad/s.
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.gyro_bias
    }
}
