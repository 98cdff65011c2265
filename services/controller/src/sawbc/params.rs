//! Parameters of the `sawbc`, `hp` and `sp` variants (`[node.params.sawbc]` etc.) and the
//! stiffness mode that tells the three apart. Defaults are tuned on `robots/paper-b.urdf`
//! (16.44 kg); the paper gives none.

use serde::Deserialize;

use crate::error::ControllerError;
use crate::param_check;
use crate::sawbc::wbc_qp::WbcQpParams;
use crate::stepping::StepGains;

/// How the Cartesian stiffness of the trunk and the swing feet is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StiffnessMode {
    /// `sawbc`: K = K_0 (soft) + K_v, K_v adapted every tick.
    Adaptive,
    /// `hp`: fixed high stiffness, K_v = 0.
    FixedHigh,
    /// `sp`: fixed soft stiffness, K_v = 0 (sawbc with the adaptation off).
    FixedSoft,
}

impl StiffnessMode {
    /// The variant name of the mode.
    pub fn variant_name(self) -> &'static str {
        match self {
            StiffnessMode::Adaptive => "sawbc",
            StiffnessMode::FixedHigh => "hp",
            StiffnessMode::FixedSoft => "sp",
        }
    }
}

/// Every tunable of the controller. Trunk 6-vectors are in the heading frame (x forward,
/// y left, z up), then roll, pitch, yaw.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SawbcParams {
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
    /// Ramp rate of the velocity command, m/s^2.
    pub max_accel: f64,
    /// Balance on four feet this long before the gait starts, s.
    pub stand_time: f64,
    /// Base height above the support plane, m; `None`: as measured at the first tick.
    pub body_height: Option<f64>,
    /// Clamp of the horizontal position error, m.
    pub pos_error_limit: f64,
    /// K_com,0 of `sawbc` and `sp`: N/m (x, y, z), N m/rad (roll, pitch, yaw).
    pub k_soft: [f64; 6],
    /// K_com,0 of `hp`.
    pub k_high: [f64; 6],
    /// D_com: N s/m, N m s/rad.
    pub d_com: [f64; 6],
    /// Bounds of K_com,v (`sawbc`); K_soft + kv_min must stay > 0. Default [0, K_high - K_soft]
    /// of the gains given (`kv_max` unset follows `k_soft` and `k_high`): the adaptation
    /// stiffens from sp's spring up to hp's and relaxes back, never below (docs/papers.md,
    /// Adaptive stiffness).
    pub kv_min: [f64; 6],
    pub kv_max: Option<[f64; 6]>,
    /// gamma_1 per axis, as a rate (the step per tick is gamma_1 * dt).
    pub gamma1: [f64; 6],
    /// B per axis: weight of the external wrench in the stiffness gradient.
    pub b_ext: [f64; 6],
    /// Leak of K_v back to 0, 1/s (keeps it bounded when the gradient is biased).
    pub kv_leak: f64,
    /// Bandwidth of the momentum observer of the external wrench T_com,e, 1/s.
    pub observer_gain: f64,
    /// Time constant of the observer's slow part (steady model error), removed from T_com,e, s.
    pub observer_bias_time: f64,
    /// Saturation of the impedance feedback wrench (N, N m).
    pub wrench_limit: [f64; 6],
    /// Swing lift height, m.
    pub swing_height: f64,
    /// K_sw,0 of `sawbc` / `sp`, K_sw of `hp`, D_sw (x, y, z world), N/m and N s/m.
    pub k_sw_soft: [f64; 3],
    pub k_sw_high: [f64; 3],
    pub d_sw: [f64; 3],
    /// Bounds of K_sw,v. Default [0, 150] N/m: like K_com,v, it never softens the swing leg
    /// below its base.
    pub ksw_v_min: [f64; 3],
    pub ksw_v_max: [f64; 3],
    /// gamma_2 (rate) of the swing stiffness update.
    pub gamma2: f64,
    /// Leak of K_sw,v, 1/s.
    pub ksw_leak: f64,
    /// Foothold velocity-error gain (x, y), s.
    pub foothold_gain: [f64; 2],
    /// Joint PD of a swing leg towards the IK of the swing point.
    pub swing_joint_kp: f64,
    pub swing_joint_kd: f64,
    /// Joint damping of a stance leg.
    pub stance_joint_kd: f64,
    /// Time constant of the ground-plane slope filter ([`crate::ground::GroundPlane`]), s.
    pub ground_time_constant: f64,
    /// Joint angles (hip, thigh, calf) of the standing pose, rad: the nominal feet when taking
    /// over a walking robot (a fresh start measures them instead).
    pub stand_pose: [f64; 3],
    /// A swing foot sensing contact after this swing progress (0..1) counts as landed
    /// ([`crate::gait::EarlyTouchdown`]); 1 or more: never (purely scheduled contacts).
    pub early_contact_after: f64,
    pub qp: WbcQpParams,
}

