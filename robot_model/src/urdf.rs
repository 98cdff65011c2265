//! URDF → [`RobotModel`]: tree building and fixed-link merging (legs and feet: `legs.rs`).
//!
//! Everything is mapped by name and structure, never by order in the file: the root link is the
//! base, movable joints create bodies, fixed joints merge their child link into the parent body,
//! and legs are recognised from where their hip joints sit on the base.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use urdf_rs::{JointType, Pose};

use crate::error::ModelError;
use crate::legs::{classify_legs, find_foot};
use crate::model::{
    BODY_COUNT, BodyId, DEFAULT_FOOT_RADIUS, FixedLink, GRAVITY, JOINT_COUNT, JointGeometry,
    JointLimits, Leg, RobotModel,
};
use crate::spatial::RigidInertia;

impl RobotModel {
    /// Loads a URDF file (see [`RobotModel::from_urdf_str`] for what is accepted).
    pub fn from_urdf_file(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        build(&text, Some(path))
    }

    /// Loads a URDF document.
    ///
    /// Accepted: one root link (the floating base), exactly 12 `revolute` or `continuous`
    /// joints forming 4 hip→thigh→calf chains on the base, any number of `fixed` joints (their
    /// links are merged into the parent body). `continuous` joints are treated as revolute with
    /// infinite position limits. `prismatic`, `planar`, `floating` and `spherical` joints are
    /// errors, as is a `floating` joint from a "world" link: the floating base is implicit.
    /// `<mimic>` and `<safety_controller>` are ignored.
    pub fn from_urdf_str(text: &str) -> Result<Self, ModelError> {
        build(text, None)
    }
}

fn pose_rotation(pose: &Pose) -> Matrix3<f64> {
    Rotation3::from_euler_angles(pose.rpy[0], pose.rpy[1], pose.rpy[2]).into_inner()
}

fn pose_position(pose: &Pose) -> Vector3<f64> {
    Vector3::new(pose.xyz[0], pose.xyz[1], pose.xyz[2])
}

/// The eight corners of the first `<box>` collision of `link`, in the link's frame; `None`
/// without one (or with a degenerate one).
fn box_corners(link: &urdf_rs::Link) -> Option<[Vector3<f64>; 8]> {
    link.collision.iter().find_map(|c| {
        let urdf_rs::Geometry::Box { size } = &c.geometry else {
            return None;
        };
        if !(size.iter().all(|v| v.is_finite() && *v > 0.0) && pose_is_finite(&c.origin)) {
            return None;
        }
        let (rot, pos) = (pose_rotation(&c.origin), pose_position(&c.origin));
        let half = Vector3::new(size[0], size[1], size[2]) / 2.0;
        Some(std::array::from_fn(|k| {
            let sign = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
            pos + rot * Vector3::new(sign(0) * half.x, sign(1) * half.y, sign(2) * half.z)
        }))
    })
}

fn pose_is_finite(pose: &Pose) -> bool {
    pose.xyz
        .iter()
        .chain(pose.rpy.iter())
        .all(|v| v.is_finite())
}

/// A body under construction: one movable joint (or the base) plus its fixed links.
pub(crate) struct TempBody {
    /// Link at the movable joint (or the root link).
    pub link: usize,
    /// The movable joint creating this body (None for the base).
    pub joint: Option<usize>,
    pub geometry: JointGeometry,
    pub inertia: RigidInertia,
    /// Movable children (indices into the temp body list).
    pub children: Vec<usize>,
}

