//! Swing-foot trajectory (paper A's cubic spline through key points) and the Raibert-style
//! foothold.

use nalgebra::{Rotation3, Vector3};

/// Knots of paper A's height profile, as (phase, fraction of the lift height): z0 at 0,
/// z_h/2 at T/4, z_h at T/2, back to z0 at T.
const KNOTS: [(f64, f64); 4] = [(0.0, 0.0), (0.25, 0.5), (0.5, 1.0), (1.0, 0.0)];

/// Clamped cubic spline (zero slope at lift-off and touch-down) through [`KNOTS`].
#[derive(Debug, Clone, Copy)]
pub struct SwingProfile {
    /// Knot slopes d(fraction)/d(phase).
    slopes: [f64; 4],
}

impl Default for SwingProfile {
    fn default() -> Self {
        Self::new()
    }
}

impl SwingProfile {
    /// Solves the C2 conditions at the two inner knots for their slopes (end slopes 0).
    pub fn new() -> Self {
        let h: [f64; 3] = std::array::from_fn(|i| KNOTS[i + 1].0 - KNOTS[i].0);
        let d: [f64; 3] = std::array::from_fn(|i| (KNOTS[i + 1].1 - KNOTS[i].1) / (h[i] * h[i]));
        // Row i (inner knot i+1): m_i/h_i + 2 m_{i+1}(1/h_i + 1/h_{i+1}) + m_{i+2}/h_{i+1}
        //   = 3 (d_i + d_{i+1}), with m_0 = m_3 = 0.
        let (a11, a12) = (2.0 * (1.0 / h[0] + 1.0 / h[1]), 1.0 / h[1]);
        let (a21, a22) = (1.0 / h[1], 2.0 * (1.0 / h[1] + 1.0 / h[2]));
        let (r1, r2) = (3.0 * (d[0] + d[1]), 3.0 * (d[1] + d[2]));
        let det = a11 * a22 - a12 * a21;
        let m1 = (r1 * a22 - a12 * r2) / det;
        let m2 = (a11 * r2 - a21 * r1) / det;
        Self {
            slopes: [0.0, m1, m2, 0.0],
        }
    }

    /// Height fraction and its phase derivative at `s` in [0, 1].
    pub fn lift(&self, s: f64) -> (f64, f64) {
        let s = s.clamp(0.0, 1.0);
        let i = if s < KNOTS[1].0 {
            0
        } else if s < KNOTS[2].0 {
            1
        } else {
            2
        };
        let (s0, y0) = KNOTS[i];
        let (s1, y1) = KNOTS[i + 1];
        let h = s1 - s0;
        let (v, dv) = hermite(
            (s - s0) / h,
            y0,
            y1,
            self.slopes[i] * h,
            self.slopes[i + 1] * h,
        );
        (v, dv / h)
    }

    /// Foot position and velocity on the swing from `start` to `end` with lift `height` at
    /// progress `s`, for a swing lasting `duration` s. x, y follow a clamped cubic from start
    /// to end; z adds the lift profile to the same blend of the end heights.
    pub fn point(
        &self,
        start: &Vector3<f64>,
        end: &Vector3<f64>,
        height: f64,
        s: f64,
        duration: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (blend, dblend) = hermite(s.clamp(0.0, 1.0), 0.0, 1.0, 0.0, 0.0);
        let (lift, dlift) = self.lift(s);
        let mut p = start + (end - start) * blend;
        let mut v = (end - start) * dblend;
        p.z += height * lift;
        v.z += height * dlift;
        (p, v / duration.max(1e-3))
    }

    /// The horizontal start of a swing to `end` taken over at progress `s` by a controller
    /// that never saw its lift-off: early in the swing the foot's own position less the
    /// spline's blend so far (the foot lags its target little then), late the steady-trot
    /// estimate `lift_off` (`lift_off_estimate`), whose error the blend then hardly passes
    /// on; weighted by the blend. Equal to `lift_off` when the foot is on the spline from it.
    pub fn take_over_start(
        &self,
        foot: &Vector3<f64>,
        end: &Vector3<f64>,
        lift_off: &Vector3<f64>,
        s: f64,
    ) -> Vector3<f64> {
        let (blend, _) = hermite(s.clamp(0.0, 1.0), 0.0, 1.0, 0.0, 0.0);
        // (1 - b) (foot - (end - foot) b / (1 - b)) + b lift_off, without the division.
        let mut start = foot + (lift_off - end) * blend;
        start.z = lift_off.z;
        start
    }
}

/// Cubic Hermite on t in [0, 1] with end values y0, y1 and end slopes m0, m1 (per unit t).
fn hermite(t: f64, y0: f64, y1: f64, m0: f64, m1: f64) -> (f64, f64) {
    let (t2, t3) = (t * t, t * t * t);
    let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1;
    let dv = (6.0 * t2 - 6.0 * t) * y0
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (-6.0 * t2 + 6.0 * t) * y1
        + (3.0 * t2 - 2.0 * t) * m1;
    (v, dv)
}

/// Where a swing at progress `s` lifted off, for a controller that takes over a walk
/// mid-swing and never saw it: the mirror of the foothold, the nominal foot point under the
/// hip as it was at lift-off, `s` swing times ago, less half a stance's travel (in a steady
/// trot a foot planted at x_h + v T_st / 2 is left at x_h - v T_st / 2). Its height is the
/// caller's (the ground's). Starting the spline at the foot instead put the target a blend
/// and a lift ahead of it, up to 5 cm.
pub fn lift_off_estimate(
    position: &Vector3<f64>,
    velocity: &Vector3<f64>,
    yaw_at_lift_off: f64,
    nominal_foot: &Vector3<f64>,
    since_lift_off: f64,
    stance_time: f64,
) -> Vector3<f64> {
    let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_at_lift_off);
    let hip = position - velocity * since_lift_off
        + yaw * Vector3::new(nominal_foot.x, nominal_foot.y, 0.0);
    let mut p = hip - velocity * (stance_time / 2.0);
    p.z = 0.0;
    p
}

