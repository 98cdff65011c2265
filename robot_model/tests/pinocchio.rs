//! Agreement with Pinocchio 4 (reference data from scripts/pinocchio/generate_reference.py),
//! with gravity, for every stored state.

mod common;

use common::*;
use nalgebra::SMatrix;
use robot_model::{Acceleration, ExternalForces, GeneralizedForce, Leg, RobotModel};
use serde_json::Value;

const ACC_TOL: f64 = 1e-9;
const MASS_TOL: f64 = 1e-10;
const FORCE_TOL: f64 = 1e-9;
const KIN_TOL: f64 = 1e-12;

fn acc_err(model: &RobotModel, got: &Acceleration, want: &Value) -> f64 {
    let w = acceleration(model, want);
    max_rel_err(
        got.to_vector().iter().copied(),
        w.to_vector().iter().copied(),
    )
}

fn force_err(model: &RobotModel, got: &GeneralizedForce, want: &Value) -> f64 {
    let w = GeneralizedForce {
        base_force: vec3(&want["base_force"]),
        base_torque: vec3(&want["base_torque"]),
        tau: by_name(model, &want["joint_tau"], None),
    };
    max_rel_err(
        got.to_vector().iter().copied(),
        w.to_vector().iter().copied(),
    )
}

/// Reference matrix rows/cols are in the file's `velocity_order`; map by name to ours.
fn matrix(model: &RobotModel, doc: &Value, m: &Value) -> SMatrix<f64, 18, 18> {
    let order: Vec<&str> = doc["velocity_order"]
        .as_array()
        .expect("velocity_order")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    let ours = model.velocity_order_names();
    let idx: Vec<usize> = ours
        .iter()
        .map(|n| {
            order
                .iter()
                .position(|o| o == n)
                .unwrap_or_else(|| panic!("{n} missing"))
        })
        .collect();
    SMatrix::from_fn(|r, c| f(&m[idx[r]][idx[c]]))
}

