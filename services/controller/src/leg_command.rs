//! Pieces of a leg's joint command every walking variant builds the same way.

use nalgebra::{Matrix3, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::JointCommand;

use crate::input::ControlInput;

/// Joint PD of a swing leg towards the IK of the swing point `p_t` (world) moving at `v_t`:
/// (q_des, qd_des, kp, kd). q̇_des = J⁻¹ of the point's velocity relative to the base. If the IK
/// fails the position term is dropped for the tick (kp = 0, damping only).
#[allow(clippy::too_many_arguments)]
pub fn swing_joint_targets(
    model: &RobotModel,
    leg: Leg,
    input: &ControlInput,
    r_bw: &Matrix3<f64>,
    jac: &Matrix3<f64>,
    q_leg: &Vector3<f64>,
    (p_t, v_t): (&Vector3<f64>, &Vector3<f64>),
    (joint_kp, joint_kd): (f64, f64),
) -> (Vector3<f64>, Vector3<f64>, f64, f64) {
    let target_b = r_bw * (p_t - input.position);
    let rel_v = r_bw * (v_t - input.velocity) - input.angular_velocity.cross(&target_b);
    match model.inverse_kinematics_near(leg, &target_b, q_leg) {
        Ok(q_ik) => (
            q_ik,
            jac.try_inverse().map_or(Vector3::zeros(), |ji| ji * rel_v),
            joint_kp,
            joint_kd,
        ),
        Err(_) => (*q_leg, Vector3::zeros(), 0.0, joint_kd),
    }
}

/// Writes one leg's torque, targets and gains into its three joint slots from `first_joint`.
pub fn write_leg(
    command: &mut JointCommand,
    first_joint: usize,
    tau: &Vector3<f64>,
    q_des: &Vector3<f64>,
    qd_des: &Vector3<f64>,
    (kp, kd): (f64, f64),
) {
    for k in 0..3 {
        command.tau_ff[first_joint + k] = tau[k];
        command.q_des[first_joint + k] = q_des[k];
        command.qd_des[first_joint + k] = qd_des[k];
        command.kp[first_joint + k] = kp;
        command.kd[first_joint + k] = kd;
    }
}
