//! Per-axis gains and limits, given as `[x, y, z]` in the params, applied to 3-vectors.

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

/// Each component of `v` clamped to ±`limit` of its axis.
pub fn clamp3(v: Vector3<f64>, limit: &[f64; 3]) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].clamp(-limit[i], limit[i]))
}

/// A horizontal error (world x, y) clamped to ±`limit` along the axes of the heading
/// `heading` (forward, left), so how far a reference may run ahead does not depend on which
/// way the robot faces.
pub fn clamp_along_heading(
    error: Vector2<f64>,
    heading: &Rotation3<f64>,
    limit: f64,
) -> Vector2<f64> {
    let local = heading.inverse() * Vector3::new(error.x, error.y, 0.0);
    let clamped = Vector3::new(
        local.x.clamp(-limit, limit),
        local.y.clamp(-limit, limit),
        0.0,
    );
    (heading * clamped).xy()
}

/// The diagonal gain matrix of per-axis gains `v`.
pub fn diag(v: &[f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(*v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clamp_turns_with_the_heading() {
        let error = Vector2::new(0.1, 0.1);
        let level = Rotation3::identity();
        assert_eq!(
            clamp_along_heading(error, &level, 0.05),
            Vector2::new(0.05, 0.05)
        );
        // Facing along the error's direction: 0.141 m straight ahead, clamped to 0.05 m.
        let diagonal = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4);
        let clamped = clamp_along_heading(error, &diagonal, 0.05);
        assert!(
            (clamped - Vector2::new(0.05, 0.05) / 2f64.sqrt()).norm() < 1e-12,
            "{clamped}"
        );
        // Within the limit: unchanged.
        let small = Vector2::new(0.01, -0.02);
        assert!((clamp_along_heading(small, &diagonal, 0.05) - small).norm() < 1e-15);
    }
}
