//! Forward dynamics: Featherstone's articulated-body algorithm with a floating base.
//!
//! Body-coordinate formulation (RBDA §9.3 with the floating-base variant of §9.6). Gravity is
//! handled by working with accelerations relative to the gravity field, `a' = a - a_g`, which
//! propagate through the tree exactly like accelerations; the real base acceleration is
//! recovered at the end. All scratch lives on the stack: no allocation per call.

use nalgebra::{SVector, Vector3, Vector6};

use crate::model::{BODY_COUNT, JOINT_COUNT, PARENT, RobotModel};
use crate::spatial::{Force, Motion, Transform, add_assign6, solve_spd6};
use crate::state::{Acceleration, ExternalForces, RobotState};

#[inline]
pub(crate) fn m6(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.ang.x, m.ang.y, m.ang.z, m.lin.x, m.lin.y, m.lin.z)
}

#[inline]
pub(crate) fn f6(f: &Force) -> Vector6<f64> {
    Vector6::new(f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z)
}

#[inline]
pub(crate) fn force_of(v: &Vector6<f64>) -> Force {
    Force::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

#[inline]
pub(crate) fn motion_of(v: &Vector6<f64>) -> Motion {
    Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

impl RobotModel {
    /// External forces converted from world wrenches (about the world origin) to each body's
    /// coordinates, given the tree transforms `xf` and base pose.
    pub(crate) fn external_body_forces(
        &self,
        state: &RobotState,
        xf: &[Transform; BODY_COUNT],
        ext: &ExternalForces,
    ) -> [Force; BODY_COUNT] {
        let mut out = [Force::ZERO; BODY_COUNT];
        if !ext.any {
            return out;
        }
        // World → body i Plücker transforms, composed down the tree.
        let mut to_body = [Transform::IDENTITY; BODY_COUNT];
        to_body[0] = Transform::from_pose(
            &state.base_quat.to_rotation_matrix().into_inner(),
            &state.base_pos,
        );
        for i in 1..BODY_COUNT {
            let p = &to_body[PARENT[i]];
            let x = &xf[i];
            // ᶦX_0 = ᶦX_p ᵖX_0: rotation E_i E_p, origin r_p + E_pᵀ r_i
            to_body[i] = Transform {
                rot: x.rot * p.rot,
                pos: p.pos + p.rot.tr_mul(&x.pos),
            };
        }
        for i in 0..BODY_COUNT {
            let w = &ext.world[i];
            if w.lin != Vector3::zeros() || w.ang != Vector3::zeros() {
                out[i] = to_body[i].apply_force(w);
            }
        }
        out
    }

    /// Forward dynamics: the acceleration produced by joint torques `tau` and external forces,
    /// with gravity, in the crate's velocity convention (see the crate docs). Joint damping and
    /// friction are NOT included: add [`RobotModel::passive_torques`] to `tau` for them.
    ///
    /// Returns NaNs only if the state itself is non-finite.
    pub fn forward_dynamics(
        &self,
        state: &RobotState,
        tau: &SVector<f64, JOINT_COUNT>,
        ext: &ExternalForces,
    ) -> Acceleration {
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        let w_b = state.base_ang_vel;
        let v_b = r0.tr_mul(&state.base_lin_vel);

        let mut xf = [Transform::IDENTITY; BODY_COUNT];
        let mut vel = [Motion::ZERO; BODY_COUNT];
        let mut bias_acc = [Motion::ZERO; BODY_COUNT];
        let mut ia = self.spatial_inertias;
        let mut pa = [Force::ZERO; BODY_COUNT];

        // Pass 1 (root to leaves): velocities, velocity-product accelerations, bias forces.
        vel[0] = Motion::new(w_b, v_b);
        pa[0] = vel[0].cross_force(&self.inertias[0].mul_motion(&vel[0]));
        for i in 1..BODY_COUNT {
            let j = i - 1;
            let g = self.joint(j);
            xf[i] = g.transform(state.q[j]);
            let vj = Motion::new(g.axis * state.qd[j], Vector3::zeros());
            vel[i] = xf[i].apply_motion(&vel[PARENT[i]]) + vj;
            bias_acc[i] = vel[i].cross_motion(&vj);
            pa[i] = vel[i].cross_force(&self.inertias[i].mul_motion(&vel[i]));
        }
        if ext.any {
            let fx = self.external_body_forces(state, &xf, ext);
            for i in 0..BODY_COUNT {
                pa[i] = pa[i] - fx[i];
            }
        }

        // Pass 2 (leaves to root): articulated inertias and bias forces.
        let mut u_col = [Vector6::zeros(); BODY_COUNT];
        let mut d_inv = [0.0; BODY_COUNT];
        let mut u_tau = [0.0; BODY_COUNT];
        for i in (1..BODY_COUNT).rev() {
            let j = i - 1;
            let s = self.joint(j).axis;
            let u = ia[i].fixed_columns::<3>(0) * s; // IA S, with S = [s; 0]
            let d = s.dot(&u.fixed_rows::<3>(0)) + self.armature[j];
            let dinv = 1.0 / d;
            let ut = tau[j] - s.dot(&pa[i].ang);
            // Articulated inertia seen through the joint: IA - U D⁻¹ Uᵀ (in place).
            ia[i].ger(-dinv, &u, &u, 1.0);
            let pa_a = f6(&pa[i]) + ia[i] * m6(&bias_acc[i]) + u * (ut * dinv);
            let p = PARENT[i];
            let up = xf[i].inertia_to_parent(&ia[i]);
            add_assign6(&mut ia[p], &up);
            pa[p] += xf[i].inv_apply_force(&force_of(&pa_a));
            u_col[i] = u;
            d_inv[i] = dinv;
            u_tau[i] = ut;
        }

        // Base: IA_0 a'_0 + pA_0 = 0.
        let a0 = solve_spd6(&ia[0], &(-f6(&pa[0])));

        // Pass 3 (root to leaves): accelerations (relative to gravity).
        let mut acc = [Motion::ZERO; BODY_COUNT];
        acc[0] = motion_of(&a0);
        let mut qdd = SVector::<f64, JOINT_COUNT>::zeros();
        for i in 1..BODY_COUNT {
            let j = i - 1;
            let a = xf[i].apply_motion(&acc[PARENT[i]]) + bias_acc[i];
            let qj = (u_tau[i] - u_col[i].dot(&m6(&a))) * d_inv[i];
            qdd[j] = qj;
            acc[i] = a + Motion::new(self.joint(j).axis * qj, Vector3::zeros());
        }

        // Back to the true base acceleration, then to the crate's convention:
        // d/dt(R v_b) = R (v̇_b + ω × v_b), where v̇_b is the spatial (body-coordinate) linear part.
        let lin_body = acc[0].lin + r0.tr_mul(&self.gravity);
        Acceleration {
            base_lin_acc: r0 * (lin_body + w_b.cross(&v_b)),
            base_ang_acc: acc[0].ang,
            qdd,
        }
    }
}
