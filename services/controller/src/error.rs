//! Errors of the controller library (construction only: the tick itself never fails).

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ControllerError {
    /// A parameter is out of its valid range.
    #[error("parameter `{field}`: {reason}")]
    Param { field: &'static str, reason: String },
    /// clarabel refused the problem at setup.
    #[error("QP setup for stance pattern {mask:#06b}: {reason}")]
    QpSetup { mask: usize, reason: String },
}