impl Default for SawbcParams {
    fn default() -> Self {
        // Soft: paper A's VMC gains (20, 20, 100 1/s^2; 400 1/s^2) times this robot's mass and
        // composite inertia; high: three times that.
        let k_soft = [330.0, 330.0, 1650.0, 64.0, 170.0, 200.0];
        let k_high = k_soft.map(|k| 3.0 * k);
        Self {
            gait_period: 0.45,
            duty_factor: 0.5,
            phase_offset: [0.0, 0.5, 0.5, 0.0],
            velocity: [0.4, 0.0],
            yaw_rate: 0.0,
            max_accel: 0.5,
            stand_time: 0.5,
            body_height: None,
            pos_error_limit: 0.05,
            k_soft,
            k_high,
            d_com: [330.0, 330.0, 330.0, 8.0, 21.0, 25.0],
            kv_min: [0.0; 6],
            kv_max: None,
            gamma1: [4.0e6, 4.0e6, 4.0e6, 4.0e4, 8.0e4, 4.0e4],
            b_ext: [1.0e-3, 1.0e-3, 1.0e-3, 0.1, 0.1, 0.1],
            kv_leak: 1.0,
            observer_gain: 20.0,
            observer_bias_time: 2.0,
            wrench_limit: [50.0, 50.0, 80.0, 12.0, 25.0, 10.0],
            swing_height: 0.08,
            k_sw_soft: [300.0, 300.0, 300.0],
            k_sw_high: [400.0, 400.0, 400.0],
            d_sw: [10.0, 10.0, 10.0],
            ksw_v_min: [0.0; 3],
            ksw_v_max: [150.0; 3],
            gamma2: 2.0e6,
            ksw_leak: 2.0,
            foothold_gain: [0.02, 0.08],
            swing_joint_kp: 3.0,
            swing_joint_kd: 2.0,
            stance_joint_kd: 0.8,
            ground_time_constant: 0.2,
            stand_pose: [0.0, 0.8, -1.6],
            early_contact_after: 0.9,
            qp: WbcQpParams::default(),
        }
    }
}

fn bad(field: &'static str, reason: &str) -> Result<(), ControllerError> {
    Err(ControllerError::Param {
        field,
        reason: reason.into(),
    })
}

fn positive(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite() && *x > 0.0)
}

impl SawbcParams {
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

    /// The upper bound of K_com,v: `kv_max`, or K_high - K_soft.
    pub fn kv_max(&self) -> [f64; 6] {
        self.kv_max
            .unwrap_or_else(|| std::array::from_fn(|i| self.k_high[i] - self.k_soft[i]))
    }

