//! Configuration errors. Every variant names the offending field by its dotted path from the
//! root of [`crate::PlantWorldConfig`] (e.g. `sensors.imu.gyro_noise_density`,
//! `pushes[1].duration`), so a wrong value in the graph's TOML is easy to find.

use thiserror::Error;

/// A configuration value the physics world cannot use.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// The value must be finite and strictly positive.
    #[error("{field}: must be a finite number > 0 (got {value})")]
    NotPositive { field: String, value: f64 },
    /// The value must be finite and not negative.
    #[error("{field}: must be a finite number >= 0 (got {value})")]
    Negative { field: String, value: f64 },
    /// The value must be finite.
    #[error("{field}: must be a finite number (got {value})")]
    NotFinite { field: String, value: f64 },
    /// The terrain scenario name is not one of the built-in scenarios.
    #[error("{field}: unknown terrain scenario `{name}` (expected one of: {expected})")]
    UnknownScenario {
        field: String,
        name: String,
        expected: String,
    },
    /// A parameter was given that the selected scenario does not read; rejected so that a
    /// typo'd intent (e.g. roughness on `paper-b-slope`) does not silently do nothing.
    #[error("{field}: not used by terrain scenario `{scenario}`")]
    UnusedParameter {
        field: String,
        scenario: &'static str,
    },
    /// Any other constraint, described in `reason`.
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
}

/// Rejects NaN and infinities.
pub(crate) fn finite(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::NotFinite {
            field: field.to_owned(),
            value,
        })
    }
}

/// Requires a finite value > 0.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive {
            field: field.to_owned(),
            value,
        })
    }
}

/// Requires a finite value >= 0.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Negative {
            field: field.to_owned(),
            value,
        })
    }
}

/// Requires every component of a vector to be finite; the error names the component index.
pub(crate) fn finite3(field: &str, value: &[f64; 3]) -> Result<(), ConfigError> {
    for (i, v) in value.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *v)?;
    }
    Ok(())
}
