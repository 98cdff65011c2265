//! The per-call algorithms never touch the heap (counted with a wrapping global allocator).

mod common;

use nalgebra::{SVector, UnitQuaternion, Vector3};
use robot_model::{Acceleration, BodyId, ExternalForces, Leg, PassiveOptions, RobotState};

// Counts per thread, so the test harness's own threads do not disturb the count.
kennel_runtime::count_allocations!();

#[test]
fn dynamics_and_kinematics_do_not_allocate() {
    let model = common::load("a1");
    let s = RobotState {
        base_pos: Vector3::new(0.1, 0.2, 0.3),
        base_quat: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        base_lin_vel: Vector3::new(0.3, 0.1, -0.2),
        base_ang_vel: Vector3::new(0.2, -0.4, 0.1),
        q: SVector::from_fn(|j, _| [0.0, 0.9, -1.8][j % 3]),
        qd: SVector::from_fn(|j, _| 0.1 * j as f64),
    };
    let tau = SVector::from_fn(|j, _| j as f64 - 6.0);
    let mut ext = ExternalForces::NONE;
    ext.add_point_force(
        BodyId::foot(Leg::FR),
        Vector3::new(1.0, 2.0, 30.0),
        Vector3::new(0.2, -0.1, 0.0),
    );

    let before = kennel_runtime::alloc_count::thread_allocations() as usize;
    let acc = model.forward_dynamics(&s, &tau, &ext);
    let gf = model.inverse_dynamics(&s, &acc, &ext);
    let m = model.mass_matrix(&s);
    let h = model.nonlinear_effects(&s);
    let _ = model.inverse_dynamics(&s, &Acceleration::default(), &ExternalForces::NONE);
    let next = model.step_rk4(&s, &tau, &ext, 1e-3);
    let next2 = model.step_semi_implicit_euler(&next, &tau, &ext, 1e-3);
    let mut checksum = acc.qdd.sum() + gf.tau.sum() + m.sum() + h.sum() + next2.q.sum();
    for leg in Leg::ALL {
        checksum += model.foot_position_world(&s, leg).sum();
        checksum += model.contact_jacobian(&s, leg).sum();
        checksum += model.foot_velocity_world(&s, leg).sum();
        checksum += model.leg_jacobian(&s.q, leg).sum();
        let p = model.foot_position_base(&s.q, leg);
        checksum += model.inverse_kinematics(leg, &p).map_or(0.0, |q| q.sum());
        // The knee 0.2 rad straighter than its limit allows, so the clamped branch runs.
        let mut straight = s.q;
        straight[leg.first_joint() + 2] = model.upper_limits()[leg.first_joint() + 2] + 0.2;
        let past_limit = model.foot_position_base(&straight, leg);
        checksum += model
            .inverse_kinematics_clamped(leg, &past_limit, &Vector3::zeros())
            .map_or(0.0, |(q, clamped)| q.sum() + f64::from(u8::from(clamped)));
    }
    checksum += model.center_of_mass_world(&s).sum();
    checksum += model.composite_inertia(&s.q).mass;
    checksum += model.centroidal_momentum(&s).angular.sum();
    checksum += model.kinetic_energy(&s);
    checksum += model
        .passive_torques(&s.qd, &PassiveOptions::default())
        .sum();
    checksum += model.joint_names().len() as f64;
    let after = kennel_runtime::alloc_count::thread_allocations() as usize;
    assert!(checksum.is_finite());
    assert_eq!(
        after - before,
        0,
        "heap allocations during the per-call API"
    );
}
