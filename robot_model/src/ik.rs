//! Analytic per-leg inverse kinematics for a hip(x) → thigh(y) → calf(y) leg.
//!
//! Valid when the three joint frames are unrotated relative to their parents (any offsets are
//! fine) and the axes are ±x, ±y, ±y: true of the A1, paper B's robot and most Unitree-style
//! URDFs. Other geometries get [`IkError::UnsupportedGeometry`].

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Vector3};

use crate::error::IkError;
use crate::model::{JointLimits, Leg, RobotModel};

const GEOM_TOL: f64 = 1e-9;
const LIMIT_TOL: f64 = 1e-9;

impl RobotModel {
    /// Joint angles (hip, thigh, calf) placing `leg`'s foot point at `foot_base` (base frame),
    /// within the joint limits. Of the up to four solutions, the first valid one in the order
    /// (foot below the hip axis first, then knee branches) is returned; use
    /// [`RobotModel::inverse_kinematics_near`] to pick by a reference posture instead.
    pub fn inverse_kinematics(
        &self,
        leg: Leg,
        foot_base: &Vector3<f64>,
    ) -> Result<Vector3<f64>, IkError> {
        let (candidates, n) = self.ik_candidates(leg, foot_base)?;
        candidates[..n]
            .first()
            .copied()
            .ok_or(IkError::OutsideJointLimits { leg })
    }

    /// Like [`RobotModel::inverse_kinematics`], choosing the solution closest to `q_ref`.
    pub fn inverse_kinematics_near(
        &self,
        leg: Leg,
        foot_base: &Vector3<f64>,
        q_ref: &Vector3<f64>,
    ) -> Result<Vector3<f64>, IkError> {
        let (candidates, n) = self.ik_candidates(leg, foot_base)?;
        nearest(&candidates[..n], q_ref).ok_or(IkError::OutsideJointLimits { leg })
    }

    /// Like [`RobotModel::inverse_kinematics_near`], but a target reachable only outside the
    /// joint limits gets the exact solution clamped into them: of the solutions, the one that
    /// needs the least clamping (then the one closest to `q_ref`). The posture is continuous as
    /// the target crosses a limit, so a joint controller tracking it does not jump there.
    /// Returns the angles and whether they were clamped. A target out of reach is still an
    /// error.
    pub fn inverse_kinematics_clamped(
        &self,
        leg: Leg,
        foot_base: &Vector3<f64>,
        q_ref: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, bool), IkError> {
        let (raw, n) = self.raw_solutions(leg, foot_base)?;
        let limits = &self.limits[leg.first_joint()..leg.first_joint() + 3];
        let (candidates, m) = within_limits(&raw[..n], limits);
        if let Some(q) = nearest(&candidates[..m], q_ref) {
            return Ok((q, false));
        }
        raw[..n]
            .iter()
            .map(|q| clamp_limits(q, limits))
            .min_by(|(qa, va), (qb, vb)| {
                va.total_cmp(vb).then_with(|| {
                    (qa - q_ref)
                        .norm_squared()
                        .total_cmp(&(qb - q_ref).norm_squared())
                })
            })
            .map(|(q, _)| (q, true))
            .ok_or(IkError::Unreachable { leg })
    }

    /// All solutions within limits (at most 4), in preference order.
    fn ik_candidates(
        &self,
        leg: Leg,
        target: &Vector3<f64>,
    ) -> Result<([Vector3<f64>; 4], usize), IkError> {
        let (raw, n) = self.raw_solutions(leg, target)?;
        let limits = &self.limits[leg.first_joint()..leg.first_joint() + 3];
        Ok(within_limits(&raw[..n], limits))
    }

