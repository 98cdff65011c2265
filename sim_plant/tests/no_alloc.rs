//! The per-step calls (terrain queries, contact, sensor sampling, push lookup) must not touch
//! the heap: a counting global allocator checks it, per thread, for every scenario.

use nalgebra::{UnitQuaternion, Vector3};
use sim_plant::sensors::{Dropout, GpsConfig};
use sim_plant::{
    N_FEET, N_JOINTS, PlantWorld, PlantWorldConfig, Push, PushSchedule, Scenario, SensorsConfig,
    TerrainConfig,
};

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

fn allocations() -> usize {
    kennel_runtime::alloc_count::thread_allocations() as usize
}

#[test]
fn per_step_calls_do_not_allocate() {
    // The counter sees allocations at all.
    let b = allocations();
    drop(std::hint::black_box(vec![1_u8]));
    assert!(allocations() > b);

    for scenario in Scenario::ALL {
        let cfg = PlantWorldConfig {
            terrain: TerrainConfig::named(scenario, 3),
            sensors: SensorsConfig {
                gps: GpsConfig {
                    dropouts: vec![Dropout {
                        start: 0.5,
                        duration: 0.2,
                    }],
                    ..GpsConfig::default()
                },
                ..SensorsConfig::default()
            },
            pushes: PushSchedule {
                pushes: vec![Push::paper_b_lateral(0.3)],
            },
            ..PlantWorldConfig::default()
        };
        let mut w = PlantWorld::new(&cfg, 0.002).expect("valid");
        let q = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.2);
        let before = allocations();
        let mut sink = 0.0;
        for k in 0..2000 {
            let t = f64::from(k) * 5e-4;
            let x = 10.0 * t;
            let s = w.terrain.surface(x, 0.1);
            sink += s.height + w.terrain.height(x, -0.1) + w.terrain.normal(x, 0.0).z;
            sink += f64::from(w.terrain.region(x, 0.0));
            for (i, foot) in w.feet.iter_mut().enumerate() {
                let p = Vector3::new(x + 0.1 * i as f64, 0.0, s.height + 0.015);
                let c = foot.step(&w.contact, &w.terrain, &p, &Vector3::new(0.3, 0.0, -0.1));
                sink += c.force.z;
            }
            let (f, _) = w.pushes.force_at(t);
            let (_, m) = w.pushes.wrench_at(t, &q);
            sink += f.y + m.z;
            if k % 4 == 0 {
                let imu = w
                    .sensors
                    .imu
                    .sample(&q, &Vector3::zeros(), &Vector3::zeros());
                let enc = w.sensors.encoders.sample(&[t; N_JOINTS]);
                let tau = w.sensors.joint_torque.sample(&[1.0; N_JOINTS]);
                let fc = w.sensors.foot_contact.sample(&[30.0; N_FEET]);
                let gps = w.sensors.gps.sample(t, &Vector3::new(x, 0.0, 0.3));
                sink += imu.accel.z + enc.velocity[0] + tau[0] + fc.force[0] + gps.position.x;
            }
        }
        assert_eq!(allocations() - before, 0, "{scenario} allocated");
        assert!(sink.is_finite());
    }
}
