//! Level-ground start: while the robot stands on all four feet on ground the graph declares
//! level, the feet's plane shows which way is down without the accelerometer. An
//! accelerometer bias and a tilt give the same specific force, and a straight walk never
//! tells them apart; this measurement does, once, at the start.
//!
//! Model: the support plane's unit normal seen in the base frame is `R^T e_z` (the world up
//! axis). With Sola's local error `R = R_nom Exp(dtheta)`, `R^T e_z = g_b + [g_b]x dtheta`,
//! `g_b = R_nom^T e_z`.

use nalgebra::Vector3;
use robot_model::support::{height_plane, height_plane_normal};
use shared_types::LEGS;

use crate::state::{NominalState, TH, skew};
use crate::update::Jac3;

/// Unit normal (pointing up, base frame) of the least-squares plane through the four foot
/// points; `None` if the feet are degenerate (collinear).
pub fn support_normal(feet: &[Vector3<f64>; LEGS]) -> Option<Vector3<f64>> {
    height_plane(feet).map(|beta| height_plane_normal([beta.y, beta.z]))
}

/// Innovation and Jacobian of the measured support normal `n_b` against the state.
pub fn measurement(n_b: &Vector3<f64>, x: &NominalState) -> (Vector3<f64>, Jac3) {
    let g_b = x.orientation.inverse() * Vector3::z();
    let mut h = Jac3::zeros();
    h.fixed_view_mut::<3, 3>(0, TH).copy_from(&skew(&g_b));
    (n_b - g_b, h)
}

/// The start window: how far the feet's plane and the accelerometer disagree about down,
/// averaged over the ticks on which all four feet were flagged (the trunk's sway and the
/// landing's first milliseconds average out of the accelerometer; the legs need no average).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelWindow {
    /// Time left, s.
    left: f64,
    disagreement_sum: Vector3<f64>,
    ticks: u32,
    all_ticks: u32,
}

impl LevelWindow {
    pub fn new(length: f64) -> Self {
        Self {
            left: length,
            disagreement_sum: Vector3::zeros(),
            ticks: 0,
            all_ticks: 0,
        }
    }

    /// One tick: `normal` is the feet's plane (base frame), `None` if a foot is not flagged.
    pub fn add(&mut self, normal: Option<&Vector3<f64>>, specific_force: &Vector3<f64>, dt: f64) {
        self.left -= dt;
        self.all_ticks += 1;
        if let (Some(n), Some(down)) = (normal, specific_force.try_normalize(f64::EPSILON)) {
            self.disagreement_sum += n - down;
            self.ticks += 1;
        }
    }

    pub fn is_done(&self) -> bool {
        self.left <= 0.0
    }

    /// The mean angle between the feet's plane and the specific force, rad, if all four feet
    /// were down for at least half of the window.
    pub fn mismatch(&self) -> Option<f64> {
        if self.ticks == 0 || 2 * self.ticks < self.all_ticks {
            return None;
        }
        Some((self.disagreement_sum / f64::from(self.ticks)).norm())
    }
}

/// Angle between two unit vectors, rad.
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn feet_under(orientation: &UnitQuaternion<f64>) -> [Vector3<f64>; LEGS] {
        // Feet on the world plane z = -0.3, seen from a base rotated by `orientation`.
        [(0.18, -0.13), (0.18, 0.13), (-0.18, -0.13), (-0.18, 0.13)]
            .map(|(x, y)| orientation.inverse() * Vector3::new(x, y, -0.3))
    }

    #[test]
    fn normal_of_level_feet_is_the_world_up_axis_in_the_base_frame() {
        let r = UnitQuaternion::from_euler_angles(0.03, -0.02, 0.7);
        let n = support_normal(&feet_under(&r)).expect("plane");
        let up_b = r.inverse() * Vector3::z();
        assert!(angle_between(&n, &up_b) < 1e-12, "{n} vs {up_b}");
    }

    #[test]
    fn a_window_reports_the_mean_disagreement_once_the_feet_were_down_long_enough() {
        let up = Vector3::z();
        let tilted = Vector3::new(0.0, 0.01, 1.0);
        let mut w = LevelWindow::new(0.004);
        w.add(Some(&up), &tilted, 0.001);
        w.add(None, &up, 0.001);
        assert!(!w.is_done());
        w.add(Some(&up), &tilted, 0.001);
        w.add(Some(&up), &tilted, 0.001);
        assert!(w.is_done());
        let m = w.mismatch().expect("three of four ticks");
        assert!((m - 0.01).abs() < 1e-4, "{m}");
        let mut short = LevelWindow::new(0.003);
        short.add(Some(&up), &up, 0.001);
        short.add(None, &up, 0.001);
        short.add(None, &up, 0.001);
        assert_eq!(short.mismatch(), None, "one tick of three");
    }

    #[test]
    fn collinear_feet_have_no_plane() {
        let feet = [0.0, 0.1, 0.2, 0.3].map(|x| Vector3::new(x, 0.0, -0.3));
        assert!(support_normal(&feet).is_none());
    }

    #[test]
    fn jacobian_matches_a_small_attitude_error() {
        let nominal = NominalState {
            orientation: UnitQuaternion::from_euler_angles(0.1, -0.05, 0.3),
            ..NominalState::default()
        };
        let dtheta = Vector3::new(2e-4, -3e-4, 1e-4);
        let truth = nominal.orientation * UnitQuaternion::from_scaled_axis(dtheta);
        let n_b = truth.inverse() * Vector3::z();
        let (y, h) = measurement(&n_b, &nominal);
        let predicted = h.fixed_view::<3, 3>(0, TH) * dtheta;
        assert!((y - predicted).norm() < 1e-7, "{y} vs {predicted}");
    }
}
