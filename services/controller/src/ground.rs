//! The ground under the robot from proprioception alone: a plane z = a + b x + c y fitted to
//! the last touch-down point of each foot (the MIT Cheetah / unitree_guide approach). It gives
//! the swing feet their landing height, the friction pyramid its axis and the body its slope.

use nalgebra::Vector3;
use robot_model::support::{height_plane, height_plane_normal};
use shared_types::LEGS;

#[derive(Debug, Clone, Copy)]
pub struct GroundPlane {
    /// Last stance position of each foot, world frame.
    points: [Vector3<f64>; LEGS],
    /// Filtered slopes (dz/dx, dz/dy).
    slope: [f64; 2],
    /// Height of the plane at the origin, from the filtered slopes and the points' mean.
    offset: f64,
}

impl GroundPlane {
    /// A level plane through `points` (the feet at the first tick).
    pub fn new(points: [Vector3<f64>; LEGS]) -> Self {
        let mut plane = Self {
            points,
            slope: [0.0; 2],
            offset: 0.0,
        };
        plane.refit(0.0);
        plane
    }

    /// Records where a stance foot stands.
    pub fn set_foot(&mut self, leg: usize, p: &Vector3<f64>) {
        self.points[leg] = *p;
    }

    /// Least-squares plane through the four points; the slopes move towards it by `blend`
    /// (0: keep, 1: jump), which filters the step-to-step jitter of single touch-downs.
    /// Degenerate point sets (collinear feet) keep the previous slopes.
    pub fn refit(&mut self, blend: f64) {
        if let Some(beta) = height_plane(&self.points) {
            for axis in 0..2 {
                self.slope[axis] += blend.clamp(0.0, 1.0) * (beta[axis + 1] - self.slope[axis]);
            }
        }
        let n = self.points.len() as f64;
        let mean = self.points.iter().sum::<Vector3<f64>>() / n;
        self.offset = mean.z - self.slope[0] * mean.x - self.slope[1] * mean.y;
    }

    /// Plane height at (x, y), m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.offset + self.slope[0] * x + self.slope[1] * y
    }

    /// Upward unit normal.
    pub fn normal(&self) -> Vector3<f64> {
        height_plane_normal(self.slope)
    }

    /// Pitch and roll (rad) of a body of heading `yaw` lying on the plane (ZYX Euler: pitch
    /// about the heading's y axis, positive nose-down; roll about its x axis, positive
    /// left-side-up).
    pub fn pitch_roll(&self, yaw: f64) -> (f64, f64) {
        let (s, c) = yaw.sin_cos();
        let along = self.slope[0] * c + self.slope[1] * s;
        let across = -self.slope[0] * s + self.slope[1] * c;
        let pitch = -along.atan();
        // The roll of a plane already pitched: the lateral slope measured in the pitched frame.
        let roll = (across * pitch.cos()).atan();
        (pitch, roll)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn feet_on(slope_x: f64, slope_y: f64, z0: f64) -> [Vector3<f64>; LEGS] {
        [(0.2, -0.13), (0.2, 0.13), (-0.2, -0.13), (-0.2, 0.13)]
            .map(|(x, y)| Vector3::new(x, y, z0 + slope_x * x + slope_y * y))
    }

    #[test]
    fn fits_a_known_plane_and_its_normal() {
        let plane = GroundPlane::new(feet_on(0.0, 0.0, 0.1));
        assert!((plane.height(3.0, -2.0) - 0.1).abs() < 1e-12);
        let mut plane = GroundPlane::new(feet_on(0.0, 0.0, 0.0));
        for (leg, p) in feet_on(0.4f64.tan(), -0.1, 0.05).iter().enumerate() {
            plane.set_foot(leg, p);
        }
        plane.refit(1.0);
        assert!((plane.height(1.0, 1.0) - (0.05 + 0.4f64.tan() - 0.1)).abs() < 1e-12);
        let n = plane.normal();
        assert!((n.dot(&Vector3::new(1.0, 0.0, 0.4f64.tan())) - 0.0).abs() < 1e-12);
        assert!((n.norm() - 1.0).abs() < 1e-12 && n.z > 0.0);
    }

    #[test]
    fn body_pitch_on_a_slope_puts_its_x_axis_in_the_plane() {
        let mut plane = GroundPlane::new(feet_on(0.0, 0.0, 0.0));
        for (leg, p) in feet_on(0.3, 0.2, 0.0).iter().enumerate() {
            plane.set_foot(leg, p);
        }
        plane.refit(1.0);
        let yaw = 0.7;
        let (pitch, roll) = plane.pitch_roll(yaw);
        let r = Rotation3::from_euler_angles(roll, pitch, yaw);
        let n = plane.normal();
        // Both body axes in the plane: the body z axis is the plane normal.
        assert!((r * Vector3::x()).dot(&n).abs() < 1e-12);
        assert!((r * Vector3::y()).dot(&n).abs() < 1e-12);
    }

    #[test]
    fn blend_filters_and_collinear_feet_keep_the_slope() {
        let mut plane = GroundPlane::new(feet_on(0.0, 0.0, 0.0));
        for (leg, p) in feet_on(0.2, 0.0, 0.0).iter().enumerate() {
            plane.set_foot(leg, p);
        }
        plane.refit(0.5);
        assert!((plane.slope[0] - 0.1).abs() < 1e-12);
        let line = [0.0, 0.1, 0.2, 0.3].map(|x| Vector3::new(x, 0.0, x));
        for (leg, p) in line.iter().enumerate() {
            plane.set_foot(leg, p);
        }
        plane.refit(1.0);
        assert!((plane.slope[0] - 0.1).abs() < 1e-12, "kept");
    }
}
