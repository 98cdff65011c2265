//! The simulated robot: rigid-body dynamics (robot_model's ABA) plus foot contact, joint
//! PD-plus-feed-forward actuation, the drives' torque disturbance, passive joint friction,
//! pushes and sensors, stepped at a fixed physics substep. IPC-free: the `sim_plant` binary drives it tick by tick.

use crate::actuator_disturbance::{ActuatorDisturbance, ActuatorDisturbanceConfig};
use crate::contact::{ContactOutput, ContactParams};
use crate::contact_stability;
use crate::error::{ConfigError, finite, finite3, non_negative};
use crate::joint_stop::JointStop;
use crate::sensors::{EncoderSample, FootContactSample, GpsSample, ImuSample};
use crate::{N_FEET, N_JOINTS, PlantWorld, PlantWorldConfig};
use nalgebra::{SVector, UnitQuaternion, Vector3};
use robot_model::{BodyId, ExternalForces, Leg, PassiveOptions, RobotModel, RobotState};
use serde::{Deserialize, Serialize};

type Vec12 = SVector<f64, N_JOINTS>;

/// A joint command: `tau = tau_ff + kp (q_des - q) + kd (qd_des - qd)` per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    pub tau_ff: [f64; N_JOINTS],
    pub q_des: [f64; N_JOINTS],
    pub qd_des: [f64; N_JOINTS],
    pub kp: [f64; N_JOINTS],
    pub kd: [f64; N_JOINTS],
}

impl Actuation {
    /// Whether every field is finite (a NaN or infinite command is never applied).
    pub fn is_finite(&self) -> bool {
        [&self.tau_ff, &self.q_des, &self.qd_des, &self.kp, &self.kd]
            .iter()
            .all(|a| a.iter().all(|v| v.is_finite()))
    }
}

/// Where and how the robot starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialState {
    /// Base position in the plane, m.
    pub x: f64,
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Joint angles per leg (hip, thigh, calf), rad.
    pub leg_pose: [f64; 3],
    /// Height of the feet above the terrain at the start, m (0: touching).
    pub drop_height: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            leg_pose: [0.0, 0.8, -1.6],
            drop_height: 0.0,
        }
    }
}

/// Physics settings of the plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Fixed physics substep, s. The tick must be a whole number of substeps.
    pub dt: f64,
    /// Joint damping of the safe mode, N m s / rad (tau = -kd qd).
    pub safe_mode_damping: f64,
    /// Apply the URDF's joint damping and friction.
    pub passive_joints: bool,
    /// Reflected rotor inertia per joint, kg m^2 (URDF has no field for it). The A1's motors
    /// (gear ratio about 9) add about 0.01, the Menagerie's value; without it the light calf
    /// makes the explicit PD and friction terms unstable at millisecond substeps.
    pub armature: f64,
    /// The joints' end stops at the URDF's position limits ([`crate::joint_stop`]): stiffness,
    /// N m / rad past the limit (0: no stops), and damping, N m s / rad.
    pub joint_stop_stiffness: f64,
    pub joint_stop_damping: f64,
    /// Torque the drives add beyond the command ([`crate::actuator_disturbance`]).
    pub actuator_disturbance: ActuatorDisturbanceConfig,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        // 0.5 ms: stable for the contact stiffness (see docs/plant.md), 2 substeps per 1 kHz tick.
        Self {
            dt: 0.0005,
            safe_mode_damping: 4.0,
            passive_joints: true,
            armature: 0.01,
            // Stable at the 0.5 ms substep: the calf's ~0.015 kg m² about the knee gives
            // ~260 rad/s against a limit of 4000 rad/s.
            joint_stop_stiffness: 1000.0,
            joint_stop_damping: 5.0,
            actuator_disturbance: ActuatorDisturbanceConfig::default(),
        }
    }
}

/// Everything one tick produced, in the project's conventions.
#[derive(Debug, Clone, Copy)]
pub struct TickOutput {
    pub imu: ImuSample,
    pub encoders: EncoderSample,
    pub measured_torque: [f64; N_JOINTS],
    pub foot_contact: FootContactSample,
    pub gps: GpsSample,
}

/// The simulated robot and its world.
pub struct Plant {
    model: RobotModel,
    world: PlantWorld,
    physics: PhysicsConfig,
    passive: PassiveOptions,
    state: RobotState,
    /// Substeps integrated so far: the sim time is this times dt, not a running sum of dt,
    /// which drifts (2e-8 s after 1000 s) off the runtime's integer tick clock.
    substeps_done: u64,
    substeps: u32,
    effort_limit: [f64; N_JOINTS],
    lower_limit: [f64; N_JOINTS],
    upper_limit: [f64; N_JOINTS],
    stop: JointStop,
    disturbance: Option<ActuatorDisturbance>,
    /// Last applied joint torque (after clamping), N m.
    applied_torque: Vec12,
    /// World-frame base acceleration averaged over the last tick (velocity change / tick), as
    /// an IMU integrating over its sample period measures it; a single substep's value would
    /// alias the contact and actuator dynamics into the accelerometer.
    base_acc_world: Vector3<f64>,
    contacts: [ContactOutput; N_FEET],
    push_force: Vector3<f64>,
    safe_mode: bool,
    safe_mode_events: u64,
    rejected_commands: u64,
}