    /// Every exact solution (at most 4), in preference order, ignoring the joint limits.
    fn raw_solutions(
        &self,
        leg: Leg,
        target: &Vector3<f64>,
    ) -> Result<([Vector3<f64>; 4], usize), IkError> {
        let j0 = leg.first_joint();
        let [hip, thigh, calf] = [0, 1, 2].map(|k| self.joint(j0 + k));
        let unrotated = |m: &Matrix3<f64>| (m - Matrix3::identity()).amax() < GEOM_TOL;
        let along = |a: &Vector3<f64>, k: usize| (a[k].abs() - 1.0).abs() < GEOM_TOL;
        if !(unrotated(&hip.parent_rot)
            && unrotated(&thigh.parent_rot)
            && unrotated(&calf.parent_rot)
            && along(&hip.axis, 0)
            && along(&thigh.axis, 1)
            && along(&calf.axis, 1))
        {
            return Err(IkError::UnsupportedGeometry { leg });
        }
        let sign = [
            hip.axis.x.signum(),
            thigh.axis.y.signum(),
            calf.axis.y.signum(),
        ];
        let (t, c, f) = (
            thigh.parent_pos,
            calf.parent_pos,
            self.foot_offsets[leg.index()],
        );
        let p = target - hip.parent_pos;

        // Abduction: the lateral offset d is invariant under the thigh/calf rotations.
        let d = t.y + c.y + f.y;
        let rho2 = p.y * p.y + p.z * p.z - d * d;
        if !rho2.is_finite() || rho2 < 0.0 {
            return Err(IkError::Unreachable { leg });
        }
        let rho = rho2.sqrt();
        // Planar two-link (thigh, calf) in the x-z plane of the hip frame.
        let a = c.x * f.x + c.z * f.z;
        let b = c.x * f.z - c.z * f.x;
        let n = a.hypot(b);
        let phi = b.atan2(a);

        let mut out = [Vector3::zeros(); 4];
        let mut count = 0;
        let mut reachable = false;
        for wz in [-rho, rho] {
            if wz == rho && rho == 0.0 {
                break; // one abduction solution only
            }
            let th1 = p.z.atan2(p.y) - wz.atan2(d);
            let (gx, gz) = (p.x - t.x, wz - t.z);
            let k = 0.5 * (gx * gx + gz * gz - (c.x * c.x + c.z * c.z) - (f.x * f.x + f.z * f.z));
            if n < GEOM_TOL || (k / n).abs() > 1.0 + 1e-12 {
                continue;
            }
            reachable = true;
            let delta = (k / n).clamp(-1.0, 1.0).acos();
            for th3 in [phi + delta, phi - delta] {
                let (s3, c3) = th3.sin_cos();
                let vx = c.x + c3 * f.x + s3 * f.z;
                let vz = c.z - s3 * f.x + c3 * f.z;
                // Ry(θ) turns the x-z angle by -θ.
                let th2 = vz.atan2(vx) - gz.atan2(gx);
                out[count] = Vector3::new(th1 * sign[0], th2 * sign[1], th3 * sign[2]);
                count += 1;
            }
        }
        if !reachable {
            return Err(IkError::Unreachable { leg });
        }
        Ok((out, count))
    }
}

/// The solutions that fit the limits (shifted by 2π where needed), without duplicates, in order.
fn within_limits(raw: &[Vector3<f64>], limits: &[JointLimits]) -> ([Vector3<f64>; 4], usize) {
    let mut out = [Vector3::zeros(); 4];
    let mut count = 0;
    for q in raw {
        if let Some(q) = fit_limits(q, limits)
            && !out[..count].iter().any(|o| (o - q).amax() < 1e-12)
        {
            out[count] = q;
            count += 1;
        }
    }
    (out, count)
}

/// The solution closest to `q_ref`; the first of equals.
fn nearest(solutions: &[Vector3<f64>], q_ref: &Vector3<f64>) -> Option<Vector3<f64>> {
    solutions
        .iter()
        .min_by(|a, b| {
            (*a - q_ref)
                .norm_squared()
                .total_cmp(&(*b - q_ref).norm_squared())
        })
        .copied()
}

/// The multiples of 2π an angle may be shifted by to meet its limits.
fn shifts(angle: f64) -> [f64; 5] {
    let base = (angle + PI).rem_euclid(TAU) - PI;
    [
        base,
        base + TAU,
        base - TAU,
        base + 2.0 * TAU,
        base - 2.0 * TAU,
    ]
}

/// Each angle shifted by 2π to its limits' nearest, then clamped into them, and the squared
/// clamping distance.
fn clamp_limits(q: &Vector3<f64>, limits: &[JointLimits]) -> (Vector3<f64>, f64) {
    let mut out = Vector3::zeros();
    let mut violation = 0.0;
    for k in 0..3 {
        let (lo, hi) = (limits[k].lower, limits[k].upper);
        let (clamped, distance) = shifts(q[k])
            .into_iter()
            .map(|v| {
                let c = v.clamp(lo, hi);
                (c, (v - c).abs())
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((q[k].clamp(lo, hi), f64::INFINITY));
        out[k] = clamped;
        violation += distance * distance;
    }
    (out, violation)
}

/// Shifts each angle by a multiple of 2π into its limits, if possible.
fn fit_limits(q: &Vector3<f64>, limits: &[JointLimits]) -> Option<Vector3<f64>> {
    let mut out = Vector3::zeros();
    for k in 0..3 {
        let (lo, hi) = (limits[k].lower - LIMIT_TOL, limits[k].upper + LIMIT_TOL);
        out[k] = shifts(q[k]).into_iter().find(|v| (lo..=hi).contains(v))?;
    }
    Some(out)
}
