//! Joint PD stand: ramps the joint targets from the pose measured at the first tick to the
//! standing pose over `ramp_s`, then holds it. Acts on joint encoders only.

use crate::error::ControllerError;
use crate::param_check;
use robot_model::RobotModel;
use serde::Deserialize;
use shared_types::{ControllerDiagnostics, JOINTS, JointCommand, LEGS, SensorSample};

/// Parameters of the stand controller (graph `params`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandParams {
    /// Standing pose per leg: hip, thigh, calf, rad.
    #[serde(default = "default_pose")]
    pub pose: [f64; 3],
    /// Position gains per joint of a leg, N m / rad.
    #[serde(default = "default_kp")]
    pub kp: [f64; 3],
    /// Velocity gains per joint of a leg, N m s / rad.
    #[serde(default = "default_kd")]
    pub kd: [f64; 3],
    /// Time to move from the initial pose to the standing pose, s.
    #[serde(default = "default_ramp")]
    pub ramp_s: f64,
}

// A1 stand (thigh 0.8, calf -1.6 puts the trunk about 0.28 m above the feet) and unitree_guide's
// simulated FixedStand gains.
fn default_pose() -> [f64; 3] {
    [0.0, 0.8, -1.6]
}
fn default_kp() -> [f64; 3] {
    [180.0, 180.0, 300.0]
}
fn default_kd() -> [f64; 3] {
    [8.0, 8.0, 15.0]
}
fn default_ramp() -> f64 {
    0.5
}

impl Default for StandParams {
    fn default() -> Self {
        Self {
            pose: default_pose(),
            kp: default_kp(),
            kd: default_kd(),
            ramp_s: default_ramp(),
        }
    }
}

/// The stand controller's state.
pub struct Stand {
    params: StandParams,
    start_pose: Option<[f64; JOINTS]>,
    start_time: f64,
}

impl Stand {
    /// A stand for `model`: every value finite, gains and ramp time >= 0, and the pose within
    /// each joint's range (a target past a joint stop pushes the leg into it, and the robot
    /// falls).
    pub fn new(params: StandParams, model: &RobotModel) -> Result<Self, ControllerError> {
        param_check::finite(&[
            ("pose", &params.pose),
            ("kp", &params.kp),
            ("kd", &params.kd),
            ("ramp_s", &[params.ramp_s]),
        ])?;
        param_check::non_negative(&[
            ("kp", &params.kp),
            ("kd", &params.kd),
            ("ramp_s", &[params.ramp_s]),
        ])?;
        let names = model.joint_names();
        for (j, limits) in model.joint_limits().iter().enumerate() {
            let q = params.pose[j % 3];
            if !(limits.lower..=limits.upper).contains(&q) {
                return Err(ControllerError::Param {
                    field: "pose",
                    reason: format!(
                        "{q} rad is outside joint {}'s range {} .. {} rad",
                        names[j], limits.lower, limits.upper
                    ),
                });
            }
        }
        Ok(Self {
            params,
            start_pose: None,
            start_time: 0.0,
        })
    }

    /// What a stand reports of itself: standing on all four feet, with no gait (a step
    /// period of 0), so a walking controller that takes over stands up on its own feet.
    pub fn diagnostics(instance: u64) -> ControllerDiagnostics {
        ControllerDiagnostics {
            controller_instance: instance,
            stance: [1; LEGS],
            step_period: 0.0,
            ..ControllerDiagnostics::default()
        }
    }

    /// The command for time `t` given the newest sensor sample.
    pub fn command(&mut self, t: f64, sensor: &SensorSample, instance: u64) -> JointCommand {
        let start = *self.start_pose.get_or_insert_with(|| {
            self.start_time = t;
            sensor.joint_position
        });
        let alpha = if self.params.ramp_s > 0.0 {
            ((t - self.start_time) / self.params.ramp_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let mut command = JointCommand {
            controller_instance: instance,
            ..JointCommand::default()
        };
        for (j, q0) in start.iter().enumerate() {
            let target = self.params.pose[j % 3];
            command.q_des[j] = q0 + alpha * (target - q0);
            command.kp[j] = self.params.kp[j % 3];
            command.kd[j] = self.params.kd[j % 3];
        }
        command
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a1() -> RobotModel {
        robot_model::load_robot_param("a1").expect("the shipped A1")
    }

    #[test]
    fn a_stand_that_cannot_hold_the_robot_is_refused_naming_the_field() {
        let refused = |params: StandParams| match Stand::new(params, &a1()) {
            Err(ControllerError::Param { field, reason }) => format!("{field}: {reason}"),
            other => panic!("accepted: {:?}", other.map(|_| ())),
        };
        let with = |f: fn(&mut StandParams)| {
            let mut p = StandParams::default();
            f(&mut p);
            p
        };
        assert!(refused(with(|p| p.kp = [-1.0, 180.0, 300.0])).starts_with("kp: -1"));
        assert!(refused(with(|p| p.kd[2] = f64::NAN)).starts_with("kd: NaN"));
        assert!(refused(with(|p| p.ramp_s = -5.0)).starts_with("ramp_s: -5"));
        assert!(refused(with(|p| p.ramp_s = f64::INFINITY)).starts_with("ramp_s: inf"));
        let pose = refused(with(|p| p.pose = [0.0, 5.0, 1.0]));
        assert!(pose.starts_with("pose: 5 rad is outside joint"), "{pose}");
    }

    #[test]
    fn ramps_from_the_measured_pose_to_the_stand_pose() {
        let mut stand = Stand::new(StandParams::default(), &a1()).expect("the default stand");
        let sensor = SensorSample::default();
        let first = stand.command(1.0, &sensor, 7);
        assert_eq!(first.q_des[1], 0.0);
        assert_eq!(first.controller_instance, 7);
        let half = stand.command(1.25, &sensor, 7);
        assert!((half.q_des[1] - 0.4).abs() < 1e-12);
        let done = stand.command(3.0, &sensor, 7);
        assert_eq!(done.q_des[2], -1.6);
        assert_eq!(done.kp[2], 300.0);
    }
}
