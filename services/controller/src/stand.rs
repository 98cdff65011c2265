//! Joint PD stand: ramps the joint targets from the pose measured at the first tick to the
//! standing pose over `ramp_s`, then holds it. Acts on joint encoders only.

use serde::Deserialize;
use shared_types::{JOINTS, JointCommand, SensorSample};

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
    pub fn new(params: StandParams) -> Self {
        Self {
            params,
            start_pose: None,
            start_time: 0.0,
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

    #[test]
    fn ramps_from_the_measured_pose_to_the_stand_pose() {
        let mut stand = Stand::new(StandParams::default());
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
