//! Contact forces whose centre of pressure is a given ZMP: lever rule, barycentric weights or
//! minimum norm on the normal forces, tangential forces in proportion, friction clipped.

use nalgebra::{Matrix3, Vector2, Vector3};
use shared_types::LEGS;

use super::support::{SupportPolygon, cross2};

/// Below this total normal force (N) the robot is treated as airborne: no contact forces.
pub(crate) const MIN_NORMAL: f64 = 1e-3;

/// Limits of [`distribute`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZmpLimits {
    /// Friction coefficient of the pyramid (plane frame).
    pub mu: f64,
    /// Shrink of the support polygon, m.
    pub margin: f64,
    /// Largest normal force of one foot, N.
    pub f_max: f64,
}

/// One tick's contact forces and the ZMP they realise.
#[derive(Debug, Clone, Copy)]
pub struct ZmpDistribution {
    /// Contact force on each foot in the plane frame (t1, t2, n), N; zero for swing legs.
    pub forces: [Vector3<f64>; LEGS],
    /// Generalised ZMP the desired force and moment call for, plane coordinates.
    pub zmp_desired: Vector2<f64>,
    /// The ZMP clamped into the (shrunk) support polygon = the forces' centre of pressure.
    pub zmp: Vector2<f64>,
    /// Some foot's tangential force was cut to the friction pyramid.
    pub friction_limited: bool,
    /// The inputs the forces belong to: feet (plane coordinates) and stance flags.
    pub feet: [Vector2<f64>; LEGS],
    pub stance: [bool; LEGS],
}

