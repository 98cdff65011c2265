//! Leg-odometry measurement: a stance foot does not move, so the base velocity in the base
//! frame is `v_b = -(omega x p_foot + J_leg qd_leg)` from encoders and the gyro, with the
//! foot point and leg Jacobian from robot_model. Model: `z = R^T v + [p]x dbg + noise`.

use nalgebra::{Matrix3, SVector, Vector3};
use robot_model::Leg;

use crate::config::LegConfig;
use crate::state::{BG, NominalState, TH, V, skew};
use crate::update::Jac3;

/// Joint vector in the canonical order.
pub type Vec12 = SVector<f64, 12>;

/// Innovation, Jacobian and noise of one foot's velocity measurement.
#[derive(Debug, Clone, Copy)]
pub struct LegMeasurement {
    pub innovation: Vector3<f64>,
    pub jacobian: Jac3,
    /// Noise the update uses (encoder term at its effective, low-frequency level).
    pub noise: Matrix3<f64>,
    /// Noise of this one sample (full encoder term), for the gate.
    pub gate_noise: Matrix3<f64>,
}

/// Builds the measurement of `leg`, whose foot point (base frame) and leg Jacobian at the
/// measured joint angles are `p` and `j` (`RobotModel::foot_position_and_jacobian`).
/// `gyro_var` is the per-sample gyro variance (rad/s)^2; `weight` in (0, 1] scales the trust
/// (noise / weight).
#[allow(clippy::too_many_arguments)]
pub fn leg_measurement(
    p: &Vector3<f64>,
    j: &Matrix3<f64>,
    x: &NominalState,
    qd: &Vec12,
    w_m: &Vector3<f64>,
    leg: Leg,
    cfg: &LegConfig,
    gyro_var: f64,
    weight: f64,
) -> LegMeasurement {
    let (p, j) = (*p, *j);
    let j0 = leg.first_joint();
    let qd_leg = Vector3::new(qd[j0], qd[j0 + 1], qd[j0 + 2]);
    let w = w_m - x.gyro_bias;
    let z = -(w.cross(&p) + j * qd_leg);
    let rt = x.orientation.to_rotation_matrix().into_inner().transpose();
    let v_b = rt * x.velocity;
    let mut h = Jac3::zeros();
    h.fixed_view_mut::<3, 3>(0, V).copy_from(&rt);
    // R^T = Exp(-dtheta) R_hat^T ~ (I - [dtheta]x) R_hat^T, so d(R^T v)/d dtheta = [R_hat^T v]x.
    h.fixed_view_mut::<3, 3>(0, TH).copy_from(&skew(&v_b));
    // The bias error enters through omega: -(dbg x p) = p x dbg.
    let px = skew(&p);
    h.fixed_view_mut::<3, 3>(0, BG).copy_from(&px);
    let jjt = j * j.transpose() / weight;
    let sf = cfg.foot_velocity_std * cfg.foot_velocity_std;
    let rest = (px * px.transpose() * gyro_var + Matrix3::identity() * sf) / weight;
    let se = cfg.joint_velocity_effective_std;
    let sq = cfg.joint_velocity_std;
    LegMeasurement {
        innovation: z - v_b,
        jacobian: h,
        noise: rest + jjt * (se * se),
        gate_noise: rest + jjt * (sq * sq),
    }
}
