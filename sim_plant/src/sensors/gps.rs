//! GPS: world-frame position fixes at a fixed rate with white noise, and configurable
//! dropouts. A fix is due at every `k / rate_hz` seconds; the first sample at or after that
//! time carries it with `valid = true`, every other sample has `valid = false` and repeats
//! the last fix (so a consumer that ignores `valid` sees a held value, not zeros). Noise is
//! drawn for every due fix, dropped or not, so a dropout does not shift later noise.

use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, non_negative, positive};
use crate::noise::{STREAM_GPS, gauss, stream};

/// A time interval without fixes: `[start, start + duration)`, seconds of sim time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dropout {
    /// Start, s.
    pub start: f64,
    /// Length, s.
    pub duration: f64,
}

/// Section `[sensors.gps]`.
///
/// Defaults: 10 Hz, 0.02 m horizontal and 0.03 m vertical standard deviation per axis
/// (an RTK-class receiver, which is what centimetre accuracy implies), no dropouts.
///
/// ```toml
/// [sensors.gps]
/// rate_hz = 10.0
/// dropouts = [{ start = 20.0, duration = 5.0 }]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsConfig {
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// White noise on x and y, each, m.
    pub horizontal_std: f64,
    /// White noise on z, m.
    pub vertical_std: f64,
    /// Intervals without fixes.
    pub dropouts: Vec<Dropout>,
}

impl Default for GpsConfig {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            horizontal_std: 0.02,
            vertical_std: 0.03,
            dropouts: Vec::new(),
        }
    }
}

impl GpsConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("sensors.gps.rate_hz", self.rate_hz)?;
        non_negative("sensors.gps.horizontal_std", self.horizontal_std)?;
        non_negative("sensors.gps.vertical_std", self.vertical_std)?;
        for (i, d) in self.dropouts.iter().enumerate() {
            non_negative(&format!("sensors.gps.dropouts[{i}].start"), d.start)?;
            non_negative(&format!("sensors.gps.dropouts[{i}].duration"), d.duration)?;
        }
        Ok(())
    }
}

/// One GPS output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsSample {
    /// Measured position, world frame, m (the last fix when `valid` is false; zero before
    /// the first fix).
    pub position: Vector3<f64>,
    /// True only on the sample that carries a new fix.
    pub valid: bool,
}

/// A seeded GPS receiver.
#[derive(Debug, Clone)]
pub struct Gps {
    rate_hz: f64,
    horizontal_std: f64,
    vertical_std: f64,
    dropouts: Vec<Dropout>,
    last_tick: Option<i64>,
    last_fix: Vector3<f64>,
    rng: ChaCha8Rng,
}

/// Tolerance on the fix schedule, s: a sim time n dt in floating point can land a hair below
/// the fix time it stands for.
const TIME_TOLERANCE: f64 = 1e-9;

impl Gps {
    pub(crate) fn new(cfg: &GpsConfig, seed: u64) -> Self {
        Self {
            rate_hz: cfg.rate_hz,
            horizontal_std: cfg.horizontal_std,
            vertical_std: cfg.vertical_std,
            dropouts: cfg.dropouts.clone(),
            last_tick: None,
            last_fix: Vector3::zeros(),
            rng: stream(seed, STREAM_GPS),
        }
    }

    /// True when `t` lies in a configured dropout.
    pub fn in_dropout(&self, t: f64) -> bool {
        self.dropouts
            .iter()
            .any(|d| t >= d.start && t < d.start + d.duration)
    }

    /// Samples at sim time `t` (s, non-decreasing between calls) from the true position.
    pub fn sample(&mut self, t: f64, p_true: &Vector3<f64>) -> GpsSample {
        let tick = ((t + TIME_TOLERANCE) * self.rate_hz).floor();
        // Negative or non-finite times have no fix; the cast saturates for absurd times.
        if tick.is_nan() || tick < 0.0 || self.last_tick.is_some_and(|last| tick as i64 <= last) {
            return GpsSample {
                position: self.last_fix,
                valid: false,
            };
        }
        self.last_tick = Some(tick as i64);
        let noise = Vector3::new(
            gauss(&mut self.rng, self.horizontal_std),
            gauss(&mut self.rng, self.horizontal_std),
            gauss(&mut self.rng, self.vertical_std),
        );
        if self.in_dropout(t) {
            return GpsSample {
                position: self.last_fix,
                valid: false,
            };
        }
        self.last_fix = p_true + noise;
        GpsSample {
            position: self.last_fix,
            valid: true,
        }
    }
}
