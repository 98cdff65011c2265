//! Paper A's second baseline ("ZMP Control", Table 2): a zero-moment-point stance controller on
//! the same gait ([`crate::gait`]), swing spline and Raibert foothold ([`crate::swing`]) as the
//! `vmc` baseline. Paper A does not define it; this is the textbook form:
//!
//! 1. Support plane: [`GroundPlane`], the least-squares plane through the four feet's last
//!    stance points (slopes low-pass filtered). All stance quantities live in its frame
//!    S = (t1 heading, t2, n normal), origin under the COM, so a slope is "flat ground with
//!    tilted gravity" and the friction pyramid is about the plane's normal.
//! 2. LIPM: COM height h above the plane, omega = sqrt(g_n / h). A DCM (capture point) law
//!    gives the tangential COM acceleration; a spring-damper holds h.
//! 3. ZMP criterion: the desired total contact force F and the trunk attitude PD's moment tau
//!    give the generalised ZMP p = c - (h F_t + J tau)/F_n; it is clamped into the support
//!    polygon (trot: the segment between the stance feet; 3-4 feet: their convex hull), shrunk
//!    by a margin. The tangential force is then re-derived from the clamped ZMP so that the
//!    moment about the COM stays tau: what the clamp removes is COM acceleration, not attitude.
//! 4. Distribution ([`distribute`]): normal forces by the lever rule (2 feet), barycentric
//!    weights (3) or the minimum-norm solution (4) with centre of pressure = the clamped ZMP;
//!    tangential forces proportional to them, plus a zero-net-force couple for yaw; each clipped
//!    to the friction pyramid in the plane frame. No QP: the ZMP fixes the solution.

mod distribution;
mod support;

pub use distribution::{ZmpDistribution, ZmpLimits, distribute};
pub use support::SupportPolygon;

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use robot_model::{Leg, RobotModel};
use shared_types::{ControllerDiagnostics, LEGS, TerrainAssessment};

use crate::anchor::Anchor;
use crate::axes::{clamp_along_heading, clamp3, diag};
use crate::diagnostics::{self, TrunkDiagnostics};
use crate::error::ControllerError;
use crate::gait::{EarlyTouchdown, Gait};
use crate::ground::GroundPlane;
use crate::input::ControlInput;
use crate::stepping::{StepTick, Stepping};
use crate::takeover::{self, Start};
use crate::whole_body::{ControlOutput, WholeBody};
use crate::zmp_params::ZmpParams;

const GRAVITY: f64 = 9.81;

/// The `zmp` controller's state.
pub struct Zmp {
    model: RobotModel,
    params: ZmpParams,
    mass: f64,
    gait: Gait,
    anchor: Option<Anchor>,
    /// Support plane through the feet's last stance points.
    ground: GroundPlane,
    /// Horizontal COM reference (world x, y) and heading.
    com_ref: Vector2<f64>,
    yaw_des: f64,
    /// Ramped velocity command, heading frame.
    v_cmd: [f64; 2],
    stepping: Stepping,
    last: Option<ZmpDistribution>,
    early: EarlyTouchdown,
    /// A swap's or restart's predecessor, taken over at the first tick.
    take_over: Option<ControllerDiagnostics>,
}

impl Zmp {
    pub fn new(model: RobotModel, params: ZmpParams) -> Result<Self, ControllerError> {
        params.validate()?;
        let gait = Gait::new(params.gait_period, params.duty_factor, params.phase_offset)?;
        let mass = params.mass.unwrap_or(model.total_mass());
        Ok(Self {
            model,
            mass,
            gait,
            anchor: None,
            ground: GroundPlane::new([Vector3::zeros(); LEGS]),
            com_ref: Vector2::zeros(),
            yaw_des: 0.0,
            v_cmd: [0.0; 2],
            stepping: Stepping::default(),
            last: None,
            early: EarlyTouchdown::default(),
            take_over: None,
            params,
        })
    }

    pub fn params(&self) -> &ZmpParams {
        &self.params
    }

