//! One filter step (IMU propagation + one velocity update per stance foot + the GPS update on
//! fix ticks) timed per call over a recorded 20 s run of the simulated A1 swaying on
//! paper-b-slope. Run: `cargo bench -p estimator --bench filter` (release).

use std::hint::black_box;
use std::time::Instant;

use estimator::propagate::propagate;
use estimator::{Cov, EstimatorConfig, Filter, NominalState};
use nalgebra::Vector3;
use shared_types::SensorSample;
use sim_plant::{InitialState, PhysicsConfig, Plant, PlantWorldConfig};

const DT: f64 = 0.001;

// The tests' scripted sway, so the benchmark times the filter on the motion the tests check.
#[path = "../tests/common/mod.rs"]
mod common;
use common::sway;

fn record(seconds: f64) -> Vec<SensorSample> {
    let world: PlantWorldConfig =
        toml::from_str("[terrain]\nscenario = \"paper-b-slope\"\n").expect("world");
    let model = robot_model::load_robot("a1").expect("a1");
    let physics = PhysicsConfig::default();
    let initial = InitialState {
        x: 9.0,
        ..InitialState::default()
    };
    let mut plant = Plant::new(model, &world, physics, &initial, DT).expect("plant");
    let n = (seconds / DT) as usize;
    let mut out = Vec::with_capacity(n + 1);
    out.push(sim_plant::wire::sensor_sample(&plant.sense()));
    for _ in 0..n {
        plant.advance(Some(&sway(plant.time())));
        out.push(sim_plant::wire::sensor_sample(&plant.sense()));
    }
    out
}

fn percentile(sorted: &[u64], p: f64) -> u64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let samples = record(20.0);
    let model = robot_model::load_robot("a1").expect("a1");
    let mut all = Vec::with_capacity(samples.len() * 3);
    let mut gps = Vec::new();
    let mut feet = 0u64;
    // Three passes over the run, a fresh filter each, for enough samples in the tail.
    for _ in 0..3 {
        let mut f = Filter::new(EstimatorConfig::default(), model.clone()).expect("filter");
        for s in &samples {
            let t0 = Instant::now();
            black_box(f.step(black_box(s), DT));
            let ns = t0.elapsed().as_nanos() as u64;
            all.push(ns);
            if s.gps_valid == 1 {
                gps.push(ns);
            }
            feet += f.stance_confidence().iter().filter(|&&c| c > 0.0).count() as u64;
        }
    }
    all.sort_unstable();
    gps.sort_unstable();
    println!(
        "filter step over {} steps (mean {:.2} stance-foot updates per step):",
        all.len(),
        feet as f64 / all.len() as f64
    );
    println!(
        "  all steps: p50 {:.2} us, p99 {:.2} us, max {:.2} us",
        percentile(&all, 0.5) as f64 * 1e-3,
        percentile(&all, 0.99) as f64 * 1e-3,
        all[all.len() - 1] as f64 * 1e-3
    );
    println!(
        "  GPS-fix steps ({}): p50 {:.2} us, p99 {:.2} us",
        gps.len(),
        percentile(&gps, 0.5) as f64 * 1e-3,
        percentile(&gps, 0.99) as f64 * 1e-3
    );
    // The covariance propagation alone: F P F^T over F's 3x3 blocks (most are 0 or I), the
    // figure to hold against a dense 15x15 product (robot_model's dense_algebra bench).
    let noise = EstimatorConfig::default().imu;
    let gravity = Vector3::new(0.0, 0.0, -9.81);
    let (mut x, mut cov) = (NominalState::default(), Cov::identity() * 1e-3);
    let t0 = Instant::now();
    for s in &samples {
        let f_m = Vector3::from(s.imu_specific_force);
        let w_m = Vector3::from(s.imu_angular_rate);
        propagate(&mut x, &mut cov, &f_m, &w_m, DT, &gravity, &noise);
    }
    black_box(cov[(14, 14)]);
    println!(
        "  propagation alone (state and P <- F P F^T + Q): mean {:.2} us",
        t0.elapsed().as_secs_f64() * 1e6 / samples.len() as f64
    );
}
