//! Typed errors of model loading and inverse kinematics.

use std::path::PathBuf;

use crate::model::Leg;

/// Why a URDF could not be turned into a [`crate::RobotModel`]. Every variant names the file,
/// link or joint at fault.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read URDF file {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("cannot parse URDF {}: {message}", path.as_ref().map_or("<string>".into(), |p| p.display().to_string()))]
    Parse {
        path: Option<PathBuf>,
        message: String,
    },

    /// Prismatic, planar, floating or spherical joints (the floating base is implicit: the root
    /// link is the base; a `floating` joint in the file is rejected, not silently dropped).
    #[error(
        "joint `{joint}` has unsupported type `{kind}` (only revolute, continuous and fixed joints are allowed; the floating base is implicit)"
    )]
    UnsupportedJointType { joint: String, kind: String },

    #[error(
        "not a 12-revolute-joint quadruped: found {found} revolute/continuous joints ({names:?})"
    )]
    JointCount { found: usize, names: Vec<String> },

    #[error("joint `{joint}` refers to link `{link}`, which is not defined")]
    UnknownLink { joint: String, link: String },

    #[error("kinematic tree is malformed: {reason}")]
    Tree { reason: String },

    #[error("joint `{joint}` has a zero or non-finite axis")]
    BadAxis { joint: String },

    /// The body moved by a movable joint (or the floating base, `joint` = "(floating base)") has no mass: the link and all
    /// links fixed to it lack `<inertial>` (urdf-rs reads a missing `<inertial>` as zero mass).
    #[error(
        "link `{link}` has zero mass (a mass of 0, or no <inertial>, which reads as 0), but it \
         is moved by `{joint}`"
    )]
    MissingInertial { link: String, joint: String },

    /// A leg joint turning about another axis than kennel's convention (module `urdf`).
    #[error(
        "joint `{joint}` turns about {axis:?} in the trunk frame in the zero pose; kennel's \
         legs turn as the A1's (hip about +x, thigh and calf about +y, each to within 0.01 \
         rad): for a mirrored axis, flip it and negate the joint's limits"
    )]
    AxisConvention {
        joint: String,
        axis: [f64; 3],
        expected: [f64; 3],
    },

    #[error("link `{link}` has a bad inertia: {reason}")]
    BadInertia { link: String, reason: String },

    #[error("cannot classify the leg of hip joint `{joint}`: {reason}")]
    LegClassification { joint: String, reason: String },

    #[error("no foot link found under calf link `{link}`: {reason}")]
    MissingFoot { link: String, reason: String },
}

/// Why a foot position has no joint solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("{leg:?} foot target is out of reach")]
    Unreachable { leg: Leg },
    #[error("{leg:?} foot target is reachable only outside the joint limits")]
    OutsideJointLimits { leg: Leg },
    #[error(
        "{leg:?} leg geometry is not hip(x)-thigh(y)-calf(y) with unrotated joint frames; no analytic IK"
    )]
    UnsupportedGeometry { leg: Leg },
}
