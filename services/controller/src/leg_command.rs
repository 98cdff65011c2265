//! Pieces of a leg's joint command every walking variant builds the same way.

use nalgebra::{Matrix3, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::JointCommand;

use crate::input::ControlInput;

/// Joint PD of a swing leg towards the IK of the swing point `p_t` (world) moving at `v_t`:
/// (q_des, qd_des, kp, kd). q̇_des = J⁻¹ of the point's velocity relative to the base.
///
/// A point reachable only outside the joint limits (a rear foot reaching back and down past the
/// knee's straightest angle, a front foot lifted above its knee's tightest fold) gets the IK
/// clamped into the limits, and the joint rates that would drive a clamped joint further out
/// are zeroed, so the targets stay continuous as the point crosses a limit. A point out of
/// reach drops the position term for the tick (kp = 0) but keeps following the point's
/// velocity, by damped least squares, since J⁻¹ blows up near full extension.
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
    match model.inverse_kinematics_clamped(leg, &target_b, q_leg) {
        Ok((q_ik, clamped)) => {
            let mut qd = jac.try_inverse().map_or(Vector3::zeros(), |ji| ji * rel_v);
            if clamped {
                let limits = &model.joint_limits()[leg.first_joint()..leg.first_joint() + 3];
                for k in 0..3 {
                    let at_upper = q_ik[k] >= limits[k].upper && qd[k] > 0.0;
                    let at_lower = q_ik[k] <= limits[k].lower && qd[k] < 0.0;
                    if at_upper || at_lower {
                        qd[k] = 0.0;
                    }
                }
            }
            (q_ik, qd, joint_kp, joint_kd)
        }
        Err(_) => (*q_leg, damped_inverse(jac) * rel_v, 0.0, joint_kd),
    }
}

/// Damping λ of the least-squares inverse, in metres: a joint rate is at most 1/(2λ) = 25 rad/s
/// per m/s of foot speed, however close to singular the leg is.
const DLS_DAMPING: f64 = 0.02;

/// Jᵀ (J Jᵀ + λ² I)⁻¹: J⁻¹ away from singularities, bounded at them.
fn damped_inverse(jac: &Matrix3<f64>) -> Matrix3<f64> {
    let jjt = jac * jac.transpose() + Matrix3::identity() * (DLS_DAMPING * DLS_DAMPING);
    jjt.try_inverse()
        .map_or(Matrix3::zeros(), |inv| jac.transpose() * inv)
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use robot_model::load_robot;

    use crate::input::Vec12;

    fn standing_input() -> ControlInput {
        let mut q = Vec12::zeros();
        for leg in Leg::ALL {
            let j0 = leg.first_joint();
            q[j0 + 1] = 0.8;
            q[j0 + 2] = -1.6;
        }
        ControlInput {
            position: Vector3::new(0.0, 0.0, 0.3),
            orientation: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            q,
            qd: Vec12::zeros(),
            contact: [false; 4],
        }
    }

    /// Returns the targets and the foot's world position for a swing point `offset` from it.
    fn targets_towards(
        offset: Vector3<f64>,
        v_t: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, f64, f64, Matrix3<f64>) {
        let model = load_robot("a1").expect("shipped model");
        let input = standing_input();
        let leg = Leg::ALL[0];
        let (foot_b, jac) = model.foot_position_and_jacobian(&input.q, leg);
        let q_leg = input.q.fixed_rows::<3>(leg.first_joint()).into_owned();
        let p_t = input.position + foot_b + offset;
        let (q, qd, kp, kd) = swing_joint_targets(
            &model,
            leg,
            &input,
            &Matrix3::identity(),
            &jac,
            &q_leg,
            (&p_t, &v_t),
            (30.0, 2.0),
        );
        (q, qd, kp, kd, jac)
    }

    #[test]
    fn reachable_point_gets_its_ik_and_velocity() {
        let v_t = Vector3::new(0.3, 0.0, 0.2);
        let (q, qd, kp, kd, jac) = targets_towards(Vector3::new(0.02, 0.0, 0.01), v_t);
        assert_eq!((kp, kd), (30.0, 2.0));
        assert!((q - Vector3::new(0.0, 0.8, -1.6)).norm() > 1e-3);
        assert!((jac * qd - v_t).norm() < 1e-9);
    }

    #[test]
    fn unreachable_point_keeps_the_velocity_target_without_the_position_term() {
        // 1 m below the foot: far beyond the leg's reach.
        let v_t = Vector3::new(0.3, 0.0, -0.2);
        let (q, qd, kp, kd, jac) = targets_towards(Vector3::new(0.0, 0.0, -1.0), v_t);
        assert_eq!((kp, kd), (0.0, 2.0));
        assert_eq!(q, Vector3::new(0.0, 0.8, -1.6));
        // Well-conditioned leg: the damped inverse is close to the exact one.
        assert!((jac * qd - v_t).norm() < 0.02 * v_t.norm(), "{}", jac * qd);
    }

    #[test]
    fn point_past_the_knee_limit_gets_clamped_targets_and_keeps_its_gains() {
        // 23 cm up, under the hip: the knee would have to fold past its tightest angle.
        let model = load_robot("a1").expect("shipped model");
        let knee_min = model.joint_limits()[Leg::ALL[0].first_joint() + 2].lower;
        let v_t = Vector3::new(0.0, 0.0, 0.5);
        let (q, qd, kp, kd, _) = targets_towards(Vector3::new(-0.02, 0.0, 0.23), v_t);
        assert_eq!((kp, kd), (30.0, 2.0));
        assert!(
            (q[2] - knee_min).abs() < 1e-12,
            "knee held at its limit: {q}"
        );
        assert!(qd[2] >= 0.0, "no rate folding the knee further: {qd}");
    }

    #[test]
    fn damped_inverse_is_bounded_at_a_singularity() {
        // A straight leg: the thigh and calf columns are parallel.
        let jac = Matrix3::new(0.0, 0.4, 0.2, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0);
        let inv = damped_inverse(&jac);
        assert!(inv.iter().all(|v| v.is_finite()));
        assert!(inv.norm() <= 1.0 / (2.0 * DLS_DAMPING) * 3.0);
        let v = Vector3::new(0.0, 1.0, 0.0);
        assert!(
            (jac * inv * v).norm() < 1e-9,
            "no motion along a lost direction"
        );
    }
}