    /// The last tick's force distribution (plane frame) and ZMP, for tests and logging.
    pub fn last_distribution(&self) -> Option<&ZmpDistribution> {
        self.last.as_ref()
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
        self.ground = GroundPlane::new(start.plane_points);
        let inertia = match self.params.inertia {
            Some(d) => diag(&d),
            None => self.model.composite_inertia(&input.q).inertia_com,
        };
        let com = input.position + r_wb * self.model.center_of_mass_base(&input.q);
        self.com_ref = Vector2::new(com.x, com.y);
        self.yaw_des = start.yaw;
        let mut t_start = t;
        if let Some(h) = start.handover {
            // Walking already: no stand phase, the gait at the old controller's phase and its
            // commanded velocity as the ramp's start.
            t_start = t - self.params.stand_time;
            h.resume(&mut self.gait, self.params.duty_factor, &mut self.v_cmd);
        }
        let below = Vector3::new(com.x, com.y, self.ground.height(com.x, com.y));
        let height = match start.handover {
            Some(h) => h.stand_height + h.stand_com.z,
            None => self.ground.normal().dot(&(com - below)),
        };
        let anchor = Anchor {
            t_start,
            t_last: t,
            height: self.params.com_height.unwrap_or(height),
            nominal_foot: start.nominal_foot,
            inertia,
        };
        self.anchor = Some(anchor);
        anchor
    }

    /// One control tick at time `t` (s). Never allocates; never fails (a non-finite input,
    /// or a non-finite result, gives a damping-only command).
    pub fn tick(&mut self, t: f64, input: &ControlInput, instance: u64) -> ControlOutput {
        if !input.is_finite() {
            return ControlOutput::damping_only(instance, self.params.swing_joint_kd);
        }
        let out = self.control(t, input, instance);
        let finite = out
            .command
            .tau_ff
            .iter()
            .chain(&out.command.q_des)
            .all(|v| v.is_finite())
            && out.command.qd_des.iter().all(|v| v.is_finite());
        if finite {
            out
        } else {
            ControlOutput::damping_only(instance, self.params.swing_joint_kd)
        }
    }

    fn control(&mut self, t: f64, input: &ControlInput, instance: u64) -> ControlOutput {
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

        // Command ramp and heading.
        let yaw_rate = if running { p.yaw_rate } else { 0.0 };
        for axis in 0..2 {
            let target = if running { p.velocity[axis] } else { 0.0 };
            let step = p.max_accel * dt;
            self.v_cmd[axis] += (target - self.v_cmd[axis]).clamp(-step, step);
        }
        self.yaw_des += yaw_rate * dt;
        let r_heading = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_des);
        let v_des_xy = (r_heading * Vector3::new(self.v_cmd[0], self.v_cmd[1], 0.0)).xy();

