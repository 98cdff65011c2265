//! The error-state Kalman filter of paper B: IMU propagation every sample, then one velocity
//! update per trusted stance foot and a position update per GPS fix, each gated, injected
//! and followed by the covariance reset.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::{Estimate, LEGS, SensorSample};

use crate::config::EstimatorConfig;
use crate::error::EstimatorError;
use crate::leg_odometry::{Vec12, leg_measurement};
use crate::level;
use crate::propagate::propagate;
use crate::readings::merge;
use crate::resume::ResumeState;
use crate::stance::StanceTracker;
use crate::state::{BA, BG, Cov, NominalState, P, TH, V};
use crate::stats::Stats;
use crate::update::{Gate, Jac3, UpdateOutcome, update3};

/// What one call of [`Filter::step`] did with its sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// The sample had a non-finite field and was dropped (its time is carried over).
    Rejected,
    /// Not aligned yet, and this sample's specific force is not gravity (free fall, an
    /// impact): it cannot show which way is down, so it was not used.
    AwaitingRest,
    /// The first good sample at rest set the initial state.
    Initialized,
    /// The first good sample took the configured resume state (`init.resume`).
    Resumed,
    /// Propagated and updated.
    Updated,
}

/// Paper B's ErKF with its nominal state, covariance and counters.
#[derive(Debug, Clone)]
pub struct Filter {
    cfg: EstimatorConfig,
    model: RobotModel,
    gravity: Vector3<f64>,
    x: NominalState,
    cov: Cov,
    initialized: bool,
    /// Time of rejected samples not yet propagated over, s.
    pending_dt: f64,
    stats: Stats,
    stance: StanceTracker,
    stance_confidence: [f64; LEGS],
    foot_world: [Vector3<f64>; LEGS],
    /// This tick's foot points (base frame) and leg Jacobians, from the encoders.
    legs: [(Vector3<f64>, Matrix3<f64>); LEGS],
    omega: Vector3<f64>,
    gps_rejections_in_row: u32,
    /// How long every weighted foot's update has been gated (or forced), s; 0 once one passes.
    legs_gated_for: f64,
    /// The level-ground start window while it runs (`init.level_ground`).
    level: Option<level::LevelWindow>,
}

impl Filter {
    /// A filter that initializes itself from its first good sample taken at rest.
    pub fn new(cfg: EstimatorConfig, model: RobotModel) -> Result<Self, EstimatorError> {
        cfg.validate()?;
        let gravity = Vector3::new(0.0, 0.0, -cfg.gravity);
        Ok(Self {
            cfg,
            model,
            gravity,
            x: NominalState::default(),
            cov: Cov::identity(),
            initialized: false,
            pending_dt: 0.0,
            stats: Stats::default(),
            stance: StanceTracker::default(),
            stance_confidence: [0.0; LEGS],
            foot_world: [Vector3::zeros(); LEGS],
            legs: [(Vector3::zeros(), Matrix3::zeros()); LEGS],
            omega: Vector3::zeros(),
            gps_rejections_in_row: 0,
            legs_gated_for: 0.0,
            level: None,
        })
    }

    /// A filter started from a known state and covariance (tests, or a warm restart).
    pub fn with_initial_state(
        cfg: EstimatorConfig,
        model: RobotModel,
        state: NominalState,
        cov: Cov,
    ) -> Result<Self, EstimatorError> {
        let mut f = Self::new(cfg, model)?;
        f.x = state;
        f.cov = cov;
        f.initialized = true;
        Ok(f)
    }

