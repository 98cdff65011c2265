//! Paper B's stiffness-adaptive whole-body controller and its two fixed-stiffness baselines:
//! `sawbc` (adaptive K_v), `hp` (fixed high stiffness) and `sp` (fixed soft stiffness).
//!
//! Per tick: TAAC desired orientation (from the terrain evaluator), the Cartesian impedance
//! T_com,d = M Ẍ_d + D Ė + (K_0 + K_v) E + T_g on the trunk, the whole-body QP over
//! [a, F] ([`wbc_qp`]) with the friction pyramid in the support-plane frame, stance torques
//! τ = -J^T R^T F, swing feet on an impedance K_sw = K_sw,0 + K_sw,v to the gait's swing
//! spline. The stance legs are the gait's, plus feet that landed in the last tenth of their
//! swing ([`crate::gait::EarlyTouchdown`]). docs/papers.md "Controller: paper B" gives each
//! formula and reading.

pub mod observer;
pub mod params;
pub mod stiffness;
pub mod wbc_qp;

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use robot_model::{Leg, RobotModel};
use shared_types::{ControllerDiagnostics, LEGS, TerrainAssessment};

use crate::anchor::Anchor;
use crate::axes::clamp_along_heading;
use crate::diagnostics::{self, TrunkDiagnostics};
use crate::error::ControllerError;
use crate::gait::{EarlyTouchdown, Gait};
use crate::ground::GroundPlane;
use crate::input::ControlInput;
use crate::qp::tuned_settings;
use crate::stepping::{StepTick, Stepping};
use crate::takeover::{self, Start};
use crate::whole_body::{ControlOutput, WholeBody};
use observer::WrenchObserver;
pub use params::{SawbcParams, StiffnessMode};
use stiffness::AdaptiveStiffness;
use wbc_qp::{WbcProblem, WbcQp};

const GRAVITY_Z: f64 = 9.81;

/// The controller's state.
pub struct Sawbc {
    model: RobotModel,
    params: SawbcParams,
    mode: StiffnessMode,
    mass: f64,
    gait: Gait,
    early: EarlyTouchdown,
    qp: WbcQp,
    anchor: Option<Anchor>,
    /// A walking robot's state to take over at the first tick (a swap or a restart).
    take_over: Option<ControllerDiagnostics>,
    p_des: Vector3<f64>,
    yaw_des: f64,
    v_cmd: [f64; 2],
    stepping: Stepping,
    /// Plane through the last stance position of each foot (the ground under the robot).
    plane: GroundPlane,
    k_com: AdaptiveStiffness<6>,
    k_sw: [AdaptiveStiffness<3>; LEGS],
    observer: WrenchObserver,
    /// Wrench of the last commanded forces and gravity (acts until this tick).
    applied: Vector6<f64>,
    /// In shadow (a swap, before the switch-over) the robot stands on the predecessor's
    /// forces, not on this controller's: its newest ones, world frame, for this tick's wrench.
    predecessor_forces: Option<[Vector3<f64>; LEGS]>,
    /// In shadow after a predecessor that reports no forces (a stand): neither its zeros nor
    /// this controller's own forces (which do not act) tell the observer what acts, so it is
    /// held at its start until the take-over ends.
    observer_held: bool,
    probe: SawbcProbe,
}

/// What the last tick computed, heading frame (x, y, z, roll, pitch, yaw), for tests and
/// diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SawbcProbe {
    /// E = desired - actual and its rate.
    pub e: [f64; 6],
    pub e_dot: [f64; 6],
    /// (K_0 + K_v) E + D Ė before the saturation.
    pub feedback_raw: [f64; 6],
    /// The saturated feedback wrench.
    pub feedback: [f64; 6],
    /// The wrench the QP's forces produce about the COM, gravity removed from z (heading frame).
    pub achieved: [f64; 6],
    /// TAAC roll and pitch target, rad.
    pub roll_pitch_des: [f64; 2],
}

