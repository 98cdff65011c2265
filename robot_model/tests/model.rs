//! Loading the shipped robots: names, masses, limits, feet; independence from file order and
//! joint names; fixed-link merging.

mod common;

use common::{load, mini_quadruped};
use nalgebra::{Rotation3, SVector, UnitQuaternion, Vector3};
use robot_model::{BodyId, Leg, LegLink, RobotModel, RobotState};

fn some_state() -> RobotState {
    RobotState {
        base_pos: Vector3::new(0.3, -0.2, 0.4),
        base_quat: UnitQuaternion::from_euler_angles(0.3, -0.4, 1.2),
        base_lin_vel: Vector3::new(0.2, -0.5, 0.1),
        base_ang_vel: Vector3::new(-0.7, 0.4, 1.1),
        q: SVector::from_fn(|j, _| [0.1, 0.8, -1.5][j % 3] + 0.05 * j as f64),
        qd: SVector::from_fn(|j, _| (j as f64 - 5.5) * 0.7),
    }
}

fn same_dynamics(a: &RobotModel, b: &RobotModel, tol: f64) {
    let s = some_state();
    let tau = SVector::from_fn(|j, _| (j as f64) - 6.0);
    let none = robot_model::ExternalForces::NONE;
    let da = a.forward_dynamics(&s, &tau, &none).to_vector();
    let db = b.forward_dynamics(&s, &tau, &none).to_vector();
    assert!(
        (da - db).amax() < tol,
        "accelerations differ by {:e}",
        (da - db).amax()
    );
    let ma = a.mass_matrix(&s);
    let mb = b.mass_matrix(&s);
    assert!(
        (ma - mb).amax() < tol,
        "mass matrices differ by {:e}",
        (ma - mb).amax()
    );
    for leg in Leg::ALL {
        assert!((a.foot_position_world(&s, leg) - b.foot_position_world(&s, leg)).amax() < 1e-12);
    }
}

#[test]
#[allow(clippy::approx_constant)] // -1.0472 is the MJCF's hip limit, not a stand-in for π/3
fn a1_masses_names_limits() {
    let m = load("a1");
    assert_eq!(m.name(), "a1");
    assert!((m.total_mass() - 12.453).abs() < 1e-12);
    assert!((m.body_inertia(BodyId::BASE).mass - 4.713).abs() < 1e-12);
    for leg in Leg::ALL {
        let mass = |l| m.body_inertia(BodyId::leg(leg, l)).mass;
        assert!((mass(LegLink::Hip) - 0.696).abs() < 1e-12);
        assert!((mass(LegLink::Thigh) - 1.013).abs() < 1e-12);
        assert!((mass(LegLink::Calf) - 0.226).abs() < 1e-12);
        assert_eq!(m.foot_radius(leg), 0.02);
        assert_eq!(m.foot_name(leg), format!("{}_foot", leg.name()));
        assert_eq!(m.foot_offset(leg), Vector3::new(0.0, 0.0, -0.2));
        assert_eq!(
            m.body_name(BodyId::foot(leg)),
            format!("{}_calf", leg.name())
        );
    }
    let names = m.joint_names();
    let mut expect = Vec::new();
    for leg in ["FR", "FL", "RR", "RL"] {
        for part in ["hip", "thigh", "calf"] {
            expect.push(format!("{leg}_{part}_joint"));
        }
    }
    assert_eq!(names.to_vec(), expect);
    let v = m.velocity_order_names();
    assert_eq!(
        &v[..6],
        &[
            "base_lin_x",
            "base_lin_y",
            "base_lin_z",
            "base_ang_x",
            "base_ang_y",
            "base_ang_z"
        ]
    );
    assert_eq!(v[6], "FR_hip_joint");
    for (j, l) in m.joint_limits().iter().enumerate() {
        assert_eq!(l.effort, 33.5);
        assert_eq!(l.friction, 0.2);
        let (lo, hi, damping, vel) = [
            (-0.802851, 0.802851, 1.0, 52.4),
            (-1.0472, 4.18879, 2.0, 28.6),
            (-2.69653, -0.916298, 2.0, 28.6),
        ][j % 3];
        assert_eq!(
            (l.lower, l.upper, l.damping, l.velocity),
            (lo, hi, damping, vel),
            "joint {j}"
        );
    }
    // the hips sit where the MJCF puts them
    let hips = m.body_poses_base(&SVector::zeros());
    assert!(
        (hips.position(BodyId::leg(Leg::RL, LegLink::Hip)) - Vector3::new(-0.183, 0.047, 0.0))
            .norm()
            < 1e-12
    );
}

