//! One filter step (IMU propagation + one velocity update per stance foot + the GPS update on
//! fix ticks) timed per call over a recorded 20 s run of the simulated A1 swaying on
//! paper-b-slope. Run: `cargo bench -p estimator --bench filter` (release).

use std::hint::black_box;
use std::time::Instant;

use estimator::{EstimatorConfig, Filter};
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
}
