//! Joint encoders: position quantized to whole counts (noise is added before quantization,
//! as jitter of a real encoder flips its last count), velocity by finite difference of the
//! quantized positions over the sample period, as the robot's driver computes it, with an
//! optional first-order low-pass. The first sample reports zero velocity.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::N_JOINTS;
use crate::error::{ConfigError, non_negative, positive};
use crate::noise::{STREAM_ENCODERS, gauss, stream};

/// Encoder parameters, section `[sensors.encoders]`.
///
/// Default resolution: 2^15 = 32768 counts per joint revolution (1.92e-4 rad per count),
/// a conservative figure (the A1's 15-bit rotor encoder behind its 9.1:1 gear is finer).
/// Default position noise 5e-5 rad (about a quarter count). At 500 Hz one count is a
/// velocity step of 0.096 rad/s, so the raw finite difference is noisy, as on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EncoderConfig {
    /// Counts per joint revolution (after the gear), > 0.
    pub counts_per_rev: f64,
    /// White noise added to the true position before quantization, rad.
    pub position_noise_std: f64,
    /// Cut-off of a first-order low-pass on the finite-difference velocity, Hz;
    /// `None` (default) reports the raw difference.
    pub velocity_cutoff_hz: Option<f64>,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            counts_per_rev: 32768.0,
            position_noise_std: 5.0e-5,
            velocity_cutoff_hz: None,
        }
    }
}

impl EncoderConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("sensors.encoders.counts_per_rev", self.counts_per_rev)?;
        non_negative(
            "sensors.encoders.position_noise_std",
            self.position_noise_std,
        )?;
        if let Some(fc) = self.velocity_cutoff_hz {
            positive("sensors.encoders.velocity_cutoff_hz", fc)?;
        }
        Ok(())
    }

    /// Angle of one count, rad.
    pub fn resolution(&self) -> f64 {
        TAU / self.counts_per_rev
    }
}

/// One reading of all joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderSample {
    /// Quantized joint positions, rad.
    pub position: [f64; N_JOINTS],
    /// Joint velocities from the quantized positions, rad/s.
    pub velocity: [f64; N_JOINTS],
}

/// The encoders of the 12 joints.
#[derive(Debug, Clone)]
pub struct JointEncoders {
    resolution: f64,
    noise_std: f64,
    dt: f64,
    /// Low-pass weight of the new difference (1 = raw).
    alpha: f64,
    previous_counts: Option<[i64; N_JOINTS]>,
    velocity: [f64; N_JOINTS],
    rng: ChaCha8Rng,
}

impl JointEncoders {
    /// Encoders sampled every `dt` seconds (validated by the caller: finite, > 0).
    pub(crate) fn new(cfg: &EncoderConfig, seed: u64, dt: f64) -> Self {
        // Exact discretization of a first-order low-pass: y += (1 - e^{-w dt}) (x - y).
        let alpha = cfg
            .velocity_cutoff_hz
            .map_or(1.0, |fc| 1.0 - (-TAU * fc * dt).exp());
        Self {
            resolution: cfg.resolution(),
            noise_std: cfg.position_noise_std,
            dt,
            alpha,
            previous_counts: None,
            velocity: [0.0; N_JOINTS],
            rng: stream(seed, STREAM_ENCODERS),
        }
    }

    /// Samples the true joint positions (rad).
    pub fn sample(&mut self, q_true: &[f64; N_JOINTS]) -> EncoderSample {
        let mut counts = [0_i64; N_JOINTS];
        for (c, q) in counts.iter_mut().zip(q_true) {
            let noisy = q + gauss(&mut self.rng, self.noise_std);
            // Joint angles are a few rad, far inside i64 for any sane resolution.
            *c = (noisy / self.resolution).round() as i64;
        }
        if let Some(prev) = self.previous_counts {
            for ((v, c), p) in self.velocity.iter_mut().zip(&counts).zip(&prev) {
                // Saturating: a diverging simulation's angles saturate the counts before they
                // turn NaN (and the plant stops), and the difference must not overflow then.
                let raw = c.saturating_sub(*p) as f64 * self.resolution / self.dt;
                *v += self.alpha * (raw - *v);
            }
        }
        self.previous_counts = Some(counts);
        EncoderSample {
            position: counts.map(|c| c as f64 * self.resolution),
            velocity: self.velocity,
        }
    }
}