/// Where a link sits: its body and its pose in that body's frame.
#[derive(Clone, Copy)]
pub(crate) struct Placement {
    pub body: usize,
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

fn link_inertia(link: &urdf_rs::Link) -> Result<RigidInertia, ModelError> {
    let bad = |reason: String| ModelError::BadInertia {
        link: link.name.clone(),
        reason,
    };
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    if !mass.is_finite() || mass < 0.0 {
        return Err(bad(format!(
            "mass {mass} is not a finite non-negative number"
        )));
    }
    if !tensor.iter().all(|v| v.is_finite()) || !pose_is_finite(&inertial.origin) {
        return Err(bad("non-finite inertia or inertial origin".into()));
    }
    if mass == 0.0 {
        if tensor.iter().any(|v| *v != 0.0) {
            return Err(bad("zero mass with a non-zero inertia tensor".into()));
        }
        return Ok(RigidInertia::ZERO);
    }
    if tensor.cholesky().is_none() {
        return Err(bad(format!(
            "inertia tensor [ixx {} ixy {} ixz {} iyy {} iyz {} izz {}] is not positive definite",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        )));
    }
    // A real body's principal moments satisfy the triangle inequality (each at most the sum
    // of the other two: I_z = ∫x²+y² <= ∫(y²+z²) + ∫(x²+z²)); one that breaks it is a typo.
    let moments = tensor.symmetric_eigenvalues();
    let tolerance = 1e-9 * moments.sum();
    if (0..3).any(|k| moments[k] > moments.sum() - moments[k] + tolerance) {
        return Err(bad(format!(
            "inertia tensor [ixx {} ixy {} ixz {} iyy {} iyz {} izz {}] has principal moments \
             {:.6}, {:.6}, {:.6}: one exceeds the sum of the other two, which no body has",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz, moments[0], moments[1], moments[2]
        )));
    }
    let rot = pose_rotation(&inertial.origin);
    Ok(RigidInertia {
        mass,
        com: pose_position(&inertial.origin),
        inertia_com: rot * tensor * rot.transpose(),
    })
}

fn build(text: &str, path: Option<&Path>) -> Result<RobotModel, ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
        path: path.map(Path::to_path_buf),
        message: e.to_string(),
    })?;
    let links = &robot.links;
    let joints = &robot.joints;

    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::Tree {
                reason: format!("link `{}` is defined twice", l.name),
            });
        }
    }

    // Joint types and tree structure.
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    let mut ends: Vec<(usize, usize)> = Vec::with_capacity(joints.len());
    for (ji, j) in joints.iter().enumerate() {
        match j.joint_type {
            JointType::Revolute | JointType::Continuous | JointType::Fixed => {}
            ref other => {
                return Err(ModelError::UnsupportedJointType {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        }
        let find = |name: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| ModelError::UnknownLink {
                    joint: j.name.clone(),
                    link: name.to_string(),
                })
        };
        let parent = find(&j.parent.link)?;
        let child = find(&j.child.link)?;
        if parent == child {
            return Err(ModelError::Tree {
                reason: format!(
                    "joint `{}` connects link `{}` to itself",
                    j.name, j.child.link
                ),
            });
        }
        if let Some(other) = parent_joint[child] {
            return Err(ModelError::Tree {
                reason: format!(
                    "link `{}` is the child of both `{}` and `{}`",
                    j.child.link, joints[other].name, j.name
                ),
            });
        }
        if !pose_is_finite(&j.origin) {
            return Err(ModelError::Tree {
                reason: format!("joint `{}` has a non-finite origin", j.name),
            });
        }
        parent_joint[child] = Some(ji);
        child_joints[parent].push(ji);
        ends.push((parent, child));
    }

    let movable: Vec<&str> = joints
        .iter()
        .filter(|j| j.joint_type != JointType::Fixed)
        .map(|j| j.name.as_str())
        .collect();
    if movable.len() != JOINT_COUNT {
        return Err(ModelError::JointCount {
            found: movable.len(),
            names: movable.iter().map(|s| s.to_string()).collect(),
        });
    }

    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(ModelError::Tree {
                reason: "no root link (the joints form a cycle)".into(),
            });
        }
        many => {
            return Err(ModelError::Tree {
                reason: format!(
                    "{} root links, expected one: {:?}",
                    many.len(),
                    many.iter()
                        .map(|&l| links[l].name.as_str())
                        .collect::<Vec<_>>()
                ),
            });
        }
    };

    // Depth-first walk from the root: place links, create bodies, merge fixed links.
    let mut bodies = vec![TempBody {
        link: root,
        joint: None,
        geometry: JointGeometry::new(Matrix3::identity(), Vector3::zeros(), Vector3::x()),
        inertia: RigidInertia::ZERO,
        children: Vec::new(),
    }];
    let mut placement: Vec<Option<Placement>> = vec![None; links.len()];
    placement[root] = Some(Placement {
        body: 0,
        rot: Matrix3::identity(),
        pos: Vector3::zeros(),
    });
    let mut order = Vec::with_capacity(links.len());
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        order.push(l);
        let Some(here) = placement[l] else { continue };
        for &ji in child_joints[l].iter().rev() {
            let j = &joints[ji];
            let child = ends[ji].1;
            let r_o = pose_rotation(&j.origin);
            let p_o = pose_position(&j.origin);
            // Pose of the joint frame (= child link frame at q = 0) in the current body frame.
            let rot = here.rot * r_o;
            let pos = here.pos + here.rot * p_o;
            if j.joint_type == JointType::Fixed {
                placement[child] = Some(Placement {
                    body: here.body,
                    rot,
                    pos,
                });
            } else {
                let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let n = axis.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(ModelError::BadAxis {
                        joint: j.name.clone(),
                    });
                }
                let id = bodies.len();
                bodies.push(TempBody {
                    link: child,
                    joint: Some(ji),
                    geometry: JointGeometry::new(rot, pos, axis / n),
                    inertia: RigidInertia::ZERO,
                    children: Vec::new(),
                });
                bodies[here.body].children.push(id);
                placement[child] = Some(Placement {
                    body: id,
                    rot: Matrix3::identity(),
                    pos: Vector3::zeros(),
                });
            }
            stack.push(child);
        }
    }
    if order.len() != links.len() {
        let unreachable: Vec<&str> = (0..links.len())
            .filter(|&l| placement[l].is_none())
            .map(|l| links[l].name.as_str())
            .collect();
        return Err(ModelError::Tree {
            reason: format!(
                "links not connected to root `{}`: {unreachable:?}",
                links[root].name
            ),
        });
    }

    // Merge inertias (validating every link).
    for &l in &order {
        let inertia = link_inertia(&links[l])?;
        if let Some(p) = placement[l] {
            let b = &mut bodies[p.body];
            b.inertia = b.inertia.combined(&inertia.transformed(&p.rot, &p.pos));
        }
    }
    for b in &bodies {
        if b.inertia.mass <= 0.0 {
            return Err(ModelError::MissingInertial {
                link: links[b.link].name.clone(),
                joint: b
                    .joint
                    .map_or("(floating base)".to_string(), |j| joints[j].name.clone()),
            });
        }
    }

    let legs = classify_legs(&bodies, joints)?;

    // Canonical arrays.
    let mut order_bodies = [0usize; BODY_COUNT];
    for leg in Leg::ALL {
        let chain = legs[leg.index()];
        for k in 0..3 {
            order_bodies[1 + 3 * leg.index() + k] = chain[k];
        }
    }
    let joint_of = |b: usize| bodies[b].joint.unwrap_or(0);
    let joint_names: [String; JOINT_COUNT] =
        std::array::from_fn(|j| joints[joint_of(order_bodies[j + 1])].name.clone());
    let body_names: [String; BODY_COUNT] =
        std::array::from_fn(|i| links[bodies[order_bodies[i]].link].name.clone());
    let geometry: [JointGeometry; JOINT_COUNT] =
        std::array::from_fn(|j| bodies[order_bodies[j + 1]].geometry);
    let inertias: [RigidInertia; BODY_COUNT] =
        std::array::from_fn(|i| bodies[order_bodies[i]].inertia);
    let limits: [JointLimits; JOINT_COUNT] = std::array::from_fn(|j| {
        let joint = &joints[joint_of(order_bodies[j + 1])];
        let (lower, upper) = if joint.joint_type == JointType::Continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (joint.limit.lower, joint.limit.upper)
        };
        let (damping, friction) = joint
            .dynamics
            .as_ref()
            .map_or((0.0, 0.0), |d| (d.damping, d.friction));
        JointLimits {
            lower,
            upper,
            velocity: joint.limit.velocity,
            effort: joint.limit.effort,
            damping,
            friction,
        }
    });

    let mut foot_names: [String; 4] = Default::default();
    let mut foot_offsets = [Vector3::zeros(); 4];
    let mut foot_radii = [DEFAULT_FOOT_RADIUS; 4];
    for leg in Leg::ALL {
        let foot = find_foot(legs[leg.index()][2], &bodies, links, &order, &placement)?;
        foot_names[leg.index()] = foot.name;
        foot_offsets[leg.index()] = foot.offset;
        foot_radii[leg.index()] = foot.radius;
    }

    // Links merged by fixed joints, with where they sit: a viewer draws them on their body.
    let canonical_body = |temp: usize| order_bodies.iter().position(|&b| b == temp);
    let fixed_links = order
        .iter()
        .filter_map(|&l| {
            let p = placement[l]?;
            (bodies[p.body].link != l).then_some((l, p))
        })
        .filter_map(|(l, p)| {
            Some(FixedLink {
                name: links[l].name.clone(),
                body: BodyId::from_index(canonical_body(p.body)?),
                rotation: p.rot,
                position: p.pos,
            })
        })
        .collect();

    let trunk_corners = box_corners(&links[bodies[order_bodies[0]].link]);
    let total_mass = inertias.iter().map(|i| i.mass).sum();
    let model = RobotModel {
        name: robot.name.clone(),
        joint_names,
        body_names,
        foot_names,
        fixed_links,
        joints: geometry,
        spatial_inertias: inertias.map(|i| i.to_matrix()),
        inertias,
        foot_offsets,
        foot_radii,
        trunk_corners,
        limits,
        armature: [0.0; JOINT_COUNT],
        gravity: GRAVITY,
        total_mass,
    };
    check_leg_axes(&model)?;
    Ok(model)
}

/// How far a joint axis may lean off kennel's convention, rad.
const AXIS_TOLERANCE_RAD: f64 = 0.01;

/// Refuses legs that do not turn as the A1's: in the zero pose, the hip about the trunk's +x,
/// the thigh and the calf about its +y. Start poses, stand-up and swing targets, and joint
/// seeds are written in that convention, so a mirrored axis (`0 -1 0`, with angles and
/// limits negated) is a robot that walks wrongly without a word.
fn check_leg_axes(model: &RobotModel) -> Result<(), ModelError> {
    let poses = model.body_poses_base(&nalgebra::SVector::zeros());
    for j in 0..JOINT_COUNT {
        let expected = if j % 3 == 0 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let axis = poses.rotation(RobotModel::joint_child(j)) * model.joint(j).axis;
        if axis.angle(&expected) > AXIS_TOLERANCE_RAD {
            return Err(ModelError::AxisConvention {
                joint: model.joint_names()[j].to_string(),
                axis: [axis.x, axis.y, axis.z],
                expected: [expected.x, expected.y, expected.z],
            });
        }
    }
    Ok(())
}
