//! Whether the contact springs are stable at the physics substep for the robot they carry.
//!
//! A foot on its spring is `m x'' = -k x - c x'` for the effective mass `m` the robot presents
//! at the foot. Semi-implicit Euler at step `dt` is stable iff `c dt / m < 2` and
//! `k dt² / m + 2 c dt / m < 4` (docs/terrain.md). The lightest effective mass at any foot in
//! any direction, `1 / λ_max(J M⁻¹ Jᵀ)` with the floating base free, is taken in the
//! initial pose: the check refuses the settings that fail there (a 10⁹ N/m spring throws the
//! robot off the ground on its first landing); other poses differ by a factor of order one,
//! which the defaults' margin (about 2x on the A1) covers.

use crate::contact::ContactParams;
use crate::error::ConfigError;
use nalgebra::{Matrix3, SMatrix};
use robot_model::{DOF, Leg, RobotModel, RobotState};

/// The lightest effective mass the robot presents at one of its feet in `state`, kg, and that
/// foot (`None`: the mass matrix is not positive definite, which the URDF checks rule out).
pub fn lightest_foot_mass(model: &RobotModel, state: &RobotState) -> Option<(f64, Leg)> {
    Leg::ALL
        .iter()
        .map(|&leg| {
            let largest = foot_inverse_mass(model, state, leg)?
                .symmetric_eigenvalues()
                .max();
            Some((1.0 / largest, leg))
        })
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// `J M⁻¹ Jᵀ` of `leg`'s foot point in `state` with its base unrotated (world frame, m/s² per
/// N): the foot's acceleration per unit force on it, the floating base free.
pub fn foot_inverse_mass(model: &RobotModel, state: &RobotState, leg: Leg) -> Option<Matrix3<f64>> {
    // World and base frames coincide with the base unrotated, so the base columns of the
    // foot's world Jacobian are [I, -[p]x] (linear velocity in world, angular in base).
    let upright = RobotState {
        base_quat: nalgebra::UnitQuaternion::identity(),
        ..*state
    };
    let mass = model.mass_matrix(&upright).cholesky()?;
    let (foot, leg_jacobian) = model.foot_position_and_jacobian(&upright.q, leg);
    let mut jacobian = SMatrix::<f64, 3, DOF>::zeros();
    jacobian
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    jacobian
        .fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-foot.cross_matrix()));
    jacobian
        .fixed_view_mut::<3, 3>(0, 6 + leg.first_joint())
        .copy_from(&leg_jacobian);
    Some(jacobian * mass.solve(&jacobian.transpose()))
}

/// Refuses contact springs that are unstable at substep `dt` for a foot of effective mass
/// `mass` kg (`leg`'s); the error names the field and the figures.
pub fn check(contact: &ContactParams, dt: f64, mass: f64, leg: Leg) -> Result<(), ConfigError> {
    let springs = [
        (
            "contact.normal_stiffness",
            "contact.normal_damping",
            contact.normal_stiffness,
            contact.normal_damping,
        ),
        (
            "contact.tangential_stiffness",
            "contact.tangential_damping",
            contact.tangential_stiffness,
            contact.tangential_damping,
        ),
    ];
    for (stiffness_field, damping_field, k, c) in springs {
        let damping = c * dt / mass;
        let total = k * dt * dt / mass + 2.0 * damping;
        let field = if damping >= 2.0 {
            damping_field
        } else if total >= 4.0 {
            stiffness_field
        } else {
            continue;
        };
        return Err(ConfigError::Invalid {
            field: field.into(),
            reason: format!(
                "the contact spring (k {k} N/m, c {c} N s/m) is unstable at physics.dt = {dt} s \
                 for the lightest effective mass at a foot, {mass:.3} kg ({leg:?}'s, in the \
                 initial pose): semi-implicit Euler needs c dt / m < 2 (it is {damping:.3}) \
                 and k dt² / m + 2 c dt / m < 4 (it is {total:.3}); lower k or c, or \
                 physics.dt"
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_springs_are_stable_and_a_stiff_one_is_refused_by_name() {
        let defaults = ContactParams::default();
        // The defaults' critical mass is 0.053 kg (docs/terrain.md).
        assert!(check(&defaults, 0.0005, 0.054, Leg::FL).is_ok());
        let err = check(&defaults, 0.0005, 0.052, Leg::FL).expect_err("unstable");
        assert!(
            err.to_string().contains("contact.normal_stiffness"),
            "{err}"
        );
        let stiff = ContactParams {
            normal_stiffness: 1e9,
            ..defaults
        };
        let err = check(&stiff, 0.0005, 0.1, Leg::RR).expect_err("unstable");
        let text = err.to_string();
        assert!(
            text.contains("contact.normal_stiffness") && text.contains("RR"),
            "{text}"
        );
        let damped = ContactParams {
            tangential_damping: 1e3,
            ..defaults
        };
        let err = check(&damped, 0.0005, 0.1, Leg::FL).expect_err("unstable");
        assert!(
            err.to_string().contains("contact.tangential_damping"),
            "{err}"
        );
    }

    fn a1_crouched() -> (RobotModel, RobotState) {
        let mut model = robot_model::load_robot(&robot_model::default_robot()).expect("the A1");
        model.set_armature([0.01; robot_model::JOINT_COUNT]);
        let mut state = RobotState::default();
        for j in 0..robot_model::JOINT_COUNT {
            state.q[j] = [0.1, 0.8, -1.5][j % 3];
        }
        state.base_pos.z = 0.3;
        (model, state)
    }

    /// Against the forward dynamics (ABA, not the mass matrix): a unit force on the foot, at
    /// rest and without gravity, accelerates the foot point by the matrix's column.
    #[test]
    fn the_foot_inverse_mass_is_the_forward_dynamics_response() {
        let (mut model, state) = a1_crouched();
        model.set_gravity(nalgebra::Vector3::zeros());
        for leg in Leg::ALL {
            let matrix = foot_inverse_mass(&model, &state, leg).expect("positive definite");
            let foot = model.foot_position_world(&state, leg);
            for axis in 0..3 {
                let mut ext = robot_model::ExternalForces::NONE;
                let force = nalgebra::Vector3::ith(axis, 1.0);
                ext.add_point_force(robot_model::BodyId::foot(leg), force, foot);
                let acc = model.forward_dynamics(&state, &nalgebra::SVector::zeros(), &ext);
                // At rest the foot's acceleration is J a: its velocity for velocities a.
                let mut moving = state;
                moving.set_velocity(&acc.to_vector());
                let foot_acc = model.foot_velocity_world(&moving, leg);
                let column = matrix.column(axis);
                assert!(
                    (foot_acc - column).norm() < 1e-9 * column.norm(),
                    "{leg:?} {axis}"
                );
            }
        }
    }

    /// The A1's lightest foot (its calf and foot about the knee, with the rotor's 0.01 kg m²
    /// over the 0.2 m calf, 0.25 kg) is above the defaults' 0.053 kg critical mass.
    #[test]
    fn the_a1_s_default_springs_are_stable() {
        let (model, state) = a1_crouched();
        let (mass, leg) = lightest_foot_mass(&model, &state).expect("positive definite");
        assert!((0.25..0.35).contains(&mass), "{mass}");
        assert!(check(&ContactParams::default(), 0.0005, mass, leg).is_ok());
    }
}
