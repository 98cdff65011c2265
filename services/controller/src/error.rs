//! Errors of the controller library (construction only: the tick itself never fails).

use thiserror::Error;

#[derive(Debug, Error)]
pub enum ControllerError {
    /// A parameter is out of its valid range.
    #[error("parameter `{field}`: {reason}")]
    Param { field: &'static str, reason: String },
    /// A motion command out of range, refused in the tick without a message (the heap);
    /// [`crate::motion::check`] names the field.
    #[error("motion command out of range (motion::check names the field)")]
    CommandRefused,
    /// clarabel refused the problem at setup.
    #[error("QP setup for stance pattern {mask:#06b}: {reason}")]
    QpSetup { mask: usize, reason: String },
}