#[test]
fn paper_b_masses() {
    let m = load("paper-b");
    assert!((m.total_mass() - 16.44).abs() < 1e-12);
    assert!((m.body_inertia(BodyId::BASE).mass - 14.668).abs() < 1e-12);
    for leg in Leg::ALL {
        let leg_mass: f64 = LegLink::ALL
            .iter()
            .map(|&l| m.body_inertia(BodyId::leg(leg, l)).mass)
            .sum();
        assert!((leg_mass - 0.443).abs() < 1e-12);
        // calf 0.100 + foot 0.020 merged
        assert!((m.body_inertia(BodyId::foot(leg)).mass - 0.12).abs() < 1e-12);
        let foot = m.foot_position_base(&SVector::zeros(), leg);
        assert!((foot.z + 0.36).abs() < 1e-12);
    }
}

/// Reverses the order of the top-level elements of a URDF.
fn reversed_elements(text: &str) -> String {
    let body_start = text.find("<robot").expect("robot");
    let open_end = body_start + text[body_start..].find('>').expect(">") + 1;
    let close = text.rfind("</robot>").expect("</robot>");
    let inner = &text[open_end..close];
    let mut elements = Vec::new();
    let mut rest = inner;
    while let Some(start) = rest
        .find("<link")
        .into_iter()
        .chain(rest.find("<joint"))
        .min()
    {
        let tag = if rest[start..].starts_with("<link") {
            "link"
        } else {
            "joint"
        };
        let after = &rest[start..];
        let self_closing = after.find("/>").expect("/>");
        let first_gt = after.find('>').expect(">");
        let len = if first_gt == self_closing + 1 {
            first_gt + 1
        } else {
            let close_tag = format!("</{tag}>");
            after.find(&close_tag).expect("close") + close_tag.len()
        };
        elements.push(after[..len].to_string());
        rest = &after[len..];
    }
    elements.reverse();
    format!("{}\n{}\n</robot>\n", &text[..open_end], elements.join("\n"))
}

#[test]
fn file_order_does_not_matter() {
    let path = common::repo_path("robots/a1.urdf");
    let text = std::fs::read_to_string(path).expect("a1.urdf");
    let a = RobotModel::from_urdf_str(&text).expect("a1");
    let b = RobotModel::from_urdf_str(&reversed_elements(&text)).expect("reversed a1");
    assert_eq!(a.joint_names(), b.joint_names());
    same_dynamics(&a, &b, 1e-12);
}

#[test]
fn legs_are_found_by_geometry_not_names() {
    // Rename every joint and link so that names carry no leg information.
    let mut text = mini_quadruped();
    let mut k = 0;
    for leg in ["FR", "FL", "RR", "RL"] {
        for part in ["hip", "thigh", "calf", "foot"] {
            text = text.replace(&format!("\"{leg}_{part}_joint\""), &format!("\"j{k}\""));
            text = text.replace(&format!("\"{leg}_{part}\""), &format!("\"link{k}\""));
            k += 1;
        }
        text = text.replace(&format!("\"{leg}_foot_fixed\""), &format!("\"fix{k}\""));
    }
    let m = RobotModel::from_urdf_str(&text).expect("renamed");
    // FR was renamed first (j0, j1, j2), FL next (j4..), RR (j8..), RL (j12..)
    assert_eq!(
        m.joint_names(),
        [
            "j0", "j1", "j2", "j4", "j5", "j6", "j8", "j9", "j10", "j12", "j13", "j14"
        ]
    );
    // feet are the calves' fixed children even without "foot" in their names
    assert_eq!(m.foot_name(Leg::RL), "link15");
    let orig = RobotModel::from_urdf_str(&mini_quadruped()).expect("mini");
    same_dynamics(&orig, &m, 1e-12);
}

#[test]
fn massless_fixed_link_with_rotation_between_base_and_hip() {
    // trunk -> (fixed, rotated) mount -> FR hip joint, with the hip origin re-expressed in the
    // mount frame: same robot.
    let path = common::repo_path("robots/a1.urdf");
    let text = std::fs::read_to_string(path).expect("a1.urdf");
    let r_m = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
    let p_m = Vector3::new(0.1, -0.02, 0.01);
    let p_h = r_m.inverse() * (Vector3::new(0.183, -0.047, 0.0) - p_m);
    let (r, p, y) = r_m.inverse().euler_angles();
    let mount = format!(
        "<link name=\"FR_mount\"/><joint name=\"FR_mount_fixed\" type=\"fixed\">\
         <origin xyz=\"{} {} {}\" rpy=\"0.3 -0.2 0.5\"/><parent link=\"trunk\"/><child link=\"FR_mount\"/></joint>\n",
        p_m.x, p_m.y, p_m.z
    );
    let old = "<origin xyz=\"0.183 -0.047 0\" rpy=\"0 0 0\"/>\n    <parent link=\"trunk\"/>";
    assert!(text.contains(old));
    let new = format!(
        "<origin xyz=\"{:.17} {:.17} {:.17}\" rpy=\"{r:.17} {p:.17} {y:.17}\"/>\n    <parent link=\"FR_mount\"/>",
        p_h.x, p_h.y, p_h.z
    );
    let moved = text.replacen(old, &new, 1).replacen(
        "<robot name=\"a1\">",
        &format!("<robot name=\"a1\">\n{mount}"),
        1,
    );
    let a = RobotModel::from_urdf_str(&text).expect("a1");
    let b = RobotModel::from_urdf_str(&moved).expect("a1 with mount");
    same_dynamics(&a, &b, 1e-10);
}

