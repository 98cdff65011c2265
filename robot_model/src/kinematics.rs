//! Forward kinematics, foot Jacobians, centre of mass, composite inertia and momentum.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::model::{BODY_COUNT, BodyId, DOF, JOINT_COUNT, Leg, PARENT, RobotModel};
use crate::spatial::{Motion, RigidInertia, skew};
use crate::state::RobotState;

/// Poses of all bodies: orientation (body axes in the reference frame) and origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPoses {
    pub rot: [Matrix3<f64>; BODY_COUNT],
    pub pos: [Vector3<f64>; BODY_COUNT],
}

impl BodyPoses {
    pub fn rotation(&self, body: BodyId) -> &Matrix3<f64> {
        &self.rot[body.index()]
    }

    pub fn position(&self, body: BodyId) -> &Vector3<f64> {
        &self.pos[body.index()]
    }
}

/// Whole-robot momentum about the centre of mass, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentroidalMomentum {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

type Vec12 = SVector<f64, JOINT_COUNT>;

impl RobotModel {
    /// Poses of one leg's hip, thigh and calf bodies in the base frame.
    fn leg_poses(&self, q: &Vec12, leg: Leg) -> [(Matrix3<f64>, Vector3<f64>); 3] {
        let j0 = leg.first_joint();
        let mut rot = Matrix3::identity();
        let mut pos = Vector3::zeros();
        let mut out = [(rot, pos); 3];
        for (k, o) in out.iter_mut().enumerate() {
            let g = self.joint(j0 + k);
            pos += rot * g.parent_pos;
            rot *= g.rotation(q[j0 + k]);
            *o = (rot, pos);
        }
        out
    }

    /// Poses of all bodies relative to the base frame (base = identity).
    pub fn body_poses_base(&self, q: &Vec12) -> BodyPoses {
        let mut out = BodyPoses {
            rot: [Matrix3::identity(); BODY_COUNT],
            pos: [Vector3::zeros(); BODY_COUNT],
        };
        for i in 1..BODY_COUNT {
            let (p, g) = (PARENT[i], self.joint(i - 1));
            out.pos[i] = out.pos[p] + out.rot[p] * g.parent_pos;
            out.rot[i] = out.rot[p] * g.rotation(q[i - 1]);
        }
        out
    }

    /// Poses of all bodies in the world frame.
    pub fn body_poses_world(&self, state: &RobotState) -> BodyPoses {
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        let mut out = self.body_poses_base(&state.q);
        for i in 0..BODY_COUNT {
            out.pos[i] = state.base_pos + r0 * out.pos[i];
            out.rot[i] = r0 * out.rot[i];
        }
        out
    }

    /// Foot point of `leg` in the base frame.
    pub fn foot_position_base(&self, q: &Vec12, leg: Leg) -> Vector3<f64> {
        let [_, _, (rot, pos)] = self.leg_poses(q, leg);
        pos + rot * self.foot_offsets[leg.index()]
    }

    /// All foot points in the base frame, canonical leg order.
    pub fn foot_positions_base(&self, q: &Vec12) -> [Vector3<f64>; 4] {
        Leg::ALL.map(|leg| self.foot_position_base(q, leg))
    }

    /// Foot point of `leg` in the world frame.
    pub fn foot_position_world(&self, state: &RobotState, leg: Leg) -> Vector3<f64> {
        state.base_pos + state.base_quat * self.foot_position_base(&state.q, leg)
    }

    pub fn foot_positions_world(&self, state: &RobotState) -> [Vector3<f64>; 4] {
        Leg::ALL.map(|leg| self.foot_position_world(state, leg))
    }

    /// Jacobian of the base-frame foot position w.r.t. the leg's (hip, thigh, calf) angles.
    pub fn leg_jacobian(&self, q: &Vec12, leg: Leg) -> Matrix3<f64> {
        self.foot_position_and_jacobian(q, leg).1
    }

    /// [`Self::foot_position_base`] and [`Self::leg_jacobian`] from one pass over the leg's
    /// poses (callers needing both per tick halve their trigonometry).
    pub fn foot_position_and_jacobian(&self, q: &Vec12, leg: Leg) -> (Vector3<f64>, Matrix3<f64>) {
        let poses = self.leg_poses(q, leg);
        let j0 = leg.first_joint();
        let (rc, pc) = poses[2];
        let foot = pc + rc * self.foot_offsets[leg.index()];
        let mut jac = Matrix3::zeros();
        for (k, (rot, pos)) in poses.iter().enumerate() {
            let axis = rot * self.joint(j0 + k).axis;
            jac.set_column(k, &axis.cross(&(foot - pos)));
        }
        (foot, jac)
    }

