//! Each rejected URDF gives its typed error, and the message names the culprit.

mod common;

use common::{mini_quadruped, repo_path};
use robot_model::{Leg, ModelError, RobotModel};

fn load_err(text: &str) -> ModelError {
    match RobotModel::from_urdf_str(text) {
        Ok(_) => panic!("URDF unexpectedly accepted"),
        Err(e) => e,
    }
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "mutation target `{from}` not found");
    text.replacen(from, to, 1)
}

#[test]
fn baseline_mini_quadruped_loads() {
    let m = RobotModel::from_urdf_str(&mini_quadruped()).expect("valid");
    assert_eq!(m.joint_names()[0], "FR_hip_joint");
    assert_eq!(m.joint_names()[11], "RL_calf_joint");
    assert_eq!(m.foot_radius(Leg::RL), 0.025);
    assert_eq!(m.foot_name(Leg::FL), "FL_foot");
}

#[test]
fn too_few_revolute_joints() {
    let text = replace_once(
        &mini_quadruped(),
        "name=\"RL_calf_joint\" type=\"revolute\"",
        "name=\"RL_calf_joint\" type=\"fixed\"",
    );
    let e = load_err(&text);
    assert!(
        matches!(e, ModelError::JointCount { found: 11, .. }),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("12-revolute") && msg.contains("found 11") && msg.contains("FR_hip_joint"),
        "{msg}"
    );
}

#[test]
fn missing_inertial_on_moving_link() {
    let text = mini_quadruped();
    let start = text.find("<link name=\"FR_thigh\">").expect("link");
    let end = start + text[start..].find("</link>").expect("end");
    let text = format!("{}<link name=\"FR_thigh\">{}", &text[..start], &text[end..]);
    let e = load_err(&text);
    match &e {
        ModelError::MissingInertial { link, joint } => {
            assert_eq!(link, "FR_thigh");
            assert!(joint.contains("FR_thigh_joint"));
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("FR_thigh"), "{e}");
}

#[test]
fn unsupported_joint_types() {
    for kind in ["prismatic", "planar", "floating", "spherical"] {
        let text = replace_once(
            &mini_quadruped(),
            "name=\"FL_calf_joint\" type=\"revolute\"",
            &format!("name=\"FL_calf_joint\" type=\"{kind}\""),
        );
        let e = load_err(&text);
        match &e {
            ModelError::UnsupportedJointType { joint, kind: k } => {
                assert_eq!(joint, "FL_calf_joint");
                assert_eq!(k, kind);
            }
            other => panic!("{kind}: {other:?}"),
        }
        assert!(e.to_string().contains("FL_calf_joint"), "{e}");
    }
}

#[test]
fn floating_joint_from_world_is_rejected() {
    let text = replace_once(
        &mini_quadruped(),
        "<link name=\"trunk\">",
        "<link name=\"world\"/><joint name=\"float_base\" type=\"floating\"><parent link=\"world\"/>\
         <child link=\"trunk\"/></joint><link name=\"trunk\">",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::UnsupportedJointType { joint, .. } if joint == "float_base"),
        "{e:?}"
    );
    assert!(e.to_string().contains("float_base"));
}

#[test]
fn continuous_joints_are_revolute_without_position_limits() {
    let text = replace_once(
        &mini_quadruped(),
        "name=\"RR_thigh_joint\" type=\"revolute\"",
        "name=\"RR_thigh_joint\" type=\"continuous\"",
    );
    let m = RobotModel::from_urdf_str(&text).expect("continuous accepted");
    let j = m.joint_index("RR_thigh_joint").expect("joint");
    assert_eq!(j, 7);
    assert_eq!(m.joint_limits()[j].lower, f64::NEG_INFINITY);
    assert_eq!(m.joint_limits()[j].upper, f64::INFINITY);
}