impl Plant {
    /// Builds the plant for a tick of `tick_dt` seconds.
    pub fn new(
        model: RobotModel,
        world_config: &PlantWorldConfig,
        physics: PhysicsConfig,
        initial: &InitialState,
        tick_dt: f64,
    ) -> Result<Self, ConfigError> {
        if !(physics.dt > 0.0 && physics.dt.is_finite()) {
            return Err(ConfigError::Invalid {
                field: "physics.dt".into(),
                reason: "must be positive".into(),
            });
        }
        let substeps = (tick_dt / physics.dt).round();
        if substeps < 1.0 || (substeps * physics.dt - tick_dt).abs() > 1e-9 {
            return Err(ConfigError::Invalid {
                field: "physics.dt".into(),
                reason: format!(
                    "the tick ({tick_dt} s) must be a whole number of substeps of {} s",
                    physics.dt
                ),
            });
        }
        if !(physics.armature >= 0.0 && physics.armature.is_finite()) {
            return Err(ConfigError::Invalid {
                field: "physics.armature".into(),
                reason: "must be zero or positive".into(),
            });
        }
        non_negative("physics.safe_mode_damping", physics.safe_mode_damping)?;
        validate_drives(&model)?;
        validate_initial(initial, &model)?;
        let stop = JointStop {
            stiffness: physics.joint_stop_stiffness,
            damping: physics.joint_stop_damping,
        };
        for (field, v) in [
            ("physics.joint_stop_stiffness", stop.stiffness),
            ("physics.joint_stop_damping", stop.damping),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(ConfigError::Invalid {
                    field: field.into(),
                    reason: "must be zero or positive".into(),
                });
            }
        }
        // The run's noise seed, as the sensors' (each draws its own stream of it).
        let disturbance = ActuatorDisturbance::new(
            &physics.actuator_disturbance,
            world_config.sensors.seed,
            physics.dt,
        )?;
        let mut model = model;
        model.set_armature([physics.armature; N_JOINTS]);
        let world = PlantWorld::new(world_config, tick_dt)?;
        let state = initial_state(&model, &world, initial);
        if let Some((mass, leg)) = contact_stability::lightest_foot_mass(&model, &state) {
            contact_stability::check(&world.contact, physics.dt, mass, leg)?;
        }
        let effort_limit = model.effort_limits();
        let model_limits = (model.lower_limits(), model.upper_limits());
        let mut plant = Self {
            model,
            world,
            passive: PassiveOptions {
                damping: physics.passive_joints,
                friction: physics.passive_joints,
                ..PassiveOptions::default()
            },
            physics,
            state,
            substeps_done: 0,
            substeps: substeps as u32,
            effort_limit,
            lower_limit: model_limits.0,
            upper_limit: model_limits.1,
            stop,
            disturbance,
            applied_torque: Vec12::zeros(),
            base_acc_world: Vector3::zeros(),
            contacts: [ContactOutput::default(); N_FEET],
            push_force: Vector3::zeros(),
            safe_mode: false,
            safe_mode_events: 0,
            rejected_commands: 0,
        };
        plant.update_contacts_only();
        Ok(plant)
    }

    /// Advances one tick under `command` (`None`: no valid command for this tick, so the plant
    /// is in its safe damping mode).
    pub fn advance(&mut self, command: Option<&Actuation>) {
        let command = match command {
            Some(c) if c.is_finite() => Some(c),
            Some(_) => {
                self.rejected_commands += 1;
                None
            }
            None => None,
        };
        let entering_safe = command.is_none() && !self.safe_mode;
        if entering_safe {
            self.safe_mode_events += 1;
        }
        self.safe_mode = command.is_none();
        let v_start = self.state.base_lin_vel;
        let mut torque_sum = Vec12::zeros();
        for _ in 0..self.substeps {
            torque_sum += self.substep(command);
        }
        let tick = self.physics.dt * f64::from(self.substeps);
        self.base_acc_world = (self.state.base_lin_vel - v_start) / tick;
        self.applied_torque = torque_sum / f64::from(self.substeps);
    }

    /// One physics substep; returns the joint torque it applied.
    fn substep(&mut self, command: Option<&Actuation>) -> Vec12 {
        let dt = self.physics.dt;
        // Actuation is recomputed every substep, as a motor driver's PD loop runs faster than
        // the command rate.
        let mut tau = Vec12::zeros();
        for j in 0..N_JOINTS {
            let q = self.state.q[j];
            let qd = self.state.qd[j];
            let t = match command {
                Some(c) => c.tau_ff[j] + c.kp[j] * (c.q_des[j] - q) + c.kd[j] * (c.qd_des[j] - qd),
                None => -self.physics.safe_mode_damping * qd,
            };
            // Finite gains and targets can still give NaN (an infinite gain times a zero
            // error): that joint gets the safe mode's damping instead.
            let t = if t.is_nan() {
                -self.physics.safe_mode_damping * qd
            } else {
                t
            };
            tau[j] = t.clamp(-self.effort_limit[j], self.effort_limit[j]);
        }
        let mut ext = ExternalForces::NONE;
        for leg in Leg::ALL {
            let p = self.model.foot_position_world(&self.state, leg);
            let v = self.model.foot_velocity_world(&self.state, leg);
            let contact = self.foot_contact(leg);
            let out = self.world.feet[leg.index()].step(&contact, &self.world.terrain, &p, &v);
            if out.in_contact {
                ext.add_point_force(BodyId::foot(leg), out.force, p);
            }
            self.contacts[leg.index()] = out;
        }
        if let Some(corners) = self.model.trunk_corners() {
            // A fallen robot lies on its trunk: its box's corners meet the ground as points
            // (the foot model with no radius). Walking, they never touch.
            let trunk = ContactParams {
                foot_radius: 0.0,
                ..self.world.contact
            };
            let r = self.state.base_quat.to_rotation_matrix();
            for (corner, c) in self.world.trunk.iter_mut().zip(corners) {
                let p = self.state.base_pos + r * c;
                let v = self.state.base_lin_vel + r * self.state.base_ang_vel.cross(c);
                let out = corner.step(&trunk, &self.world.terrain, &p, &v);
                if out.in_contact {
                    ext.add_point_force(BodyId::BASE, out.force, p);
                }
            }
        }
        let (push_force, push_moment) = self
            .world
            .pushes
            .wrench_at(self.time(), &self.state.base_quat);
        self.push_force = push_force;
        if push_force != Vector3::zeros() {
            // wrench_at's moment is about the trunk origin; add_wrench wants it about the
            // world origin.
            let about_origin = push_moment + self.state.base_pos.cross(&push_force);
            ext.add_wrench(BodyId::BASE, push_force, about_origin);
        }
        let mut total = tau + self.model.passive_torques(&self.state.qd, &self.passive);
        if let Some(d) = self.disturbance.as_mut() {
            total += Vec12::from(d.step());
        }
        for j in 0..N_JOINTS {
            let (q, qd) = (self.state.q[j], self.state.qd[j]);
            if let Some(t) = self
                .stop
                .torque(q, qd, self.lower_limit[j], self.upper_limit[j])
            {
                total[j] += t;
            }
        }
        let acc = self.model.forward_dynamics(&self.state, &total, &ext);
        self.state = robot_model::integrate_semi_implicit(&self.state, &acc, dt);
        self.substeps_done += 1;
        tau
    }

    /// The contact model of one foot: the world's, with the robot's foot sphere (a world
    /// setting it is not).
    fn foot_contact(&self, leg: Leg) -> ContactParams {
        ContactParams {
            foot_radius: self.model.foot_radius(leg),
            ..self.world.contact
        }
    }

    /// Contact outputs for the current state without stepping (for the first tick's sensors).
    fn update_contacts_only(&mut self) {
        for leg in Leg::ALL {
            let p = self.model.foot_position_world(&self.state, leg);
            let mut probe = self.world.feet[leg.index()];
            let contact = self.foot_contact(leg);
            self.contacts[leg.index()] =
                probe.step(&contact, &self.world.terrain, &p, &Vector3::zeros());
        }
    }

    /// Samples every sensor at the current time.
    pub fn sense(&mut self) -> TickOutput {
        let q: [f64; N_JOINTS] = self.state.q.into();
        let tau: [f64; N_JOINTS] = self.applied_torque.into();
        let normal: [f64; N_FEET] = std::array::from_fn(|i| self.contacts[i].normal_force);
        let time = self.time();
        let sensors = &mut self.world.sensors;
        TickOutput {
            imu: sensors.imu.sample(
                &self.state.base_quat,
                &self.base_acc_world,
                &self.state.base_ang_vel,
            ),
            encoders: sensors.encoders.sample(&q),
            measured_torque: sensors.joint_torque.sample(&tau),
            foot_contact: sensors.foot_contact.sample(&normal),
            gps: sensors.gps.sample(time, &self.state.base_pos),
        }
    }

    /// Whether the simulation still holds a finite state. It does not once the integration
    /// has blown up (a gain or contact stiffness beyond the explicit step's stability), and
    /// then nothing the plant senses means anything.
    pub fn is_finite(&self) -> bool {
        self.state.is_finite()
    }

    pub fn state(&self) -> &RobotState {
        &self.state
    }
    pub fn model(&self) -> &RobotModel {
        &self.model
    }
    pub fn world(&self) -> &PlantWorld {
        &self.world
    }
    /// Sim time, s.
    pub fn time(&self) -> f64 {
        self.substeps_done as f64 * self.physics.dt
    }
    pub fn applied_torque(&self) -> &Vec12 {
        &self.applied_torque
    }
    pub fn base_acceleration(&self) -> &Vector3<f64> {
        &self.base_acc_world
    }
    pub fn contacts(&self) -> &[ContactOutput; N_FEET] {
        &self.contacts
    }
    pub fn push_force(&self) -> &Vector3<f64> {
        &self.push_force
    }
    pub fn safe_mode(&self) -> bool {
        self.safe_mode
    }
    pub fn safe_mode_events(&self) -> u64 {
        self.safe_mode_events
    }
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }
}

