//! Kinematics, inverse kinematics, composite inertia, passive torques and the integrators.

mod common;

use common::{load, mini_quadruped};
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector3};
use robot_model::{ExternalForces, IkError, Leg, PassiveOptions, RobotModel, RobotState};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn random_q(m: &RobotModel, rng: &mut Rng) -> SVector<f64, 12> {
    let (lo, hi) = (m.lower_limits(), m.upper_limits());
    SVector::from_fn(|j, _| rng.uniform(lo[j], hi[j]))
}

#[test]
fn leg_jacobian_matches_finite_differences() {
    let m = load("a1");
    let mut rng = Rng(7);
    for _ in 0..20 {
        let q = random_q(&m, &mut rng);
        for leg in Leg::ALL {
            let jac = m.leg_jacobian(&q, leg);
            let h = 1e-6;
            for k in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp[leg.first_joint() + k] += h;
                qm[leg.first_joint() + k] -= h;
                let fd =
                    (m.foot_position_base(&qp, leg) - m.foot_position_base(&qm, leg)) / (2.0 * h);
                assert!((fd - jac.column(k)).amax() < 1e-8, "{leg:?} joint {k}");
            }
            // the other legs' joints do not move this foot
            let mut q2 = q;
            q2[(leg.first_joint() + 3) % 12] += 0.3;
            assert_eq!(
                m.foot_position_base(&q, leg),
                m.foot_position_base(&q2, leg)
            );
        }
    }
}

#[test]
fn a1_standing_foot_position_by_hand() {
    let m = load("a1");
    let q = SVector::from_fn(|j, _| [0.0, 0.9, -1.8][j % 3]);
    // thigh 0.9 rad forward, calf -1.8: foot x = -0.2 sin 0.9 - 0.2 sin(0.9 - 1.8)
    let x = 0.183 - 0.2 * 0.9f64.sin() - 0.2 * (-0.9f64).sin();
    let z = -0.2 * 0.9f64.cos() - 0.2 * (-0.9f64).cos();
    let p = m.foot_position_base(&q, Leg::FR);
    assert!(
        (p - Vector3::new(x, -0.047 - 0.08505, z)).norm() < 1e-12,
        "{p}"
    );
    let p = m.foot_position_base(&q, Leg::RL);
    assert!(
        (p - Vector3::new(x - 0.366, 0.047 + 0.08505, z)).norm() < 1e-12,
        "{p}"
    );
}

#[test]
fn inverse_kinematics_round_trip() {
    for robot in ["a1", "paper-b"] {
        let m = load(robot);
        let mut rng = Rng(11);
        for _ in 0..200 {
            let q = random_q(&m, &mut rng);
            for leg in Leg::ALL {
                let j0 = leg.first_joint();
                let q_leg = Vector3::new(q[j0], q[j0 + 1], q[j0 + 2]);
                let p = m.foot_position_base(&q, leg);
                let sol = m
                    .inverse_kinematics_near(leg, &p, &q_leg)
                    .expect("reachable");
                assert!(
                    (sol - q_leg).amax() < 1e-7,
                    "{robot} {leg:?}: {sol} vs {q_leg}"
                );
                let any = m.inverse_kinematics(leg, &p).expect("reachable");
                let mut q2 = q;
                q2.fixed_rows_mut::<3>(j0).copy_from(&any);
                assert!((m.foot_position_base(&q2, leg) - p).norm() < 1e-10);
            }
        }
    }
}