/// Paper A's foothold, world frame: x_f = x_h + v T_st / 2 + K (v - v_d), where
/// `hip_at_touchdown` is the nominal foot point under the hip predicted at touch-down and K's
/// two gains act along the heading's forward and left axes (`heading`: the commanded yaw).
pub fn foothold(
    hip_at_touchdown: &Vector3<f64>,
    velocity: &Vector3<f64>,
    velocity_des: &Vector3<f64>,
    stance_time: f64,
    gain: &[f64; 2],
    heading: &Rotation3<f64>,
    ground_z: f64,
) -> Vector3<f64> {
    let error = heading.inverse() * (velocity - velocity_des);
    let feedback = heading * Vector3::new(gain[0] * error.x, gain[1] * error.y, 0.0);
    let mut p = *hip_at_touchdown;
    for axis in 0..2 {
        p[axis] += velocity[axis] * stance_time / 2.0 + feedback[axis];
    }
    p.z = ground_z;
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lift_passes_paper_a_key_points_with_flat_ends() {
        let profile = SwingProfile::new();
        for (s, y) in KNOTS {
            assert!((profile.lift(s).0 - y).abs() < 1e-12, "knot {s}");
        }
        assert!(profile.lift(0.0).1.abs() < 1e-12);
        assert!(profile.lift(1.0).1.abs() < 1e-12);
        let peak = (0..=100)
            .map(|i| profile.lift(i as f64 / 100.0).0)
            .fold(0.0, f64::max);
        assert!(peak <= 1.0 + 1e-9, "no overshoot above z_h: {peak}");
    }

    #[test]
    fn point_moves_from_start_to_end_and_velocity_is_the_derivative() {
        let profile = SwingProfile::new();
        let (a, b) = (Vector3::new(0.0, 0.0, 0.02), Vector3::new(0.1, 0.02, 0.03));
        let (p0, _) = profile.point(&a, &b, 0.08, 0.0, 0.2);
        let (p1, _) = profile.point(&a, &b, 0.08, 1.0, 0.2);
        assert!((p0 - a).norm() < 1e-12 && (p1 - b).norm() < 1e-12);
        let (pm, _) = profile.point(&a, &b, 0.08, 0.5, 0.2);
        assert!((pm.z - (0.025 + 0.08)).abs() < 1e-12);
        let (s, ds) = (0.3, 1e-6);
        let (pa, v) = profile.point(&a, &b, 0.08, s, 0.2);
        let (pb, _) = profile.point(&a, &b, 0.08, s + ds, 0.2);
        assert!(((pb - pa) / (ds * 0.2) - v).norm() < 1e-4);
    }

    #[test]
    fn a_swing_taken_over_on_its_spline_keeps_its_start() {
        let profile = SwingProfile::new();
        let (lift_off, end) = (
            Vector3::new(0.0, 0.02, 0.01),
            Vector3::new(0.12, 0.03, 0.02),
        );
        for s in [0.0, 0.2, 0.5, 0.8, 1.0] {
            let (foot, _) = profile.point(&lift_off, &end, 0.08, s, 0.2);
            let start = profile.take_over_start(&foot, &end, &lift_off, s);
            assert!((start - lift_off).norm() < 1e-12, "s {s}: {start}");
        }
    }

    #[test]
    fn a_steady_trot_s_lift_off_mirrors_its_foothold() {
        // Hip point at touch-down x_h: the foot lands at x_h + v T_st / 2, the hip moves on by
        // v T_st in stance, and the foot is left v T_st / 2 behind the hip's point then.
        let (v, t_st, t_sw) = (Vector3::new(0.4, 0.1, 0.0), 0.225, 0.225);
        let nominal = Vector3::new(0.18, -0.13, -0.3);
        let landed = foothold(
            &nominal,
            &v,
            &v,
            t_st,
            &[0.1, 0.1],
            &Rotation3::identity(),
            0.0,
        );
        // Lift-off at the end of that stance; 0.3 of the next swing later the base is at:
        let since = 0.3 * t_sw;
        let position = v * (t_st + since);
        let p = lift_off_estimate(&position, &v, 0.0, &nominal, since, t_st);
        assert!(
            (p.x - landed.x).abs() < 1e-12 && (p.y - landed.y).abs() < 1e-12,
            "{p}"
        );
        assert_eq!(p.z, 0.0);
    }

    #[test]
    fn foothold_adds_half_stance_travel_and_velocity_error() {
        let p = foothold(
            &Vector3::new(0.2, -0.13, 0.1),
            &Vector3::new(0.4, 0.0, 0.0),
            &Vector3::new(0.3, 0.0, 0.0),
            0.2,
            &[0.1, 0.1],
            &Rotation3::identity(),
            0.02,
        );
        assert!((p.x - (0.2 + 0.04 + 0.01)).abs() < 1e-12);
        assert_eq!(p.z, 0.02);
    }

    #[test]
    fn the_foothold_gains_act_along_the_heading() {
        // Forward gain 0.02 s, lateral 0.08 s; the robot faces world +y and lags 0.1 m/s
        // behind its command: the forward gain must act, along world y.
        let facing_y = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let p = foothold(
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.3, 0.0),
            &Vector3::new(0.0, 0.4, 0.0),
            0.2,
            &[0.02, 0.08],
            &facing_y,
            0.0,
        );
        assert!((p.y - (0.03 - 0.002)).abs() < 1e-12, "{p}");
        assert!(p.x.abs() < 1e-12, "{p}");
    }
}
