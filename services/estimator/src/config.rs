//! Filter configuration, read from the graph's `[node.params]` table. Every field is optional;
//! noise defaults are the simulated sensors' defaults (sim_plant/src/sensors), so a default
//! graph runs a filter whose model matches its plant.

use serde::{Deserialize, Serialize};

use crate::error::{EstimatorError, non_negative, positive};
use crate::resume::ResumeState;

/// Continuous-time IMU noise (Allan parameters), the sim's `[sensors.imu]` defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuNoise {
    /// m/s^2/sqrt(Hz).
    pub accel_noise_density: f64,
    /// m/s^3/sqrt(Hz).
    pub accel_bias_random_walk: f64,
    /// Extra white acceleration noise for trunk vibration the accelerometer picks up (contact
    /// and joint-servo oscillation above the sample rate, aliased), m/s^2/sqrt(Hz). Not a
    /// sensor parameter: see docs/papers.md (Estimator) for how it was set.
    pub accel_vibration_density: f64,
    /// rad/s/sqrt(Hz).
    pub gyro_noise_density: f64,
    /// rad/s^2/sqrt(Hz).
    pub gyro_bias_random_walk: f64,
}

impl Default for ImuNoise {
    fn default() -> Self {
        Self {
            accel_noise_density: 2.0e-3,
            accel_bias_random_walk: 3.0e-3,
            accel_vibration_density: 0.015,
            gyro_noise_density: 2.4e-4,
            gyro_bias_random_walk: 2.0e-5,
        }
    }
}

/// Leg-odometry measurement model and stance detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LegConfig {
    /// Joint-velocity noise of one sample, rad/s, used by the gate. sim_plant's encoders at
    /// 1 kHz: position error sqrt(5e-5^2 + res^2/12) = 7.46e-5 rad (jitter plus quantization
    /// of 2^15 counts), times sqrt(2) / 1 ms = 0.105; the default rounds it up to 0.12.
    pub joint_velocity_std: f64,
    /// Joint-velocity noise the update uses, rad/s. A difference of two position readings
    /// has almost no power at the filter's bandwidth: through a filter whose velocity gain
    /// per tick is K it acts like white noise of K times the per-sample variance. Default:
    /// the per-sample value (white, conservative), which walking needs to ride out
    /// touch-downs and slips; [`EstimatorConfig::planted_feet`] uses 0.03
    /// (0.105 * sqrt(K = 0.08)), which makes the filter consistent (docs/papers.md).
    pub joint_velocity_effective_std: f64,
    /// Foot-point velocity noise in stance, m/s. sim_plant's compliant contact lets a planted
    /// foot centre move by dF/k (measured standing: 1.6, 0.35, 0.7 mm/s RMS in x, y, z, so
    /// 0.002 for planted feet); the default 0.01 also covers touch-down while walking.
    pub foot_velocity_std: f64,
    /// Below this normal-force reading a flagged foot is not trusted at all, N (the sim's
    /// contact threshold).
    pub force_min: f64,
    /// From this reading on a stance foot gets full weight, N.
    pub force_full: f64,
    /// A foot is not trusted until it has been flagged this long, s: the touch-down slide and
    /// its spring-back (src/stance.rs). 0 trusts it at once.
    pub settle_time: f64,
    /// A faster gait settles for at most this fraction of the foot's previous stance, so
    /// that a short stance keeps some trusted samples (0.4 of the default trot's measured
    /// 0.21 s stance is above `settle_time`, which then applies). In (0, 1].
    pub settle_fraction: f64,
    /// A foot whose reading falls this far below the highest of its last few readings is
    /// unloading (lift-off) and not trusted, N. Above the reading noise (sim: 2 N).
    pub unload_drop: f64,
    /// Chi-square gate on the 3-dof innovation (99.9 %: 16.27).
    pub gate_chi2: f64,
    /// After every weighted foot has been gated this long, s, the next updates are applied
    /// anyway: a slip gates one or two feet for a few ms, while all of them disagreeing for
    /// longer means the state has drifted and the gate would keep it drifting.
    pub max_gated_s: f64,
}

impl Default for LegConfig {
    fn default() -> Self {
        Self {
            joint_velocity_std: 0.12,
            joint_velocity_effective_std: 0.12,
            foot_velocity_std: 0.01,
            force_min: 15.0,
            force_full: 30.0,
            settle_time: 0.08,
            settle_fraction: 0.4,
            unload_drop: 8.0,
            gate_chi2: 16.27,
            max_gated_s: 0.05,
        }
    }
}

