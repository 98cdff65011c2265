//! Parameters of the `vmc` variant (`[node.params.vmc]`). Defaults are unitree_guide's A1
//! trotting values (docs/papers-controller.md gives the source of each).

use serde::Deserialize;

use crate::error::ControllerError;
use crate::param_check;
use crate::qp::QpParams;
use crate::stepping::StepGains;
use crate::terrain_adapt::TerrainAdaptParams;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VmcParams {
    /// Gait period, s.
    pub gait_period: f64,
    /// Stance fraction of the period.
    pub duty_factor: f64,
    /// Per-leg phase offsets (FR, FL, RR, RL); the default is a trot.
    pub phase_offset: [f64; 4],
    /// Commanded body velocity (forward, left) in the heading frame, m/s.
    pub velocity: [f64; 2],
    /// Commanded yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Rate at which the velocity command ramps to `velocity`, m/s^2.
    pub max_accel: f64,
    /// Balance on four feet this long before the gait starts, s.
    pub stand_time: f64,
    /// Base height above the mean stance-foot height, m; `None`: as measured at the first tick.
    pub body_height: Option<f64>,
    /// VMC position / velocity gains (x, y, z), 1/s^2 and 1/s.
    pub kp_pos: [f64; 3],
    pub kd_pos: [f64; 3],
    /// VMC orientation / angular-rate gains (x, y, z).
    pub kp_ori: [f64; 3],
    pub kd_ori: [f64; 3],
    /// Saturation of the desired linear (m/s^2) and angular (rad/s^2) accelerations.
    pub acc_limit: [f64; 3],
    pub ang_acc_limit: [f64; 3],
    /// Clamp of the horizontal position error, m.
    pub pos_error_limit: f64,
    /// Mass, kg; `None`: the URDF's total mass.
    pub mass: Option<f64>,
    /// Body inertia diagonal, kg m^2; `None`: the URDF's composite inertia at the first tick.
    pub inertia: Option<[f64; 3]>,
    pub qp: QpParams,
    /// Swing lift height z_h, m.
    pub swing_height: f64,
    /// Cartesian swing PD gains (x, y, z).
    pub swing_kp: [f64; 3],
    pub swing_kd: [f64; 3],
    /// Foothold velocity-error gain K (x, y), s.
    pub foothold_gain: [f64; 2],
    /// Joint PD of a swing leg towards the IK of the swing point.
    pub swing_joint_kp: f64,
    pub swing_joint_kd: f64,
    /// Joint damping of a stance leg.
    pub stance_joint_kd: f64,
    /// Fraction of the fitted ground's roll and pitch the trunk follows (0: level).
    pub slope_follow: [f64; 2],
    /// Time constant of the ground-plane slope filter, s.
    pub ground_time_constant: f64,
    /// Bounds of paper A's terrain adaptation (`terrain-vmc` only).
    pub terrain: TerrainAdaptParams,
    /// Joint angles (hip, thigh, calf) of the standing pose, rad: the nominal feet of a swap's
    /// controller taking over a walking robot (a fresh start measures them instead).
    pub stand_pose: [f64; 3],
}

impl Default for VmcParams {
    fn default() -> Self {
        Self {
            gait_period: 0.45,
            duty_factor: 0.5,
            phase_offset: [0.0, 0.5, 0.5, 0.0],
            velocity: [0.4, 0.0],
            yaw_rate: 0.0,
            max_accel: 0.5,
            stand_time: 0.5,
            body_height: None,
            kp_pos: [20.0, 20.0, 100.0],
            kd_pos: [20.0, 20.0, 20.0],
            kp_ori: [400.0, 400.0, 400.0],
            kd_ori: [50.0, 50.0, 50.0],
            acc_limit: [3.0, 3.0, 5.0],
            ang_acc_limit: [40.0, 40.0, 10.0],
            pos_error_limit: 0.05,
            mass: None,
            inertia: None,
            qp: QpParams::default(),
            swing_height: 0.08,
            swing_kp: [400.0, 400.0, 400.0],
            swing_kd: [10.0, 10.0, 10.0],
            foothold_gain: [0.005, 0.005],
            swing_joint_kp: 3.0,
            swing_joint_kd: 2.0,
            stance_joint_kd: 0.8,
            slope_follow: [0.5, 0.5],
            ground_time_constant: 0.2,
            terrain: TerrainAdaptParams::default(),
            stand_pose: [0.0, 0.8, -1.6],
        }
    }
}

impl VmcParams {
    /// The legs' gains, as [`crate::stepping`] takes them.
    pub fn step_gains(&self) -> StepGains {
        StepGains {
            foothold_gain: self.foothold_gain,
            swing_height: self.swing_height,
            swing_joint_kp: self.swing_joint_kp,
            swing_joint_kd: self.swing_joint_kd,
            stance_joint_kd: self.stance_joint_kd,
        }
    }

    pub fn validate(&self) -> Result<(), ControllerError> {
        self.qp.validate()?;
        self.terrain.validate()?;
        param_check::finite(&[
            ("velocity", &self.velocity),
            ("yaw_rate", &[self.yaw_rate]),
            ("foothold_gain", &self.foothold_gain),
            ("phase_offset", &self.phase_offset),
            ("stand_pose", &self.stand_pose),
            ("slope_follow", &self.slope_follow),
        ])?;
        param_check::walk(self.velocity, self.yaw_rate)?;
        param_check::walk_period(self.gait_period)?;
        param_check::walk_duty(self.duty_factor)?;
        // Magnitudes: the limits are used as clamp(-x, x), the gains as springs and dampers.
        param_check::non_negative(&[
            ("acc_limit", &self.acc_limit),
            ("ang_acc_limit", &self.ang_acc_limit),
            ("pos_error_limit", &[self.pos_error_limit]),
            ("swing_joint_kp", &[self.swing_joint_kp]),
            ("swing_joint_kd", &[self.swing_joint_kd]),
            ("stance_joint_kd", &[self.stance_joint_kd]),
        ])?;
        param_check::finite_non_negative(&[
            ("stand_time", &[self.stand_time]),
            ("kp_pos", &self.kp_pos),
            ("kd_pos", &self.kd_pos),
            ("kp_ori", &self.kp_ori),
            ("kd_ori", &self.kd_ori),
            ("swing_kp", &self.swing_kp),
            ("swing_kd", &self.swing_kd),
            ("swing_height", &[self.swing_height]),
        ])?;
        // A walk that cannot speed up never leaves the stand.
        param_check::positive(&[
            ("ground_time_constant", &[self.ground_time_constant]),
            ("max_accel", &[self.max_accel]),
        ])?;
        param_check::positive_if_given(&[
            (
                "body_height",
                self.body_height.as_ref().map(std::slice::from_ref),
            ),
            ("mass", self.mass.as_ref().map(std::slice::from_ref)),
            ("inertia", self.inertia.as_ref().map(|i| &i[..])),
        ])?;
        if self.slope_follow.iter().any(|f| !(0.0..=1.0).contains(f)) {
            return Err(ControllerError::Param {
                field: "slope_follow",
                reason: format!("{:?} must be in [0, 1]", self.slope_follow),
            });
        }
        Ok(())
    }
}
