//! Time stepping of the floating-base state.
//!
//! Two steppers, both with torques and external forces held constant over the step:
//! - [`RobotModel::step_rk4`]: classical 4th-order Runge–Kutta. The quaternion is integrated as
//!   4 numbers with `q̇ = ½ q ⊗ (0, ω_base)` and renormalised at every stage (normalising keeps
//!   4th order; the stage values are only used through the rotation they represent). Used for
//!   accuracy checks (energy conservation) and wherever ABA evaluations are affordable.
//! - [`RobotModel::step_semi_implicit_euler`]: velocities first, then positions with the new
//!   velocities; the orientation is advanced by the exact exponential of `ω_base dt`. One ABA
//!   per step, symplectic-like behaviour, the usual choice for a contact simulator at 1–2 ms.

use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};

use crate::model::{JOINT_COUNT, RobotModel};
use crate::state::{Acceleration, ExternalForces, RobotState};

type Vec12 = SVector<f64, JOINT_COUNT>;

/// Time derivative of a state.
#[derive(Clone, Copy)]
struct Derivative {
    pos: Vector3<f64>,
    quat: Quaternion<f64>,
    q: Vec12,
    acc: Acceleration,
}

impl RobotModel {
    fn derivative(&self, s: &RobotState, tau: &Vec12, ext: &ExternalForces) -> Derivative {
        Derivative {
            pos: s.base_lin_vel,
            quat: s.base_quat.quaternion() * Quaternion::from_imag(s.base_ang_vel) * 0.5,
            q: s.qd,
            acc: self.forward_dynamics(s, tau, ext),
        }
    }

    /// `s + h d`, with the quaternion renormalised.
    fn advance(s: &RobotState, d: &Derivative, h: f64) -> RobotState {
        RobotState {
            base_pos: s.base_pos + d.pos * h,
            base_quat: UnitQuaternion::new_normalize(s.base_quat.quaternion() + d.quat * h),
            base_lin_vel: s.base_lin_vel + d.acc.base_lin_acc * h,
            base_ang_vel: s.base_ang_vel + d.acc.base_ang_acc * h,
            q: s.q + d.q * h,
            qd: s.qd + d.acc.qdd * h,
        }
    }

    /// One classical RK4 step of length `dt` (4 forward-dynamics evaluations).
    pub fn step_rk4(
        &self,
        state: &RobotState,
        tau: &Vec12,
        ext: &ExternalForces,
        dt: f64,
    ) -> RobotState {
        let k1 = self.derivative(state, tau, ext);
        let k2 = self.derivative(&Self::advance(state, &k1, 0.5 * dt), tau, ext);
        let k3 = self.derivative(&Self::advance(state, &k2, 0.5 * dt), tau, ext);
        let k4 = self.derivative(&Self::advance(state, &k3, dt), tau, ext);
        let w = dt / 6.0;
        let sum =
            |a: &dyn Fn(&Derivative) -> Vec12| (a(&k1) + a(&k2) * 2.0 + a(&k3) * 2.0 + a(&k4)) * w;
        let sum3 = |a: &dyn Fn(&Derivative) -> Vector3<f64>| {
            (a(&k1) + a(&k2) * 2.0 + a(&k3) * 2.0 + a(&k4)) * w
        };
        let dquat = (k1.quat + k2.quat * 2.0 + k3.quat * 2.0 + k4.quat) * w;
        RobotState {
            base_pos: state.base_pos + sum3(&|k| k.pos),
            base_quat: UnitQuaternion::new_normalize(state.base_quat.quaternion() + dquat),
            base_lin_vel: state.base_lin_vel + sum3(&|k| k.acc.base_lin_acc),
            base_ang_vel: state.base_ang_vel + sum3(&|k| k.acc.base_ang_acc),
            q: state.q + sum(&|k| k.q),
            qd: state.qd + sum(&|k| k.acc.qdd),
        }
    }

    /// One semi-implicit (symplectic) Euler step of length `dt` (1 forward-dynamics evaluation).
    pub fn step_semi_implicit_euler(
        &self,
        state: &RobotState,
        tau: &Vec12,
        ext: &ExternalForces,
        dt: f64,
    ) -> RobotState {
        let acc = self.forward_dynamics(state, tau, ext);
        integrate_semi_implicit(state, &acc, dt)
    }
}

/// Semi-implicit (symplectic) Euler from an already computed acceleration: velocities first,
/// then positions with the new velocities; the base-frame angular velocity rotates the
/// quaternion on the right (exponential map).
pub fn integrate_semi_implicit(state: &RobotState, acc: &Acceleration, dt: f64) -> RobotState {
    let lin = state.base_lin_vel + acc.base_lin_acc * dt;
    let ang = state.base_ang_vel + acc.base_ang_acc * dt;
    let qd = state.qd + acc.qdd * dt;
    RobotState {
        base_pos: state.base_pos + lin * dt,
        base_quat: state.base_quat * UnitQuaternion::from_scaled_axis(ang * dt),
        base_lin_vel: lin,
        base_ang_vel: ang,
        q: state.q + qd * dt,
        qd,
    }
}