/// GPS measurement model, the sim's `[sensors.gps]` defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpsConfig {
    /// m, x and y each.
    pub horizontal_std: f64,
    /// m.
    pub vertical_std: f64,
    /// Chi-square gate on the 3-dof innovation (99.9 %: 16.27).
    pub gate_chi2: f64,
    /// After this many gated fixes in a row the next fix is accepted anyway, so a diverged
    /// filter cannot lock GPS out for ever.
    pub max_consecutive_rejections: u32,
}

impl Default for GpsConfig {
    fn default() -> Self {
        Self {
            horizontal_std: 0.02,
            vertical_std: 0.03,
            gate_chi2: 16.27,
            max_consecutive_rejections: 5,
        }
    }
}

/// Initial state and covariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitConfig {
    /// Ground point under the base when the first sample carries no GPS fix, m: the base
    /// starts above it by the legs' height.
    pub position: [f64; 3],
    /// Start heading, rad (yaw is not observable from gravity).
    pub yaw: f64,
    /// Position std when started from `position`, m.
    pub position_std: f64,
    pub velocity_std: f64,
    /// Roll and pitch std after levelling from one accelerometer sample, rad.
    pub tilt_std: f64,
    /// The filter levels itself from the first sample whose specific-force norm is within
    /// this fraction of g; a sample in free fall or at an impact cannot show which way is
    /// down (a realtime estimator may start while the robot lands).
    pub rest_tolerance: f64,
    pub yaw_std: f64,
    pub accel_bias_std: f64,
    pub gyro_bias_std: f64,
    /// The robot starts standing on level ground: over the first `level_window` s after
    /// alignment the feet's plane (on the ticks all four are flagged) measures roll and
    /// pitch, which tells the accelerometer's bias from a tilt (a straight walk cannot).
    /// Off by default: on a sloped start it would report the slope as a tilt.
    pub level_ground: bool,
    /// How long the start window runs after alignment, s: it averages how far the feet's
    /// plane and the accelerometer disagree, and ends with the one tilt update.
    pub level_window: f64,
    /// Std of the window's tilt reading (the ground's flatness and the legs' kinematic
    /// error), rad.
    pub level_tilt_std: f64,
    /// The feet are not believed if, over the window, they disagree with the specific force
    /// about down by more than this on the mean, rad: more than a bias explains, so the
    /// ground is not level.
    pub level_max_mismatch: f64,
    /// Resume from this state instead of aligning at rest (a restarted estimator: the
    /// supervisor writes its predecessor's last estimate here). The first good sample takes
    /// it, carried to that sample's time; the level-ground window is skipped.
    pub resume: Option<ResumeState>,
}

impl Default for InitConfig {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            yaw: 0.0,
            position_std: 1.0,
            velocity_std: 0.1,
            tilt_std: 0.02,
            rest_tolerance: 0.1,
            yaw_std: 0.01,
            accel_bias_std: 0.05,
            gyro_bias_std: 0.005,
            level_ground: false,
            level_window: 0.3,
            level_tilt_std: 0.002,
            level_max_mismatch: 0.02,
            resume: None,
        }
    }
}

/// The whole filter configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorConfig {
    pub imu: ImuNoise,
    pub leg: LegConfig,
    pub gps: GpsConfig,
    pub init: InitConfig,
    /// Magnitude of gravity, m/s^2 (world -z).
    pub gravity: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            imu: ImuNoise::default(),
            leg: LegConfig::default(),
            gps: GpsConfig::default(),
            init: InitConfig::default(),
            gravity: 9.81,
        }
    }
}

