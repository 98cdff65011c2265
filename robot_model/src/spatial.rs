//! Spatial (6D) algebra in Featherstone's convention, on fixed-size nalgebra types.
//!
//! Motion vectors are `[angular; linear]`, force vectors `[moment; force]`, both expressed in
//! some body's coordinates about that body's origin. Kept as pairs of 3-vectors rather than
//! 6-vectors because every operation below has a cheap block form.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Skew-symmetric matrix of `v`, so that `skew(v) * w == v.cross(&w)`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `a += b` for 6x6 matrices (nalgebra's generic `+=` does not always inline).
#[inline(always)]
pub fn add_assign6(a: &mut Matrix6<f64>, b: &Matrix6<f64>) {
    for (x, y) in a.as_mut_slice().iter_mut().zip(b.as_slice()) {
        *x += *y;
    }
}

/// Solves `a x = b` for a symmetric positive-definite 6x6 `a` (Cholesky, fully on the stack).
/// Returns NaNs if `a` is not positive definite.
#[inline]
pub fn solve_spd6(a: &Matrix6<f64>, b: &Vector6<f64>) -> Vector6<f64> {
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return Vector6::repeat(f64::NAN);
        }
        let d = d.sqrt();
        l[j][j] = d;
        let inv = 1.0 / d;
        for i in j + 1..6 {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v * inv;
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v / l[i][i];
    }
    let mut x = Vector6::zeros();
    for i in (0..6).rev() {
        let mut v = y[i];
        for k in i + 1..6 {
            v -= l[k][i] * x[k];
        }
        x[i] = v / l[i][i];
    }
    x
}

/// Spatial motion vector (velocity or acceleration).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

/// Spatial force vector (wrench).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Moment about the frame origin.
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Motion = Motion {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn new(ang: Vector3<f64>, lin: Vector3<f64>) -> Self {
        Self { ang, lin }
    }

    /// `self ×m m` (motion cross product).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// `self ×f f` (force cross product, the dual of `cross_motion`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl Force {
    pub const ZERO: Force = Force {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn new(ang: Vector3<f64>, lin: Vector3<f64>) -> Self {
        Self { ang, lin }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

/// Plücker transform `ᴮX_A` from frame A coordinates to frame B coordinates.
///
/// `rot` is `E`, mapping A-coordinates of a free vector to B-coordinates (the transpose of B's
/// orientation in A); `pos` is `r`, B's origin in A-coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vector3::new(0.0, 0.0, 0.0),
    };

    /// From the pose of frame B in frame A: orientation `r_ab` (B axes in A) and origin `p_ab`.
    #[inline]
    pub fn from_pose(r_ab: &Matrix3<f64>, p_ab: &Vector3<f64>) -> Self {
        Self {
            rot: r_ab.transpose(),
            pos: *p_ab,
        }
    }

    /// Motion from A to B coordinates: `X m`.
    #[inline]
    pub fn apply_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.rot * m.ang,
            lin: self.rot * (m.lin - self.pos.cross(&m.ang)),
        }
    }

    /// Motion from B back to A coordinates: `X⁻¹ m`.
    #[inline]
    pub fn inv_apply_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot.tr_mul(&m.ang);
        Motion {
            ang,
            lin: self.rot.tr_mul(&m.lin) + self.pos.cross(&ang),
        }
    }

    /// Force from A to B coordinates: `X* f`.
    #[inline]
    pub fn apply_force(&self, f: &Force) -> Force {
        Force {
            ang: self.rot * (f.ang - self.pos.cross(&f.lin)),
            lin: self.rot * f.lin,
        }
    }

    /// Force from B back to A coordinates: `Xᵀ f` (= `(X*)⁻¹ f`).
    #[inline]
    pub fn inv_apply_force(&self, f: &Force) -> Force {
        let lin = self.rot.tr_mul(&f.lin);
        Force {
            ang: self.rot.tr_mul(&f.ang) + self.pos.cross(&lin),
            lin,
        }
    }

    /// The 6x6 motion-transform matrix (tests and documentation only).
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-self.rot * skew(&self.pos)));
        x
    }

    /// `Xᵀ I X`: a (symmetric) articulated or rigid inertia from B coordinates to A coordinates.
    ///
    /// Block form of `Xᵀ I X` with `X = diag(E, E) [1 0; -r× 1]`, about half the flops of two
    /// 6x6 products.
    #[inline]
    pub fn inertia_to_parent(&self, i: &Matrix6<f64>) -> Matrix6<f64> {
        let e = &self.rot;
        let a = i.fixed_view::<3, 3>(0, 0);
        let b = i.fixed_view::<3, 3>(0, 3);
        let c = i.fixed_view::<3, 3>(3, 3);
        let a1 = e.tr_mul(&(a * e));
        let b1 = e.tr_mul(&(b * e));
        let c1 = e.tr_mul(&(c * e));
        let rx = skew(&self.pos);
        let b1r = b1 * rx;
        let rc = rx * c1;
        let top_right = b1 + rc;
        let top_left = a1 - b1r - b1r.transpose() - rc * rx;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&top_left);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
        out.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&top_right.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c1);
        out
    }
}