/// A target reachable only past a joint limit gets the exact solution clamped into the limits,
/// continuously as the target crosses the limit; inside the limits it is the exact solution.
#[test]
fn clamped_inverse_kinematics_is_continuous_across_a_limit() {
    for robot in ["a1", "paper-b"] {
        let m = load(robot);
        let leg = Leg::RR;
        let j0 = leg.first_joint();
        let limits = &m.joint_limits()[j0..j0 + 3];
        // Straighten the knee from inside its range to 0.3 rad past its straightest angle,
        // with the thigh fixed: the foot moves down and out of the reachable postures.
        let knee_max = limits[2].upper;
        let mut q = SVector::<f64, 12>::zeros();
        q[j0 + 1] = 0.8;
        let mut previous: Option<Vector3<f64>> = None;
        let mut clamped_seen = false;
        for step in 0..=120 {
            let knee = knee_max - 0.3 + 0.6 * step as f64 / 120.0;
            q[j0 + 2] = knee;
            let p = m.foot_position_base(&q, leg);
            let q_ref = Vector3::new(0.0, 0.8, knee_max - 0.3);
            let (sol, clamped) = m
                .inverse_kinematics_clamped(leg, &p, &q_ref)
                .expect("in reach");
            for k in 0..3 {
                assert!(
                    (limits[k].lower - 1e-9..=limits[k].upper + 1e-9).contains(&sol[k]),
                    "{robot}: joint {k} = {} outside its limits",
                    sol[k]
                );
            }
            if knee <= knee_max - 1e-6 {
                assert!(!clamped, "{robot}: knee {knee} is inside the range");
                assert!(
                    (sol - Vector3::new(0.0, 0.8, knee)).amax() < 1e-7,
                    "{robot}: {sol}"
                );
            } else if knee > knee_max + 1e-6 {
                assert!(clamped, "{robot}: knee {knee} is past the range");
                assert!(
                    (sol[2] - knee_max).abs() < 1e-12,
                    "{robot}: knee held at its limit"
                );
                clamped_seen = true;
            }
            if let Some(prev) = previous {
                assert!(
                    (sol - prev).amax() < 0.02,
                    "{robot}: posture jumps from {prev} to {sol} at knee {knee}"
                );
            }
            previous = Some(sol);
        }
        assert!(clamped_seen);
        let far = Vector3::new(0.0, -0.13, -0.9);
        assert_eq!(
            m.inverse_kinematics_clamped(leg, &far, &Vector3::zeros()),
            Err(IkError::Unreachable { leg })
        );
    }
}

#[test]
fn inverse_kinematics_errors() {
    let m = load("a1");
    let far = Vector3::new(0.183, -0.13, -0.6);
    assert_eq!(
        m.inverse_kinematics(Leg::FR, &far),
        Err(IkError::Unreachable { leg: Leg::FR })
    );
    // a straight leg needs knee 0, outside the A1's knee range
    let straight = Vector3::new(0.183, -0.047 - 0.08505, -0.4);
    assert_eq!(
        m.inverse_kinematics(Leg::FR, &straight),
        Err(IkError::OutsideJointLimits { leg: Leg::FR })
    );
    // inside the abduction offset circle
    let inside = Vector3::new(0.183, -0.047 - 0.01, 0.0);
    assert_eq!(
        m.inverse_kinematics(Leg::FR, &inside),
        Err(IkError::Unreachable { leg: Leg::FR })
    );
    // a hip tilted 0.005 rad off x (within the loader's axis tolerance) has no analytic
    // solution here
    let text = mini_quadruped().replacen("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"1 0 0.005\"/>", 1);
    let odd = RobotModel::from_urdf_str(&text).expect("loads");
    let bad: Vec<_> = Leg::ALL
        .iter()
        .filter(|&&l| {
            odd.inverse_kinematics(l, &Vector3::new(0.18, 0.0, -0.3))
                == Err(IkError::UnsupportedGeometry { leg: l })
        })
        .collect();
    assert_eq!(bad.len(), 1);
}

