//! Parameters of the terrain evaluator (`[node.params]`), with defaults and validation.

use serde::Deserialize;
use thiserror::Error;

/// A parameter outside its valid range.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    /// The named parameter is invalid.
    #[error("parameter `{name}` is invalid: {reason}")]
    Invalid {
        /// Dotted parameter name.
        name: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
}

fn invalid(name: &'static str, reason: &'static str) -> ConfigError {
    ConfigError::Invalid { name, reason }
}

/// Paper A's complexity estimator parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComplexityConfig {
    /// Weight rho per axis of the foothold spread D_sigma in C_m.
    pub rho: [f64; 3],
    /// Weight theta per axis of the momentum spread d_sigma in C_m.
    pub theta: [f64; 3],
    /// Weight k_i per leg of the z foothold error.
    pub leg_weights: [f64; 4],
    /// Momentum window: q, the window holds q + 1 samples (ticks).
    pub momentum_window: usize,
    /// The first gait cycles with foothold evidence that are still the gait's start-up: they
    /// score 0 and stay out of the normalization windows on every axis, and the momentum
    /// window fills only after them. Their steps are planned during the speed ramp and sway
    /// less than the steady trot, so as a window's minimum they would score the steady walk
    /// on flat ground as complexity for `normalization_cycles` cycles. 0: every cycle with
    /// evidence counts (the momentum window still starts after the first).
    pub startup_cycles: usize,
    /// Characteristic lengths (m) that normalize the foothold errors: x, y (step length scale)
    /// and z (foot clearance scale). Replace the paper's near-zero desired / previous coordinate.
    pub length_scale: [f64; 3],
    /// Number of past gait cycles over which D_max / D_min and d_max / d_min are taken.
    pub normalization_cycles: usize,
    /// Floor on D_max - D_min (dimensionless, normalized foothold error).
    pub foothold_range_floor: f64,
    /// Floor on d_max - d_min, kg m/s.
    pub momentum_range_floor: f64,
    /// A contact that rises less than this long after the foot's last contact fell is not a
    /// touch-down, s: a foot that scuffs the ground as it lifts off (or bounces on landing)
    /// has not ended a swing, and its distance to the new swing's target is no terrain.
    pub min_air_time: f64,
}

impl Default for ComplexityConfig {
    fn default() -> Self {
        Self {
            rho: [0.5; 3],
            theta: [0.5; 3],
            leg_weights: [1.0; 4],
            momentum_window: 200,
            startup_cycles: 2,
            length_scale: [0.10, 0.10, 0.08],
            normalization_cycles: 20,
            foothold_range_floor: 0.2,
            momentum_range_floor: 1.0,
            min_air_time: 0.05,
        }
    }
}

/// Paper B's terrain-aware adaptation (TAAC) parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaacConfig {
    /// Sliding window of support-plane angle samples (ticks) for S_TCI.
    pub window: usize,
    /// Maximum S_TCI per angle (roll, pitch, yaw): the value on a steady support plane.
    pub gain: [f64; 3],
    /// Reference standard deviation (rad) of the support-plane angle: at this jitter S_TCI is
    /// half its maximum.
    pub reference_std: f64,
    /// Reference roll and pitch phi_Rd (rad); yaw follows the estimate.
    pub reference_roll_pitch: [f64; 2],
}

impl Default for TaacConfig {
    fn default() -> Self {
        Self {
            window: 500,
            gain: [1.0, 1.0, 0.0],
            reference_std: 0.05,
            reference_roll_pitch: [0.0, 0.0],
        }
    }
}

/// Every parameter of the evaluator.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainConfig {
    /// Paper A.
    pub complexity: ComplexityConfig,
    /// Paper B.
    pub taac: TaacConfig,
}

fn finite_nonneg(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite() && *x >= 0.0)
}

impl ComplexityConfig {
    /// Checks ranges so the estimator can divide and index without further checks.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !finite_nonneg(&self.rho) {
            return Err(invalid("complexity.rho", "must be finite and >= 0"));
        }
        if !finite_nonneg(&self.theta) {
            return Err(invalid("complexity.theta", "must be finite and >= 0"));
        }
        if !finite_nonneg(&self.leg_weights) || self.leg_weights.iter().sum::<f64>() <= 0.0 {
            return Err(invalid(
                "complexity.leg_weights",
                "must be finite, >= 0 and not all 0",
            ));
        }
        // Upper bounds keep the preallocated windows to a sane size.
        if self.momentum_window == 0 || self.momentum_window > 100_000 {
            return Err(invalid(
                "complexity.momentum_window",
                "must be in 1..=100000",
            ));
        }
        if self.startup_cycles > 10_000 {
            return Err(invalid("complexity.startup_cycles", "must be in 0..=10000"));
        }
        if !self.length_scale.iter().all(|l| l.is_finite() && *l > 0.0) {
            return Err(invalid("complexity.length_scale", "must be finite and > 0"));
        }
        if self.normalization_cycles < 2 || self.normalization_cycles > 10_000 {
            return Err(invalid(
                "complexity.normalization_cycles",
                "must be in 2..=10000",
            ));
        }
        if !(self.foothold_range_floor.is_finite() && self.foothold_range_floor > 0.0) {
            return Err(invalid("complexity.foothold_range_floor", "must be > 0"));
        }
        if !(self.momentum_range_floor.is_finite() && self.momentum_range_floor > 0.0) {
            return Err(invalid("complexity.momentum_range_floor", "must be > 0"));
        }
        if !(self.min_air_time.is_finite() && self.min_air_time >= 0.0) {
            return Err(invalid(
                "complexity.min_air_time",
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }
}

impl TaacConfig {
    /// Checks ranges so the estimator can divide without further checks.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.window < 2 || self.window > 100_000 {
            return Err(invalid("taac.window", "must be in 2..=100000"));
        }
        if !finite_nonneg(&self.gain) {
            return Err(invalid("taac.gain", "must be finite and >= 0"));
        }
        if !(self.reference_std.is_finite() && self.reference_std > 0.0) {
            return Err(invalid("taac.reference_std", "must be > 0"));
        }
        if !self.reference_roll_pitch.iter().all(|a| a.is_finite()) {
            return Err(invalid("taac.reference_roll_pitch", "must be finite"));
        }
        Ok(())
    }
}

impl TerrainConfig {
    /// Validates both parts.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.complexity.validate()?;
        self.taac.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_rejected() {
        assert_eq!(TerrainConfig::default().validate(), Ok(()));
        let mut c = TerrainConfig::default();
        c.complexity.momentum_window = 0;
        assert!(c.validate().is_err());
        let mut c = TerrainConfig::default();
        c.complexity.startup_cycles = 10_001;
        assert!(c.validate().is_err());
        let mut c = TerrainConfig::default();
        c.complexity.length_scale[2] = 0.0;
        assert!(c.validate().is_err());
        let mut c = TerrainConfig::default();
        c.taac.gain[0] = f64::NAN;
        assert!(c.validate().is_err());
    }

    #[test]
    fn parses_partial_toml_and_rejects_unknown_fields() {
        let c: TerrainConfig =
            toml::from_str("[complexity]\nrho = [1.0, 0.5, 0.25]\n").expect("partial");
        assert_eq!(c.complexity.rho, [1.0, 0.5, 0.25]);
        assert_eq!(c.taac, TaacConfig::default());
        assert!(toml::from_str::<TerrainConfig>("[complexity]\nrh = 1.0\n").is_err());
        assert!(toml::from_str::<TerrainConfig>("[tac]\n").is_err());
    }
}
