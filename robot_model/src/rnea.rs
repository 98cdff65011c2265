//! Inverse dynamics: recursive Newton-Euler with a floating base, in body coordinates.

use nalgebra::{SVector, Vector3};

use crate::model::{BODY_COUNT, DOF, JOINT_COUNT, PARENT, RobotModel};
use crate::spatial::{Force, Motion, Transform};
use crate::state::{Acceleration, ExternalForces, GeneralizedForce, RobotState};

impl RobotModel {
    /// The generalized force needed for acceleration `acc` at `state` with gravity and the
    /// given external forces: `M(q) a + h(q, v) - Jᵀ f_ext`. With a real (unactuated) floating
    /// base, the base part is the wrench that would have to act on the base.
    pub fn inverse_dynamics(
        &self,
        state: &RobotState,
        acc: &Acceleration,
        ext: &ExternalForces,
    ) -> GeneralizedForce {
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        let w_b = state.base_ang_vel;
        let v_b = r0.tr_mul(&state.base_lin_vel);

        let mut xf = [Transform::IDENTITY; BODY_COUNT];
        let mut vel = [Motion::ZERO; BODY_COUNT];
        let mut f = [Force::ZERO; BODY_COUNT];

        // Body-coordinate spatial acceleration of the base, minus gravity:
        // v̇_b = Rᵀ p̈ - ω × v_b (inverse of d/dt(R v_b) = R (v̇_b + ω × v_b)).
        vel[0] = Motion::new(w_b, v_b);
        let mut a_rel = [Motion::ZERO; BODY_COUNT];
        a_rel[0] = Motion::new(
            acc.base_ang_acc,
            r0.tr_mul(&(acc.base_lin_acc - self.gravity)) - w_b.cross(&v_b),
        );
        f[0] = self.inertias[0].mul_motion(&a_rel[0])
            + vel[0].cross_force(&self.inertias[0].mul_motion(&vel[0]));
        for i in 1..BODY_COUNT {
            let j = i - 1;
            let g = self.joint(j);
            xf[i] = g.transform(state.q[j]);
            let vj = Motion::new(g.axis * state.qd[j], Vector3::zeros());
            let p = PARENT[i];
            vel[i] = xf[i].apply_motion(&vel[p]) + vj;
            a_rel[i] = xf[i].apply_motion(&a_rel[p])
                + Motion::new(g.axis * acc.qdd[j], Vector3::zeros())
                + vel[i].cross_motion(&vj);
            let inertia = &self.inertias[i];
            f[i] = inertia.mul_motion(&a_rel[i]) + vel[i].cross_force(&inertia.mul_motion(&vel[i]));
        }
        if ext.any {
            let fx = self.external_body_forces(state, &xf, ext);
            for i in 0..BODY_COUNT {
                f[i] = f[i] - fx[i];
            }
        }

        let mut tau = SVector::<f64, JOINT_COUNT>::zeros();
        for i in (1..BODY_COUNT).rev() {
            let j = i - 1;
            tau[j] = self.joint(j).axis.dot(&f[i].ang) + self.armature[j] * acc.qdd[j];
            let up = xf[i].inv_apply_force(&f[i]);
            f[PARENT[i]] += up;
        }
        GeneralizedForce {
            base_force: r0 * f[0].lin,
            base_torque: f[0].ang,
            tau,
        }
    }

    /// Bias term `h(q, v)` (Coriolis, centrifugal and gravity), so that `M a + h = τ`.
    pub fn nonlinear_effects(&self, state: &RobotState) -> SVector<f64, DOF> {
        self.inverse_dynamics(state, &Acceleration::default(), &ExternalForces::NONE)
            .to_vector()
    }

    /// Gravity-only generalized force `g(q)` (zero velocities and accelerations).
    pub fn gravity_forces(&self, state: &RobotState) -> SVector<f64, DOF> {
        let mut still = *state;
        still.base_lin_vel = Vector3::zeros();
        still.base_ang_vel = Vector3::zeros();
        still.qd = SVector::zeros();
        self.nonlinear_effects(&still)
    }
}