#[test]
fn fixed_link_mass_is_merged_into_the_parent() {
    let text = mini_quadruped().replacen(
        "<link name=\"trunk\">",
        "<link name=\"battery\"><inertial><origin xyz=\"0.05 0 0\" rpy=\"0 0 0.4\"/><mass value=\"1\"/>\
         <inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.002\" iyz=\"0\" izz=\"0.003\"/></inertial></link>\
         <joint name=\"battery_fixed\" type=\"fixed\"><origin xyz=\"0.05 0 -0.02\"/>\
         <parent link=\"trunk\"/><child link=\"battery\"/></joint><link name=\"trunk\">",
        1,
    );
    let m = RobotModel::from_urdf_str(&text).expect("with battery");
    let base = m.body_inertia(BodyId::BASE);
    assert!((base.mass - 6.0).abs() < 1e-12);
    // battery COM at (0.1, 0, -0.02), trunk COM at the origin
    let com = Vector3::new(0.1, 0.0, -0.02) / 6.0;
    assert!((base.com - com).norm() < 1e-15);
    // inertia about the merged COM: trunk diag + battery (rotated about z by 0.4) + parallel axes
    let rz = Rotation3::from_euler_angles(0.0, 0.0, 0.4).into_inner();
    let ib =
        rz * nalgebra::Matrix3::from_diagonal(&Vector3::new(0.001, 0.002, 0.003)) * rz.transpose();
    let shift = |m: f64, d: Vector3<f64>| {
        (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
    };
    let expect = nalgebra::Matrix3::from_diagonal(&Vector3::new(0.02, 0.05, 0.06))
        + shift(5.0, -com)
        + ib
        + shift(1.0, Vector3::new(0.1, 0.0, -0.02) - com);
    assert!((base.inertia_com - expect).amax() < 1e-15);
    assert!((m.total_mass() - (5.0 + 4.0 * 1.9 + 1.0)).abs() < 1e-12);
}

#[test]
fn split_calf_matches_the_mjcf_merged_calf() {
    // Unitree's URDF has calf 0.166 kg + foot 0.06 kg on a fixed link; the MJCF (our a1.urdf)
    // has them merged and rounded to 6 digits.
    let path = common::repo_path("robots/a1.urdf");
    let text = std::fs::read_to_string(path).expect("a1.urdf");
    let mut split = text.clone();
    for leg in ["FR", "FL", "RR", "RL"] {
        let start = split
            .find(&format!("<link name=\"{leg}_calf\">"))
            .expect("calf");
        let end = start + split[start..].find("</link>").expect("end");
        split.replace_range(
            start..end,
            &format!(
                "<link name=\"{leg}_calf\"><inertial><origin xyz=\"0.006435 0.0 -0.107388\"/><mass value=\"0.166\"/>\
                 <inertia ixx=\"0.002997972\" ixy=\"0.0\" ixz=\"-0.000141163\" iyy=\"0.003014022\" iyz=\"0.0\" izz=\"3.2426e-05\"/></inertial>"
            ),
        );
        let foot = format!("<link name=\"{leg}_foot\">");
        split = split.replacen(
            &foot,
            &format!("{foot}<inertial><mass value=\"0.06\"/><inertia ixx=\"9.6e-06\" ixy=\"0\" ixz=\"0\" iyy=\"9.6e-06\" iyz=\"0\" izz=\"9.6e-06\"/></inertial>"),
            1,
        );
    }
    let a = RobotModel::from_urdf_str(&text).expect("a1");
    let b = RobotModel::from_urdf_str(&split).expect("split a1");
    for leg in Leg::ALL {
        let (ia, ib) = (
            a.body_inertia(BodyId::foot(leg)),
            b.body_inertia(BodyId::foot(leg)),
        );
        assert!((ia.mass - ib.mass).abs() < 1e-12);
        assert!(
            (ia.com - ib.com).amax() < 1e-6,
            "{:?} vs {:?}",
            ia.com,
            ib.com
        );
        assert!((ia.inertia_com - ib.inertia_com).amax() < 1e-8);
    }
}

#[test]
fn the_trunk_box_gives_eight_corners_in_the_base_frame() {
    for (robot, half) in [
        ("a1", [0.125, 0.04, 0.057]),
        ("paper-b", [0.2725, 0.1575, 0.06]),
    ] {
        let m = robot_model::load_robot(robot).expect("shipped robot");
        let corners = m.trunk_corners().expect("a trunk box");
        for axis in 0..3 {
            let (lo, hi) = corners
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| {
                    (l.min(c[axis]), h.max(c[axis]))
                });
            assert!(
                (hi - half[axis]).abs() < 1e-12 && (lo + half[axis]).abs() < 1e-12,
                "{robot}"
            );
        }
        // All eight are distinct.
        for (i, a) in corners.iter().enumerate() {
            assert!(
                corners[i + 1..].iter().all(|b| (a - b).norm() > 1e-6),
                "{robot}"
            );
        }
    }
    // The mini quadruped's trunk has no collision box: no corners (feet-only contact).
    let m = RobotModel::from_urdf_str(&mini_quadruped()).expect("mini quadruped");
    assert!(m.trunk_corners().is_none());
}