/// Rigid-body inertia: mass, centre of mass `com` and rotational inertia `inertia_com` about the
/// COM, all in the body's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    pub const ZERO: RigidInertia = RigidInertia {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia_com: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Rotational inertia about the frame origin (parallel-axis theorem).
    #[inline]
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let cx = skew(&self.com);
        self.inertia_com - cx * cx * self.mass
    }

    /// `I v`: momentum of the body moving with spatial velocity `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        // f = m (v + ω × c); n = I_c ω + c × f  (the moment of the momentum about the origin)
        let lin = (v.lin + v.ang.cross(&self.com)) * self.mass;
        Force {
            ang: self.inertia_com * v.ang + self.com.cross(&lin),
            lin,
        }
    }

    /// The 6x6 spatial inertia matrix `[I_o, m c×; -m c×, m 1]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let mc = skew(&self.com) * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.inertia_origin());
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&mc);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-mc));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        out
    }

    /// The same body expressed in a parent frame where this body's frame has orientation `r`
    /// and origin `p`.
    pub fn transformed(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> RigidInertia {
        RigidInertia {
            mass: self.mass,
            com: r * self.com + p,
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// Sum of two bodies expressed in the same frame (the fixed-joint merge).
    pub fn combined(&self, o: &RigidInertia) -> RigidInertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return RigidInertia::ZERO;
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let shift = |b: &RigidInertia| {
            let d = skew(&(b.com - com));
            b.inertia_com - d * d * b.mass
        };
        RigidInertia {
            mass,
            com,
            inertia_com: shift(self) + shift(o),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn sample_transform() -> Transform {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        Transform::from_pose(&r, &Vector3::new(0.1, -0.4, 0.25))
    }

    fn m6(m: &Motion) -> Vector6<f64> {
        Vector6::new(m.ang.x, m.ang.y, m.ang.z, m.lin.x, m.lin.y, m.lin.z)
    }

    fn f6(f: &Force) -> Vector6<f64> {
        Vector6::new(f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z)
    }

    #[test]
    fn block_forms_match_matrices() {
        let x = sample_transform();
        let xm = x.to_matrix();
        let m = Motion::new(Vector3::new(0.2, -1.0, 0.5), Vector3::new(1.5, 0.3, -0.8));
        let f = Force::new(Vector3::new(-0.4, 0.9, 0.1), Vector3::new(2.0, -1.0, 0.7));
        assert!((m6(&x.apply_motion(&m)) - xm * m6(&m)).norm() < 1e-14);
        assert!((m6(&x.inv_apply_motion(&x.apply_motion(&m))) - m6(&m)).norm() < 1e-14);
        let xf = xm.try_inverse().expect("invertible").transpose();
        assert!((f6(&x.apply_force(&f)) - xf * f6(&f)).norm() < 1e-13);
        assert!((f6(&x.inv_apply_force(&f)) - xm.transpose() * f6(&f)).norm() < 1e-13);

        let body = RigidInertia {
            mass: 1.3,
            com: Vector3::new(0.05, -0.02, 0.1),
            inertia_com: Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.04),
        };
        let im = body.to_matrix();
        let expect = xm.transpose() * im * xm;
        assert!((x.inertia_to_parent(&im) - expect).norm() < 1e-13);
        assert!((f6(&body.mul_motion(&m)) - im * m6(&m)).norm() < 1e-13);
        let vf = m.cross_force(&f);
        let vm = m.cross_motion(&m);
        assert!(m6(&vm).norm() < 1e-15);
        // ×* is minus the transpose of ×m
        let e = Motion::new(Vector3::new(0.3, 0.1, -0.2), Vector3::new(-0.5, 0.4, 0.6));
        assert!((m.cross_motion(&e).dot(&f) + e.dot(&vf)).abs() < 1e-14);
    }

    #[test]
    fn spd_solve() {
        let body = RigidInertia {
            mass: 1.3,
            com: Vector3::new(0.05, -0.02, 0.1),
            inertia_com: Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.04),
        };
        let a = body.to_matrix();
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, 0.1, -0.7);
        let x = solve_spd6(&a, &b);
        assert!((a * x - b).norm() < 1e-12);
        assert!(solve_spd6(&Matrix6::zeros(), &b)[0].is_nan());
    }

    #[test]
    fn combining_matches_spatial_sum() {
        let a = RigidInertia {
            mass: 2.0,
            com: Vector3::new(0.1, 0.0, -0.05),
            inertia_com: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)),
        };
        let r = Rotation3::from_euler_angles(0.5, 0.2, -0.3).into_inner();
        let b = RigidInertia {
            mass: 0.5,
            com: Vector3::new(0.0, 0.2, 0.0),
            inertia_com: Matrix3::from_diagonal(&Vector3::new(0.001, 0.002, 0.0015)),
        }
        .transformed(&r, &Vector3::new(0.0, 0.0, -0.3));
        let c = a.combined(&b);
        assert!((c.to_matrix() - a.to_matrix() - b.to_matrix()).norm() < 1e-14);
    }
}
