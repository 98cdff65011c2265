//! Wire orientations (`[w, x, y, z]` quaternions, the samples' order) as nalgebra rotations and
//! as roll, pitch, yaw: the one conversion every process that reads a sample's attitude uses.

use nalgebra::{Quaternion, UnitQuaternion};

/// The rotation of a wire quaternion, normalized; none if it is not finite or its norm is at
/// most `min_norm` (too far from a rotation to be one).
pub fn from_wire(q: &[f64; 4], min_norm: f64) -> Option<UnitQuaternion<f64>> {
    let [w, x, y, z] = *q;
    let quat = Quaternion::new(w, x, y, z);
    let norm = quat.norm();
    (norm.is_finite() && norm > min_norm).then(|| UnitQuaternion::from_quaternion(quat))
}

/// Roll, pitch, yaw (Z-Y-X Euler angles) of a wire quaternion, rad. A degenerate quaternion
/// gives NaN.
pub fn roll_pitch_yaw(q: &[f64; 4]) -> [f64; 3] {
    from_wire(q, 0.0).map_or([f64::NAN; 3], |r| {
        let (roll, pitch, yaw) = r.euler_angles();
        [roll, pitch, yaw]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wire_quaternion_is_w_first() {
        // 0.3 rad of roll about x: w = cos 0.15, x = sin 0.15.
        let q = [0.15_f64.cos(), 0.15_f64.sin(), 0.0, 0.0];
        let [roll, pitch, yaw] = roll_pitch_yaw(&q);
        assert!((roll - 0.3).abs() < 1e-12 && pitch.abs() < 1e-12 && yaw.abs() < 1e-12);
        // Not normalized on the wire: normalized here.
        let doubled = q.map(|v| 2.0 * v);
        assert!((roll_pitch_yaw(&doubled)[0] - 0.3).abs() < 1e-12);
        assert!(from_wire(&[0.0; 4], 1e-9).is_none());
        assert!(from_wire(&[f64::NAN, 0.0, 0.0, 0.0], 1e-9).is_none());
        assert!(roll_pitch_yaw(&[0.0; 4])[0].is_nan());
    }
}