#[test]
fn composite_inertia_is_the_locked_robot() {
    let m = load("a1");
    let mut rng = Rng(5);
    let q = random_q(&m, &mut rng);
    let s = RobotState {
        q,
        base_quat: UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        ..Default::default()
    };
    let ci = m.composite_inertia(&q);
    assert!((ci.mass - m.total_mass()).abs() < 1e-12);
    assert!((ci.com - m.center_of_mass_base(&q)).norm() < 1e-14);
    // base-frame angular block of M = locked inertia about the base origin
    let mm = m.mass_matrix(&s);
    let c = ci.com;
    let about_origin =
        ci.inertia_com + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * ci.mass;
    assert!((mm.fixed_view::<3, 3>(3, 3) - about_origin).amax() < 1e-14);
    assert!((mm.fixed_view::<3, 3>(0, 0) - Matrix3::identity() * m.total_mass()).amax() < 1e-12);
    let world = m.centroidal_inertia_world(&s);
    let r = s.base_quat.to_rotation_matrix().into_inner();
    assert!((world - r * ci.inertia_com * r.transpose()).amax() < 1e-15);
}

#[test]
fn free_fall_has_no_internal_motion() {
    let m = load("a1");
    let mut rng = Rng(3);
    let s = RobotState {
        base_quat: UnitQuaternion::from_euler_angles(0.5, -0.3, 2.0),
        q: random_q(&m, &mut rng),
        ..Default::default()
    };
    let a = m.forward_dynamics(&s, &SVector::zeros(), &ExternalForces::NONE);
    assert!((a.base_lin_acc - Vector3::new(0.0, 0.0, -9.81)).amax() < 1e-12);
    assert!(
        a.base_ang_acc.amax() < 1e-12 && a.qdd.amax() < 1e-10,
        "{a:?}"
    );
}

#[test]
fn standing_support_forces_hold_the_robot() {
    // Supporting the robot at its COM with m g: no acceleration anywhere at rest.
    let m = load("paper-b");
    let s = RobotState {
        q: SVector::from_fn(|j, _| [0.0, 0.9, -1.8][j % 3]),
        ..Default::default()
    };
    let mut ext = ExternalForces::NONE;
    // put each body's own weight on it at its COM
    let poses = m.body_poses_world(&s);
    for i in 0..robot_model::BODY_COUNT {
        let body = if i == 0 {
            robot_model::BodyId::BASE
        } else {
            let leg = Leg::ALL[(i - 1) / 3];
            robot_model::BodyId::leg(leg, robot_model::LegLink::ALL[(i - 1) % 3])
        };
        let bi = m.body_inertia(body);
        let com = poses.pos[i] + poses.rot[i] * bi.com;
        ext.add_point_force(body, -m.gravity() * bi.mass, com);
    }
    let a = m.forward_dynamics(&s, &SVector::zeros(), &ext);
    assert!(a.to_vector().amax() < 1e-10, "{a:?}");
}

#[test]
fn passive_torques_oppose_motion() {
    let m = load("a1");
    let qd = SVector::from_fn(|j, _| if j % 2 == 0 { 1.0 } else { -0.002 });
    let t = m.passive_torques(&qd, &PassiveOptions::default());
    // hip: damping 1, friction 0.2 tanh(100)
    assert!((t[0] - (-1.0 - 0.2 * 100f64.tanh())).abs() < 1e-15);
    // thigh: damping 2 at -0.002 rad/s, friction smoothed: 0.2 tanh(0.2)
    assert!((t[1] - (0.004 + 0.2 * 0.2f64.tanh())).abs() < 1e-15);
    let only_damping = PassiveOptions {
        friction: false,
        ..Default::default()
    };
    assert_eq!(m.passive_torques(&qd, &only_damping)[2], -2.0);
    let none = PassiveOptions {
        damping: false,
        friction: false,
        ..Default::default()
    };
    assert_eq!(m.passive_torques(&qd, &none), SVector::<f64, 12>::zeros());
}