/// The shipped URDFs draw the robot in a viewer: every link has a `<visual>` (the trunk's
/// box, each hip's, and a cylinder along each thigh and calf from its joint to the next, the
/// foot's sphere), and the visuals change nothing the model reads.
#[test]
fn the_shipped_robots_have_a_visual_for_every_link_and_it_changes_no_dynamics() {
    for (robot, text) in robot_model::SHIPPED_URDFS {
        let urdf = urdf_rs::read_from_string(text).expect("shipped URDF");
        let link = |name: &str| {
            urdf.links
                .iter()
                .find(|l| l.name == name)
                .unwrap_or_else(|| panic!("{robot}: no link {name}"))
        };
        let child_joint = |parent: &str| {
            urdf.joints
                .iter()
                .find(|j| j.parent.link == parent)
                .unwrap_or_else(|| panic!("{robot}: nothing hangs from {parent}"))
        };
        // urdf-rs geometries have no `PartialEq`; their Debug text names shape and size.
        let shape = |g: Option<&urdf_rs::Geometry>| format!("{g:?}");
        let trunk = link("trunk");
        assert_eq!(
            shape(trunk.visual.first().map(|v| &v.geometry)),
            shape(trunk.collision.first().map(|c| &c.geometry)),
            "{robot}: the trunk is drawn as its collision box"
        );
        for leg in ["FR", "FL", "RR", "RL"] {
            assert!(
                !link(&format!("{leg}_hip")).visual.is_empty(),
                "{robot} {leg}_hip"
            );
            for part in ["thigh", "calf"] {
                let name = format!("{leg}_{part}");
                let visual = link(&name)
                    .visual
                    .first()
                    .unwrap_or_else(|| panic!("{robot}: {name} has no visual"));
                let urdf_rs::Geometry::Cylinder { length, .. } = visual.geometry else {
                    panic!("{robot}: {name} is not drawn as a cylinder");
                };
                // From this link's joint (its origin) to the next one, centred between them.
                let end = Vector3::from(child_joint(&name).origin.xyz.0);
                let centre = Vector3::from(visual.origin.xyz.0);
                let [r, p, y] = visual.origin.rpy.0;
                let axis = Rotation3::from_euler_angles(r, p, y) * Vector3::z();
                assert!((length - end.norm()).abs() < 1e-12, "{robot} {name}");
                assert!((centre - end / 2.0).norm() < 1e-12, "{robot} {name}");
                assert!(axis.cross(&end).norm() < 1e-12, "{robot} {name} axis");
            }
            let foot = link(&format!("{leg}_foot"));
            assert_eq!(
                shape(foot.visual.first().map(|v| &v.geometry)),
                shape(foot.collision.first().map(|c| &c.geometry)),
                "{robot}: the foot is drawn as its contact sphere"
            );
        }
        // Without its visuals the robot is the same model, bit for bit.
        let stripped = without_visuals(text);
        assert!(!stripped.contains("<visual"), "{robot}");
        let with = RobotModel::from_urdf_str(text).expect("shipped");
        let without = RobotModel::from_urdf_str(&stripped).expect("stripped");
        same_dynamics(&with, &without, f64::MIN_POSITIVE);
        assert_eq!(with.trunk_corners(), without.trunk_corners(), "{robot}");
    }
}

/// The URDF text with every `<visual>...</visual>` element removed.
fn without_visuals(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("<visual>") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("</visual>").expect("a closed <visual>");
        rest = &rest[start + end + "</visual>".len()..];
    }
    out + rest
}
