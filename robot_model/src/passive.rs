//! Joint damping and Coulomb friction from the URDF `<dynamics>` tags.

use nalgebra::SVector;

use crate::model::{JOINT_COUNT, RobotModel};

/// Which passive joint torques to compute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassiveOptions {
    pub damping: bool,
    pub friction: bool,
    /// Friction is smoothed as `-f tanh(qd / friction_velocity)`: a smooth, explicit stand-in
    /// for Coulomb friction that an explicit integrator can step without chattering. It holds
    /// no static load at exactly zero velocity (no stiction). rad/s, must be > 0.
    pub friction_velocity: f64,
}

impl Default for PassiveOptions {
    fn default() -> Self {
        Self {
            damping: true,
            friction: true,
            friction_velocity: 0.01,
        }
    }
}

impl RobotModel {
    /// Passive joint torques `-damping qd - friction tanh(qd / v_s)` for the selected terms.
    /// The simulator adds them to the commanded torques before [`RobotModel::forward_dynamics`].
    pub fn passive_torques(
        &self,
        qd: &SVector<f64, JOINT_COUNT>,
        opts: &PassiveOptions,
    ) -> SVector<f64, JOINT_COUNT> {
        let vs = opts.friction_velocity.max(f64::MIN_POSITIVE);
        SVector::from_fn(|j, _| {
            let l = &self.limits[j];
            let mut t = 0.0;
            if opts.damping {
                t -= l.damping * qd[j];
            }
            if opts.friction {
                t -= l.friction * (qd[j] / vs).tanh();
            }
            t
        })
    }
}
