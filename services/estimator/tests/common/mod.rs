//! In-process harness: the simulated A1 (sim_plant::Plant, no IPC) under a joint PD with a
//! scripted sway, feeding its sensor samples to the filter and its true state to the checks.
#![allow(dead_code)]

use estimator::{EstimatorConfig, Filter, PoseSample, StepOutcome};
use nalgebra::Vector3;
use shared_types::SensorSample;
use sim_plant::{Actuation, InitialState, PhysicsConfig, Plant, PlantWorldConfig, TickOutput};

/// The plant's tick (1 kHz, the default graph's plant rate).
pub const DT: f64 = 0.001;

/// Plant on `scenario` at `x0` with the sensor section `sensors_toml` (TOML body).
pub fn plant(scenario: &str, x0: f64, extra_toml: &str) -> Plant {
    let text = format!("[terrain]\nscenario = \"{scenario}\"\n{extra_toml}");
    let world: PlantWorldConfig = toml::from_str(&text).expect("world config");
    let model = robot_model::load_robot("a1").expect("a1 model");
    let initial = InitialState {
        x: x0,
        ..InitialState::default()
    };
    // The plant's own physics: armature and a tick-averaged IMU keep the accelerometer honest
    // at the default 0.5 ms substep (the aliasing found here is fixed in sim_plant).
    Plant::new(model, &world, PhysicsConfig::default(), &initial, DT).expect("plant")
}

/// The plant node's own conversion.
pub fn sensor_sample(out: &TickOutput) -> SensorSample {
    sim_plant::wire::sensor_sample(out)
}

/// Stand PD of the brief (q_des [0, 0.8, -1.6], kp [180, 180, 300], kd [8, 8, 15]) plus a
/// scripted sway from t = 1 s, ramped in over 2 s: hips together (lateral sway and roll,
/// 0.35 Hz), thigh/calf height bob with the rear legs a quarter period behind the front (pitch
/// and heave, 0.5 Hz). Feet stay planted: this exercises attitude, heave and small lateral
/// motion, not walking.
pub fn sway(t: f64) -> Actuation {
    let ramp = ((t - 1.0) / 2.0).clamp(0.0, 1.0);
    let tau = std::f64::consts::TAU;
    let mut a = Actuation {
        tau_ff: [0.0; 12],
        q_des: [0.0; 12],
        qd_des: [0.0; 12],
        kp: [0.0; 12],
        kd: [0.0; 12],
    };
    for leg in 0..4 {
        let phase = if leg < 2 { 0.0 } else { tau / 4.0 };
        let bob = ramp * 0.15 * (tau * 0.5 * t + phase).sin();
        let hip = ramp * 0.08 * (tau * 0.35 * t).sin();
        let q = [hip, 0.8 + bob, -1.6 - 2.0 * bob];
        for k in 0..3 {
            let j = 3 * leg + k;
            a.q_des[j] = q[k];
            a.kp[j] = [180.0, 180.0, 300.0][k];
            a.kd[j] = [8.0, 8.0, 15.0][k];
        }
    }
    a
}

pub fn truth_pose(plant: &Plant) -> PoseSample {
    let s = plant.state();
    let q = s.base_quat.quaternion();
    PoseSample {
        position: s.base_pos.into(),
        orientation: [q.w, q.i, q.j, q.k],
    }
}

pub fn estimate_pose(f: &Filter) -> PoseSample {
    let x = f.state();
    let q = x.orientation.quaternion();
    PoseSample {
        position: x.position.into(),
        orientation: [q.w, q.i, q.j, q.k],
    }
}

/// True 15-dof error (estimate minus truth; attitude as the local error `Log(R_hat^T R)`,
/// sign flipped to match dx = truth (-) estimate).
pub fn error_state(f: &Filter, plant: &Plant) -> nalgebra::SVector<f64, 15> {
    let x = f.state();
    let s = plant.state();
    let imu = &plant.world().sensors.imu;
    let mut e = nalgebra::SVector::<f64, 15>::zeros();
    e.fixed_rows_mut::<3>(0)
        .copy_from(&(s.base_pos - x.position));
    e.fixed_rows_mut::<3>(3)
        .copy_from(&(s.base_lin_vel - x.velocity));
    let dq = x.orientation.inverse() * s.base_quat;
    e.fixed_rows_mut::<3>(6).copy_from(&dq.scaled_axis());
    e.fixed_rows_mut::<3>(9)
        .copy_from(&(imu.accel_bias() - x.accel_bias));
    e.fixed_rows_mut::<3>(12)
        .copy_from(&(imu.gyro_bias() - x.gyro_bias));
    e
}

/// Runs `seconds` of sway; `each` sees the filter and plant after every filter step, and
/// `tamper` may change the sample before the filter sees it.
pub fn run(
    plant: &mut Plant,
    filter: &mut Filter,
    seconds: f64,
    tamper: impl FnMut(f64, &mut SensorSample),
    each: impl FnMut(f64, StepOutcome, &Filter, &Plant),
) {
    run_from(plant, filter, 0.0, seconds, tamper, each);
}

/// As [`run`], but the filter sees its first sample at `start` s (the plant has settled on
/// its feet by then: the first second has no sway).
pub fn run_from(
    plant: &mut Plant,
    filter: &mut Filter,
    start: f64,
    seconds: f64,
    tamper: impl FnMut(f64, &mut SensorSample),
    each: impl FnMut(f64, StepOutcome, &Filter, &Plant),
) {
    run_every(plant, filter, start, seconds, 1, tamper, each);
}

/// As [`run_from`], but the filter steps on every `stride`-th sample, `stride` ticks apart,
/// with the readings since its last step (`Filter::step_readings`: their merge, and each
/// reading's contacts for the stance tracker),
/// as an estimator node at 1 / `stride` of the plant's rate does. Each sample's header counts the plant's ticks, as
/// the plant node's publisher does.
pub fn run_every(
    plant: &mut Plant,
    filter: &mut Filter,
    start: f64,
    seconds: f64,
    stride: usize,
    mut tamper: impl FnMut(f64, &mut SensorSample),
    mut each: impl FnMut(f64, StepOutcome, &Filter, &Plant),
) {
    let steps = (seconds / DT).round() as usize;
    let skip = (start / DT).round() as usize;
    let mut since_step = Vec::with_capacity(stride);
    for k in 0..=steps {
        if k > 0 {
            let t = plant.time();
            plant.advance(Some(&sway(t)));
        }
        let out = plant.sense();
        if k < skip {
            continue;
        }
        let mut s = sensor_sample(&out);
        s.header.seq = k as u64;
        s.header.sim_time_ns = (k as u64) * 1_000_000;
        tamper(plant.time(), &mut s);
        since_step.push(s);
        if !(k - skip).is_multiple_of(stride) {
            continue;
        }
        let o = filter.step_readings(&since_step, DT * stride as f64);
        since_step.clear();
        each(plant.time(), o, filter, plant);
    }
}

pub fn filter() -> Filter {
    let model = robot_model::load_robot("a1").expect("a1 model");
    Filter::new(EstimatorConfig::default(), model).expect("filter")
}

pub fn norm3(v: &[f64]) -> f64 {
    Vector3::new(v[0], v[1], v[2]).norm()
}