#[test]
fn leg_in_the_same_quadrant_as_another() {
    // move RL's hip to the right side: two legs in the RR quadrant
    let text = replace_once(
        &mini_quadruped(),
        "<origin xyz=\"-0.18 0.05 0\"/>",
        "<origin xyz=\"-0.18 -0.06 0\"/>",
    );
    let e = load_err(&text);
    match &e {
        ModelError::LegClassification { joint, reason } => {
            assert!(
                joint == "RL_hip_joint" || joint == "RR_hip_joint",
                "{joint}"
            );
            assert!(
                reason.contains("RR_hip_joint") && reason.contains("RL_hip_joint"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("_hip_joint"));
}

#[test]
fn leg_on_the_base_axis_cannot_be_classified() {
    let text = replace_once(
        &mini_quadruped(),
        "<origin xyz=\"0.18 0.05 0\"/>",
        "<origin xyz=\"0.18 0 0\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::LegClassification { joint, .. } if joint == "FL_hip_joint"),
        "{e:?}"
    );
    assert!(e.to_string().contains("FL_hip_joint"), "{e}");
}

#[test]
fn leg_with_wrong_chain_structure() {
    // hang RL's calf from RL's hip: the hip then has two movable children
    let text = replace_once(
        &mini_quadruped(),
        "<parent link=\"RL_thigh\"/><child link=\"RL_calf\"/>",
        "<parent link=\"RL_hip\"/><child link=\"RL_calf\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::LegClassification { joint, .. } if joint == "RL_hip_joint"),
        "{e:?}"
    );
    assert!(e.to_string().contains("RL_hip_joint"));
}

#[test]
fn inertia_not_positive_definite() {
    let text = mini_quadruped();
    let start = text.find("<link name=\"FR_calf\">").expect("link");
    let bad = text[start..].replacen("ixx=\"0.001\"", "ixx=\"-0.001\"", 1);
    let e = load_err(&format!("{}{}", &text[..start], bad));
    match &e {
        ModelError::BadInertia { link, reason } => {
            assert_eq!(link, "FR_calf");
            assert!(reason.contains("positive definite"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("FR_calf"));
}

/// Positive definite, but no body has it: izz above ixx + iyy (a typo in one moment).
#[test]
fn inertia_breaking_the_triangle_inequality() {
    let text = mini_quadruped();
    let start = text.find("<link name=\"FR_calf\">").expect("link");
    let at = |s: &str, what: &str| s.find(what).map(|i| i + what.len());
    let izz = at(&text[start..], "izz=\"").expect("izz") + start;
    let end = izz + text[izz..].find('"').expect("end of izz");
    let bad = format!("{}0.1{}", &text[..izz], &text[end..]);
    let e = load_err(&bad);
    match &e {
        ModelError::BadInertia { link, reason } => {
            assert_eq!(link, "FR_calf");
            assert!(
                reason.contains("exceeds the sum of the other two"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    // A flat plate in the xy plane is a body: izz = ixx + iyy, the bound with equality.
    let plate = format!("{}0.002{}", &text[..izz], &text[end..]);
    assert!(RobotModel::from_urdf_str(&plate).is_ok());
}

/// A mirrored thigh axis walked the robot sideways, and a hip turning about y (the hip's
/// and the thigh's axes swapped) fell, both without a word.
#[test]
fn leg_axes_off_the_convention_are_refused_naming_the_joint() {
    let text = mini_quadruped();
    let thigh = text.find("<joint name=\"FL_thigh_joint\"").expect("joint");
    let mirrored = format!(
        "{}{}",
        &text[..thigh],
        text[thigh..].replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 -1 0\"/>", 1)
    );
    let e = load_err(&mirrored);
    assert!(
        matches!(&e, ModelError::AxisConvention { joint, .. } if joint == "FL_thigh_joint"),
        "{e:?}"
    );
    assert!(e.to_string().contains("negate the joint's limits"), "{e}");
    let hip = text.find("<joint name=\"RR_hip_joint\"").expect("joint");
    let about_y = format!(
        "{}{}",
        &text[..hip],
        text[hip..].replacen("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 1 0\"/>", 1)
    );
    let e = load_err(&about_y);
    assert!(
        matches!(&e, ModelError::AxisConvention { joint, expected, .. }
            if joint == "RR_hip_joint" && *expected == [1.0, 0.0, 0.0]),
        "{e:?}"
    );
}

#[test]
fn bad_inertia_on_a_fixed_link_is_caught_too() {
    let text = replace_once(
        &mini_quadruped(),
        "<link name=\"RR_foot\">",
        "<link name=\"RR_foot\"><inertial><mass value=\"0.05\"/>\
         <inertia ixx=\"0.001\" ixy=\"0.002\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/></inertial>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::BadInertia { link, .. } if link == "RR_foot"),
        "{e:?}"
    );
}

#[test]
fn negative_mass_is_bad_inertia() {
    let text = replace_once(
        &mini_quadruped(),
        "<mass value=\"5\"/>",
        "<mass value=\"-5\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::BadInertia { link, .. } if link == "trunk"),
        "{e:?}"
    );
}

#[test]
fn missing_file_names_the_path() {
    let path = repo_path("robots/no_such_robot.urdf");
    let e = match RobotModel::from_urdf_file(&path) {
        Ok(_) => panic!("loaded a missing file"),
        Err(e) => e,
    };
    assert!(matches!(e, ModelError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("no_such_robot.urdf"), "{e}");
}

#[test]
fn parse_error_names_the_path() {
    let dir = std::env::temp_dir().join(format!("robot_model_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let path = dir.join("broken.urdf");
    std::fs::write(&path, "<robot name=\"x\"><link name=\"a\"></robot>").expect("write");
    let e = match RobotModel::from_urdf_file(&path) {
        Ok(_) => panic!("parsed a broken file"),
        Err(e) => e,
    };
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        matches!(e, ModelError::Parse { path: Some(_), .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("broken.urdf"), "{e}");
    let e = load_err("this is not xml");
    assert!(matches!(e, ModelError::Parse { path: None, .. }), "{e:?}");
}

#[test]
fn joint_to_an_undefined_link() {
    let text = replace_once(
        &mini_quadruped(),
        "<child link=\"FR_foot\"/>",
        "<child link=\"FR_toe\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::UnknownLink { joint, link } if joint == "FR_foot_fixed" && link == "FR_toe"),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("FR_foot_fixed") && msg.contains("FR_toe"),
        "{msg}"
    );
}

#[test]
fn calf_without_foot() {
    let text = replace_once(
        &mini_quadruped(),
        "<parent link=\"RR_calf\"/><child link=\"RR_foot\"/>",
        "<parent link=\"trunk\"/><child link=\"RR_foot\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::MissingFoot { link, .. } if link == "RR_calf"),
        "{e:?}"
    );
    assert!(e.to_string().contains("RR_calf"));
}

#[test]
fn two_roots_are_rejected() {
    let text = replace_once(
        &mini_quadruped(),
        "<link name=\"trunk\">",
        "<link name=\"stray\"/><link name=\"trunk\">",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::Tree { reason } if reason.contains("stray") && reason.contains("trunk")),
        "{e:?}"
    );
}

#[test]
fn zero_axis_is_rejected() {
    let text = replace_once(
        &mini_quadruped(),
        "<axis xyz=\"1 0 0\"/>",
        "<axis xyz=\"0 0 0\"/>",
    );
    let e = load_err(&text);
    assert!(
        matches!(&e, ModelError::BadAxis { joint } if joint.ends_with("_hip_joint")),
        "{e:?}"
    );
}
