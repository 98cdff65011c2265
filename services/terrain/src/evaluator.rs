//! The per-tick terrain evaluator: (estimate, contact flags, controller diagnostics) ->
//! [`TerrainAssessment`]. Gait cycles end when leg 0's scheduled phase wraps around.

use crate::complexity::ComplexityEstimator;
use crate::config::{ConfigError, TerrainConfig};
use crate::orientation::optimal_orientation;
use crate::tci::{TciEstimator, support_angles};
use robot_model::support::support_normal;
use shared_types::{ControllerDiagnostics, Estimate, TerrainAssessment};
use thiserror::Error;

/// An input the evaluator refused; its state is unchanged.
#[derive(Debug, Error, PartialEq)]
pub enum EvalError {
    /// A field the evaluator reads is NaN or infinite.
    #[error("non-finite input field `{0}`")]
    NonFinite(&'static str),
    /// The estimate's orientation quaternion has (near) zero norm.
    #[error("orientation quaternion has zero norm")]
    ZeroQuaternion,
}

/// Counters for the node's heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EvaluatorStats {
    /// Ticks whose inputs were refused.
    pub rejected_inputs: u64,
    /// Ticks the support normal could not be computed (kept the previous one).
    pub support_fallbacks: u64,
    /// Completed gait cycles.
    pub cycles: u64,
    /// Contact rises not counted as touch-downs: less than `complexity.min_air_time` in the
    /// air (lift-off scuffs, landing bounces), or a second one in a swing (a foot that bounced
    /// off or hopped).
    pub ignored_touchdowns: u64,
    /// Times the walk changed (a motion command, another controller instance) and paper A's
    /// normalization started again.
    pub walk_restarts: u64,
}

/// World x, y, z -> the heading frame of yaw `yaw` (forward, left, up).
fn heading_frame(yaw: f64) -> impl Fn([f64; 3]) -> [f64; 3] {
    let (sin, cos) = yaw.sin_cos();
    move |[x, y, z]| [cos * x + sin * y, cos * y - sin * x, z]
}

/// A phase drop larger than this is a wrap-around (1 -> 0), not jitter.
const WRAP_DROP: f64 = 0.5;

/// The terrain evaluator; all storage is allocated in [`Self::new`].
#[derive(Debug, Clone)]
pub struct Evaluator {
    cfg: TerrainConfig,
    complexity: ComplexityEstimator,
    tci: TciEstimator,
    prev_phase: Option<f64>,
    prev_contact: Option<[bool; 4]>,
    /// Sim time of each foot's last contact fall, ns.
    lifted_at_ns: [Option<u64>; 4],
    /// Each leg's scheduled swing (`stance == 0`) on the last tick.
    swinging: [bool; 4],
    /// The leg's swing has started and has not touched down yet: a swing ends in one landing.
    landing_due: [bool; 4],
    /// Each leg's desired foothold at its last tick of scheduled swing, world frame (the
    /// controller reports the foot itself as desired once the leg is scheduled in stance).
    swing_target: [Option<[f64; 3]>; 4],
    normal: [f64; 3],
    /// The controller instance whose diagnostics the last tick read.
    controller_instance: Option<u64>,
    assessment: TerrainAssessment,
    stats: EvaluatorStats,
}

fn check(values: &[f64], name: &'static str) -> Result<(), EvalError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EvalError::NonFinite(name))
    }
}

