//! Typed errors of the estimator library.

use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum EstimatorError {
    /// A configuration value is out of range; `field` is its dotted path.
    #[error("estimator config: {field}: {reason}")]
    Config { field: String, reason: String },
    /// Accuracy evaluation got sequences it cannot pair.
    #[error("accuracy: {0}")]
    Accuracy(String),
}

/// Checks `value > 0` and finite.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), EstimatorError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(EstimatorError::Config {
            field: field.into(),
            reason: format!("must be positive and finite, got {value}"),
        })
    }
}

/// Checks `value >= 0` and finite.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), EstimatorError> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(EstimatorError::Config {
            field: field.into(),
            reason: format!("must be non-negative and finite, got {value}"),
        })
    }
}