    /// Jacobian (3x18) of the foot's world-frame velocity w.r.t. the generalized velocity
    /// `v = [lin vel world, ang vel base, qd]`: `ṗ_foot = J v`.
    pub fn contact_jacobian(&self, state: &RobotState, leg: Leg) -> SMatrix<f64, 3, DOF> {
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        let p_b = self.foot_position_base(&state.q, leg);
        let mut jac = SMatrix::<f64, 3, DOF>::zeros();
        jac.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        // ω_b × p_b rotated to world: d/dω_b = -R [p_b]×
        jac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-r0 * skew(&p_b)));
        jac.fixed_view_mut::<3, 3>(0, 6 + leg.first_joint())
            .copy_from(&(r0 * self.leg_jacobian(&state.q, leg)));
        jac
    }

    /// Foot-point velocity in the world frame.
    pub fn foot_velocity_world(&self, state: &RobotState, leg: Leg) -> Vector3<f64> {
        let p_b = self.foot_position_base(&state.q, leg);
        let rel = self.foot_velocity_base(&state.q, &state.qd, leg);
        state.base_lin_vel + state.base_quat * (state.base_ang_vel.cross(&p_b) + rel)
    }

    /// Foot-point velocity relative to the base, in the base frame, from the joint rates only
    /// (`J_leg qd_leg`; add `ω × p` for the base rotation).
    pub fn foot_velocity_base(&self, q: &Vec12, qd: &Vec12, leg: Leg) -> Vector3<f64> {
        let j0 = leg.first_joint();
        self.leg_jacobian(q, leg) * Vector3::new(qd[j0], qd[j0 + 1], qd[j0 + 2])
    }

    /// Whole-robot inertia in the base frame at joint angles `q`: total mass, COM and
    /// rotational inertia about the COM (base axes), i.e. the composite rigid body.
    pub fn composite_inertia(&self, q: &Vec12) -> RigidInertia {
        let poses = self.body_poses_base(q);
        (0..BODY_COUNT).fold(RigidInertia::ZERO, |acc, i| {
            acc.combined(&self.inertias[i].transformed(&poses.rot[i], &poses.pos[i]))
        })
    }

    /// Centre of mass in the base frame.
    pub fn center_of_mass_base(&self, q: &Vec12) -> Vector3<f64> {
        let poses = self.body_poses_base(q);
        let mut sum = Vector3::zeros();
        for i in 0..BODY_COUNT {
            let b = &self.inertias[i];
            sum += (poses.pos[i] + poses.rot[i] * b.com) * b.mass;
        }
        sum / self.total_mass
    }

    /// Centre of mass in the world frame.
    pub fn center_of_mass_world(&self, state: &RobotState) -> Vector3<f64> {
        state.base_pos + state.base_quat * self.center_of_mass_base(&state.q)
    }

    /// Composite inertia about the COM with base-frame axes rotated into world axes.
    pub fn centroidal_inertia_world(&self, state: &RobotState) -> Matrix3<f64> {
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        r0 * self.composite_inertia(&state.q).inertia_com * r0.transpose()
    }

    /// Spatial velocities of all bodies in their own frames.
    pub fn body_velocities(&self, state: &RobotState) -> [Motion; BODY_COUNT] {
        let mut vel = [Motion::ZERO; BODY_COUNT];
        vel[0] = Motion::new(
            state.base_ang_vel,
            state
                .base_quat
                .inverse_transform_vector(&state.base_lin_vel),
        );
        for i in 1..BODY_COUNT {
            let g = self.joint(i - 1);
            let x = g.transform(state.q[i - 1]);
            vel[i] = x.apply_motion(&vel[PARENT[i]])
                + Motion::new(g.axis * state.qd[i - 1], Vector3::zeros());
        }
        vel
    }

    /// Kinetic energy (J), excluding armature.
    pub fn kinetic_energy(&self, state: &RobotState) -> f64 {
        let vel = self.body_velocities(state);
        let rotor: f64 = (0..JOINT_COUNT)
            .map(|j| self.armature[j] * state.qd[j] * state.qd[j])
            .sum();
        0.5 * (vel
            .iter()
            .zip(&self.inertias)
            .map(|(v, i)| v.dot(&i.mul_motion(v)))
            .sum::<f64>()
            + rotor)
    }

    /// Gravitational potential energy (J) relative to the world origin.
    pub fn potential_energy(&self, state: &RobotState) -> f64 {
        -self.total_mass * self.gravity.dot(&self.center_of_mass_world(state))
    }

    /// Linear momentum and angular momentum about the COM, world frame.
    pub fn centroidal_momentum(&self, state: &RobotState) -> CentroidalMomentum {
        let vel = self.body_velocities(state);
        let poses = self.body_poses_world(state);
        let mut linear = Vector3::zeros();
        let mut angular = Vector3::zeros();
        for i in 0..BODY_COUNT {
            let h = self.inertias[i].mul_motion(&vel[i]);
            let lin = poses.rot[i] * h.lin;
            linear += lin;
            angular += poses.rot[i] * h.ang + poses.pos[i].cross(&lin);
        }
        let com = self.center_of_mass_world(state);
        CentroidalMomentum {
            linear,
            angular: angular - com.cross(&linear),
        }
    }
}
