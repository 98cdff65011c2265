//! Resuming a filter that was running. A restarted estimator process takes the last estimate
//! its predecessor published (the supervisor keeps it, `kennel run`'s restart policy) instead
//! of aligning from rest, which a walking robot is not. A cold start mid-walk levels from one
//! accelerometer sample (off by the trot's acceleration), takes the configured start point and
//! zero velocity, and then jumps by metres at the first GPS fix, and the controller's
//! footholds jump with it: the robot fell (docs/architecture.md, Supervision).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use shared_types::Estimate;

use crate::state::{Cov, NominalState, P, TH, V};

/// Where the resume state goes in the estimator node's params (`[node.params.filter.init]`):
/// the supervisor writes it there for the restarted process.
pub const RESUME_PARAM_PATH: [&str; 3] = ["filter", "init", "resume"];

/// The trunk's acceleration and angular acceleration in a trot, m/s^2 and rad/s^2: what the
/// time between the resume state and the first sample can change of the velocity and the
/// rate (the state is carried over that time at constant velocity and rate).
const GAP_ACCEL: f64 = 2.0;
const GAP_ANGULAR_ACCEL: f64 = 4.0;

/// An estimate to resume from, with its sim time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResumeState {
    /// Sim time of the estimate, ns.
    pub sim_time_ns: u64,
    /// Base position, world, m.
    pub position: [f64; 3],
    /// Base velocity, world, m/s.
    pub velocity: [f64; 3],
    /// Base to world, `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Bias-corrected rate, base frame, rad/s.
    pub angular_velocity: [f64; 3],
    pub accel_bias: [f64; 3],
    pub gyro_bias: [f64; 3],
    /// Error-state covariance diagonal: position, velocity, attitude, accel bias, gyro bias.
    pub covariance_diagonal: [f64; 15],
}

impl ResumeState {
    /// The state of an aligned, finite estimate stamped `sim_time_ns`; `None` otherwise.
    pub fn from_estimate(e: &Estimate, sim_time_ns: u64) -> Option<Self> {
        let s = Self {
            sim_time_ns,
            position: e.position,
            velocity: e.velocity,
            orientation: e.orientation,
            angular_velocity: e.angular_velocity,
            accel_bias: e.accel_bias,
            gyro_bias: e.gyro_bias,
            covariance_diagonal: e.covariance_diagonal,
        };
        (e.aligned == 1 && s.is_valid()).then_some(s)
    }

    /// Every field finite, the quaternion not degenerate, the variances not negative.
    pub fn is_valid(&self) -> bool {
        let finite = |a: &[f64]| a.iter().all(|v| v.is_finite());
        finite(&self.position)
            && finite(&self.velocity)
            && finite(&self.orientation)
            && finite(&self.angular_velocity)
            && finite(&self.accel_bias)
            && finite(&self.gyro_bias)
            && finite(&self.covariance_diagonal)
            && self.covariance_diagonal.iter().all(|v| *v >= 0.0)
            && self.orientation.iter().map(|v| v * v).sum::<f64>() > 0.25
    }

    /// The state `gap` seconds later, carried at constant velocity and rate, and its
    /// covariance, widened by what the trot's accelerations can do in that time.
    pub fn at(&self, gap: f64) -> (NominalState, Cov) {
        let [w, x, y, z] = self.orientation;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let v = Vector3::from(self.velocity);
        let omega = Vector3::from(self.angular_velocity);
        let state = NominalState {
            position: Vector3::from(self.position) + v * gap,
            velocity: v,
            orientation: q * UnitQuaternion::from_scaled_axis(omega * gap),
            accel_bias: Vector3::from(self.accel_bias),
            gyro_bias: Vector3::from(self.gyro_bias),
        };
        let mut cov = Cov::zeros();
        for (k, d) in self.covariance_diagonal.iter().enumerate() {
            cov[(k, k)] = *d;
        }
        let dv = GAP_ACCEL * gap;
        let dp = 0.5 * GAP_ACCEL * gap * gap;
        let dth = 0.5 * GAP_ANGULAR_ACCEL * gap * gap;
        for k in 0..3 {
            cov[(P + k, P + k)] += dp * dp;
            cov[(V + k, V + k)] += dv * dv;
            cov[(TH + k, TH + k)] += dth * dth;
        }
        // The biases change too slowly to matter over a restart: their variance stays.
        (state, cov)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::BA;

    fn moving() -> ResumeState {
        let q = UnitQuaternion::from_euler_angles(0.02, -0.01, 0.3).into_inner();
        ResumeState {
            sim_time_ns: 5_000_000_000,
            position: [2.0, 0.1, 0.3],
            velocity: [0.4, 0.0, 0.0],
            orientation: [q.w, q.i, q.j, q.k],
            angular_velocity: [0.0, 0.0, 0.5],
            accel_bias: [0.05, -0.04, 0.08],
            gyro_bias: [0.001, 0.0, 0.0],
            covariance_diagonal: [1e-4; 15],
        }
    }

    #[test]
    fn the_state_is_carried_over_the_gap_and_its_doubt_widened() {
        let r = moving();
        let (x, cov) = r.at(0.1);
        assert!((x.position - Vector3::new(2.04, 0.1, 0.3)).norm() < 1e-12);
        let (_, _, yaw) = x.orientation.euler_angles();
        assert!((yaw - 0.35).abs() < 1e-3, "{yaw}");
        assert_eq!(x.accel_bias, Vector3::new(0.05, -0.04, 0.08));
        assert!(cov[(V, V)] > 1e-4 + 0.039 && cov[(V, V)] < 1e-4 + 0.041);
        assert_eq!(cov[(BA, BA)], 1e-4);
        let (same, cov0) = r.at(0.0);
        assert_eq!(same.position, Vector3::from(r.position));
        assert_eq!(cov0[(P, P)], 1e-4);
    }

    #[test]
    fn only_an_aligned_finite_estimate_can_be_resumed_from() {
        let r = moving();
        let mut e = Estimate {
            position: r.position,
            velocity: r.velocity,
            orientation: r.orientation,
            angular_velocity: r.angular_velocity,
            accel_bias: r.accel_bias,
            gyro_bias: r.gyro_bias,
            covariance_diagonal: r.covariance_diagonal,
            aligned: 1,
            ..Estimate::default()
        };
        assert_eq!(ResumeState::from_estimate(&e, r.sim_time_ns), Some(r));
        e.aligned = 0;
        assert_eq!(ResumeState::from_estimate(&e, 1), None);
        e.aligned = 1;
        e.velocity[1] = f64::NAN;
        assert_eq!(ResumeState::from_estimate(&e, 1), None);
        e.velocity[1] = 0.0;
        e.orientation = [0.0; 4];
        assert_eq!(ResumeState::from_estimate(&e, 1), None);
    }
}