impl Evaluator {
    /// A new evaluator; fails on an invalid configuration.
    pub fn new(cfg: TerrainConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            complexity: ComplexityEstimator::new(cfg.complexity.clone())?,
            tci: TciEstimator::new(cfg.taac.clone())?,
            cfg,
            prev_phase: None,
            prev_contact: None,
            lifted_at_ns: [None; 4],
            swinging: [false; 4],
            landing_due: [false; 4],
            swing_target: [None; 4],
            normal: [0.0, 0.0, 1.0],
            controller_instance: None,
            assessment: TerrainAssessment {
                support_normal: [0.0, 0.0, 1.0],
                ..TerrainAssessment::default()
            },
            stats: EvaluatorStats::default(),
        })
    }

    /// One tick. `foot_contact` are the sensor's contact flags (1 = contact). A foot's air
    /// time (`complexity.min_air_time`) is timed by `estimate.header.sim_time_ns`, which the
    /// runtime stamps; a caller outside it must set it. On error the inputs are ignored and
    /// the previous assessment stays.
    pub fn step(
        &mut self,
        estimate: &Estimate,
        foot_contact: &[u8; 4],
        diagnostics: &ControllerDiagnostics,
    ) -> Result<&TerrainAssessment, EvalError> {
        let q = match self.check_inputs(estimate, diagnostics) {
            Ok(q) => q,
            Err(e) => {
                self.stats.rejected_inputs += 1;
                return Err(e);
            }
        };
        // Another controller walks differently: a new walk for paper A's normalization.
        if self
            .controller_instance
            .is_some_and(|i| i != diagnostics.controller_instance)
        {
            self.restart_walk();
        }
        self.controller_instance = Some(diagnostics.controller_instance);
        let [w, x, y, z] = q;
        // Body z axis in the world (third column of R(q)) and yaw (ZYX).
        let body_z = [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ];
        let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));

        // Paper A's x and y are the walk's forward and lateral axes, which the controller's
        // velocity scale (1 - C_m) acts along: its commanded heading, not world x and y. In
        // world axes a turning walk rotates each leg's steady offset and the trot's sway from
        // x into y, which the sliding normalization reads as terrain.
        // The swing target is held in the world and turned with the touch-down's own heading:
        // positions turned at two headings would differ by the turn times their distance from
        // the world origin.
        let to_heading = heading_frame(diagnostics.desired_orientation[2]);
        let contact = foot_contact.map(|c| c != 0);
        for leg in 0..4 {
            let i = 3 * leg;
            let desired = [
                diagnostics.desired_foothold[i],
                diagnostics.desired_foothold[i + 1],
                diagnostics.desired_foothold[i + 2],
            ];
            // Paper A's desired foot position is the swing's: hold it through the stance,
            // where the measured touch-down usually comes a few ticks after the schedule's.
            let swinging = diagnostics.stance[leg] == 0;
            if swinging || self.swing_target[leg].is_none() {
                self.swing_target[leg] = Some(desired);
            }
            if swinging && !self.swinging[leg] {
                self.landing_due[leg] = true;
            }
            self.swinging[leg] = swinging;
        }
        let now_ns = estimate.header.sim_time_ns;
        let min_air_ns = (self.cfg.complexity.min_air_time * 1e9) as u64;
        if let Some(prev) = self.prev_contact {
            for leg in 0..4 {
                if prev[leg] && !contact[leg] {
                    self.lifted_at_ns[leg] = Some(now_ns);
                }
                if contact[leg] && !prev[leg] {
                    // Only the end of an air phase seen from its start counts: the plant's
                    // first landing (its feet start touching unloaded) is no swing's end.
                    let airborne = self.lifted_at_ns[leg]
                        .is_some_and(|t| now_ns.saturating_sub(t) >= min_air_ns);
                    if !airborne || !self.landing_due[leg] {
                        self.stats.ignored_touchdowns += 1;
                        continue;
                    }
                    self.landing_due[leg] = false;
                    let i = 3 * leg;
                    let counted = self.complexity.touchdown(
                        leg,
                        to_heading([
                            estimate.foot_position[i],
                            estimate.foot_position[i + 1],
                            estimate.foot_position[i + 2],
                        ]),
                        to_heading(self.swing_target[leg].unwrap_or_default()),
                    );
                    if !counted {
                        self.stats.ignored_touchdowns += 1;
                    }
                }
            }
        }
        self.prev_contact = Some(contact);
        let m = &diagnostics;
        self.complexity.push_momentum(
            to_heading([
                m.desired_momentum[0],
                m.desired_momentum[1],
                m.desired_momentum[2],
            ]),
            to_heading([
                m.actual_momentum[0],
                m.actual_momentum[1],
                m.actual_momentum[2],
            ]),
        );

        let phase = diagnostics.gait_phase[0];
        if let Some(prev) = self.prev_phase
            && prev - phase > WRAP_DROP
        {
            let c = self.complexity.end_cycle();
            self.stats.cycles += 1;
            self.assessment.complexity = c.complexity;
            self.assessment.foothold_sigma = c.foothold_sigma;
            self.assessment.momentum_sigma = c.momentum_sigma;
            self.assessment.gait_cycle = self.stats.cycles;
        }
        self.prev_phase = Some(phase);

        match support_normal(&estimate.foot_position, &contact, body_z) {
            Ok(n) => {
                self.normal = n;
                self.tci.push(support_angles(n, yaw));
            }
            // Swing-heavy or degenerate support: keep the last plane.
            Err(_) => self.stats.support_fallbacks += 1,
        }
        let s = self.tci.index();
        let rp = self.cfg.taac.reference_roll_pitch;
        let sup = if self.tci.is_empty() {
            rp
        } else {
            self.tci.mean_angles()
        };
        self.assessment.support_normal = self.normal;
        self.assessment.terrain_complexity_index = s;
        self.assessment.desired_orientation =
            optimal_orientation([rp[0], rp[1], yaw], [sup[0], sup[1], yaw], s);
        Ok(&self.assessment)
    }

    /// Finiteness of every field read; returns the normalized quaternion.
    fn check_inputs(
        &self,
        estimate: &Estimate,
        diagnostics: &ControllerDiagnostics,
    ) -> Result<[f64; 4], EvalError> {
        check(&estimate.orientation, "estimate.orientation")?;
        check(&estimate.foot_position, "estimate.foot_position")?;
        check(
            &diagnostics.desired_foothold,
            "diagnostics.desired_foothold",
        )?;
        check(
            &diagnostics.desired_momentum,
            "diagnostics.desired_momentum",
        )?;
        check(&diagnostics.actual_momentum, "diagnostics.actual_momentum")?;
        check(&diagnostics.gait_phase, "diagnostics.gait_phase")?;
        check(
            &diagnostics.desired_orientation,
            "diagnostics.desired_orientation",
        )?;
        let q = estimate.orientation;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm < 1e-9 {
            return Err(EvalError::ZeroQuaternion);
        }
        Ok(q.map(|v| v / norm))
    }

    /// The current assessment (header left default: the runtime stamps it on publish).
    pub fn assessment(&self) -> TerrainAssessment {
        self.assessment
    }

    /// Counters.
    pub fn stats(&self) -> EvaluatorStats {
        self.stats
    }

    /// The walk was changed (the node calls this for each new motion command; a change of
    /// controller instance does it in [`Self::step`]): paper A's spreads are normalized
    /// against the new walk alone, after its start-up (`complexity.startup_cycles`).
    pub fn restart_walk(&mut self) {
        self.complexity.restart_walk();
        self.stats.walk_restarts += 1;
    }
}
