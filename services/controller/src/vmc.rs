//! Paper A's baseline whole-body controller: virtual model control on the trunk, foot forces
//! from the QP ([`crate::qp`]), stance torques by Jacobian transpose, swing feet on the
//! spline to a Raibert-style foothold ([`crate::swing`]), all on a periodic gait.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use robot_model::{Leg, RobotModel};
use shared_types::{ControllerDiagnostics, LEGS, TerrainAssessment};

use crate::anchor::Anchor;
use crate::axes::{clamp_along_heading, clamp3, diag};
use crate::diagnostics::{self, TrunkDiagnostics};
use crate::error::ControllerError;
use crate::gait::Gait;
use crate::ground::GroundPlane;
use crate::input::ControlInput;
use crate::qp::{ForceQp, QpOutput, tuned_settings};
use crate::stepping::{StepTick, Stepping};
use crate::takeover::{self, Start};
use crate::terrain_adapt::TerrainAdapt;
use crate::vmc_params::VmcParams;
use crate::whole_body::{ControlOutput, WholeBody};

const GRAVITY_Z: f64 = 9.81;

/// The controller's state.
pub struct Vmc {
    model: RobotModel,
    params: VmcParams,
    mass: f64,
    gait: Gait,
    qp: ForceQp,
    anchor: Option<Anchor>,
    /// Desired base position (x, y tracked, z from the height) and heading.
    p_des: Vector3<f64>,
    yaw_des: f64,
    /// Ramped velocity command, heading frame.
    v_cmd: [f64; 2],
    stepping: Stepping,
    /// Height of each foot at its last stance (the ground under it).
    ground_z: [f64; LEGS],
    /// Plane through the last stance points of the feet.
    ground: GroundPlane,
    /// Paper A's terrain adaptation (`terrain-vmc`); `None`: the original VMC.
    adapt: Option<TerrainAdapt>,
    /// Gait cycle of the last assessment taken.
    assessed_cycle: Option<u64>,
    /// Net foot force on the robot of the previous tick (f_pre of F_c).
    previous_foot_force: Vector3<f64>,
    /// A swap's hand-over, applied at the next tick.
    take_over: Option<ControllerDiagnostics>,
}

impl Vmc {
    pub fn new(model: RobotModel, params: VmcParams) -> Result<Self, ControllerError> {
        params.validate()?;
        let gait = Gait::new(params.gait_period, params.duty_factor, params.phase_offset)?;
        let qp = ForceQp::new(params.qp, &tuned_settings())?;
        let mass = params.mass.unwrap_or(model.total_mass());
        Ok(Self {
            model,
            mass,
            gait,
            qp,
            anchor: None,
            p_des: Vector3::zeros(),
            yaw_des: 0.0,
            v_cmd: [0.0; 2],
            stepping: Stepping::default(),
            ground_z: [0.0; LEGS],
            ground: GroundPlane::new([Vector3::zeros(); LEGS]),
            adapt: None,
            assessed_cycle: None,
            previous_foot_force: Vector3::zeros(),
            take_over: None,
            params,
        })
    }

    /// Paper A's terrain-aware VMC (`terrain-vmc`): the same controller adapted by the
    /// terrain evaluator's assessment ([`crate::terrain_adapt`]).
    pub fn terrain_aware(model: RobotModel, params: VmcParams) -> Result<Self, ControllerError> {
        let mut vmc = Self::new(model, params)?;
        vmc.adapt = Some(TerrainAdapt::new(params.terrain)?);
        Ok(vmc)
    }

    pub fn params(&self) -> &VmcParams {
        &self.params
    }