fn check_robot(robot: &str, file: &str) {
    let mut model = load(robot);
    let doc = reference(file);
    assert!((model.total_mass() - f(&doc["total_mass"])).abs() < 1e-12);
    let states = doc["states"].as_array().expect("states");
    assert!(states.len() >= 20);
    let mut worst = [0.0f64; 8];
    for (n, s) in states.iter().enumerate() {
        let st = state(&model, s);
        let tau = tau(&model, s);
        let ext = external(s);
        let exp = &s["expected"];
        let none = ExternalForces::NONE;

        let acc = model.forward_dynamics(&st, &tau, &none);
        let e = acc_err(&model, &acc, &exp["forward"]);
        assert!(
            e < ACC_TOL,
            "{robot} state {n}: forward dynamics error {e:e}"
        );
        worst[0] = worst[0].max(e);

        let acc_x = model.forward_dynamics(&st, &tau, &ext);
        let e = acc_err(&model, &acc_x, &exp["forward_fext"]);
        assert!(
            e < ACC_TOL,
            "{robot} state {n}: forward dynamics with fext error {e:e}"
        );
        worst[1] = worst[1].max(e);

        let m = model.mass_matrix(&st);
        let want = matrix(&model, &doc, &exp["mass_matrix"]);
        let e = (m - want).amax();
        assert!(e < MASS_TOL, "{robot} state {n}: mass matrix error {e:e}");
        worst[2] = worst[2].max(e);

        let a_in = acceleration(&model, &s["inverse_input"]);
        let gf = model.inverse_dynamics(&st, &a_in, &none);
        let e = force_err(&model, &gf, &exp["inverse"]);
        assert!(
            e < FORCE_TOL,
            "{robot} state {n}: inverse dynamics error {e:e}"
        );
        worst[3] = worst[3].max(e);
        let gf_x = model.inverse_dynamics(&st, &a_in, &ext);
        let e = force_err(&model, &gf_x, &exp["inverse_fext"]);
        assert!(
            e < FORCE_TOL,
            "{robot} state {n}: inverse dynamics with fext error {e:e}"
        );
        worst[3] = worst[3].max(e);
        let h = GeneralizedForce::from_vector(&model.nonlinear_effects(&st));
        let e = force_err(&model, &h, &exp["nonlinear_effects"]);
        assert!(
            e < FORCE_TOL,
            "{robot} state {n}: nonlinear effects error {e:e}"
        );
        worst[3] = worst[3].max(e);

        // RNEA(ABA(tau)) == tau, with and without external forces; base wrench must vanish.
        for (a, x) in [(&acc, &none), (&acc_x, &ext)] {
            let back = model.inverse_dynamics(&st, a, x);
            let want = GeneralizedForce {
                tau,
                ..Default::default()
            };
            let e = max_rel_err(
                back.to_vector().iter().copied(),
                want.to_vector().iter().copied(),
            );
            assert!(e < 1e-9, "{robot} state {n}: RNEA(ABA(tau)) error {e:e}");
            worst[4] = worst[4].max(e);
        }

        // Kinematics.
        for leg in Leg::ALL {
            let p = model.foot_position_world(&st, leg);
            let want = vec3(&exp["foot_pos_world"][leg.name()]);
            let e = (p - want).amax();
            assert!(
                e < KIN_TOL,
                "{robot} state {n}: {leg:?} foot position error {e:e}"
            );
            let j = model.contact_jacobian(&st, leg);
            let wj =
                SMatrix::<f64, 3, 18>::from_fn(
                    |r, c| f(&exp["contact_jacobian"][leg.name()][r][c]),
                );
            // the reference columns are in velocity_order == ours (checked by matrix())
            let e = (j - wj).amax();
            assert!(
                e < KIN_TOL,
                "{robot} state {n}: {leg:?} contact Jacobian error {e:e}"
            );
            worst[5] = worst[5].max(e);
            let v = model.foot_velocity_world(&st, leg);
            assert!((v - wj * st.velocity()).amax() < 1e-11);
        }
        let e = (model.center_of_mass_world(&st) - vec3(&exp["com_world"])).amax();
        assert!(e < KIN_TOL, "{robot} state {n}: COM error {e:e}");
        let ke = model.kinetic_energy(&st);
        let e = (ke - f(&exp["kinetic_energy"])).abs() / ke.max(1.0);
        assert!(e < 1e-12, "{robot} state {n}: kinetic energy error {e:e}");
        let ke_m = 0.5 * st.velocity().dot(&(m * st.velocity()));
        assert!((ke - ke_m).abs() < 1e-10 * ke.max(1.0));
        let hg = model.centroidal_momentum(&st);
        let e = (hg.linear - vec3(&exp["centroidal_momentum"]["linear"]))
            .amax()
            .max((hg.angular - vec3(&exp["centroidal_momentum"]["angular"])).amax());
        assert!(
            e < 1e-11,
            "{robot} state {n}: centroidal momentum error {e:e}"
        );
        worst[6] = worst[6].max(e);

        if !exp["forward_armature"].is_null() {
            model.set_armature([f(&doc["armature"]); 12]);
            let a = model.forward_dynamics(&st, &tau, &none);
            let e = acc_err(&model, &a, &exp["forward_armature"]);
            assert!(
                e < ACC_TOL,
                "{robot} state {n}: forward dynamics (armature) error {e:e}"
            );
            let gf = model.inverse_dynamics(&st, &a_in, &none);
            let e2 = force_err(&model, &gf, &exp["inverse_armature"]);
            assert!(
                e2 < FORCE_TOL,
                "{robot} state {n}: inverse dynamics (armature) error {e2:e}"
            );
            let want = matrix(&model, &doc, &exp["mass_matrix_armature"]);
            let e3 = (model.mass_matrix(&st) - want).amax();
            assert!(
                e3 < MASS_TOL,
                "{robot} state {n}: mass matrix (armature) error {e3:e}"
            );
            worst[7] = worst[7].max(e).max(e2).max(e3);
            model.set_armature([0.0; 12]);
        }
    }
    eprintln!(
        "{robot}: {} states; max rel err: aba {:.1e}, aba+fext {:.1e}; mass matrix abs {:.1e}; \
         rnea/nle {:.1e}; rnea(aba) {:.1e}; jacobian {:.1e}; momentum {:.1e}; armature {:.1e}",
        states.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4],
        worst[5],
        worst[6],
        worst[7]
    );
}

#[test]
fn a1_matches_pinocchio() {
    check_robot("a1", "pinocchio_a1.json");
}

#[test]
fn paper_b_matches_pinocchio() {
    check_robot("paper-b", "pinocchio_paper_b.json");
}

#[test]
fn velocity_order_matches_reference() {
    let model = load("a1");
    let doc = reference("pinocchio_a1.json");
    let order: Vec<&str> = doc["velocity_order"]
        .as_array()
        .expect("velocity_order")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(order, model.velocity_order_names().to_vec());
}
