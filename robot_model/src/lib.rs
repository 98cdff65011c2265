//! Kinematics and rigid-body dynamics of a 12-joint quadruped with a floating base, shared by
//! the simulator, the controllers and the estimator.
//!
//! # Conventions (fixed by the project)
//! - World frame: z up. Base frame: x forward, y left, z up.
//! - Quaternions are `[w, x, y, z]` (nalgebra's [`UnitQuaternion::new`](nalgebra::UnitQuaternion)
//!   takes `Quaternion::new(w, x, y, z)`); `base_quat` maps base-frame vectors to the world.
//! - Legs in canonical (Unitree) order FR, FL, RR, RL; per leg hip (abduction), thigh, calf.
//!   Joint `j` = `3 * leg + k`. URDF names are kept: [`RobotModel::joint_names`].
//! - Generalized velocity `v` (18) = [base linear velocity in the WORLD frame (3), base angular
//!   velocity in the BASE frame (3), joint rates (12)] ([`RobotModel::velocity_order_names`]).
//!   Accelerations are exactly the time derivatives of those vectors (MuJoCo's `qvel`/`qacc`):
//!   `base_lin_acc` is the world-frame acceleration of the base origin (not the spatial
//!   acceleration), `base_ang_acc` the derivative of the base-frame angular velocity.
//! - Generalized forces are dual to `v`: [world-frame force on the base, base-frame moment
//!   about the base origin, joint torques]. `M`, `h`, `RNEA` all use this ordering.
//! - Gravity 9.81 m/s² along -z by default ([`RobotModel::set_gravity`]).
//! - SI units, angles in radians.
//!
//! # Model
//! [`RobotModel::from_urdf_file`] reads a URDF with urdf-rs: the root link is the floating base,
//! the 12 revolute (or continuous) joints are recognised by structure, and legs by the hip
//! joint origins on the base (front/rear by the sign of x, left/right by the sign of y).
//! Links on fixed joints are merged into their parent body (13 bodies). The foot point is the
//! origin of a link fixed to the calf (preferring one named `*foot*`); its contact radius is the
//! link's collision sphere (default 0.02 m).
//!
//! # Algorithms
//! ABA ([`RobotModel::forward_dynamics`]), RNEA ([`RobotModel::inverse_dynamics`]), CRBA
//! ([`RobotModel::mass_matrix`]) and the bias term ([`RobotModel::nonlinear_effects`]) in
//! Featherstone's body-coordinate formulation, on fixed-size arrays: no heap allocation per call.
//! Checked against Pinocchio (tests/pinocchio.rs). Passive damping/friction:
//! [`RobotModel::passive_torques`]. Integrators: [`RobotModel::step_rk4`] and
//! [`RobotModel::step_semi_implicit_euler`] (see [`integrator`]). The ground under the feet
//! (support planes, for the controllers, the estimator and the terrain evaluator): [`support`].

// The tree recursions index several parallel per-body arrays by body number; index loops say
// that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

mod aba;
pub mod attitude;
mod crba;
pub mod error;
mod ik;
pub mod integrator;
mod kinematics;
mod legs;
mod model;
mod passive;
mod rnea;
pub mod shipped;
pub mod spatial;
mod state;
pub mod support;
mod urdf;

pub use error::{IkError, ModelError};
pub use integrator::integrate_semi_implicit;
pub use kinematics::{BodyPoses, CentroidalMomentum};
pub use model::{
    BODY_COUNT, BodyId, DEFAULT_FOOT_RADIUS, DOF, FixedLink, GRAVITY, JOINT_COUNT, JointLimits,
    Leg, LegLink, RobotModel,
};
pub use passive::PassiveOptions;
pub use shipped::{
    RobotParamError, SHIPPED_URDFS, default_robot, load_robot, load_robot_param, shipped_urdf,
};
pub use spatial::RigidInertia;
pub use state::{Acceleration, ExternalForces, GeneralizedForce, RobotState};
