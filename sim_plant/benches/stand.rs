//! Wall time per simulated second of the A1 standing under a joint PD on flat ground: the
//! plant's whole tick (dynamics, contact, actuation, sensors) at 1 kHz with 0.5 ms substeps.
//! `cargo bench -p sim_plant --bench stand`; scripts/bench/plant-vs-mujoco.sh runs it beside
//! MuJoCo on the same robot.

use robot_model::RobotModel;
use sim_plant::{Actuation, InitialState, PhysicsConfig, Plant, PlantWorldConfig};
use std::time::Instant;

fn main() {
    let model = RobotModel::from_urdf_str(include_str!("../../robots/a1.urdf")).expect("a1.urdf");
    let pose = InitialState::default().leg_pose;
    let (kp, kd) = ([180.0, 180.0, 300.0], [8.0, 8.0, 15.0]);
    let stand = Actuation {
        tau_ff: [0.0; 12],
        q_des: std::array::from_fn(|j| pose[j % 3]),
        qd_des: [0.0; 12],
        kp: std::array::from_fn(|j| kp[j % 3]),
        kd: std::array::from_fn(|j| kd[j % 3]),
    };
    let tick = 0.001;
    let sim_seconds = 10.0;
    let mut best = f64::INFINITY;
    let mut all = Vec::new();
    for _ in 0..5 {
        let mut plant = Plant::new(
            model.clone(),
            &PlantWorldConfig::default(),
            PhysicsConfig::default(),
            &InitialState::default(),
            tick,
        )
        .expect("plant");
        let start = Instant::now();
        for _ in 0..(sim_seconds / tick) as usize {
            plant.advance(Some(&stand));
            std::hint::black_box(plant.sense());
        }
        let per_sim_second = start.elapsed().as_secs_f64() / sim_seconds;
        best = best.min(per_sim_second);
        all.push(per_sim_second);
        assert!(
            plant.state().base_pos.z > 0.2,
            "the robot fell: the benchmark is not of standing"
        );
    }
    all.sort_by(f64::total_cmp);
    println!(
        "sim_plant A1 stand, 1 kHz tick, 0.5 ms substeps: median {:.2} ms wall per simulated s (best {:.2} ms), {:.1} us per tick",
        all[2] * 1e3,
        best * 1e3,
        all[2] * 1e3
    );
}
