//! The trunk's orientation error, the one way every walking variant computes it.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};

/// Rotation vector (world frame, rad) of `r_des · Rᵀ`: the rotation that takes the trunk's
/// `orientation` to the desired one. Taken through the quaternion, whose angle is an atan2:
/// nalgebra's `Rotation3::scaled_axis` takes an unclamped acos of the trace, which is NaN when
/// rounding puts a near-identity trace above 3. That NaN reached hp's QP 0.178 s into a walk
/// and made it fall back to the previous forces.
pub fn orientation_error(
    r_des: &Rotation3<f64>,
    orientation: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    (UnitQuaternion::from_rotation_matrix(r_des) * orientation.inverse()).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_rotation_vector_and_stays_finite_at_identity() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let r_des = Rotation3::from_euler_angles(0.15, -0.1, 0.25);
        let e = orientation_error(&r_des, &q);
        let back = UnitQuaternion::from_scaled_axis(e) * q;
        assert!(back.angle_to(&UnitQuaternion::from_rotation_matrix(&r_des)) < 1e-12);
        // Near-identity errors about many attitudes: the matrix formula's trace rounds above 3
        // for some of them.
        let mut seen_nan = false;
        for i in 0..20000 {
            let t = f64::from(i);
            let base = UnitQuaternion::from_euler_angles(0.37 * t.sin(), 0.21 * t.cos(), 0.013 * t);
            let tiny = UnitQuaternion::from_euler_angles(1e-9 * (t * 0.7).sin(), 1e-9, 0.0);
            let q = tiny * base;
            let r_des = base.to_rotation_matrix();
            seen_nan |= (r_des * q.to_rotation_matrix().inverse())
                .scaled_axis()
                .iter()
                .any(|v| v.is_nan());
            let e = orientation_error(&r_des, &q);
            assert!(e.iter().all(|v| v.is_finite()), "{e:?} at {i}");
            assert!(e.norm() < 1e-6);
        }
        assert!(
            seen_nan,
            "the matrix formula no longer fails: this guard may be obsolete"
        );
    }
}