    pub fn state(&self) -> &NominalState {
        &self.x
    }
    pub fn covariance(&self) -> &Cov {
        &self.cov
    }
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }
    pub fn stance_confidence(&self) -> &[f64; LEGS] {
        &self.stance_confidence
    }
    pub fn foot_positions_world(&self) -> &[Vector3<f64>; LEGS] {
        &self.foot_world
    }
    /// Bias-corrected angular rate of the last sample, base frame.
    pub fn angular_velocity(&self) -> &Vector3<f64> {
        &self.omega
    }

    /// Processes one sensor sample taken `dt` seconds after the previous one. Never
    /// allocates.
    pub fn step(&mut self, s: &SensorSample, dt: f64) -> StepOutcome {
        self.step_merged(s, dt, 1)
    }

    /// Processes the plant's readings since the last step, oldest first, spanning `dt` s (an
    /// estimator slower than the plant gets several). One reading is [`Filter::step`]. Of
    /// several, a reading with a non-finite field is dropped whole and counted, as `step`
    /// drops one, and the filter steps once on the merge of the others ([`crate::merge`],
    /// [`Filter::step_merged`]). Never allocates.
    pub fn step_readings(&mut self, readings: &[SensorSample], dt: f64) -> StepOutcome {
        if let [one] = readings {
            return self.step(one, dt);
        }
        let corrupt = readings.iter().filter(|s| !sample_is_finite(s)).count();
        let Some(merged) = merge(readings) else {
            // None good (or none at all): the time is carried, as for one rejected sample.
            self.stats.rejected_samples += corrupt as u64;
            self.pending_dt += if dt.is_finite() { dt.max(0.0) } else { 0.0 };
            return StepOutcome::Rejected;
        };
        self.stats.rejected_samples += corrupt as u64;
        self.step_merged(&merged, dt, readings.len() - corrupt)
    }

    /// As [`Filter::step`], with `s` the merge of the last `readings` readings of the plant
    /// (`readings::merge`: an estimator slower than the plant). Its rates and joint
    /// velocities are their means, which stand for the middle of the step, not its end: the
    /// leg updates compare them with the velocity the state had there. Never allocates.
    pub fn step_merged(&mut self, s: &SensorSample, dt: f64, readings: usize) -> StepOutcome {
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        if !sample_is_finite(s) {
            self.stats.rejected_samples += 1;
            self.pending_dt += dt;
            return StepOutcome::Rejected;
        }
        let f_m = Vector3::from(s.imu_specific_force);
        let w_m = Vector3::from(s.imu_angular_rate);
        let q = Vec12::from(s.joint_position);
        let qd = Vec12::from(s.joint_velocity);
        self.legs = Leg::ALL.map(|leg| self.model.foot_position_and_jacobian(&q, leg));
        if !self.initialized {
            if let Some(r) = self.cfg.init.resume {
                self.resume(s, &r);
                self.finish_tick(&w_m);
                return StepOutcome::Resumed;
            }
            if !self.at_rest(&f_m) {
                self.stats.samples_awaiting_rest += 1;
                return StepOutcome::AwaitingRest;
            }
            self.initialize(s, &f_m);
            self.finish_tick(&w_m);
            return StepOutcome::Initialized;
        }
        let dt = dt + std::mem::take(&mut self.pending_dt);
        if dt > 0.0 {
            propagate(
                &mut self.x,
                &mut self.cov,
                &f_m,
                &w_m,
                dt,
                &self.gravity,
                &self.cfg.imu,
            );
        }
        // How much the velocity changed from the readings' centre, (readings - 1) / 2 readings
        // before the newest, to the step's end (0 for one reading).
        let lead = if readings > 1 && dt > 0.0 {
            let before = (readings - 1) as f64 / 2.0 * dt / readings as f64;
            let r = self.x.orientation.to_rotation_matrix();
            (r * (f_m - self.x.accel_bias) + self.gravity) * before
        } else {
            Vector3::zeros()
        };
        self.leg_updates(s, &qd, &w_m, dt, &lead);
        if self.level.is_some() {
            self.level_update(s, &f_m, dt);
        }
        if s.gps_valid == 1 {
            self.gps_update(&Vector3::from(s.gps_position));
        }
        self.finish_tick(&w_m);
        StepOutcome::Updated
    }

    /// One velocity update per trusted stance foot; `lead` is the velocity change since the
    /// instant the sample's rates stand for (`step_merged`).
    fn leg_updates(
        &mut self,
        s: &SensorSample,
        qd: &Vec12,
        w_m: &Vector3<f64>,
        dt: f64,
        lead: &Vector3<f64>,
    ) {
        let nd = self.cfg.imu.gyro_noise_density;
        // Per-sample gyro variance; a zero dt (repeated sample) is treated as a 1 ms sample.
        let gyro_var = nd * nd / dt.max(1e-3);
        // A slipping foot is gated for a few ticks; every stance foot disagreeing with the
        // state for this long means the state is wrong, and gating would lock the legs out
        // for good while it drifts further (as GPS's forced fixes). Forced updates go on until
        // one would have passed the gate.
        let chi2 = self.cfg.leg.gate_chi2;
        let forced = self.legs_gated_for >= self.cfg.leg.max_gated_s;
        let (mut passed, mut gated) = (false, false);
        for leg in Leg::ALL {
            let i = leg.index();
            let weight = self.stance.weight(
                i,
                s.foot_contact[i] == 1,
                s.foot_normal_force[i],
                dt,
                &self.cfg.leg,
            );
            self.stance_confidence[i] = 0.0;
            if weight <= 0.0 {
                continue;
            }
            let (p, j) = &self.legs[i];
            // The state as it was at that instant (itself where `lead` is 0).
            let then = NominalState {
                velocity: self.x.velocity - lead,
                ..self.x
            };
            let m = leg_measurement(p, j, &then, qd, w_m, leg, &self.cfg.leg, gyro_var, weight);
            let gate = Gate {
                chi2: if forced { f64::INFINITY } else { chi2 },
                noise: &m.gate_noise,
            };
            match update3(
                &mut self.x,
                &mut self.cov,
                &m.innovation,
                &m.jacobian,
                &m.noise,
                Some(gate),
            ) {
                UpdateOutcome::Applied { nis } => {
                    self.stance_confidence[i] = weight;
                    passed |= nis <= chi2;
                    if forced {
                        self.stats.forced_leg_updates += 1;
                    }
                }
                UpdateOutcome::Gated { .. } => {
                    self.stats.gated_leg_updates += 1;
                    gated = true;
                }
                UpdateOutcome::Singular => {}
            }
        }
        if passed {
            self.legs_gated_for = 0.0;
        } else if gated || forced {
            self.legs_gated_for += dt;
        }
    }

    fn gps_update(&mut self, z: &Vector3<f64>) {
        let g = &self.cfg.gps;
        let mut h = Jac3::zeros();
        h.fixed_view_mut::<3, 3>(0, P)
            .copy_from(&Matrix3::identity());
        let r = Matrix3::from_diagonal(&Vector3::new(
            g.horizontal_std * g.horizontal_std,
            g.horizontal_std * g.horizontal_std,
            g.vertical_std * g.vertical_std,
        ));
        let forced = self.gps_rejections_in_row >= g.max_consecutive_rejections;
        let gate = (!forced).then_some(Gate {
            chi2: g.gate_chi2,
            noise: &r,
        });
        let y = z - self.x.position;
        match update3(&mut self.x, &mut self.cov, &y, &h, &r, gate) {
            UpdateOutcome::Applied { .. } => {
                self.gps_rejections_in_row = 0;
                self.stats.gps_updates += 1;
                if forced {
                    self.stats.forced_gps_updates += 1;
                }
            }
            UpdateOutcome::Gated { .. } => {
                self.gps_rejections_in_row += 1;
                self.stats.gated_gps_updates += 1;
            }
            UpdateOutcome::Singular => {}
        }
    }

    /// Whether a specific force can be gravity alone: its norm within `init.rest_tolerance`
    /// of g. One read in free fall (near 0) or at an impact points anywhere.
    fn at_rest(&self, f_m: &Vector3<f64>) -> bool {
        (f_m.norm() - self.cfg.gravity).abs() <= self.cfg.init.rest_tolerance * self.cfg.gravity
    }

    /// Takes over a predecessor's state, carried to this sample's time (a restart mid-walk:
    /// no rest to align at, and the level-ground window does not apply).
    fn resume(&mut self, s: &SensorSample, r: &ResumeState) {
        let gap_ns = s.header.sim_time_ns.saturating_sub(r.sim_time_ns);
        let (x, cov) = r.at(gap_ns as f64 * 1e-9);
        self.x = x;
        self.cov = cov;
        self.initialized = true;
        self.pending_dt = 0.0;
        self.level = None;
        self.stats.resumed_after_ns = Some(gap_ns);
    }

    /// Levels the base from the accelerometer (roll, pitch), takes the configured heading,
    /// the GPS fix if this sample has one (else the base above the configured ground point
    /// by the legs' height) and zero velocity.
    fn initialize(&mut self, s: &SensorSample, f_m: &Vector3<f64>) {
        let n = self.cfg.init;
        // At rest the specific force is R^T (0, 0, g): the world z axis seen in the base frame.
        let roll = f_m.y.atan2(f_m.z);
        let pitch = (-f_m.x).atan2(f_m.y.hypot(f_m.z));
        let orientation = UnitQuaternion::from_euler_angles(roll, pitch, n.yaw);
        let gps = s.gps_valid == 1;
        self.x = NominalState {
            position: if gps {
                Vector3::from(s.gps_position)
            } else {
                Vector3::from(n.position) + self.height_above_feet(s, &orientation)
            },
            orientation,
            ..NominalState::default()
        };
        let g = &self.cfg.gps;
        let pos_var = if gps {
            [
                g.horizontal_std.powi(2),
                g.horizontal_std.powi(2),
                g.vertical_std.powi(2),
            ]
        } else {
            [n.position_std.powi(2); 3]
        };
        let mut cov = Cov::zeros();
        for k in 0..3 {
            cov[(P + k, P + k)] = pos_var[k];
            cov[(V + k, V + k)] = n.velocity_std.powi(2);
            cov[(TH + k, TH + k)] = if k == 2 { n.yaw_std } else { n.tilt_std }.powi(2);
            cov[(BA + k, BA + k)] = n.accel_bias_std.powi(2);
            cov[(BG + k, BG + k)] = n.gyro_bias_std.powi(2);
        }
        self.cov = cov;
        self.initialized = true;
        self.pending_dt = 0.0;
        self.level = n
            .level_ground
            .then(|| level::LevelWindow::new(n.level_window));
    }

    /// Runs the start window; at its end, one tilt update from the feet's plane, unless the
    /// plane and the mean specific force disagreed by more than a bias explains or a foot
    /// is up at that tick.
    fn level_update(&mut self, s: &SensorSample, f_m: &Vector3<f64>, dt: f64) {
        let Some(window) = self.level.as_mut() else {
            return;
        };
        let normal = s
            .foot_contact
            .iter()
            .all(|&c| c == 1)
            .then(|| level::support_normal(&self.legs.map(|(p, _)| p)))
            .flatten();
        window.add(normal.as_ref(), f_m, dt);
        if !window.is_done() {
            return;
        }
        let mismatch = window.mismatch();
        self.level = None;
        let n = &self.cfg.init;
        match (normal, mismatch) {
            (Some(n_b), Some(m)) if m <= n.level_max_mismatch => {
                let noise = Matrix3::identity() * n.level_tilt_std.powi(2);
                let (y, h) = level::measurement(&n_b, &self.x);
                if let UpdateOutcome::Applied { .. } =
                    update3(&mut self.x, &mut self.cov, &y, &h, &noise, None)
                {
                    self.stats.level_ground_updates += 1;
                }
            }
            _ => self.stats.level_ground_refused += 1,
        }
    }

    /// The base above the ground its feet stand on, world z: the mean depth of the flagged
    /// feet's soles (all four if none is flagged) below the base, levelled by `orientation`.
    fn height_above_feet(
        &self,
        s: &SensorSample,
        orientation: &UnitQuaternion<f64>,
    ) -> Vector3<f64> {
        let any = s.foot_contact.contains(&1);
        let (mut depth, mut feet) = (0.0, 0.0);
        for leg in Leg::ALL {
            if any && s.foot_contact[leg.index()] != 1 {
                continue;
            }
            let foot = orientation * self.legs[leg.index()].0;
            depth += -foot.z + self.model.foot_radius(leg);
            feet += 1.0;
        }
        Vector3::new(0.0, 0.0, depth / feet)
    }

    /// Foot positions in the world and the bias-corrected rate, for the estimate.
    fn finish_tick(&mut self, w_m: &Vector3<f64>) {
        for (world, (base, _)) in self.foot_world.iter_mut().zip(&self.legs) {
            *world = self.x.position + self.x.orientation * base;
        }
        self.omega = w_m - self.x.gyro_bias;
    }

    /// The wire estimate of the current state (header left for the runtime to stamp).
    pub fn estimate(&self) -> Estimate {
        let q = self.x.orientation.quaternion();
        let mut e = Estimate {
            position: self.x.position.into(),
            velocity: self.x.velocity.into(),
            orientation: [q.w, q.i, q.j, q.k],
            angular_velocity: self.omega.into(),
            accel_bias: self.x.accel_bias.into(),
            gyro_bias: self.x.gyro_bias.into(),
            stance_confidence: self.stance_confidence,
            rejected_samples: self.stats.rejected_samples,
            gated_updates: self.stats.gated_updates(),
            aligned: u8::from(self.initialized),
            ..Estimate::default()
        };
        for (k, d) in e.covariance_diagonal.iter_mut().enumerate() {
            *d = self.cov[(k, k)];
        }
        for (leg, p) in self.foot_world.iter().enumerate() {
            e.foot_position[3 * leg..3 * leg + 3].copy_from_slice(p.as_slice());
        }
        e
    }
}

/// Every field the filter reads is finite (the GPS position only on a fix).
pub fn sample_is_finite(s: &SensorSample) -> bool {
    let all = |a: &[f64]| a.iter().all(|v| v.is_finite());
    all(&s.imu_specific_force)
        && all(&s.imu_angular_rate)
        && all(&s.joint_position)
        && all(&s.joint_velocity)
        && all(&s.joint_torque)
        && all(&s.foot_normal_force)
        && (s.gps_valid != 1 || all(&s.gps_position))
}
