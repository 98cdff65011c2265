//! Shared helpers of the integration tests: model loading and the Pinocchio reference files.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::PathBuf;

use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};
use robot_model::{Acceleration, BodyId, ExternalForces, Leg, RobotModel, RobotState};
use serde_json::Value;

pub fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

pub fn load(robot: &str) -> RobotModel {
    let path = repo_path(&format!("robots/{robot}.urdf"));
    match RobotModel::from_urdf_file(&path) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

pub fn reference(name: &str) -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

pub fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(f(&v[0]), f(&v[1]), f(&v[2]))
}

/// A per-joint field (by URDF name) in canonical order.
pub fn by_name(model: &RobotModel, obj: &Value, field: Option<&str>) -> SVector<f64, 12> {
    SVector::from_fn(|j, _| {
        let name = model.joint_names()[j];
        let entry = &obj[name];
        assert!(!entry.is_null(), "joint {name} missing in reference");
        match field {
            Some(fl) => f(&entry[fl]),
            None => f(entry),
        }
    })
}

pub fn state(model: &RobotModel, s: &Value) -> RobotState {
    let q = &s["base_quat"];
    RobotState {
        base_pos: vec3(&s["base_pos"]),
        base_quat: UnitQuaternion::from_quaternion(Quaternion::new(
            f(&q[0]),
            f(&q[1]),
            f(&q[2]),
            f(&q[3]),
        )),
        base_lin_vel: vec3(&s["base_lin_vel"]),
        base_ang_vel: vec3(&s["base_ang_vel"]),
        q: by_name(model, &s["joints"], Some("q")),
        qd: by_name(model, &s["joints"], Some("qd")),
    }
}

pub fn tau(model: &RobotModel, s: &Value) -> SVector<f64, 12> {
    by_name(model, &s["joints"], Some("tau"))
}

pub fn acceleration(model: &RobotModel, a: &Value) -> Acceleration {
    Acceleration {
        base_lin_acc: vec3(&a["base_lin_acc"]),
        base_ang_acc: vec3(&a["base_ang_acc"]),
        qdd: by_name(model, &a["joint_acc"], None),
    }
}

pub fn external(s: &Value) -> ExternalForces {
    let mut ext = ExternalForces::NONE;
    for e in s["external_forces"].as_array().expect("external_forces") {
        let leg = match e["leg"].as_str() {
            Some("FR") => Leg::FR,
            Some("FL") => Leg::FL,
            Some("RR") => Leg::RR,
            Some("RL") => Leg::RL,
            other => panic!("bad leg {other:?}"),
        };
        ext.add_point_force(
            BodyId::foot(leg),
            vec3(&e["force_world"]),
            vec3(&e["point_world"]),
        );
    }
    ext
}

pub fn leg_of(name: &str) -> Leg {
    match name {
        "FR" => Leg::FR,
        "FL" => Leg::FL,
        "RR" => Leg::RR,
        "RL" => Leg::RL,
        other => panic!("bad leg {other}"),
    }
}

/// Largest |a - b| / max(1, |b|) over paired values.
pub fn max_rel_err(a: impl IntoIterator<Item = f64>, b: impl IntoIterator<Item = f64>) -> f64 {
    a.into_iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// A minimal valid quadruped URDF (A1-like geometry, simple inertias), for mutation tests.
/// Links come before joints, legs in FL, RR, FR, RL order on purpose.
pub fn mini_quadruped() -> String {
    let inertial = |m: f64, z: f64| {
        format!(
            "<inertial><origin xyz=\"0 0 {z}\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.0005\"/></inertial>"
        )
    };
    let mut links = String::from(
        "<link name=\"trunk\"><inertial><mass value=\"5\"/>\
         <inertia ixx=\"0.02\" ixy=\"0\" ixz=\"0\" iyy=\"0.05\" iyz=\"0\" izz=\"0.06\"/></inertial></link>\n",
    );
    let mut joints = String::new();
    for leg in ["FL", "RR", "FR", "RL"] {
        let sx = if leg.starts_with('F') { 1.0 } else { -1.0 };
        let sy = if leg.ends_with('L') { 1.0 } else { -1.0 };
        links += &format!("<link name=\"{leg}_hip\">{}</link>\n", inertial(0.7, 0.0));
        links += &format!(
            "<link name=\"{leg}_thigh\">{}</link>\n",
            inertial(1.0, -0.03)
        );
        links += &format!("<link name=\"{leg}_calf\">{}</link>\n", inertial(0.2, -0.1));
        links += &format!(
            "<link name=\"{leg}_foot\"><collision><geometry><sphere radius=\"0.025\"/></geometry></collision></link>\n"
        );
        let joint = |name: &str, parent: &str, child: &str, xyz: String, axis: &str| {
            format!(
                "<joint name=\"{leg}_{name}_joint\" type=\"revolute\"><origin xyz=\"{xyz}\"/>\
                 <parent link=\"{leg}_{parent}\"/><child link=\"{leg}_{child}\"/><axis xyz=\"{axis}\"/>\
                 <limit lower=\"-1\" upper=\"1\" effort=\"30\" velocity=\"20\"/>\
                 <dynamics damping=\"0.5\" friction=\"0.1\"/></joint>\n"
            )
        };
        joints += &joint(
            "hip",
            "TRUNK",
            "hip",
            format!("{} {} 0", 0.18 * sx, 0.05 * sy),
            "1 0 0",
        )
        .replace(&format!("{leg}_TRUNK"), "trunk");
        joints += &joint(
            "thigh",
            "hip",
            "thigh",
            format!("0 {} 0", 0.08 * sy),
            "0 1 0",
        );
        joints += &joint("calf", "thigh", "calf", "0 0 -0.2".into(), "0 1 0");
        joints += &format!(
            "<joint name=\"{leg}_foot_fixed\" type=\"fixed\"><origin xyz=\"0 0 -0.2\"/>\
             <parent link=\"{leg}_calf\"/><child link=\"{leg}_foot\"/></joint>\n"
        );
    }
    format!("<?xml version=\"1.0\"?>\n<robot name=\"mini\">\n{links}{joints}</robot>\n")
}
