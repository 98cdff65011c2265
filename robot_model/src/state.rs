//! State, acceleration, generalized-force and external-force types in the crate's convention.

use nalgebra::{SVector, UnitQuaternion, Vector3};

use crate::model::{BODY_COUNT, BodyId, DOF, JOINT_COUNT};
use crate::spatial::Force;

/// Full state of the floating-base robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    /// Base origin in the world frame.
    pub base_pos: Vector3<f64>,
    /// Base orientation (maps base-frame vectors to world-frame vectors).
    pub base_quat: UnitQuaternion<f64>,
    /// Base origin velocity, WORLD frame.
    pub base_lin_vel: Vector3<f64>,
    /// Base angular velocity, BASE frame.
    pub base_ang_vel: Vector3<f64>,
    /// Joint angles, canonical order.
    pub q: SVector<f64, JOINT_COUNT>,
    /// Joint rates, canonical order.
    pub qd: SVector<f64, JOINT_COUNT>,
}

impl Default for RobotState {
    fn default() -> Self {
        Self {
            base_pos: Vector3::zeros(),
            base_quat: UnitQuaternion::identity(),
            base_lin_vel: Vector3::zeros(),
            base_ang_vel: Vector3::zeros(),
            q: SVector::zeros(),
            qd: SVector::zeros(),
        }
    }
}

impl RobotState {
    /// Generalized velocity `v` = [lin vel world (3), ang vel base (3), joint rates (12)].
    /// Whether every value is finite (an integration that blew up is not).
    pub fn is_finite(&self) -> bool {
        let [x, y, z, w] = [
            self.base_quat.i,
            self.base_quat.j,
            self.base_quat.k,
            self.base_quat.w,
        ];
        [x, y, z, w].iter().all(|v| v.is_finite())
            && self.base_pos.iter().all(|v| v.is_finite())
            && self.base_lin_vel.iter().all(|v| v.is_finite())
            && self.base_ang_vel.iter().all(|v| v.is_finite())
            && self.q.iter().all(|v| v.is_finite())
            && self.qd.iter().all(|v| v.is_finite())
    }

    pub fn velocity(&self) -> SVector<f64, DOF> {
        let mut v = SVector::<f64, DOF>::zeros();
        v.fixed_rows_mut::<3>(0).copy_from(&self.base_lin_vel);
        v.fixed_rows_mut::<3>(3).copy_from(&self.base_ang_vel);
        v.fixed_rows_mut::<JOINT_COUNT>(6).copy_from(&self.qd);
        v
    }

    /// Sets the velocities from a generalized velocity vector (same layout as [`Self::velocity`]).
    pub fn set_velocity(&mut self, v: &SVector<f64, DOF>) {
        self.base_lin_vel = v.fixed_rows::<3>(0).into_owned();
        self.base_ang_vel = v.fixed_rows::<3>(3).into_owned();
        self.qd = v.fixed_rows::<JOINT_COUNT>(6).into_owned();
    }
}

/// Time derivative of the generalized velocity (MuJoCo's `qacc` convention).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Acceleration {
    /// d/dt of `base_lin_vel` (WORLD frame); the base origin's acceleration.
    pub base_lin_acc: Vector3<f64>,
    /// d/dt of `base_ang_vel` (BASE frame components).
    pub base_ang_acc: Vector3<f64>,
    pub qdd: SVector<f64, JOINT_COUNT>,
}

impl Acceleration {
    pub fn to_vector(&self) -> SVector<f64, DOF> {
        let mut a = SVector::<f64, DOF>::zeros();
        a.fixed_rows_mut::<3>(0).copy_from(&self.base_lin_acc);
        a.fixed_rows_mut::<3>(3).copy_from(&self.base_ang_acc);
        a.fixed_rows_mut::<JOINT_COUNT>(6).copy_from(&self.qdd);
        a
    }

    pub fn from_vector(a: &SVector<f64, DOF>) -> Self {
        Self {
            base_lin_acc: a.fixed_rows::<3>(0).into_owned(),
            base_ang_acc: a.fixed_rows::<3>(3).into_owned(),
            qdd: a.fixed_rows::<JOINT_COUNT>(6).into_owned(),
        }
    }
}

/// Generalized force dual to the generalized velocity: `Pᵀ v` is power.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GeneralizedForce {
    /// Force on the base, WORLD frame (dual of the world-frame linear velocity).
    pub base_force: Vector3<f64>,
    /// Moment on the base about its origin, BASE frame.
    pub base_torque: Vector3<f64>,
    /// Joint torques.
    pub tau: SVector<f64, JOINT_COUNT>,
}

impl GeneralizedForce {
    pub fn to_vector(&self) -> SVector<f64, DOF> {
        let mut f = SVector::<f64, DOF>::zeros();
        f.fixed_rows_mut::<3>(0).copy_from(&self.base_force);
        f.fixed_rows_mut::<3>(3).copy_from(&self.base_torque);
        f.fixed_rows_mut::<JOINT_COUNT>(6).copy_from(&self.tau);
        f
    }

    pub fn from_vector(f: &SVector<f64, DOF>) -> Self {
        Self {
            base_force: f.fixed_rows::<3>(0).into_owned(),
            base_torque: f.fixed_rows::<3>(3).into_owned(),
            tau: f.fixed_rows::<JOINT_COUNT>(6).into_owned(),
        }
    }
}

/// External forces on bodies (contacts, pushes), stored per body as a world-frame wrench about
/// the world origin so several point forces on one body simply add up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalForces {
    /// `ang` = moment about the world origin, `lin` = force; world frame.
    pub(crate) world: [Force; BODY_COUNT],
    pub(crate) any: bool,
}

impl Default for ExternalForces {
    fn default() -> Self {
        Self::NONE
    }
}

impl ExternalForces {
    pub const NONE: ExternalForces = ExternalForces {
        world: [Force::ZERO; BODY_COUNT],
        any: false,
    };

    /// Adds a world-frame `force` applied at the world point `point` on `body` (e.g. a foot
    /// contact force at the foot point on the calf).
    pub fn add_point_force(&mut self, body: BodyId, force: Vector3<f64>, point: Vector3<f64>) {
        self.add_wrench(body, force, point.cross(&force));
    }

    /// Adds a world-frame force and a world-frame moment about the world ORIGIN.
    pub fn add_wrench(
        &mut self,
        body: BodyId,
        force: Vector3<f64>,
        moment_about_origin: Vector3<f64>,
    ) {
        let w = &mut self.world[body.index()];
        w.lin += force;
        w.ang += moment_about_origin;
        self.any = true;
    }

    pub fn clear(&mut self) {
        *self = Self::NONE;
    }

    pub fn is_empty(&self) -> bool {
        !self.any
    }

    /// Total world-frame force and moment about the world origin on `body`.
    pub fn wrench(&self, body: BodyId) -> (Vector3<f64>, Vector3<f64>) {
        let w = &self.world[body.index()];
        (w.lin, w.ang)
    }
}