/// The URDF's drive limits and passive joint terms, which the plant applies as written: a
/// file without `<limit effort>` reads 0 (every torque clamped to nothing), a revolute joint
/// without `<limit>` reads [0, 0] (the end stops pin it), and a negative damping or friction
/// feeds energy into the joint.
fn validate_drives(model: &RobotModel) -> Result<(), ConfigError> {
    let names = model.joint_names();
    for (limits, name) in model.joint_limits().iter().zip(names) {
        let bad = |reason: String| ConfigError::Invalid {
            field: "robot".into(),
            reason: format!("joint `{name}` of `{}`: {reason}", model.name()),
        };
        if !(limits.effort > 0.0 && limits.effort.is_finite()) {
            return Err(bad(format!(
                "<limit effort> is {} N m (a joint without <limit> reads 0); it must be \
                 finite and > 0, since every torque is clamped to it",
                limits.effort
            )));
        }
        // NaN bounds are no interval either.
        if limits.lower.partial_cmp(&limits.upper) != Some(std::cmp::Ordering::Less) {
            return Err(bad(format!(
                "<limit lower upper> is [{}, {}] rad; lower must be below upper",
                limits.lower, limits.upper
            )));
        }
        for (what, v) in [("damping", limits.damping), ("friction", limits.friction)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(bad(format!(
                    "<dynamics {what}> is {v}; it must be finite and >= 0"
                )));
            }
        }
    }
    Ok(())
}