    pub fn qp_failures(&self) -> u64 {
        self.qp.failures()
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
        for (z, p) in self.ground_z.iter_mut().zip(&start.plane_points) {
            *z = p.z;
        }
        self.ground = GroundPlane::new(start.plane_points);
        let inertia = match self.params.inertia {
            Some(d) => diag(&d),
            None => self.model.composite_inertia(&input.q).inertia_com,
        };
        self.p_des = input.position;
        self.yaw_des = start.yaw;
        let mut t_start = t;
        if let Some(h) = start.handover {
            // Walking already: no stand phase, the gait at the old controller's phase, its
            // forces as x_pre and its commanded velocity as the ramp's start.
            t_start = t - self.params.stand_time;
            h.resume(&mut self.gait, self.params.duty_factor, &mut self.v_cmd);
            self.qp.set_previous(h.forces);
            self.previous_foot_force = h.forces.iter().sum();
        }
        let anchor = Anchor {
            t_start,
            t_last: t,
            height: self.params.body_height.unwrap_or(match start.handover {
                Some(h) => h.stand_height,
                None => input.position.z - start.ground,
            }),
            nominal_foot: start.nominal_foot,
            inertia,
        };
        self.anchor = Some(anchor);
        anchor
    }

    /// Takes a new terrain assessment (once per gait cycle): the velocity factors, force
    /// scaling and compensation gains, and the gait period T_fc.
    fn take_assessment(&mut self, terrain: Option<&TerrainAssessment>) {
        let (Some(adapt), Some(a)) = (self.adapt.as_mut(), terrain) else {
            return;
        };
        if self.assessed_cycle == Some(a.gait_cycle) {
            return;
        }
        self.assessed_cycle = Some(a.gait_cycle);
        adapt.set_assessment(a);
        let period = adapt.period(self.params.gait_period);
        // Only fails on an invalid period, which the clamps in TerrainAdapt rule out.
        let _ = self.gait.set_timing(period, self.params.duty_factor);
    }

    /// One control tick at time `t` (s) with the newest terrain assessment (used by
    /// `terrain-vmc` only). Never allocates; never fails (a non-finite input gives a
    /// damping-only command).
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
        // A copy (plain numbers, no heap): the tick below mutates other fields of self.
        let p = self.params;
        let dt = anchor.advance(t);
        self.anchor = Some(anchor);

        self.take_assessment(terrain);
        if !self.gait.running() && anchor.stood(t, p.stand_time) {
            self.gait.start();
        }
        self.gait.advance(dt);
        let running = self.gait.running();

