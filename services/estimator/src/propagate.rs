//! IMU propagation at the IMU rate (Sola sec. 5.4 and 7.2): nominal state by Euler
//! integration with the bias-corrected readings, error covariance `P <- F P F^T + Q` with the
//! discrete noise from the continuous densities.

use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

use crate::config::ImuNoise;
use crate::state::{BA, BG, Cov, NominalState, P, TH, V, skew, symmetrize};

/// Advances `x` and `cov` by `dt` under specific force `f_m` and rate `w_m` (base frame).
/// `gravity` is the world gravity vector (0, 0, -g).
pub fn propagate(
    x: &mut NominalState,
    cov: &mut Cov,
    f_m: &Vector3<f64>,
    w_m: &Vector3<f64>,
    dt: f64,
    gravity: &Vector3<f64>,
    noise: &ImuNoise,
) {
    let f = f_m - x.accel_bias;
    let w = w_m - x.gyro_bias;
    let rot_step = UnitQuaternion::from_scaled_axis(w * dt);
    let exp_wdt = rot_step.to_rotation_matrix().into_inner();
    let r0 = x.orientation.to_rotation_matrix().into_inner();
    // The specific force is rotated with the end-of-interval attitude: the sample at tick k
    // is the tick's mean acceleration seen in the base frame at tick k (sim_plant's IMU).
    let r1 = r0 * exp_wdt;
    let a = r1 * f + gravity;
    // Error Jacobian F (Sola eq. 269, with the end-of-interval attitude), at the pre-step
    // nominal state: dtheta' = Exp(w dt)^T dtheta - dw_b dt and
    // dv' = dv - R1 [f]x dtheta' dt - R1 da_b dt.
    let rfx = r1 * skew(&f) * dt;
    let blocks = Transition {
        dt,
        v_th: -rfx * exp_wdt.transpose(),
        v_ba: -r1 * dt,
        v_bg: rfx * dt,
        th_th: exp_wdt.transpose(),
    };
    x.position += x.velocity * dt + 0.5 * a * dt * dt;
    x.velocity += a * dt;
    x.orientation = UnitQuaternion::new_normalize((x.orientation * rot_step).into_inner());

    blocks.apply(cov);
    // Discrete impulses (Sola eq. 262): variance = density^2 * dt for each block.
    let accel = noise
        .accel_noise_density
        .hypot(noise.accel_vibration_density);
    let q = [
        (V, accel),
        (TH, noise.gyro_noise_density),
        (BA, noise.accel_bias_random_walk),
        (BG, noise.gyro_bias_random_walk),
    ];
    for (offset, density) in q {
        let var = density * density * dt;
        for k in 0..3 {
            cov[(offset + k, offset + k)] += var;
        }
    }
    symmetrize(cov);
}

/// The blocks of F that differ from the identity: F = I except F_pv = dt I, F_vθ, F_vba, F_vbg,
/// F_θθ and F_θbg = -dt I. `apply` forms F P F^T from them, about a fifth of the
/// multiplications of the dense 15x15 products (the filter step's largest cost).
struct Transition {
    dt: f64,
    v_th: Matrix3<f64>,
    v_ba: Matrix3<f64>,
    v_bg: Matrix3<f64>,
    th_th: Matrix3<f64>,
}

type Rows3 = SMatrix<f64, 3, 15>;

impl Transition {
    /// `cov <- F cov F^T`.
    fn apply(&self, cov: &mut Cov) {
        // M = F P, by row blocks (each new row block from the old rows).
        let row = |cov: &Cov, at: usize| -> Rows3 { cov.fixed_rows::<3>(at).into() };
        let (p, v, th, ba, bg) = (
            row(cov, P),
            row(cov, V),
            row(cov, TH),
            row(cov, BA),
            row(cov, BG),
        );
        cov.fixed_rows_mut::<3>(P).copy_from(&(p + v * self.dt));
        cov.fixed_rows_mut::<3>(V)
            .copy_from(&(v + self.v_th * th + self.v_ba * ba + self.v_bg * bg));
        cov.fixed_rows_mut::<3>(TH)
            .copy_from(&(self.th_th * th - bg * self.dt));
        // M F^T, by column blocks: column block j of M F^T is sum_k M_k F_jk^T.
        let col =
            |cov: &Cov, at: usize| -> SMatrix<f64, 15, 3> { cov.fixed_columns::<3>(at).into() };
        let (p, v, th, ba, bg) = (
            col(cov, P),
            col(cov, V),
            col(cov, TH),
            col(cov, BA),
            col(cov, BG),
        );
        cov.fixed_columns_mut::<3>(P).copy_from(&(p + v * self.dt));
        cov.fixed_columns_mut::<3>(V).copy_from(
            &(v + th * self.v_th.transpose()
                + ba * self.v_ba.transpose()
                + bg * self.v_bg.transpose()),
        );
        cov.fixed_columns_mut::<3>(TH)
            .copy_from(&(th * self.th_th.transpose() - bg * self.dt));
    }

    #[cfg(test)]
    fn dense(&self) -> Cov {
        let mut fx = Cov::identity();
        fx.fixed_view_mut::<3, 3>(P, V)
            .copy_from(&(Matrix3::identity() * self.dt));
        fx.fixed_view_mut::<3, 3>(V, TH).copy_from(&self.v_th);
        fx.fixed_view_mut::<3, 3>(V, BA).copy_from(&self.v_ba);
        fx.fixed_view_mut::<3, 3>(V, BG).copy_from(&self.v_bg);
        fx.fixed_view_mut::<3, 3>(TH, TH).copy_from(&self.th_th);
        fx.fixed_view_mut::<3, 3>(TH, BG)
            .copy_from(&(-Matrix3::identity() * self.dt));
        fx
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_product_equals_the_dense_one() {
        let m = |seed: f64| Matrix3::from_fn(|i, j| (seed + 1.7 * i as f64 - 0.9 * j as f64).sin());
        let t = Transition {
            dt: 0.003,
            v_th: m(0.1),
            v_ba: m(1.2),
            v_bg: m(2.3),
            th_th: m(3.4),
        };
        // A full symmetric P, every entry different, so no cross term can hide.
        let a = Cov::from_fn(|i, j| ((i * 15 + j) as f64 * 0.37).cos());
        let p = a * a.transpose();
        let fx = t.dense();
        let want = fx * p * fx.transpose();
        let mut got = p;
        t.apply(&mut got);
        assert!(
            (got - want).amax() < 1e-12 * want.amax(),
            "{}",
            (got - want).amax()
        );
    }
}
