//! `kennel dynamics --robot FILE`: the robot model's forward dynamics, inverse dynamics and
//! mass matrix for states read as JSON Lines on stdin, so anyone can check the model against
//! another rigid-body library.
//!
//! Velocities follow MuJoCo's `qvel` convention: base linear velocity in the world frame, base
//! angular velocity in the base frame; accelerations are the time derivatives of exactly those.

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};
use robot_model::{Acceleration, ExternalForces, JOINT_COUNT, RobotModel, RobotState};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointInput {
    q: f64,
    qd: f64,
    tau: f64,
    /// Joint acceleration for the inverse dynamics (default 0).
    #[serde(default)]
    qdd: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateInput {
    base_pos: [f64; 3],
    /// `[w, x, y, z]`, base to world.
    base_quat: [f64; 4],
    base_lin_vel: [f64; 3],
    base_ang_vel: [f64; 3],
    joints: BTreeMap<String, JointInput>,
    /// Base accelerations for the inverse dynamics (default 0).
    #[serde(default)]
    base_lin_acc: [f64; 3],
    #[serde(default)]
    base_ang_acc: [f64; 3],
}

#[derive(Serialize)]
struct InverseDynamics {
    /// World-frame force on the base, N.
    base_force: [f64; 3],
    /// Base-frame moment about the base origin, N m.
    base_torque: [f64; 3],
    joint_torque: BTreeMap<String, f64>,
}

#[derive(Serialize)]
struct Output {
    base_lin_acc: [f64; 3],
    base_ang_acc: [f64; 3],
    joint_acc: BTreeMap<String, f64>,
    /// Generalized forces that produce the input's accelerations (`qdd`, `base_*_acc`; zero
    /// when absent: then gravity, Coriolis and centrifugal terms).
    inverse_dynamics: InverseDynamics,
    /// 18 x 18, rows and columns in `velocity_order`.
    mass_matrix: Vec<Vec<f64>>,
    velocity_order: Vec<String>,
}

pub fn run(robot: &Path) -> Result<()> {
    let model = RobotModel::from_urdf_file(robot)
        .with_context(|| format!("--robot {}", robot.display()))?;
    let names: Vec<String> = model.joint_names().iter().map(|s| s.to_string()).collect();
    let velocity_order: Vec<String> = model
        .velocity_order_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let stdin = std::io::stdin();
    let mut stdout = std::io::stdout().lock();
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let at = format!("stdin line {}", i + 1);
        let input: StateInput = serde_json::from_str(&line).with_context(|| at.clone())?;
        let (state, tau, acc) = to_model(&input, &names).with_context(|| at.clone())?;
        let fwd = model.forward_dynamics(&state, &tau, &ExternalForces::NONE);
        let inv = model.inverse_dynamics(&state, &acc, &ExternalForces::NONE);
        let m = model.mass_matrix(&state);
        let by_name =
            |v: &SVector<f64, JOINT_COUNT>| names.iter().cloned().zip(v.iter().copied()).collect();
        let output = Output {
            base_lin_acc: fwd.base_lin_acc.into(),
            base_ang_acc: fwd.base_ang_acc.into(),
            joint_acc: by_name(&fwd.qdd),
            inverse_dynamics: InverseDynamics {
                base_force: inv.base_force.into(),
                base_torque: inv.base_torque.into(),
                joint_torque: by_name(&inv.tau),
            },
            mass_matrix: (0..m.nrows())
                .map(|r| m.row(r).iter().copied().collect())
                .collect(),
            velocity_order: velocity_order.clone(),
        };
        serde_json::to_writer(&mut stdout, &output)?;
        writeln!(stdout)?;
    }
    Ok(())
}

fn to_model(
    input: &StateInput,
    names: &[String],
) -> Result<(RobotState, SVector<f64, JOINT_COUNT>, Acceleration)> {
    if let Some(unknown) = input.joints.keys().find(|k| !names.contains(k)) {
        bail!(
            "unknown joint \"{unknown}\" (the model's joints: {})",
            names.join(", ")
        );
    }
    let [w, x, y, z] = input.base_quat;
    let norm = (w * w + x * x + y * y + z * z).sqrt();
    if !(norm.is_finite() && (norm - 1.0).abs() < 1e-6) {
        bail!("base_quat has norm {norm}: it must be a unit quaternion [w, x, y, z]");
    }
    let mut state = RobotState {
        base_pos: Vector3::from(input.base_pos),
        base_quat: UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        base_lin_vel: Vector3::from(input.base_lin_vel),
        base_ang_vel: Vector3::from(input.base_ang_vel),
        ..RobotState::default()
    };
    let mut tau = SVector::<f64, JOINT_COUNT>::zeros();
    let mut acc = Acceleration {
        base_lin_acc: Vector3::from(input.base_lin_acc),
        base_ang_acc: Vector3::from(input.base_ang_acc),
        ..Acceleration::default()
    };
    for (j, name) in names.iter().enumerate() {
        let joint = input
            .joints
            .get(name)
            .ok_or_else(|| anyhow!("joint \"{name}\" is missing from \"joints\""))?;
        state.q[j] = joint.q;
        state.qd[j] = joint.qd;
        tau[j] = joint.tau;
        acc.qdd[j] = joint.qdd;
    }
    Ok((state, tau, acc))
}
