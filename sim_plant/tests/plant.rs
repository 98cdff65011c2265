//! The plant as a whole: a dropped A1 settles under a joint PD stand on every scenario, the
//! same seed gives identical outputs, a bad command puts it in its safe damping mode, and the
//! joints stop at their limits.

use robot_model::RobotModel;
use sim_plant::terrain::{Scenario, TerrainConfig};
use sim_plant::{Actuation, InitialState, PhysicsConfig, Plant, PlantWorldConfig};

const A1: &str = include_str!("../../robots/a1.urdf");
const TICK: f64 = 0.001;

fn model() -> RobotModel {
    RobotModel::from_urdf_str(A1).expect("robots/a1.urdf loads")
}

fn world(scenario: Scenario, seed: u64) -> PlantWorldConfig {
    PlantWorldConfig {
        terrain: TerrainConfig::named(scenario, 0),
        sensors: sim_plant::SensorsConfig {
            seed,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// unitree_guide's simulated FixedStand gains at the stand pose.
fn stand() -> Actuation {
    let pose = InitialState::default().leg_pose;
    let kp = [180.0, 180.0, 300.0];
    let kd = [8.0, 8.0, 15.0];
    Actuation {
        tau_ff: [0.0; 12],
        q_des: std::array::from_fn(|j| pose[j % 3]),
        qd_des: [0.0; 12],
        kp: std::array::from_fn(|j| kp[j % 3]),
        kd: std::array::from_fn(|j| kd[j % 3]),
    }
}

fn plant(scenario: Scenario, drop_height: f64, seed: u64) -> Plant {
    let initial = InitialState {
        drop_height,
        ..InitialState::default()
    };
    Plant::new(
        model(),
        &world(scenario, seed),
        PhysicsConfig::default(),
        &initial,
        TICK,
    )
    .expect("plant builds")
}

#[test]
fn a_dropped_a1_settles_within_a_centimetre_in_one_second_on_every_scenario() {
    for scenario in Scenario::ALL {
        // Nominal: the trunk height with the feet just touching in the stand pose.
        let nominal = plant(scenario, 0.0, 1).state().base_pos.z;
        let mut p = plant(scenario, 0.1, 1);
        assert!((p.state().base_pos.z - nominal - 0.1).abs() < 1e-9);
        let command = stand();
        let mut max_sink: f64 = 0.0;
        for tick in 0..1500 {
            p.advance(Some(&command));
            let z = p.state().base_pos.z;
            if tick >= 1000 {
                assert!(
                    (z - nominal).abs() < 0.01,
                    "{scenario:?}: trunk at {z:.4} m, nominal {nominal:.4} m, t = {:.3} s",
                    p.time()
                );
                for c in p.contacts() {
                    max_sink = max_sink.max(c.penetration);
                }
            }
        }
        eprintln!(
            "{scenario:?}: nominal {nominal:.4} m, settled {:.4} m, max stance sinkage {:.2} mm",
            p.state().base_pos.z,
            max_sink * 1e3
        );
        assert!(
            max_sink < 0.003,
            "{scenario:?}: stance sinkage {max_sink:.4} m"
        );
        let (roll, pitch, _) = p.state().base_quat.euler_angles();
        assert!(
            roll.abs() < 0.05 && pitch.abs() < 0.05,
            "{scenario:?}: roll {roll}, pitch {pitch}"
        );
        assert!(
            p.contacts().iter().all(|c| c.in_contact),
            "{scenario:?}: a foot is in the air"
        );
    }
}

#[test]
fn same_seed_same_outputs_other_seed_other_noise() {
    let run = |seed: u64| {
        let mut p = plant(Scenario::Flat, 0.05, seed);
        let mut outputs = Vec::new();
        for _ in 0..300 {
            p.advance(Some(&stand()));
            let out = p.sense();
            outputs.push((
                out.imu.accel,
                out.encoders.position,
                out.gps.position,
                p.state().base_pos,
            ));
        }
        outputs
    };
    let a = run(5);
    let b = run(5);
    let c = run(6);
    assert!(
        a.iter()
            .zip(&b)
            .all(|(x, y)| x.0 == y.0 && x.1 == y.1 && x.2 == y.2 && x.3 == y.3),
        "not bit-identical"
    );
    assert!(
        a.iter().zip(&c).any(|(x, y)| x.0 != y.0),
        "the seed must change the noise"
    );
    // The physics does not depend on the sensor seed.
    assert!(a.iter().zip(&c).all(|(x, y)| x.3 == y.3));
}

#[test]
fn a_non_finite_command_is_rejected_and_the_plant_goes_safe() {
    let mut p = plant(Scenario::Flat, 0.0, 1);
    for _ in 0..200 {
        p.advance(Some(&stand()));
    }
    assert!(!p.safe_mode());
    let mut bad = stand();
    bad.tau_ff[4] = f64::NAN;
    p.advance(Some(&bad));
    assert!(p.safe_mode());
    assert_eq!(p.rejected_commands(), 1);
    assert_eq!(p.safe_mode_events(), 1);
    assert!(p.applied_torque().iter().all(|t| t.is_finite()));
    // Still safe while commands are missing; one event per entry, not per tick.
    p.advance(None);
    p.advance(None);
    assert_eq!(p.safe_mode_events(), 1);
    // A valid command brings it back; the next loss is a new event.
    p.advance(Some(&stand()));
    assert!(!p.safe_mode());
    p.advance(None);
    assert_eq!(p.safe_mode_events(), 2);
    assert!(p.state().base_pos.iter().all(|v| v.is_finite()));
}

#[test]
fn commanded_torque_is_clamped_to_the_effort_limit() {
    let mut p = plant(Scenario::Flat, 0.0, 1);
    let mut huge = stand();
    huge.tau_ff = [1e4; 12];
    p.advance(Some(&huge));
    let limits = p.model().effort_limits();
    for (t, l) in p.applied_torque().iter().zip(limits) {
        assert!(t.abs() <= l + 1e-12, "{t} exceeds {l}");
    }
}

/// Standing, the front-right knee is driven hard towards straight (q_des = -0.2 rad, past its
/// -0.916 rad limit) for 1 s: the end stop holds it near the limit. Without stops the same
/// command straightens it far past it.
#[test]
fn a_knee_driven_past_its_limit_stops_there() {
    let knee_limit = model().upper_limits()[2];
    let run = |physics: PhysicsConfig| {
        let mut p = Plant::new(
            model(),
            &world(Scenario::Flat, 1),
            physics,
            &InitialState::default(),
            TICK,
        )
        .expect("plant builds");
        let mut command = stand();
        command.q_des[2] = -0.2;
        let mut straightest = f64::NEG_INFINITY;
        for _ in 0..1000 {
            p.advance(Some(&command));
            straightest = straightest.max(p.state().q[2]);
        }
        straightest
    };
    let with_stops = run(PhysicsConfig::default());
    // 33.5 N m of effort against 1000 N m/rad: at most ~0.034 rad past the limit.
    assert!(with_stops < knee_limit + 0.04, "knee reached {with_stops}");
    let without = run(PhysicsConfig {
        joint_stop_stiffness: 0.0,
        joint_stop_damping: 0.0,
        ..PhysicsConfig::default()
    });
    assert!(without > knee_limit + 0.3, "knee reached {without}");
}

#[test]
fn a_negative_joint_stop_is_refused_naming_the_field() {
    let physics = PhysicsConfig {
        joint_stop_damping: -1.0,
        ..PhysicsConfig::default()
    };
    let e = Plant::new(
        model(),
        &world(Scenario::Flat, 0),
        physics,
        &InitialState::default(),
        TICK,
    )
    .err()
    .expect("negative damping");
    assert!(e.to_string().contains("physics.joint_stop_damping"), "{e}");
}

/// A 10⁹ N/m contact spring threw the robot off the ground on its first landing, and the run
/// exited 0.
#[test]
fn contact_springs_unstable_at_the_substep_are_refused_naming_the_field() {
    let build = |stiffness: f64, damping: f64| {
        let mut w = world(Scenario::Flat, 0);
        w.contact.normal_stiffness = stiffness;
        w.contact.normal_damping = damping;
        Plant::new(
            model(),
            &w,
            PhysicsConfig::default(),
            &InitialState::default(),
            TICK,
        )
        .err()
        .map(|e| e.to_string())
    };
    assert_eq!(build(5.0e4, 200.0), None);
    let stiff = build(1e9, 200.0).expect("refused");
    assert!(
        stiff.starts_with("contact.normal_stiffness: ") && stiff.contains("unstable"),
        "{stiff}"
    );
    // c dt / m = 2000 x 0.0005 / 0.3 > 2: the damping's own limit.
    let damped = build(5.0e4, 2000.0).expect("refused");
    assert!(damped.starts_with("contact.normal_damping: "), "{damped}");
}

/// The error of building the A1's plant with these settings, `None` if it builds.
fn build_error(urdf: &str, physics: PhysicsConfig, initial: InitialState) -> Option<String> {
    let model = RobotModel::from_urdf_str(urdf).expect("the URDF loads");
    Plant::new(model, &world(Scenario::Flat, 0), physics, &initial, TICK)
        .err()
        .map(|e| e.to_string())
}

#[test]
fn a_start_pose_or_safe_mode_the_plant_cannot_use_is_refused_naming_the_field() {
    let initial = |f: fn(&mut InitialState)| {
        let mut i = InitialState::default();
        f(&mut i);
        i
    };
    let physics = PhysicsConfig::default;
    let cases: [(&str, PhysicsConfig, InitialState); 5] = [
        ("initial.yaw", physics(), initial(|i| i.yaw = f64::NAN)),
        // Feet below the ground: the contact springs would launch the robot.
        (
            "initial.drop_height",
            physics(),
            initial(|i| i.drop_height = -0.03),
        ),
        (
            "initial.leg_pose[1]",
            physics(),
            initial(|i| i.leg_pose[1] = f64::INFINITY),
        ),
        // The A1's knee bends to -2.697 rad at most.
        (
            "initial.leg_pose[2]",
            physics(),
            initial(|i| i.leg_pose[2] = -2.9),
        ),
        (
            "physics.safe_mode_damping",
            PhysicsConfig {
                safe_mode_damping: -1.0,
                ..physics()
            },
            InitialState::default(),
        ),
    ];
    for (field, physics, initial) in cases {
        let e = build_error(A1, physics, initial).expect(field);
        assert!(e.starts_with(field), "{field}: {e}");
    }
    assert_eq!(build_error(A1, physics(), InitialState::default()), None);
}

/// A URDF read as written: a joint without an effort limit would clamp every torque to 0, and
/// one without position limits would be pinned at 0 by the end stops.
#[test]
fn drive_limits_the_plant_cannot_apply_are_refused_naming_the_joint() {
    let joint = r#"<joint name="FR_calf_joint" type="revolute">"#;
    let start = A1.find(joint).expect("the A1 has FR_calf_joint");
    let limit = start + A1[start..].find("<limit").expect("a <limit>");
    let end = limit + A1[limit..].find("/>").expect("<limit/> closes") + 2;
    let with_limit = |l: &str| format!("{}{l}{}", &A1[..limit], &A1[end..]);
    let cases = [
        (
            with_limit(r#"<limit lower="-2.7" upper="-0.9" velocity="21"/>"#),
            "<limit effort>",
        ),
        (
            with_limit(r#"<limit effort="33.5" velocity="21"/>"#),
            "<limit lower upper>",
        ),
    ];
    for (urdf, needle) in cases {
        let e =
            build_error(&urdf, PhysicsConfig::default(), InitialState::default()).expect(needle);
        assert!(
            e.starts_with("robot") && e.contains("FR_calf_joint") && e.contains(needle),
            "{e}"
        );
    }
}

/// Finite gains and targets whose terms are +inf and -inf: the torque would be NaN.
#[test]
fn a_command_whose_torque_is_not_a_number_leaves_the_state_finite() {
    let mut p = plant(Scenario::Flat, 0.0, 1);
    let mut command = stand();
    for j in 0..12 {
        command.kp[j] = f64::MAX;
        command.kd[j] = f64::MAX;
        command.q_des[j] = p.state().q[j] + 10.0;
        command.qd_des[j] = -10.0;
    }
    assert!(command.is_finite());
    for _ in 0..10 {
        p.advance(Some(&command));
    }
    assert!(p.is_finite(), "{:?}", p.state());
    assert!(p.applied_torque().iter().all(|t| t.is_finite()));
}

/// The clock counts substeps: a push starting at 1 s acts from substep 2000 on, the one that
/// starts at 1 s. Summing dt made it 0.5 ms late (the sum of 2000 substeps is below 1 s).
#[test]
fn a_push_acts_from_the_substep_at_its_start() {
    let substep = PhysicsConfig::default().dt;
    let mut world = world(Scenario::Flat, 1);
    world.pushes = sim_plant::push::PushSchedule {
        pushes: vec![sim_plant::push::Push::paper_b_lateral(1.0)],
    };
    let mut p = Plant::new(
        model(),
        &world,
        PhysicsConfig::default(),
        &InitialState::default(),
        substep,
    )
    .expect("plant builds");
    for _ in 0..2000 {
        p.advance(Some(&stand()));
    }
    assert_eq!(p.time(), 1.0);
    assert_eq!(*p.push_force(), nalgebra::Vector3::zeros());
    p.advance(Some(&stand()));
    assert_eq!(p.push_force().y, 100.0, "the substep starting at 1 s");
}

#[test]
fn a_tick_that_is_not_a_whole_number_of_substeps_is_an_error() {
    let e = Plant::new(
        model(),
        &world(Scenario::Flat, 0),
        PhysicsConfig::default(),
        &InitialState::default(),
        0.00125,
    )
    .err()
    .expect("1.25 ms is 2.5 substeps");
    assert!(e.to_string().contains("physics.dt"), "{e}");
}

#[test]
fn a_standing_robot_reads_gravity_on_its_accelerometer_and_its_joints_are_still() {
    let mut p = plant(Scenario::Flat, 0.0, 1);
    let command = stand();
    for _ in 0..1000 {
        p.advance(Some(&command));
    }
    // Over the next second: mean specific force is the gravity reaction (plus the configured
    // accelerometer bias); the joints do not chatter from substep to substep.
    let mut sum = nalgebra::Vector3::zeros();
    let mut max_joint_speed: f64 = 0.0;
    let n = 1000;
    for _ in 0..n {
        p.advance(Some(&command));
        sum += p.sense().imu.accel;
        max_joint_speed = max_joint_speed.max(p.state().qd.amax());
    }
    let mean = sum / n as f64;
    let bias = nalgebra::Vector3::new(0.05, -0.04, 0.08);
    assert!(
        (mean - bias - nalgebra::Vector3::new(0.0, 0.0, 9.81)).norm() < 0.05,
        "mean specific force {mean:?}"
    );
    assert!(
        max_joint_speed < 0.05,
        "joints move at {max_joint_speed} rad/s while standing"
    );
}

/// A lateral push at the trunk origin of a robot standing far from the world origin is a pure
/// force there: it must not yaw the trunk (a moment taken about the wrong point gave
/// x × F of yaw, ~500 N m at x = 5 m).
#[test]
fn a_push_at_the_trunk_origin_does_not_yaw_a_robot_far_from_the_world_origin() {
    let initial = InitialState {
        x: 5.0,
        ..InitialState::default()
    };
    let mut world = world(Scenario::Flat, 1);
    world.pushes.pushes = vec![sim_plant::Push::paper_b_lateral(0.5)];
    let mut plant = Plant::new(model(), &world, PhysicsConfig::default(), &initial, TICK)
        .expect("plant builds");
    let command = stand();
    let mut max_yaw_rate: f64 = 0.0;
    for _ in 0..800 {
        plant.advance(Some(&command));
        max_yaw_rate = max_yaw_rate.max(plant.state().base_ang_vel.z.abs());
    }
    assert!(
        max_yaw_rate < 0.5,
        "yaw rate {max_yaw_rate:.2} rad/s from a push through the trunk origin"
    );
    assert!(
        plant.state().base_lin_vel.y > 0.05,
        "the push moved the robot sideways"
    );
}

/// A robot knocked over lies on its trunk: the corners of the URDF's trunk box meet the
/// ground. (With contacts at the feet only, a fallen trunk sank through the floor: seen at
/// -0.17 m in a recorded fall.)
#[test]
fn a_knocked_over_robot_lies_on_its_trunk_not_under_the_floor() {
    let mut cfg = world(Scenario::Flat, 1);
    // 0.3 s of 400 N sideways at the top of the trunk: over it goes.
    cfg.pushes.pushes.push(sim_plant::push::Push {
        start: 0.5,
        duration: 0.3,
        force: [0.0, 400.0, 0.0],
        point: [0.0, 0.0, 0.05],
    });
    let mut p = Plant::new(
        model(),
        &cfg,
        PhysicsConfig::default(),
        &InitialState::default(),
        TICK,
    )
    .expect("plant builds");
    let corners = *p.model().trunk_corners().expect("the A1's trunk has a box");
    let (mut lowest, mut resting, mut max_roll) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    for k in 0..3000 {
        p.advance(Some(&stand()));
        let s = p.state();
        let r = s.base_quat.to_rotation_matrix();
        let low = corners
            .iter()
            .map(|c| (s.base_pos + r * c).z)
            .fold(f64::INFINITY, f64::min);
        lowest = lowest.min(low);
        if k >= 2500 {
            resting = resting.min(low);
        }
        max_roll = max_roll.max(s.base_quat.euler_angles().0.abs());
    }
    println!(
        "lowest trunk corner {lowest:.4} m (at rest {resting:.4} m), largest roll {max_roll:.2} rad"
    );
    assert!(max_roll > 1.0, "the push did not knock it over: {max_roll}");
    // The foot contact's compliance lets the landing corner in by about 2 cm at the 2 m/s
    // impact, and by a few millimetres under the trunk's weight at rest.
    assert!(
        lowest > -0.03,
        "a trunk corner went {lowest} m under the floor"
    );
    assert!(
        resting > -0.005,
        "at rest a trunk corner is {resting} m under the floor"
    );
}

/// The drives' torque disturbance moves a standing robot's joints about their PD set point,
/// by about sigma / kp, and is seeded by the run like the sensor noise.
#[test]
fn an_actuator_disturbance_jostles_a_standing_robot_the_same_way_for_the_same_seed() {
    let run = |sigma: f64, seed: u64| {
        let physics = PhysicsConfig {
            actuator_disturbance: sim_plant::actuator_disturbance::ActuatorDisturbanceConfig {
                sigma,
                ..Default::default()
            },
            ..PhysicsConfig::default()
        };
        let mut p = Plant::new(
            model(),
            &world(Scenario::Flat, seed),
            physics,
            &InitialState::default(),
            TICK,
        )
        .expect("plant builds");
        let command = stand();
        let mut q = Vec::new();
        for tick in 0..3000 {
            p.advance(Some(&command));
            if tick >= 1000 {
                q.push(p.state().q);
            }
        }
        let base_z = p.state().base_pos.z;
        (q, base_z)
    };
    // Largest excursion of any joint from its mean over the last two seconds.
    let spread = |q: &[nalgebra::SVector<f64, 12>]| {
        (0..12)
            .map(|j| {
                let mean = q.iter().map(|v| v[j]).sum::<f64>() / q.len() as f64;
                q.iter().map(|v| (v[j] - mean).abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let (clean, z_clean) = run(0.0, 4);
    let (shaken, z_shaken) = run(1.0, 4);
    let (again, _) = run(1.0, 4);
    let (other, _) = run(1.0, 5);
    assert!(spread(&clean) < 1e-4, "clean spread {}", spread(&clean));
    // 1 N m against kp 180-300 N m/rad: a few milliradians.
    let s = spread(&shaken);
    assert!((2e-3..3e-2).contains(&s), "disturbed spread {s}");
    assert!((z_shaken - z_clean).abs() < 0.01, "the robot still stands");
    assert_eq!(shaken, again, "same seed, same torques");
    assert_ne!(shaken, other, "the run's seed changes the disturbance");
}
