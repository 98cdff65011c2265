//! Parameters of the `zmp` variant (`[node.params.zmp]`), paper A's second baseline. Gait,
//! swing and foothold values are the `vmc` ones (unitree_guide's A1 trot); the stance values
//! are ours (docs: "Controller: paper A's ZMP baseline").

use serde::Deserialize;

use crate::error::ControllerError;
use crate::param_check;
use crate::stepping::StepGains;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZmpParams {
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
    /// COM height h above the support plane (along its normal), m; `None`: as measured at the
    /// first tick. Sets the LIPM's omega = sqrt(g_n / h).
    pub com_height: Option<f64>,
    /// DCM (capture point) feedback gain k, 1/s: xi_err decays as exp(-k t).
    pub dcm_gain: f64,
    /// Clamp of the desired COM acceleration (tangential 1, 2, normal), m/s^2.
    pub acc_limit: [f64; 3],
    /// Normal (height) spring-damper on the COM, 1/s^2 and 1/s.
    pub kp_height: f64,
    pub kd_height: f64,
    /// Trunk attitude PD gains (x, y, z) and the clamp of the angular acceleration.
    pub kp_ori: [f64; 3],
    pub kd_ori: [f64; 3],
    pub ang_acc_limit: [f64; 3],
    /// Clamp of the horizontal COM reference error, m.
    pub pos_error_limit: f64,
    /// Mass, kg; `None`: the URDF's total mass.
    pub mass: Option<f64>,
    /// Body inertia diagonal, kg m^2; `None`: the URDF's composite inertia at the first tick.
    pub inertia: Option<[f64; 3]>,
    /// Friction coefficient of the pyramid, in the support-plane frame.
    pub mu: f64,
    /// The support polygon is shrunk by this much before the ZMP is clamped into it, m.
    pub zmp_margin: f64,
    /// Largest normal force of one foot, N.
    pub f_max: f64,
    /// Time constant of the support-plane slope filter ([`crate::ground::GroundPlane`]), s.
    pub ground_time_constant: f64,
    /// How much of the support plane's (roll, pitch) the trunk follows: 0 = level, 1 = parallel.
    pub attitude_follows_plane: [f64; 2],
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
    /// A swing foot sensing contact after this swing progress (0..1) counts as landed;
    /// 1 or more: never (purely scheduled contacts).
    pub early_contact_after: f64,
    /// Joint angles (hip, thigh, calf) of the standing pose, rad: the nominal feet when taking
    /// over a walking robot (a fresh start measures them instead).
    pub stand_pose: [f64; 3],
}

impl Default for ZmpParams {
    fn default() -> Self {
        Self {
            gait_period: 0.45,
            duty_factor: 0.5,
            phase_offset: [0.0, 0.5, 0.5, 0.0],
            velocity: [0.4, 0.0],
            yaw_rate: 0.0,
            max_accel: 0.5,
            stand_time: 0.5,
            com_height: None,
            dcm_gain: 4.0,
            acc_limit: [3.0, 3.0, 5.0],
            kp_height: 100.0,
            kd_height: 20.0,
            kp_ori: [400.0, 400.0, 400.0],
            kd_ori: [50.0, 50.0, 50.0],
            ang_acc_limit: [40.0, 40.0, 10.0],
            pos_error_limit: 0.1,
            mass: None,
            inertia: None,
            mu: 0.55,
            zmp_margin: 0.02,
            f_max: 150.0,
            ground_time_constant: 0.2,
            attitude_follows_plane: [0.0, 1.0],
            swing_height: 0.08,
            swing_kp: [400.0, 400.0, 400.0],
            swing_kd: [10.0, 10.0, 10.0],
            foothold_gain: [0.005, 0.005],
            swing_joint_kp: 3.0,
            swing_joint_kd: 2.0,
            stance_joint_kd: 0.8,
            early_contact_after: 0.5,
            stand_pose: [0.0, 0.8, -1.6],
        }
    }
}

impl ZmpParams {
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
        let bad = |field, reason: String| Err(ControllerError::Param { field, reason });
        param_check::finite(&[
            ("velocity", &self.velocity),
            ("yaw_rate", &[self.yaw_rate]),
            ("phase_offset", &self.phase_offset),
            ("foothold_gain", &self.foothold_gain),
            ("stand_pose", &self.stand_pose),
            ("attitude_follows_plane", &self.attitude_follows_plane),
            ("dcm_gain", &[self.dcm_gain]),
            ("zmp_margin", &[self.zmp_margin]),
            ("ground_time_constant", &[self.ground_time_constant]),
            ("early_contact_after", &[self.early_contact_after]),
        ])?;
        param_check::walk(self.velocity, self.yaw_rate)?;
        param_check::walk_period(self.gait_period)?;
        param_check::walk_duty(self.duty_factor)?;
        // Magnitudes: the limits are used as clamp(-x, x), the gains as springs and dampers.
        param_check::non_negative(&[
            ("acc_limit", &self.acc_limit),
            ("ang_acc_limit", &self.ang_acc_limit),
            ("pos_error_limit", &[self.pos_error_limit]),
            ("stand_time", &[self.stand_time]),
            ("swing_joint_kp", &[self.swing_joint_kp]),
            ("swing_joint_kd", &[self.swing_joint_kd]),
            ("stance_joint_kd", &[self.stance_joint_kd]),
        ])?;
        param_check::finite_non_negative(&[
            ("kp_height", &[self.kp_height]),
            ("kd_height", &[self.kd_height]),
            ("kp_ori", &self.kp_ori),
            ("kd_ori", &self.kd_ori),
            ("swing_kp", &self.swing_kp),
            ("swing_kd", &self.swing_kd),
            ("swing_height", &[self.swing_height]),
        ])?;
        // A walk that cannot speed up never leaves the stand.
        param_check::positive(&[("max_accel", &[self.max_accel])])?;
        if self.dcm_gain <= 0.0 {
            return bad("dcm_gain", format!("{} must be > 0", self.dcm_gain));
        }
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return bad("mu", format!("{} must be > 0", self.mu));
        }
        if !(self.f_max > 0.0 && self.f_max.is_finite()) {
            return bad("f_max", format!("{} must be > 0", self.f_max));
        }
        if !(0.0..0.2).contains(&self.zmp_margin) {
            return bad(
                "zmp_margin",
                format!("{} m must be in [0, 0.2)", self.zmp_margin),
            );
        }
        if self.ground_time_constant < 0.0 {
            return bad("ground_time_constant", "must be >= 0".into());
        }
        if self
            .attitude_follows_plane
            .iter()
            .any(|f| !(0.0..=1.0).contains(f))
        {
            return bad("attitude_follows_plane", "each must be in [0, 1]".into());
        }
        for (field, v) in [("mass", self.mass), ("com_height", self.com_height)] {
            if let Some(v) = v
                && !(v > 0.0 && v.is_finite())
            {
                return bad(field, format!("{v} must be > 0"));
            }
        }
        if let Some(d) = self.inertia
            && !d.iter().all(|v| *v > 0.0 && v.is_finite())
        {
            return bad("inertia", "each diagonal entry must be > 0".into());
        }
        Ok(())
    }
}