#[test]
fn semi_implicit_euler_converges_to_rk4() {
    let m = load("a1");
    let mut rng = Rng(9);
    let s0 = RobotState {
        base_pos: Vector3::new(0.0, 0.0, 0.5),
        base_quat: UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3),
        base_lin_vel: Vector3::new(0.3, -0.1, 0.2),
        base_ang_vel: Vector3::new(0.5, -0.8, 0.3),
        q: SVector::from_fn(|j, _| [0.0, 0.9, -1.8][j % 3]),
        qd: SVector::from_fn(|_, _| rng.uniform(-1.0, 1.0)),
    };
    let tau = SVector::from_fn(|j, _| [0.05, 0.2, -0.1][j % 3]);
    let run = |dt: f64, rk4: bool| {
        let mut s = s0;
        for _ in 0..(0.2 / dt).round() as usize {
            s = if rk4 {
                m.step_rk4(&s, &tau, &ExternalForces::NONE, dt)
            } else {
                m.step_semi_implicit_euler(&s, &tau, &ExternalForces::NONE, dt)
            };
        }
        s
    };
    let exact = run(1e-4, true);
    let err = |s: &RobotState| {
        (s.q - exact.q)
            .amax()
            .max((s.base_pos - exact.base_pos).amax())
            .max(s.base_quat.angle_to(&exact.base_quat))
    };
    let e1 = err(&run(2e-3, false));
    let e2 = err(&run(1e-3, false));
    // first order: halving the step halves the error
    assert!(e2 < 0.6 * e1 && e2 > 0.4 * e1, "{e1:e} {e2:e}");
    // fourth order: halving the step divides the error by about 16
    let (r1, r2) = (err(&run(4e-3, true)), err(&run(2e-3, true)));
    eprintln!("rk4 errors {r1:e} {r2:e}, euler {e1:e} {e2:e}");
    assert!(r2 < r1 / 10.0 && r2 < 1e-7, "{r1:e} {r2:e}");
}

#[test]
fn rk4_uniform_translation_is_exact() {
    // Pure translation without gravity: a straight line, no rotation, no joint motion.
    let mut m = load("paper-b");
    m.set_gravity(Vector3::zeros());
    let s0 = RobotState {
        base_lin_vel: Vector3::new(0.4, -0.2, 0.1),
        ..Default::default()
    };
    let mut s = s0;
    for _ in 0..1000 {
        s = m.step_rk4(&s, &SVector::zeros(), &ExternalForces::NONE, 1e-3);
    }
    assert!((s.base_pos - Vector3::new(0.4, -0.2, 0.1)).norm() < 1e-12);
    assert!(s.base_quat.angle() < 1e-12);
}

/// What a URDF viewer draws from: link-to-link joint poses and the fixed links on their bodies.
/// Chained from the base they must put every body and every foot where the kinematics does.
#[test]
fn joint_poses_and_fixed_links_chain_to_the_bodies_and_feet() {
    for robot in ["a1", "paper-b"] {
        let m = load(robot);
        let mut rng = Rng(11);
        let q = random_q(&m, &mut rng);
        let poses = m.body_poses_base(&q);
        let mut chained = [(Matrix3::identity(), Vector3::zeros()); 13];
        for j in 0..12 {
            let parent = RobotModel::joint_parent(j).index();
            let (rot, pos) = m.joint_pose(j, q[j]);
            let (parent_rot, parent_pos) = chained[parent];
            chained[j + 1] = (parent_rot * rot, parent_pos + parent_rot * pos);
            assert!(
                (chained[j + 1].0 - poses.rot[j + 1]).amax() < 1e-12,
                "{robot} {j}"
            );
            assert!(
                (chained[j + 1].1 - poses.pos[j + 1]).amax() < 1e-12,
                "{robot} {j}"
            );
        }
        let feet: Vec<_> = m
            .fixed_links()
            .iter()
            .filter(|l| Leg::ALL.iter().any(|&leg| m.foot_name(leg) == l.name))
            .collect();
        assert_eq!(feet.len(), 4, "{robot}: {:?}", m.fixed_links());
        for leg in Leg::ALL {
            let foot = feet
                .iter()
                .find(|l| l.name == m.foot_name(leg))
                .expect("foot");
            let (body_rot, body_pos) = chained[foot.body.index()];
            let at = body_pos + body_rot * foot.position;
            assert!(
                (at - m.foot_position_base(&q, leg)).amax() < 1e-12,
                "{robot} {leg:?}"
            );
        }
    }
}
