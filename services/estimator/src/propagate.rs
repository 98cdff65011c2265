//! IMU propagation at the IMU rate (Sola sec. 5.4 and 7.2): nominal state by Euler
//! integration with the bias-corrected readings, error covariance `P <- F P F^T + Q` with the
//! discrete noise from the continuous densities.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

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
    let mut fx = Cov::identity();
    let idt = Matrix3::identity() * dt;
    let rfx = r1 * skew(&f) * dt;
    fx.fixed_view_mut::<3, 3>(P, V).copy_from(&idt);
    fx.fixed_view_mut::<3, 3>(V, TH)
        .copy_from(&(-rfx * exp_wdt.transpose()));
    fx.fixed_view_mut::<3, 3>(V, BA).copy_from(&(-r1 * dt));
    fx.fixed_view_mut::<3, 3>(V, BG).copy_from(&(rfx * dt));
    fx.fixed_view_mut::<3, 3>(TH, TH)
        .copy_from(&exp_wdt.transpose());
    fx.fixed_view_mut::<3, 3>(TH, BG).copy_from(&(-idt));

    x.position += x.velocity * dt + 0.5 * a * dt * dt;
    x.velocity += a * dt;
    x.orientation = UnitQuaternion::new_normalize((x.orientation * rot_step).into_inner());

    *cov = fx * *cov * fx.transpose();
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