    pub fn validate(&self) -> Result<(), ControllerError> {
        self.qp.validate()?;
        let kv_max = self.kv_max();
        param_check::finite(&[
            ("phase_offset", &self.phase_offset),
            ("velocity", &self.velocity),
            ("k_soft", &self.k_soft),
            ("k_high", &self.k_high),
            ("d_com", &self.d_com),
            ("kv_min", &self.kv_min),
            ("kv_max", &kv_max),
            ("gamma1", &self.gamma1),
            ("b_ext", &self.b_ext),
            ("wrench_limit", &self.wrench_limit),
            ("k_sw_soft", &self.k_sw_soft),
            ("k_sw_high", &self.k_sw_high),
            ("d_sw", &self.d_sw),
            ("ksw_v_min", &self.ksw_v_min),
            ("ksw_v_max", &self.ksw_v_max),
            ("foothold_gain", &self.foothold_gain),
            ("stand_pose", &self.stand_pose),
            ("gait_period", &[self.gait_period]),
            ("duty_factor", &[self.duty_factor]),
            ("yaw_rate", &[self.yaw_rate]),
            ("stand_time", &[self.stand_time]),
            ("kv_leak", &[self.kv_leak]),
            ("observer_gain", &[self.observer_gain]),
            ("observer_bias_time", &[self.observer_bias_time]),
            ("gamma2", &[self.gamma2]),
            ("ksw_leak", &[self.ksw_leak]),
            ("ground_time_constant", &[self.ground_time_constant]),
            ("early_contact_after", &[self.early_contact_after]),
        ])?;
        param_check::walk(self.velocity, self.yaw_rate)?;
        param_check::walk_period(self.gait_period)?;
        param_check::walk_duty(self.duty_factor)?;
        param_check::non_negative(&[
            ("stand_time", &[self.stand_time]),
            ("swing_joint_kp", &[self.swing_joint_kp]),
            ("swing_joint_kd", &[self.swing_joint_kd]),
            ("stance_joint_kd", &[self.stance_joint_kd]),
        ])?;
        if let Some(h) = self.body_height
            && !(h.is_finite() && h > 0.0)
        {
            return bad("body_height", "must be > 0");
        }
        // D^-1 appears in the stiffness gradient; K must stay positive for the impedance
        // to be restoring (the paper's Lyapunov argument).
        if !positive(&self.d_com) || !positive(&self.d_sw) {
            return bad("d_com / d_sw", "damping must be > 0");
        }
        if !positive(&self.k_soft) || !positive(&self.k_high) || !positive(&self.k_sw_soft) {
            return bad("k_soft / k_high / k_sw_soft", "stiffness must be > 0");
        }
        if !positive(&self.k_sw_high) || !positive(&self.wrench_limit) {
            return bad("k_sw_high / wrench_limit", "must be > 0");
        }
        for i in 0..6 {
            if !(self.kv_min[i] <= 0.0 && self.kv_max()[i] >= 0.0) {
                return bad(
                    "kv_min / kv_max",
                    "need kv_min <= 0 <= kv_max (unset: k_high - k_soft)",
                );
            }
            if self.k_soft[i] + self.kv_min[i] <= 0.0 {
                return bad("kv_min", "k_soft + kv_min must be > 0");
            }
        }
        for i in 0..3 {
            if !(self.ksw_v_min[i] <= 0.0 && self.ksw_v_max[i] >= 0.0) {
                return bad("ksw_v_min / ksw_v_max", "need ksw_v_min <= 0 <= ksw_v_max");
            }
            if self.k_sw_soft[i] + self.ksw_v_min[i] <= 0.0 {
                return bad("ksw_v_min", "k_sw_soft + ksw_v_min must be > 0");
            }
        }
        let rates = [self.kv_leak, self.observer_gain, self.gamma2, self.ksw_leak];
        if rates
            .iter()
            .chain(&self.gamma1)
            .chain(&self.b_ext)
            .any(|v| *v < 0.0)
        {
            return bad("gamma / b_ext / leaks / observer_gain", "must be >= 0");
        }
        if self.early_contact_after < 0.0 {
            return bad("early_contact_after", "must be >= 0");
        }
        if self.ground_time_constant <= 0.0 {
            return bad("ground_time_constant", "must be > 0");
        }
        if self.observer_bias_time <= 0.0 {
            return bad("observer_bias_time", "must be > 0");
        }
        if self.observer_gain * 0.02 > 1.0 {
            // The observer is integrated with dt up to 20 ms (the tick's dt clamp).
            return bad("observer_gain", "must be <= 50 1/s");
        }
        if !(self.swing_height > 0.0 && self.max_accel > 0.0 && self.pos_error_limit > 0.0) {
            return bad("swing_height / max_accel / pos_error_limit", "must be > 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_adaptive_range_follows_the_gains_given() {
        let p = SawbcParams {
            k_soft: [100.0; 6],
            k_high: [250.0; 6],
            ..SawbcParams::default()
        };
        assert_eq!(p.kv_max(), [150.0; 6]);
        let fixed = SawbcParams {
            kv_max: Some([10.0; 6]),
            ..p
        };
        assert_eq!(fixed.kv_max(), [10.0; 6]);
        // hp softer than sp leaves sawbc no range to adapt in.
        let inverted = SawbcParams {
            k_high: [50.0; 6],
            ..p
        };
        assert!(inverted.validate().is_err());
    }
}