        // Command ramp and the desired trajectory of the base.
        let yaw_rate = if running { p.yaw_rate } else { 0.0 };
        self.yaw_des += yaw_rate * dt;
        let r_heading = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_des);
        let adaptation = self.adapt.as_mut().map(|a| {
            a.observe(dt, &input.velocity, &self.previous_foot_force, self.mass);
            a.adaptation(p.gait_period, self.mass, &r_heading)
        });
        let velocity_scale = adaptation.map_or([1.0; 2], |a| a.velocity_scale);
        for ((v_cmd, v), scale) in self.v_cmd.iter_mut().zip(p.velocity).zip(velocity_scale) {
            let target = if running { scale * v } else { 0.0 };
            let step = p.max_accel * dt;
            *v_cmd += (target - *v_cmd).clamp(-step, step);
        }
        let v_des = r_heading * Vector3::new(self.v_cmd[0], self.v_cmd[1], 0.0);
        let w_des = Vector3::new(0.0, 0.0, yaw_rate);
        self.p_des += v_des * dt;
        let lag = (self.p_des - input.position).xy();
        let lag = clamp_along_heading(lag, &r_heading, p.pos_error_limit);
        self.p_des.x = input.position.x + lag.x;
        self.p_des.y = input.position.y + lag.y;

        let stance = self.gait.stance();
        let mut foot_b = [Vector3::zeros(); LEGS];
        let mut foot_w = [Vector3::zeros(); LEGS];
        for leg in Leg::ALL {
            let i = leg.index();
            foot_b[i] = self.model.foot_position_base(&input.q, leg);
            foot_w[i] = input.position + r_wb * foot_b[i];
            if stance[i] {
                self.ground_z[i] = foot_w[i].z;
                self.ground.set_foot(i, &foot_w[i]);
            }
        }
        self.ground.refit(dt / p.ground_time_constant.max(dt));
        // The trunk follows the ground's slope by `slope_follow` (0: level, paper A's baseline
        // reading; 1: parallel to the plane), which keeps the legs inside their workspace on
        // ramps.
        let (pitch_g, roll_g) = self.ground.pitch_roll(self.yaw_des);
        let r_des = Rotation3::from_euler_angles(
            p.slope_follow[0] * roll_g,
            p.slope_follow[1] * pitch_g,
            self.yaw_des,
        );
        let normal = self.ground.normal();
        let ground = self.ground_z.iter().sum::<f64>() / LEGS as f64;
        self.p_des.z = ground + anchor.height;

        // Virtual model: spring-dampers on the base pose give the desired trunk accelerations.
        let e_p = self.p_des - input.position;
        let w_world = r_wb * input.angular_velocity;
        let acc_des = clamp3(
            diag(&p.kp_pos) * e_p + diag(&p.kd_pos) * (v_des - input.velocity),
            &p.acc_limit,
        );
        let e_r = crate::attitude::orientation_error(&r_des, &input.orientation);
        let ang_acc_des = clamp3(
            diag(&p.kp_ori) * e_r + diag(&p.kd_ori) * (w_des - w_world),
            &p.ang_acc_limit,
        );
        let inertia_w = r_wb * anchor.inertia * r_wb.transpose();
        let com = input.position + r_wb * self.model.center_of_mass_base(&input.q);
        // Paper A: b = [F_vm - M g + F_c; T_vm], with terrain-vmc's stance forces scaled by
        // (1 + D_sigma): the virtual wrench F_vm, T_vm, not the weight (a constant push).
        let mut force_des = self.mass * acc_des;
        let mut torque_des = inertia_w * ang_acc_des;
        if let Some(a) = adaptation {
            [force_des, torque_des] = a.apply(&force_des, &torque_des);
        }
        let force_des = force_des + self.mass * Vector3::new(0.0, 0.0, GRAVITY_Z);
        let b = Vector6::new(
            force_des.x,
            force_des.y,
            force_des.z,
            torque_des.x,
            torque_des.y,
            torque_des.z,
        );
        let r: [Vector3<f64>; LEGS] = std::array::from_fn(|i| foot_w[i] - com);
        self.qp.set_heading(self.yaw_des);
        let qp: QpOutput = self.qp.solve_on(&stance, &r, &b, &normal);
        self.previous_foot_force = qp.forces.iter().sum();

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
            forces: &qp.forces,
            scheduled: &stance,
            gains: p.step_gains(),
        };
        let swing_force = |_, e, e_dot| diag(&p.swing_kp) * e + diag(&p.swing_kd) * e_dot;
        self.stepping
            .command(&tick, swing_force, &mut command, &mut diagnostics);
        let disturbance = adaptation.map_or(Vector3::zeros(), |a| a.compensation);
        let trunk = TrunkDiagnostics {
            mass: self.mass,
            velocity: (&v_des, &input.velocity),
            angular_momentum: (&(inertia_w * w_des), &(inertia_w * w_world)),
            orientation: &r_des,
            disturbance: &disturbance,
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

impl WholeBody for Vmc {
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        Vmc::tick(self, t, input, terrain, instance)
    }

    fn uses_terrain(&self) -> bool {
        self.adapt.is_some()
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

    /// Under `terrain-vmc`, `period` is T_f, the period before the terrain shortens it.
    fn set_gait_timing(&mut self, period: f64, duty: f64) -> Result<(), ControllerError> {
        self.gait.set_timing(period, duty)?;
        self.params.gait_period = period;
        self.params.duty_factor = duty;
        if let Some(adapt) = &self.adapt {
            let period = adapt.period(period);
            self.gait.set_timing(period, duty)?;
        }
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
        // Keeps the phase; terrain-vmc shortens it again at its next assessment.
        let _ = self
            .gait
            .set_timing(self.params.gait_period, self.params.duty_factor);
    }

    fn qp_failures(&self) -> u64 {
        Vmc::qp_failures(self)
    }
}
