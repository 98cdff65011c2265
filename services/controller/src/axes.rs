//! Per-axis gains and limits, given as `[x, y, z]` in the params, applied to 3-vectors.

use nalgebra::{Matrix3, Vector3};

/// Each component of `v` clamped to ±`limit` of its axis.
pub fn clamp3(v: Vector3<f64>, limit: &[f64; 3]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].clamp(-limit[i], limit[i]))
}

/// The diagonal gain matrix of per-axis gains `v`.
pub fn diag(v: &[f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(*v))
}
