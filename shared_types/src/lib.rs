//! Wire samples and topic names shared by every kennel process. Nothing else lives here:
//! no math, no iceoryx2 setup.
//!
//! # Conventions (stated once, used everywhere)
//! - SI units: metres, seconds, radians, newtons, newton-metres, kilograms. Times on the wire
//!   are integer nanoseconds (`*_ns`) so that lockstep runs stay bit-identical.
//! - World frame: right-handed, z up against gravity, x forward along a terrain course.
//! - Base (trunk) frame: x forward, y left, z up, origin at the trunk link origin.
//! - Heading frame: the world frame turned about z by the controller's commanded yaw: x the
//!   walk's forward, y its left, z up. Velocity commands and paper A's per-axis terrain
//!   coefficients are in it.
//! - Quaternions are `[w, x, y, z]` and rotate base-frame vectors into the world frame.
//! - Roll, pitch, yaw are Z-Y-X Euler angles of base to world: R = Rz(yaw) Ry(pitch) Rx(roll).
//! - Base linear velocity is expressed in the world frame, base angular velocity in the base
//!   frame (MuJoCo's `qvel` convention).
//! - Legs are ordered FR, FL, RR, RL; joints per leg hip (abduction), thigh, calf; so joint
//!   index `3 * leg + joint`. Per-foot 3-vectors are flattened as `[x, y, z]` per leg in that
//!   order (`foot[3 * leg + axis]`).
//! - Wall times come from `CLOCK_MONOTONIC`, which all processes on a machine share.

#[doc(hidden)]
pub mod layout;
mod samples;
pub mod topics;

pub use layout::{WireLayout, WireSample, fnv1a};
pub use samples::*;

/// Number of legs.
pub const LEGS: usize = 4;
/// Number of actuated joints.
pub const JOINTS: usize = 12;
