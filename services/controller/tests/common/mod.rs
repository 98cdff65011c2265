//! Closed loop of a simulated robot and a controller in one process (no IPC): plant at 1 kHz,
//! controller at 500 Hz on the plant's TRUE state, the terrain evaluator (if the variant reads
//! it) at the controller's rate on the same state.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::PathBuf;

use controller::{ControlInput, Vmc, VmcParams, WholeBody};
use robot_model::{RobotModel, RobotState};
use shared_types::{ControllerDiagnostics, Estimate};
use sim_plant::{
    InitialState, PhysicsConfig, Plant, PlantWorldConfig, Push, PushSchedule, Scenario,
    TerrainConfig,
};

pub fn a1() -> RobotModel {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1.urdf");
    RobotModel::from_urdf_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Paper B's robot (`robots/paper-b.urdf`).
pub fn paper_b() -> RobotModel {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/paper-b.urdf");
    RobotModel::from_urdf_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

pub fn plant(scenario: Scenario) -> Plant {
    plant_of(a1(), scenario, &[])
}

/// A plant of `model` on `scenario` with `pushes`.
pub fn plant_of(model: RobotModel, scenario: Scenario, pushes: &[Push]) -> Plant {
    let world = PlantWorldConfig {
        terrain: TerrainConfig::named(scenario, 0),
        pushes: PushSchedule {
            pushes: pushes.to_vec(),
        },
        ..PlantWorldConfig::default()
    };
    Plant::new(
        model,
        &world,
        PhysicsConfig::default(),
        &InitialState::default(),
        0.001,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The controller's view of the true state (contacts from the plant's contact model).
pub fn input_of(plant: &Plant, state: &RobotState) -> ControlInput {
    ControlInput {
        position: state.base_pos,
        orientation: state.base_quat,
        velocity: state.base_lin_vel,
        angular_velocity: state.base_ang_vel,
        q: state.q,
        qd: state.qd,
        contact: std::array::from_fn(|i| plant.contacts()[i].in_contact),
    }
}

/// What a walk achieved.
#[derive(Debug, Clone, Copy)]
pub struct WalkResult {
    pub distance: f64,
    pub lateral: f64,
    pub mean_speed: f64,
    pub min_height_ratio: f64,
    pub max_roll: f64,
    pub max_pitch: f64,
    pub qp_failures: u64,
    /// Lift-offs per foot (contact lost), proof of stepping.
    pub liftoffs: [u32; 4],
    /// Highest foot point above the terrain, m.
    pub max_clearance: f64,
    /// Mean forward speed over the last 10 s, m/s.
    pub cruise_speed: f64,
    pub fell_at: Option<f64>,
}

/// Options of [`walk_controller`].
#[derive(Debug, Clone, Default)]
pub struct WalkOptions {
    /// Joint q/qd and contact flags from the plant's (quantized, noisy) sensors instead of
    /// the true state; the base state stays true (no estimator here).
    pub encoders: bool,
    pub pushes: Vec<Push>,
}

/// Runs `seconds` of sim time; stops early on a fall (height < 60 %, |roll| or |pitch| > 0.6).
pub fn walk(scenario: Scenario, params: VmcParams, seconds: f64) -> WalkResult {
    walk_with(scenario, params, seconds, false)
}

/// [`walk`] of the `vmc` variant on the A1, with `encoders` (see [`WalkOptions::encoders`]).
pub fn walk_with(
    scenario: Scenario,
    params: VmcParams,
    seconds: f64,
    encoders: bool,
) -> WalkResult {
    let mut vmc = Vmc::new(a1(), params).unwrap_or_else(|e| panic!("{e}"));
    let options = WalkOptions {
        encoders,
        ..WalkOptions::default()
    };
    walk_controller(a1(), scenario, &mut vmc, seconds, &options)
}

/// The plant's true state as the estimator would publish it (what the terrain evaluator reads).
fn true_estimate(plant: &Plant) -> Estimate {
    let s = plant.state();
    let q = s.base_quat.coords; // (x, y, z, w)
    let mut estimate = Estimate {
        position: s.base_pos.into(),
        velocity: s.base_lin_vel.into(),
        orientation: [q.w, q.x, q.y, q.z],
        angular_velocity: s.base_ang_vel.into(),
        aligned: 1,
        ..Estimate::default()
    };
    for (i, foot) in plant.model().foot_positions_world(s).iter().enumerate() {
        estimate.foot_position[3 * i..3 * i + 3].copy_from_slice(foot.as_slice());
    }
    // The runtime stamps every sample; the evaluator times a foot's air phase by it.
    estimate.header.sim_time_ns = (plant.time() * 1e9).round() as u64;
    estimate
}

/// Runs `controller` on a plant of `model` for `seconds` of sim time; stops early on a fall
/// (height < 60 %, |roll| or |pitch| > 0.6).
pub fn walk_controller(
    model: RobotModel,
    scenario: Scenario,
    controller: &mut dyn WholeBody,
    seconds: f64,
    options: &WalkOptions,
) -> WalkResult {
    let mut plant = plant_of(model, scenario, &options.pushes);
    let mut evaluator = controller.uses_terrain().then(|| {
        terrain::Evaluator::new(terrain::TerrainConfig::default()).unwrap_or_else(|e| panic!("{e}"))
    });
    let mut diagnostics = ControllerDiagnostics::default();
    let encoders = options.encoders;
    let start = *plant.state();
    let terrain_h = |p: &Plant, x: f64, y: f64| p.world().terrain.height(x, y);
    let h0 = start.base_pos.z - terrain_h(&plant, start.base_pos.x, start.base_pos.y);
    let mut result = WalkResult {
        distance: 0.0,
        lateral: 0.0,
        mean_speed: 0.0,
        min_height_ratio: f64::INFINITY,
        max_roll: 0.0,
        max_pitch: 0.0,
        qp_failures: 0,
        liftoffs: [0; 4],
        max_clearance: 0.0,
        cruise_speed: 0.0,
        fell_at: None,
    };
    let mut actuation = None;
    let mut was_contact = [true; 4];
    let mut x_at_cruise = None;
    let ticks = (seconds / 0.001).round() as u64;
    for tick in 0..ticks {
        let state = *plant.state();
        // Sensors are sampled every plant tick (the encoder velocity differences need it).
        let sensed = plant.sense();
        if tick % 2 == 0 {
            let mut input = input_of(&plant, &state);
            if encoders {
                input.q = sensed.encoders.position.into();
                input.qd = sensed.encoders.velocity.into();
                input.contact = sensed.foot_contact.contact;
            }
            let terrain = evaluator.as_mut().and_then(|e| {
                let contact = sensed.foot_contact.contact.map(u8::from);
                e.step(&true_estimate(&plant), &contact, &diagnostics)
                    .ok()
                    .copied()
            });
            let out = controller.tick(plant.time(), &input, terrain.as_ref(), 1);
            diagnostics = out.diagnostics;
            actuation = Some(sim_plant::wire::actuation(&out.command));
        }
        plant.advance(actuation.as_ref());
        for (i, c) in plant.contacts().iter().enumerate() {
            if was_contact[i] && !c.in_contact {
                result.liftoffs[i] += 1;
            }
            was_contact[i] = c.in_contact;
        }
        for foot in plant.model().foot_positions_world(plant.state()) {
            let clearance = foot.z - terrain_h(&plant, foot.x, foot.y);
            result.max_clearance = result.max_clearance.max(clearance);
        }
        if x_at_cruise.is_none() && plant.time() >= seconds - 10.0 {
            x_at_cruise = Some(plant.state().base_pos.x);
        }
        let s = plant.state();
        let h = s.base_pos.z - terrain_h(&plant, s.base_pos.x, s.base_pos.y);
        let (roll, pitch, _) = s.base_quat.euler_angles();
        result.min_height_ratio = result.min_height_ratio.min(h / h0);
        result.max_roll = result.max_roll.max(roll.abs());
        result.max_pitch = result.max_pitch.max(pitch.abs());
        if h / h0 < 0.6 || roll.abs() > 0.6 || pitch.abs() > 0.6 || !h.is_finite() {
            result.fell_at = Some(plant.time());
            break;
        }
    }
    let end = plant.state();
    result.distance = end.base_pos.x - start.base_pos.x;
    result.lateral = end.base_pos.y - start.base_pos.y;
    result.mean_speed = result.distance / plant.time();
    result.qp_failures = controller.qp_failures();
    if let Some(x) = x_at_cruise {
        result.cruise_speed = (end.base_pos.x - x) / 10.0;
    }
    result
}