/// Normal forces of the stance feet with sum `total` and centre of pressure `cop` (inside
/// their hull): lever rule on 2 feet, barycentric weights on 3, and on 4 the minimum-norm
/// solution moved along the null space of the 3 equalities just enough for 0 <= f <= f_max.
fn normal_forces(
    feet: &[Vector2<f64>; LEGS],
    stance: &[bool; LEGS],
    cop: &Vector2<f64>,
    total: f64,
    f_max: f64,
) -> [f64; LEGS] {
    let mut idx = [0; LEGS];
    let mut n = 0;
    for (i, _) in stance.iter().enumerate().filter(|(_, s)| **s) {
        idx[n] = i;
        n += 1;
    }
    let mut f = [0.0; LEGS];
    let even = |f: &mut [f64; LEGS]| {
        for &i in &idx[..n] {
            f[i] = total / n as f64;
        }
    };
    match n {
        0 => {}
        1 => f[idx[0]] = total,
        2 => {
            let (a, b) = (feet[idx[0]], feet[idx[1]]);
            let d = b - a;
            if d.norm_squared() < 1e-12 {
                even(&mut f);
            } else {
                let s = ((cop - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                f[idx[0]] = (1.0 - s) * total;
                f[idx[1]] = s * total;
            }
        }
        3 => {
            let (a, b, c) = (feet[idx[0]], feet[idx[1]], feet[idx[2]]);
            let det = cross2(&(b - a), &(c - a));
            if det.abs() < 1e-9 {
                even(&mut f);
            } else {
                let l1 = cross2(&(cop - a), &(c - a)) / det;
                let l2 = cross2(&(b - a), &(cop - a)) / det;
                let w = [1.0 - l1 - l2, l1, l2].map(|w: f64| w.max(0.0));
                let sum: f64 = w.iter().sum();
                for k in 0..3 {
                    f[idx[k]] = total * w[k] / sum.max(1e-12);
                }
            }
        }
        _ => {
            // A f = b with rows (1, x_i, y_i): f0 = A'(AA')^-1 b, null space by cofactors.
            let a = Matrix3x4::from_fn(|r, c| match r {
                0 => 1.0,
                1 => feet[c].x,
                _ => feet[c].y,
            });
            let b = Vector3::new(total, total * cop.x, total * cop.y);
            match (a * a.transpose()).try_inverse() {
                None => even(&mut f),
                Some(inv) => {
                    let f0 = a.transpose() * (inv * b);
                    let null = nalgebra::Vector4::from_fn(|c, _| {
                        let cols: [usize; 3] = match c {
                            0 => [1, 2, 3],
                            1 => [0, 2, 3],
                            2 => [0, 1, 3],
                            _ => [0, 1, 2],
                        };
                        let m = Matrix3::from_fn(|r, k| a[(r, cols[k])]);
                        if c % 2 == 0 {
                            m.determinant()
                        } else {
                            -m.determinant()
                        }
                    });
                    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                    for k in 0..4 {
                        if null[k].abs() < 1e-12 {
                            continue;
                        }
                        let (t0, t1) = (-f0[k] / null[k], (f_max - f0[k]) / null[k]);
                        lo = lo.max(t0.min(t1));
                        hi = hi.min(t0.max(t1));
                    }
                    // Empty interval only from rounding or f_max: take its middle.
                    let t = if lo <= hi {
                        0.0_f64.clamp(lo, hi)
                    } else if lo.is_finite() && hi.is_finite() {
                        (lo + hi) / 2.0
                    } else {
                        0.0
                    };
                    for k in 0..4 {
                        f[k] = (f0[k] + t * null[k]).max(0.0);
                    }
                }
            }
        }
    }
    f.map(|v| v.min(f_max))
}

type Matrix3x4 = nalgebra::Matrix3x4<f64>;

/// The ZMP force distribution, everything in the support-plane frame (t1, t2, n), origin on
/// the plane. `com` = (c1, c2, h); `force` = desired total contact force on the robot;
/// `moment` = desired moment about the COM. With J tau = (tau_2, -tau_1):
///
/// p_des = c_t - (h F_t + J tau_t) / F_n,  p = clamp(p_des, polygon),
/// F_t' = (F_n (c_t - p) - J tau_t) / h    (keeps the moment tau_t about the COM),
/// f_n,i: centre of pressure p, sum F_n;  f_t,i = f_n,i / F_n F_t' + yaw couple,
/// |f_t,i components| <= mu f_n,i.
pub fn distribute(
    feet: &[Vector2<f64>; LEGS],
    stance: &[bool; LEGS],
    com: &Vector3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
    limits: &ZmpLimits,
) -> ZmpDistribution {
    let n_stance = stance.iter().filter(|s| **s).count();
    let f_n = force.z.clamp(0.0, n_stance as f64 * limits.f_max);
    let c = Vector2::new(com.x, com.y);
    let mut out = ZmpDistribution {
        forces: [Vector3::zeros(); LEGS],
        zmp_desired: c,
        zmp: c,
        friction_limited: false,
        feet: *feet,
        stance: *stance,
    };
    let Some(polygon) = SupportPolygon::new(feet, stance, limits.margin) else {
        return out;
    };
    if f_n < MIN_NORMAL {
        return out;
    }
    let h = com.z.max(0.05);
    let j_tau = Vector2::new(moment.y, -moment.x);
    let p_des = c - (Vector2::new(force.x, force.y) * h + j_tau) / f_n;
    let p = polygon.clamp(&p_des);
    let f_t = ((c - p) * f_n - j_tau) / h;
    let normal = normal_forces(feet, stance, &p, f_n, limits.f_max);
    let realised: f64 = normal.iter().sum();
    // Yaw: what the proportional forces give about the COM, the rest as a pure couple about
    // the stance centroid (zero net force, zero tilt moment).
    let yaw_prop = cross2(&(p - c), &f_t);
    let mut centroid = Vector2::zeros();
    for (foot, _) in feet.iter().zip(stance).filter(|(_, s)| **s) {
        centroid += foot / n_stance as f64;
    }
    let spread: f64 = feet
        .iter()
        .zip(stance)
        .filter(|(_, s)| **s)
        .map(|(foot, _)| (foot - centroid).norm_squared())
        .sum();
    let couple = if spread > 1e-6 {
        (moment.z - yaw_prop) / spread
    } else {
        0.0
    };
    for i in 0..LEGS {
        if !stance[i] || normal[i] <= 0.0 {
            continue;
        }
        let r = feet[i] - centroid;
        let mut t = f_t * (normal[i] / realised.max(MIN_NORMAL)) + Vector2::new(-r.y, r.x) * couple;
        let lim = limits.mu * normal[i];
        let over = (t.x.abs() / lim).max(t.y.abs() / lim);
        if over > 1.0 {
            t /= over;
            out.friction_limited = true;
        }
        out.forces[i] = Vector3::new(t.x, t.y, normal[i]);
    }
    out.zmp_desired = p_des;
    out.zmp = p;
    out
}

#[cfg(test)]
mod tests {
    use super::super::support::cross2;
    use super::*;

    const LIMITS: ZmpLimits = ZmpLimits {
        mu: 0.5,
        margin: 0.02,
        f_max: 150.0,
    };

    /// A1-like stance feet in plane coordinates (FR, FL, RR, RL).
    fn feet() -> [Vector2<f64>; LEGS] {
        [(0.18, -0.13), (0.18, 0.13), (-0.18, -0.13), (-0.18, 0.13)]
            .map(|(x, y)| Vector2::new(x, y))
    }

    fn cop(d: &ZmpDistribution) -> Vector2<f64> {
        let total: f64 = d.forces.iter().map(|f| f.z).sum();
        d.feet
            .iter()
            .zip(&d.forces)
            .map(|(p, f)| p * f.z)
            .sum::<Vector2<f64>>()
            / total
    }

    /// Moment of the forces about `com` (feet on the plane, z = 0).
    fn moment(d: &ZmpDistribution, com: &Vector3<f64>) -> Vector3<f64> {
        d.feet
            .iter()
            .zip(&d.forces)
            .map(|(p, f)| (Vector3::new(p.x, p.y, 0.0) - com).cross(f))
            .sum()
    }

    fn check_friction(d: &ZmpDistribution, mu: f64) {
        for (i, f) in d.forces.iter().enumerate() {
            assert!(f.z >= 0.0, "leg {i} pulls: {f:?}");
            assert!(
                f.x.abs() <= mu * f.z + 1e-9 && f.y.abs() <= mu * f.z + 1e-9,
                "{f:?}"
            );
            if !d.stance[i] {
                assert_eq!(*f, Vector3::zeros(), "swing leg {i} carries force");
            }
        }
    }

    #[test]
    fn trot_segment_cop_is_the_zmp_and_the_moment_is_kept() {
        let stance = [true, false, false, true];
        let f = feet();
        // COM over a point of the FR-RL diagonal: the force and a pitch/roll moment call for
        // a ZMP on the line, so nothing is clamped and the full wrench is realised.
        let on_line = f[0] * 0.3 + f[3] * 0.7;
        let com = Vector3::new(on_line.x + 0.01, on_line.y + 0.01 * 0.13 / 0.18, 0.28);
        let force = Vector3::new(3.0, -1.0, 120.0);
        let d0 = distribute(&f, &stance, &com, &force, &Vector3::zeros(), &LIMITS);
        // Pick the moment that moves the ZMP exactly onto the diagonal point `on_line`.
        let c = com.xy();
        let want = on_line - (c - (force.xy() * com.z) / force.z);
        let tau = Vector3::new(want.y * force.z, -want.x * force.z, 0.5);
        let d = distribute(&f, &stance, &com, &force, &tau, &LIMITS);
        assert!(
            (d.zmp_desired - on_line).norm() < 1e-9,
            "{:?}",
            d.zmp_desired
        );
        assert!((d.zmp - on_line).norm() < 1e-9);
        assert!((cop(&d) - d.zmp).norm() < 1e-9);
        let total: Vector3<f64> = d.forces.iter().sum();
        assert!((total - force).norm() < 1e-9, "{total:?}");
        assert!(
            (moment(&d, &com) - tau).norm() < 1e-9,
            "{:?}",
            moment(&d, &com)
        );
        check_friction(&d, LIMITS.mu);
        // Without the moment the ZMP is off the line: projected onto it.
        assert!((d0.zmp - d0.zmp_desired).norm() > 1e-3);
        assert!((cop(&d0) - d0.zmp).norm() < 1e-9);
        let dir = (f[3] - f[0]).normalize();
        assert!(
            cross2(&dir, &(d0.zmp - f[0])).abs() < 1e-12,
            "on the diagonal"
        );
    }

    #[test]
    fn zmp_outside_is_clamped_to_the_shrunk_support_polygon() {
        let f = feet();
        let com = Vector3::new(0.0, 0.0, 0.28);
        // A hard braking force (and a sideways one) puts the ZMP far ahead of the front feet.
        let force = Vector3::new(-200.0, 30.0, 120.0);
        for stance in [
            [true; 4],
            [true, false, false, true],
            [false, true, true, false],
        ] {
            let d = distribute(&f, &stance, &com, &force, &Vector3::zeros(), &LIMITS);
            let polygon = SupportPolygon::new(&f, &stance, LIMITS.margin).unwrap();
            assert!(!polygon.contains(&d.zmp_desired, 1e-6));
            assert!(polygon.contains(&d.zmp, 1e-9), "{:?}", d.zmp);
            assert!((cop(&d) - d.zmp).norm() < 1e-9, "{:?} {:?}", cop(&d), d.zmp);
            let sum_z: f64 = d.forces.iter().map(|f| f.z).sum();
            assert!((sum_z - force.z).abs() < 1e-9);
            // The clamped ZMP keeps the margin from every stance foot's edge.
            let full = SupportPolygon::new(&f, &stance, 0.0).unwrap();
            assert!(full.contains(&d.zmp, 1e-9));
            check_friction(&d, LIMITS.mu);
        }
        // Four feet: clamped onto the front edge shrunk by the margin (x = 0.16); the rear
        // feet keep the lever-rule share 0.02 / 0.36 of the weight.
        let d = distribute(
            &f,
            &[true; 4],
            &com,
            &Vector3::new(-100.0, 0.0, 120.0),
            &Vector3::zeros(),
            &LIMITS,
        );
        assert!(
            (d.zmp.x - 0.16).abs() < 1e-9 && d.zmp.y.abs() < 1e-9,
            "{:?}",
            d.zmp
        );
        let rear = 120.0 * 0.02 / 0.36 / 2.0;
        assert!((d.forces[2].z - rear).abs() < 1e-9 && (d.forces[3].z - rear).abs() < 1e-9);
    }

    #[test]
    fn four_feet_minimum_norm_matches_cop_and_stays_non_negative() {
        let f = feet();
        for (x, y) in [(0.0, 0.0), (0.1, 0.05), (-0.15, -0.1), (0.155, 0.105)] {
            let com = Vector3::new(x, y, 0.3);
            let d = distribute(
                &f,
                &[true; 4],
                &com,
                &Vector3::new(0.0, 0.0, 130.0),
                &Vector3::zeros(),
                &LIMITS,
            );
            assert!((d.zmp - com.xy()).norm() < 1e-9);
            assert!((cop(&d) - d.zmp).norm() < 1e-9, "{:?}", cop(&d));
            check_friction(&d, LIMITS.mu);
        }
        // Centred: equal shares.
        let d = distribute(
            &f,
            &[true; 4],
            &Vector3::new(0.0, 0.0, 0.3),
            &Vector3::new(0.0, 0.0, 130.0),
            &Vector3::zeros(),
            &LIMITS,
        );
        assert!(d.forces.iter().all(|f| (f.z - 32.5).abs() < 1e-9));
    }

    #[test]
    fn friction_pyramid_is_respected_and_reported() {
        let f = feet();
        let com = Vector3::new(0.0, 0.0, 0.28);
        // Sideways push over the diagonal and a large yaw moment: the tangential forces exceed
        // mu f_n and are cut.
        for stance in [[true; 4], [true, false, false, true]] {
            let d = distribute(
                &f,
                &stance,
                &com,
                &Vector3::new(5.0, 90.0, 100.0),
                &Vector3::new(0.0, 0.0, 30.0),
                &LIMITS,
            );
            assert!(d.friction_limited);
            check_friction(&d, LIMITS.mu);
        }
        // A small demand is not cut and the yaw couple gives exactly the asked yaw moment.
        let d = distribute(
            &f,
            &[true; 4],
            &com,
            &Vector3::new(2.0, 1.0, 120.0),
            &Vector3::new(0.0, 0.0, 1.5),
            &LIMITS,
        );
        assert!(!d.friction_limited);
        let m = moment(&d, &com);
        assert!((m - Vector3::new(0.0, 0.0, 1.5)).norm() < 1e-9, "{m:?}");
    }

    #[test]
    fn no_force_without_stance_or_weight() {
        let f = feet();
        let com = Vector3::new(0.0, 0.0, 0.3);
        let d = distribute(
            &f,
            &[false; 4],
            &com,
            &Vector3::new(0.0, 0.0, 120.0),
            &Vector3::zeros(),
            &LIMITS,
        );
        assert!(d.forces.iter().all(|f| *f == Vector3::zeros()));
        let d = distribute(
            &f,
            &[true; 4],
            &com,
            &Vector3::new(5.0, 0.0, -10.0),
            &Vector3::zeros(),
            &LIMITS,
        );
        assert!(d.forces.iter().all(|f| *f == Vector3::zeros()));
    }
}