fn mul(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| a[i] * b[i])
}

fn split(v: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        v.fixed_rows::<3>(0).into_owned(),
        v.fixed_rows::<3>(3).into_owned(),
    )
}

fn join(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Unit tangent of the plane of upward `normal` along the heading `yaw` (the first friction
/// pyramid axis).
fn tangent_along(normal: &Vector3<f64>, yaw: f64) -> Vector3<f64> {
    let h = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    (h - normal * normal.dot(&h)).normalize()
}

/// Roll and pitch of TAAC from the assessment, if finite; level otherwise.
fn taac_roll_pitch(terrain: Option<&TerrainAssessment>) -> (f64, f64) {
    match terrain {
        Some(t) if t.desired_orientation[..2].iter().all(|v| v.is_finite()) => {
            // Beyond 0.5 rad the assessment is not a body pose this robot can hold.
            (
                t.desired_orientation[0].clamp(-0.5, 0.5),
                t.desired_orientation[1].clamp(-0.5, 0.5),
            )
        }
        _ => (0.0, 0.0),
    }
}

impl Sawbc {
    pub fn new(
        model: RobotModel,
        params: SawbcParams,
        mode: StiffnessMode,
    ) -> Result<Self, ControllerError> {
        params.validate()?;
        let gait = Gait::new(params.gait_period, params.duty_factor, params.phase_offset)?;
        let mass = model.total_mass();
        let qp = WbcQp::new(params.qp, mass, &tuned_settings())?;
        let p = &params;
        let k_sw = AdaptiveStiffness::new(
            p.ksw_v_min,
            p.ksw_v_max,
            [p.gamma2; 3],
            [0.0; 3],
            p.ksw_leak,
        );
        Ok(Self {
            model,
            mode,
            mass,
            gait,
            early: EarlyTouchdown::default(),
            qp,
            anchor: None,
            take_over: None,
            predecessor_forces: None,
            observer_held: false,
            p_des: Vector3::zeros(),
            yaw_des: 0.0,
            v_cmd: [0.0; 2],
            stepping: Stepping::default(),
            plane: GroundPlane::new([Vector3::zeros(); LEGS]),
            k_com: AdaptiveStiffness::new(p.kv_min, p.kv_max(), p.gamma1, p.b_ext, p.kv_leak),
            k_sw: [k_sw; LEGS],
            observer: WrenchObserver::new(p.observer_gain, p.observer_bias_time),
            applied: Vector6::zeros(),
            probe: SawbcProbe::default(),
            params,
        })
    }

    pub fn params(&self) -> &SawbcParams {
        &self.params
    }

    pub fn mode(&self) -> StiffnessMode {
        self.mode
    }

    /// K_com,0 of the mode.
    pub fn base_stiffness(&self) -> [f64; 6] {
        match self.mode {
            StiffnessMode::FixedHigh => self.params.k_high,
            _ => self.params.k_soft,
        }
    }

    /// D_com of the mode: `d_com` for `sp`; for `hp` and `sawbc` scaled by the square root of
    /// their stiffness over sp's (for `sawbc`, K_0 + K_v now), so that a stiffer impedance
    /// keeps sp's damping ratio (ζ = D / 2√(K M)) instead of ringing.
    pub fn damping(&self) -> [f64; 6] {
        let p = &self.params;
        match self.mode {
            StiffnessMode::FixedHigh => {
                std::array::from_fn(|i| p.d_com[i] * (p.k_high[i] / p.k_soft[i]).sqrt())
            }
            StiffnessMode::Adaptive => {
                let kv = self.k_com.kv();
                std::array::from_fn(|i| p.d_com[i] * ((p.k_soft[i] + kv[i]) / p.k_soft[i]).sqrt())
            }
            _ => p.d_com,
        }
    }

    /// K_com,v now (always 0 for `hp` and `sp`).
    pub fn stiffness_variation(&self) -> [f64; 6] {
        self.k_com.kv()
    }

    /// K_com,0 + K_com,v now, heading frame (x, y, z, roll, pitch, yaw).
    pub fn stiffness(&self) -> [f64; 6] {
        let (k0, kv) = (self.base_stiffness(), self.k_com.kv());
        std::array::from_fn(|i| k0[i] + kv[i])
    }

    /// K_sw,v per leg now.
    pub fn swing_stiffness_variation(&self) -> [[f64; 3]; LEGS] {
        self.k_sw.map(|k| k.kv())
    }

    /// The observer's external wrench T_com,e (slow part removed), world frame (N, N m).
    pub fn external_wrench(&self) -> [f64; 6] {
        self.observer.disturbance().into()
    }

    pub fn qp_failures(&self) -> u64 {
        self.qp.failures()
    }

    /// The last tick's errors and wrenches.
    pub fn probe(&self) -> &SawbcProbe {
        &self.probe
    }

    fn anchor(&mut self, t: f64, input: &ControlInput, r_wb: &Matrix3<f64>) -> Anchor {
        if let Some(a) = self.anchor {
            return a;
        }
        let start = Start::new(
            &self.model,
            input,
            r_wb,
            self.take_over.take(),
            &self.params.stand_pose,
            self.mass,
        );
        self.stepping.reset(&start.feet);
        self.plane = GroundPlane::new(start.plane_points);
        self.p_des = input.position;
        self.yaw_des = start.yaw;
        let mut t_start = t;
        if let Some(h) = start.handover {
            // Walking already: no stand phase, the gait at the old controller's phase, its
            // forces as the QP's previous ones and its commanded velocity as the ramp's start.
            t_start = t - self.params.stand_time;
            h.resume(&mut self.gait, self.params.duty_factor, &mut self.v_cmd);
            self.qp.set_previous_forces(h.forces);
        }
        let anchor = Anchor {
            t_start,
            t_last: t,
            height: self.params.body_height.unwrap_or(match start.handover {
                Some(h) => h.stand_height,
                None => input.position.z - self.plane.height(input.position.x, input.position.y),
            }),
            nominal_foot: start.nominal_foot,
            inertia: self.model.composite_inertia(&input.q).inertia_com,
        };
        self.anchor = Some(anchor);
        anchor
    }

    /// One control tick at time `t` (s). Never allocates beyond clarabel's one per solve;
    /// never fails (a non-finite input gives a damping-only command).
    pub fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        if !input.is_finite() {
            return ControlOutput::damping_only(instance, self.params.swing_joint_kd);
        }
        let ControlOutput {
            mut command,
            mut diagnostics,
        } = ControlOutput::blank(instance);
        let r_wb = input.orientation.to_rotation_matrix().into_inner();
        let mut anchor = self.anchor(t, input, &r_wb);
        let p = self.params;
        let dt = anchor.advance(t);
        self.anchor = Some(anchor);

        if !self.gait.running() && anchor.stood(t, p.stand_time) {
            self.gait.start();
        }
        self.gait.advance(dt);
        let running = self.gait.running();

        // Command ramp; its slope is the feed-forward Ẍ_d of the impedance.
        let yaw_rate = if running { p.yaw_rate } else { 0.0 };
        let mut a_cmd = [0.0; 2];
        for ((v_cmd, a), v) in self.v_cmd.iter_mut().zip(&mut a_cmd).zip(p.velocity) {
            let target = if running { v } else { 0.0 };
            let step = (target - *v_cmd).clamp(-p.max_accel * dt, p.max_accel * dt);
            *v_cmd += step;
            *a = if dt > 0.0 { step / dt } else { 0.0 };
        }
        self.yaw_des += yaw_rate * dt;
        let r_head = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_des);
        let rh = r_head.into_inner();

        // Feet, the support plane and the trunk references on it.
        let scheduled = self.gait.stance();
        let stance = self
            .early
            .support(&self.gait, &input.contact, p.early_contact_after);
        let mut foot_b = [Vector3::zeros(); LEGS];
        let mut foot_w = [Vector3::zeros(); LEGS];
        for leg in Leg::ALL {
            let i = leg.index();
            foot_b[i] = self.model.foot_position_base(&input.q, leg);
            foot_w[i] = input.position + r_wb * foot_b[i];
            if stance[i] {
                self.plane.set_foot(i, &foot_w[i]);
            }
        }
        self.plane.refit(dt / p.ground_time_constant.max(dt));
        let normal = self.plane.normal();
        let grad = [-normal.x / normal.z, -normal.y / normal.z];
        let mut v_des = rh * Vector3::new(self.v_cmd[0], self.v_cmd[1], 0.0);
        // Walking on the plane: the height reference rises with it.
        v_des.z = grad[0] * v_des.x + grad[1] * v_des.y;
        let a_des = rh * Vector3::new(a_cmd[0], a_cmd[1], 0.0);
        let w_des = Vector3::new(0.0, 0.0, yaw_rate);
        self.p_des += v_des * dt;
        let lag = (self.p_des - input.position).xy();
        let lag = clamp_along_heading(lag, &r_head, p.pos_error_limit);
        self.p_des.x = input.position.x + lag.x;
        self.p_des.y = input.position.y + lag.y;
        self.p_des.z = self.plane.height(input.position.x, input.position.y) + anchor.height;

        // TAAC orientation: roll and pitch from the evaluator, heading from the command.
        let (roll_d, pitch_d) = taac_roll_pitch(terrain);
        let r_des = Rotation3::from_euler_angles(roll_d, pitch_d, self.yaw_des);
        let w_world = r_wb * input.angular_velocity;

        // Generalised error E = desired - actual and its rate, heading frame.
        let e_lin = rh.transpose() * (self.p_des - input.position);
        let e_ang = rh.transpose() * crate::attitude::orientation_error(&r_des, &input.orientation);
        let ed_lin = rh.transpose() * (v_des - input.velocity);
        let ed_ang = rh.transpose() * (w_des - w_world);
        let e: [f64; 6] = join(&e_lin, &e_ang).into();
        let e_dot: [f64; 6] = join(&ed_lin, &ed_ang).into();

        // External wrench from the momentum balance, then the stiffness update.
        let inertia_w = r_wb * anchor.inertia * r_wb.transpose();
        let com_b = self.model.center_of_mass_base(&input.q);
        let com = input.position + r_wb * com_b;
        let v_com = input.velocity + r_wb * input.angular_velocity.cross(&com_b);
        let momentum = join(&(v_com * self.mass), &(inertia_w * w_world));
        if self.observer_held {
            self.observer.restart();
        } else {
            self.observer.update(&momentum, &self.applied, dt);
        }
        let (te_lin, te_ang) = split(&self.observer.disturbance());
        let t_ext: [f64; 6] = join(&(rh.transpose() * te_lin), &(rh.transpose() * te_ang)).into();
        if self.mode == StiffnessMode::Adaptive && running {
            self.k_com.update(&e, &e_dot, &p.d_com, &t_ext, dt);
        }
        let k = self.stiffness();
        let d = self.damping();
        diagnostics.impedance_stiffness = k;
        diagnostics.impedance_damping = d;

        // Cartesian impedance: T_com,d = M Ẍ_d + D Ė + (K_0 + K_v) E + T_g.
        let fb = mul(&k, &e);
        let damp = mul(&d, &e_dot);
        let fb_h: [f64; 6] =
            std::array::from_fn(|i| (fb[i] + damp[i]).clamp(-p.wrench_limit[i], p.wrench_limit[i]));
        let fb_h = Vector6::from(fb_h);
        let (fl, ft) = split(&fb_h);
        let force_des = rh * fl + a_des * self.mass + Vector3::new(0.0, 0.0, self.mass * GRAVITY_Z);
        let torque_des = rh * ft;
        let target = join(&force_des, &torque_des);

        let prob = WbcProblem {
            target,
            inertia: inertia_w,
            r: std::array::from_fn(|i| foot_w[i] - com),
            normal,
            tangent: tangent_along(&normal, self.yaw_des),
            jacobian_world: Leg::ALL.map(|leg| r_wb * self.model.leg_jacobian(&input.q, leg)),
        };
        let qp = self.qp.solve(&stance, &prob);
        // The wrench of a set of foot forces and gravity about the COM, over the feet `on`.
        let wrench = |forces: &[Vector3<f64>; LEGS], on: &[bool; LEGS]| {
            let mut f_sum = Vector3::new(0.0, 0.0, -self.mass * GRAVITY_Z);
            let mut m_sum = Vector3::zeros();
            for ((f, r), _) in forces.iter().zip(&prob.r).zip(on).filter(|(_, on)| **on) {
                f_sum += f;
                m_sum += r.cross(f);
            }
            (f_sum, m_sum)
        };
        let (f_sum, m_sum) = wrench(&qp.forces, &[true; LEGS]);
        // What the observer is told acted: a foot that has not touched down (a late landing
        // the schedule already loads) pushes on nothing, so its commanded force is left out;
        // counted, its missing load would read as an external wrench every step.
        let applied = self.predecessor_forces.take().unwrap_or(qp.forces);
        let (f, m) = wrench(&applied, &input.contact);
        self.applied = join(&f, &m);
        let (fa, ma) = (rh.transpose() * f_sum, rh.transpose() * m_sum);
        let raw: [f64; 6] = std::array::from_fn(|i| fb[i] + damp[i]);
        self.probe = SawbcProbe {
            e,
            e_dot,
            feedback_raw: raw,
            feedback: fb_h.into(),
            achieved: [fa.x, fa.y, fa.z, ma.x, ma.y, ma.z],
            roll_pitch_des: [roll_d, pitch_d],
        };

        let k_sw0 = match self.mode {
            StiffnessMode::FixedHigh => p.k_sw_high,
            _ => p.k_sw_soft,
        };
        let adaptive = self.mode == StiffnessMode::Adaptive;
        for (k_sw, planted) in self.k_sw.iter_mut().zip(stance) {
            if planted {
                k_sw.relax(dt);
            }
        }
        let tick = StepTick {
            model: &self.model,
            gait: &self.gait,
            ground: &self.plane,
            input,
            r_wb: &r_wb,
            foot_b: &foot_b,
            foot_w: &foot_w,
            w_world: &w_world,
            v_des: &v_des,
            w_des: &w_des,
            heading: &r_head,
            nominal_foot: &anchor.nominal_foot,
            support: &stance,
            forces: &qp.forces,
            scheduled: &scheduled,
            gains: p.step_gains(),
        };
        let k_sw = &mut self.k_sw;
        let swing_force = |i: usize, e: Vector3<f64>, e_dot: Vector3<f64>| {
            let (e, e_dot): ([f64; 3], [f64; 3]) = (e.into(), e_dot.into());
            if adaptive {
                // No force sensing on a swing foot: the external term is 0.
                k_sw[i].update(&e, &e_dot, &p.d_sw, &[0.0; 3], dt);
            }
            let kv = k_sw[i].kv();
            Vector3::from_fn(|a, _| (k_sw0[a] + kv[a]) * e[a] + p.d_sw[a] * e_dot[a])
        };
        self.stepping
            .command(&tick, swing_force, &mut command, &mut diagnostics);
        let trunk = TrunkDiagnostics {
            mass: self.mass,
            velocity: (&v_des, &v_com),
            angular_momentum: (&(inertia_w * w_des), &(inertia_w * w_world)),
            orientation: &r_des,
            disturbance: &te_lin,
            step_period: self.gait.walking_period(),
        };
        diagnostics::write_trunk(&mut diagnostics, &trunk);
        diagnostics.qp_solve_wall_ns = qp.solve_time_ns;
        diagnostics.qp_iterations = qp.iterations;
        diagnostics.qp_status = qp.status as u32;
        diagnostics.qp_failures = self.qp.failures();
        ControlOutput {
            command,
            diagnostics,
        }
    }
}