impl EstimatorConfig {
    /// The noise model for feet that stay planted (standing, swaying), from the simulated
    /// sensors alone: no vibration allowance (sim_plant's accelerometer is tick-averaged), the
    /// encoder velocity at its low-frequency level, the compliant contact's foot motion, and
    /// bias priors at the RMS of sim_plant's initial biases ((0.05, -0.04, 0.08) m/s^2:
    /// 0.06; (0.002, -0.0015, 0.001) rad/s: 0.0016). The default keeps the walking
    /// allowances; this one is consistent (tests/sim_runs.rs NEES).
    pub fn planted_feet() -> Self {
        let mut c = Self::default();
        c.imu.accel_vibration_density = 0.0;
        c.leg.joint_velocity_std = 0.105;
        c.leg.joint_velocity_effective_std = 0.03;
        c.leg.foot_velocity_std = 0.002;
        c.init.accel_bias_std = 0.06;
        c.init.gyro_bias_std = 0.0016;
        c
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), EstimatorError> {
        let i = &self.imu;
        non_negative("imu.accel_noise_density", i.accel_noise_density)?;
        non_negative("imu.accel_bias_random_walk", i.accel_bias_random_walk)?;
        non_negative("imu.accel_vibration_density", i.accel_vibration_density)?;
        non_negative("imu.gyro_noise_density", i.gyro_noise_density)?;
        non_negative("imu.gyro_bias_random_walk", i.gyro_bias_random_walk)?;
        let l = &self.leg;
        non_negative("leg.joint_velocity_std", l.joint_velocity_std)?;
        non_negative(
            "leg.joint_velocity_effective_std",
            l.joint_velocity_effective_std,
        )?;
        if l.joint_velocity_effective_std > l.joint_velocity_std {
            return Err(EstimatorError::Config {
                field: "leg.joint_velocity_effective_std".into(),
                reason: "must not exceed leg.joint_velocity_std (the per-sample noise)".into(),
            });
        }
        // Zero noise would make S singular for a foot at rest.
        positive("leg.foot_velocity_std", l.foot_velocity_std)?;
        non_negative("leg.force_min", l.force_min)?;
        if !(l.force_full > l.force_min && l.force_full.is_finite()) {
            return Err(EstimatorError::Config {
                field: "leg.force_full".into(),
                reason: "must be finite and above leg.force_min".into(),
            });
        }
        non_negative("leg.settle_time", l.settle_time)?;
        if !(l.settle_fraction > 0.0 && l.settle_fraction <= 1.0) {
            return Err(EstimatorError::Config {
                field: "leg.settle_fraction".into(),
                reason: format!("{} must be in (0, 1]", l.settle_fraction),
            });
        }
        positive("leg.unload_drop", l.unload_drop)?;
        positive("leg.gate_chi2", l.gate_chi2)?;
        positive("leg.max_gated_s", l.max_gated_s)?;
        positive("gps.horizontal_std", self.gps.horizontal_std)?;
        positive("gps.vertical_std", self.gps.vertical_std)?;
        positive("gps.gate_chi2", self.gps.gate_chi2)?;
        if self.gps.max_consecutive_rejections == 0 {
            // The guard forces a fix once this many were gated in a row: 0 forces every one.
            return Err(EstimatorError::Config {
                field: "gps.max_consecutive_rejections".into(),
                reason: "must be at least 1 (0 would apply every fix ungated)".into(),
            });
        }
        let n = &self.init;
        for (k, v) in n.position.iter().enumerate() {
            if !v.is_finite() {
                return Err(EstimatorError::Config {
                    field: format!("init.position[{k}]"),
                    reason: "must be finite".into(),
                });
            }
        }
        if !n.yaw.is_finite() {
            return Err(EstimatorError::Config {
                field: "init.yaw".into(),
                reason: "must be finite".into(),
            });
        }
        positive("init.position_std", n.position_std)?;
        positive("init.velocity_std", n.velocity_std)?;
        positive("init.tilt_std", n.tilt_std)?;
        if n.resume.is_some_and(|r| !r.is_valid()) {
            return Err(EstimatorError::Config {
                field: "init.resume".into(),
                reason: "every field must be finite, the orientation a quaternion and the \
                         variances non-negative"
                    .into(),
            });
        }
        positive("init.level_window", n.level_window)?;
        positive("init.level_tilt_std", n.level_tilt_std)?;
        positive("init.level_max_mismatch", n.level_max_mismatch)?;
        if !(n.rest_tolerance > 0.0 && n.rest_tolerance < 1.0) {
            return Err(EstimatorError::Config {
                field: "init.rest_tolerance".into(),
                reason: format!("{} must be in (0, 1)", n.rest_tolerance),
            });
        }
        positive("init.yaw_std", n.yaw_std)?;
        positive("init.accel_bias_std", n.accel_bias_std)?;
        positive("init.gyro_bias_std", n.gyro_bias_std)?;
        positive("gravity", self.gravity)
    }
}