/// The start pose's values: finite, the feet not below the ground, and every joint inside
/// its limits (outside them the end stops would kick the legs in the first substep).
fn validate_initial(initial: &InitialState, model: &RobotModel) -> Result<(), ConfigError> {
    finite("initial.x", initial.x)?;
    finite("initial.y", initial.y)?;
    finite("initial.yaw", initial.yaw)?;
    non_negative("initial.drop_height", initial.drop_height)?;
    finite3("initial.leg_pose", &initial.leg_pose)?;
    let (lower, upper) = (model.lower_limits(), model.upper_limits());
    for (j, name) in model.joint_names().iter().enumerate() {
        let angle = initial.leg_pose[j % 3];
        if !(lower[j]..=upper[j]).contains(&angle) {
            return Err(ConfigError::Invalid {
                field: format!("initial.leg_pose[{}]", j % 3),
                reason: format!(
                    "{angle} rad is outside joint `{name}`'s limits [{}, {}] rad",
                    lower[j], upper[j]
                ),
            });
        }
    }
    Ok(())
}

/// The start pose: legs in `leg_pose`, the lowest foot `drop_height` above the terrain.
fn initial_state(model: &RobotModel, world: &PlantWorld, initial: &InitialState) -> RobotState {
    let mut q = Vec12::zeros();
    for j in 0..N_JOINTS {
        q[j] = initial.leg_pose[j % 3];
    }
    let base_quat = UnitQuaternion::from_euler_angles(0.0, 0.0, initial.yaw);
    let mut state = RobotState {
        base_quat,
        q,
        ..RobotState::default()
    };
    state.base_pos = Vector3::new(initial.x, initial.y, 0.0);
    // Lift the base until every foot sphere clears the terrain under it by drop_height.
    let lift = Leg::ALL
        .iter()
        .map(|&leg| {
            let p = model.foot_position_world(&state, leg);
            world.terrain.height(p.x, p.y) + model.foot_radius(leg) + initial.drop_height - p.z
        })
        .fold(f64::NEG_INFINITY, f64::max);
    state.base_pos.z = lift;
    state
}