impl WholeBody for Sawbc {
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        Sawbc::tick(self, t, input, terrain, instance)
    }

    fn set_command(&mut self, velocity: [f64; 2], yaw_rate: f64) {
        if velocity.iter().all(|v| v.is_finite()) && yaw_rate.is_finite() {
            self.params.velocity = velocity;
            self.params.yaw_rate = yaw_rate;
        }
    }

    fn walk_command(&self) -> ([f64; 2], f64) {
        (self.params.velocity, self.params.yaw_rate)
    }

    fn set_gait_timing(&mut self, period: f64, duty: f64) -> Result<(), ControllerError> {
        self.gait.set_timing(period, duty)?;
        self.params.gait_period = period;
        self.params.duty_factor = duty;
        Ok(())
    }

    fn gait_timing(&self) -> (f64, f64) {
        (self.params.gait_period, self.params.duty_factor)
    }

    /// In shadow the wrench observer also takes the predecessor's forces as the applied ones:
    /// its own would read the difference between the two controllers as an external wrench,
    /// and the stiffness would adapt to it. A predecessor without a gait (a stand) reports no
    /// forces: its zeros read the robot's weight as a push (130-150 N in shadow), and so did
    /// this controller's own, so the observer is held until the take-over ends.
    fn take_over(&mut self, from: &ControllerDiagnostics) -> bool {
        let started = self.anchor.is_some();
        let walking = from.step_period.is_finite() && from.step_period > 0.05;
        self.observer_held = !walking;
        if started && !walking {
            self.predecessor_forces = None;
        } else if started {
            let forces = std::array::from_fn(|i| {
                Vector3::new(
                    from.foot_force[3 * i],
                    from.foot_force[3 * i + 1],
                    from.foot_force[3 * i + 2],
                )
            });
            self.predecessor_forces = forces
                .iter()
                .all(|f: &Vector3<f64>| f.iter().all(|v| v.is_finite()))
                .then_some(forces);
        }
        let duty = self.params.duty_factor;
        takeover::accept(&mut self.take_over, started, &mut self.gait, from, duty)
    }

    fn end_take_over(&mut self) {
        self.observer_held = false;
        let _ = self
            .gait
            .set_timing(self.params.gait_period, self.params.duty_factor);
    }

    /// All three modes follow the TAAC orientation, so they differ only in stiffness.
    fn uses_terrain(&self) -> bool {
        true
    }

    fn qp_failures(&self) -> u64 {
        Sawbc::qp_failures(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pyramid's first axis lies in the plane and points along the heading (uphill on a
    /// slope climbed straight), whatever the yaw.
    #[test]
    fn tangent_lies_in_the_plane_along_the_heading() {
        let slope = 0.4f64.tan();
        let normal = Vector3::new(-slope, 0.0, 1.0).normalize();
        let t = tangent_along(&normal, 0.0);
        assert!(t.dot(&normal).abs() < 1e-12 && (t.norm() - 1.0).abs() < 1e-12);
        assert!(
            (t.z.atan2(t.x) - 0.4).abs() < 1e-12,
            "climbs at the slope angle"
        );
        for yaw in [0.7, -2.0, 3.0] {
            let t = tangent_along(&normal, yaw);
            assert!(t.dot(&normal).abs() < 1e-12 && (t.norm() - 1.0).abs() < 1e-12);
            let heading = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
            // In the span of the heading and the normal, on the heading's side.
            assert!(heading.cross(&normal).dot(&t).abs() < 1e-12 && t.dot(&heading) > 0.0);
        }
    }
}