        // Feet, and the support plane through their last stance points.
        let scheduled = self.gait.stance();
        // A foot that landed early supports the body, and its point re-fits the plane at once.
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
                self.ground.set_foot(i, &foot_w[i]);
            }
        }
        let com = input.position + r_wb * self.model.center_of_mass_base(&input.q);
        self.ground.refit(dt / p.ground_time_constant.max(dt));
        let n = self.ground.normal();
        let slope = Vector2::new(-n.x / n.z, -n.y / n.z);
        // A horizontal world vector lifted into the plane (same x, y).
        let lift = |v: &Vector2<f64>| Vector3::new(v.x, v.y, slope.dot(v));
        // Plane frame origin: the plane point under the COM.
        let origin = Vector3::new(com.x, com.y, self.ground.height(com.x, com.y));
        let (_, _, yaw) = input.orientation.euler_angles();
        let heading = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
        let t1 = (heading - n * heading.dot(&n)).normalize();
        let r_s = Matrix3::from_columns(&[t1, n.cross(&t1), n]);
        let r_sw = r_s.transpose();

        // Reference: horizontal COM track at the commanded velocity, error clamped.
        self.com_ref += v_des_xy * dt;
        let e_xy = clamp_along_heading(com.xy() - self.com_ref, &r_heading, p.pos_error_limit);
        self.com_ref = com.xy() - e_xy;
        let v_des = lift(&v_des_xy);
        let w_world = r_wb * input.angular_velocity;
        let v_com = input.velocity + w_world.cross(&(com - input.position));

        // LIPM in the plane frame: c = (c1, c2, h), gravity g_s = R_s' g.
        let c_s = r_sw * (com - origin);
        let g_s = r_sw * Vector3::new(0.0, 0.0, -GRAVITY);
        let g_n = -g_s.z;
        let omega = (g_n.max(1.0) / anchor.height).sqrt();
        let e_c = (r_sw * lift(&e_xy)).xy();
        let e_v = (r_sw * (v_com - v_des)).xy();
        // DCM xi = c + c'/omega; with p' = xi - v_d/omega + (k/omega)(xi - xi_d) the LIPM
        // c'' = omega^2 (c - p') gives the error of xi the decay rate k.
        let e_xi = e_c + e_v / omega;
        let a_t = -omega * (e_v + e_xi * p.dcm_gain);
        let a_n = p.kp_height * (anchor.height - c_s.z) - p.kd_height * (r_sw * v_com).z;
        let a_s = clamp3(Vector3::new(a_t.x, a_t.y, a_n), &p.acc_limit);
        let force_s = (a_s - g_s) * self.mass;

        // Trunk attitude: heading from the command, roll / pitch (partly) along the plane.
        let (pitch_g, roll_g) = self.ground.pitch_roll(self.yaw_des);
        let [follow_roll, follow_pitch] = p.attitude_follows_plane;
        let r_des = Rotation3::from_euler_angles(
            follow_roll * roll_g,
            follow_pitch * pitch_g,
            self.yaw_des,
        );
        let w_des = Vector3::new(0.0, 0.0, yaw_rate);
        let e_r = crate::attitude::orientation_error(&r_des, &input.orientation);
        let ang_acc = clamp3(
            diag(&p.kp_ori) * e_r + diag(&p.kd_ori) * (w_des - w_world),
            &p.ang_acc_limit,
        );
        let inertia_w = r_wb * anchor.inertia * r_wb.transpose();
        let moment_s = r_sw * (inertia_w * ang_acc);

        let feet_s: [Vector2<f64>; LEGS] =
            std::array::from_fn(|i| (r_sw * (foot_w[i] - origin)).xy());
        let limits = ZmpLimits {
            mu: p.mu,
            margin: p.zmp_margin,
            f_max: p.f_max,
        };
        let dist = distribute(&feet_s, &stance, &c_s, &force_s, &moment_s, &limits);
        self.last = Some(dist);
        let forces_w: [Vector3<f64>; LEGS] = std::array::from_fn(|i| r_s * dist.forces[i]);

        let tick = StepTick {
            model: &self.model,
            gait: &self.gait,
            ground: &self.ground,
            input,
            r_wb: &r_wb,
            foot_b: &foot_b,
            foot_w: &foot_w,
            w_world: &w_world,
            v_des: &v_des,
            w_des: &w_des,
            heading: &r_heading,
            nominal_foot: &anchor.nominal_foot,
            support: &stance,
            forces: &forces_w,
            scheduled: &scheduled,
            gains: p.step_gains(),
        };
        let swing_force = |_, e, e_dot| diag(&p.swing_kp) * e + diag(&p.swing_kd) * e_dot;
        self.stepping
            .command(&tick, swing_force, &mut command, &mut diagnostics);
        let trunk = TrunkDiagnostics {
            mass: self.mass,
            velocity: (&v_des, &input.velocity),
            angular_momentum: (&(inertia_w * w_des), &(inertia_w * w_world)),
            orientation: &r_des,
            disturbance: &Vector3::zeros(),
            step_period: self.gait.walking_period(),
        };
        diagnostics::write_trunk(&mut diagnostics, &trunk);
        // No QP: status "solved", no iterations, no failures.
        ControlOutput {
            command,
            diagnostics,
        }
    }
}

impl WholeBody for Zmp {
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        _terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        Zmp::tick(self, t, input, instance)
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

    fn take_over(&mut self, from: &ControllerDiagnostics) -> bool {
        let started = self.anchor.is_some();
        let duty = self.params.duty_factor;
        takeover::accept(&mut self.take_over, started, &mut self.gait, from, duty)
    }

    fn end_take_over(&mut self) {
        let _ = self
            .gait
            .set_timing(self.params.gait_period, self.params.duty_factor);
    }

    /// The ZMP distribution is closed-form: it cannot fail.
    fn qp_failures(&self) -> u64 {
        0
    }
}
