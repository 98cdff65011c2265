//! The force QP against references: (1) the cost built by `cost_terms` equals paper A's cost
//! written out with explicit A, S, G, W; (2) clarabel's solution satisfies the KKT conditions
//! (stationarity, primal and dual feasibility, complementarity); (3) for two stance feet it
//! matches an exhaustive active-set solver (every subset of the 12 inequalities). The
//! inequalities (friction pyramid, f_min, f_max) are written out here, not taken from the
//! code under test, and every solution is checked against them, with each case's named
//! constraint active.

use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use controller::qp::{
    CostWeights, ForceQp, QpParams, QpStatus, cost_terms, default_settings, tuned_settings,
};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};

const MG: f64 = 12.8 * 9.81;

fn feet() -> [Vector3<f64>; 4] {
    [(0.19, -0.13), (0.17, 0.14), (-0.18, -0.13), (-0.2, 0.12)]
        .map(|(x, y)| Vector3::new(x, y, -0.28))
}

struct Case {
    name: &'static str,
    stance: [bool; 4],
    b: Vector6<f64>,
    params: QpParams,
    /// The constraint the case's name says binds at the optimum.
    active: Option<Active>,
}

#[derive(Clone, Copy, Debug)]
enum Active {
    /// |f_x| or |f_y| = mu f_z on some foot.
    Friction,
    /// f_z = f_min on every stance foot.
    FMin,
    /// f_z = f_max on some foot.
    FMax,
}

fn cases() -> Vec<Case> {
    let base = QpParams::default();
    vec![
        Case {
            name: "4 stance, standing",
            stance: [true; 4],
            b: Vector6::new(0.0, 0.0, MG, 0.0, 0.0, 0.0),
            params: base,
            active: None,
        },
        Case {
            name: "4 stance, push sideways and pitch: friction active",
            stance: [true; 4],
            b: Vector6::new(20.0, 70.0, MG, 3.0, -8.0, 2.0),
            params: base,
            active: Some(Active::Friction),
        },
        Case {
            name: "4 stance, f_max 30 N active",
            stance: [true; 4],
            b: Vector6::new(5.0, 0.0, MG, 0.0, 2.0, 0.0),
            params: QpParams {
                f_max: 30.0,
                ..base
            },
            active: Some(Active::FMax),
        },
        Case {
            name: "trot FR+RL, roll moment",
            stance: [true, false, false, true],
            b: Vector6::new(10.0, -5.0, MG, 4.0, -2.0, 1.0),
            params: base,
            active: None,
        },
        Case {
            name: "trot FL+RR, f_min 40 N active",
            stance: [false, true, true, false],
            b: Vector6::new(0.0, 0.0, 40.0, 0.0, 0.0, 0.0),
            params: QpParams {
                f_min: 40.0,
                ..base
            },
            active: Some(Active::FMin),
        },
    ]
}

/// Paper A's cost as dense matrices: P = 2(A'SA + G + W), q = -2(A'Sb + G x_pre).
fn reference_cost(
    case: &Case,
    legs: &[usize],
    r: &[Vector3<f64>; 4],
) -> (DMatrix<f64>, DVector<f64>) {
    let n = 3 * legs.len();
    let mut a = DMatrix::zeros(6, n);
    for (k, &leg) in legs.iter().enumerate() {
        let rr = r[leg];
        let skew = nalgebra::Matrix3::new(0.0, -rr.z, rr.y, rr.z, 0.0, -rr.x, -rr.y, rr.x, 0.0);
        for i in 0..3 {
            a[(i, 3 * k + i)] = 1.0;
            for j in 0..3 {
                a[(3 + i, 3 * k + j)] = skew[(i, j)];
            }
        }
    }
    let s = DMatrix::from_diagonal(&DVector::from_row_slice(&case.params.s));
    let wg: Vec<f64> = (0..n)
        .map(|i| case.params.w[i % 3] + case.params.g)
        .collect();
    let b = DVector::from_row_slice(case.b.as_slice());
    let p = (a.transpose() * &s * &a + DMatrix::from_diagonal(&DVector::from_vec(wg))) * 2.0;
    let q = -(a.transpose() * s * b) * 2.0; // x_pre = 0
    (p, q)
}

/// Upper triangle of a dense matrix as clarabel CSC.
fn upper_csc(p: &DMatrix<f64>) -> clarabel::algebra::CscMatrix<f64> {
    let n = p.ncols();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for c in 0..n {
        for r in 0..=c {
            rowval.push(r);
            nzval.push(p[(r, c)]);
        }
        colptr.push(rowval.len());
    }
    clarabel::algebra::CscMatrix::new(n, n, colptr, rowval, nzval)
}

fn legs_of(stance: &[bool; 4]) -> Vec<usize> {
    (0..4).filter(|&l| stance[l]).collect()
}

/// The inequalities G f <= h of `k` stance feet on flat ground, written out: per foot the
/// four faces of the friction pyramid (+-f_x - mu f_z <= 0, +-f_y - mu f_z <= 0), then
/// -f_z <= -f_min and f_z <= f_max.
fn dense_constraints(case: &Case, k: usize) -> (DMatrix<f64>, DVector<f64>) {
    let QpParams {
        mu, f_min, f_max, ..
    } = case.params;
    let faces: [([f64; 3], f64); 6] = [
        ([1.0, 0.0, -mu], 0.0),
        ([-1.0, 0.0, -mu], 0.0),
        ([0.0, 1.0, -mu], 0.0),
        ([0.0, -1.0, -mu], 0.0),
        ([0.0, 0.0, -1.0], -f_min),
        ([0.0, 0.0, 1.0], f_max),
    ];
    let (mut g, mut h) = (DMatrix::zeros(6 * k, 3 * k), DVector::zeros(6 * k));
    for foot in 0..k {
        for (row, (coef, bound)) in faces.iter().enumerate() {
            for (col, c) in coef.iter().enumerate() {
                g[(6 * foot + row, 3 * foot + col)] = *c;
            }
            h[6 * foot + row] = *bound;
        }
    }
    (g, h)
}

/// A dense matrix as clarabel CSC (every entry stored).
fn dense_csc(a: &DMatrix<f64>) -> clarabel::algebra::CscMatrix<f64> {
    let (m, n) = a.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for c in 0..n {
        for r in 0..m {
            rowval.push(r);
            nzval.push(a[(r, c)]);
        }
        colptr.push(rowval.len());
    }
    clarabel::algebra::CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The forces of the stance feet keep inside the pyramid and the normal bounds, and the
/// case's named constraint binds (within `tol` N).
fn assert_feasible_and_active(case: &Case, forces: &[Vector3<f64>], tol: f64, solver: &str) {
    let QpParams {
        mu, f_min, f_max, ..
    } = case.params;
    let name = case.name;
    for f in forces {
        assert!(f.z <= f_max + tol, "{name} ({solver}): f_z {} > f_max", f.z);
        assert!(f.z >= f_min - tol, "{name} ({solver}): f_z {} < f_min", f.z);
        assert!(
            f.x.abs() <= mu * f.z + tol && f.y.abs() <= mu * f.z + tol,
            "{name} ({solver}): {f:?} outside the friction pyramid"
        );
    }
    let active = match case.active {
        None => return,
        Some(Active::Friction) => forces
            .iter()
            .any(|f| (f.x.abs().max(f.y.abs()) - mu * f.z).abs() < tol),
        Some(Active::FMax) => forces.iter().any(|f| (f.z - f_max).abs() < tol),
        Some(Active::FMin) => forces.iter().all(|f| (f.z - f_min).abs() < tol),
    };
    assert!(
        active,
        "{name} ({solver}): {:?} not active in {forces:?}",
        case.active
    );
}

#[test]
fn cost_terms_equal_paper_a_cost() {
    let r = feet();
    for case in cases() {
        let legs = legs_of(&case.stance);
        let n = 3 * legs.len();
        let (mut p, mut q) = (vec![0.0; n * (n + 1) / 2], vec![0.0; n]);
        cost_terms(
            &CostWeights::new(&case.params, 0.0),
            &legs,
            &r,
            &case.b,
            &[Vector3::zeros(); 4],
            &mut p,
            &mut q,
        );
        let (p_ref, q_ref) = reference_cost(&case, &legs, &r);
        for col in 0..n {
            for row in 0..=col {
                let got = p[col * (col + 1) / 2 + row];
                assert!(
                    (got - p_ref[(row, col)]).abs() < 1e-9,
                    "{}: P[{row},{col}]",
                    case.name
                );
            }
            assert!(
                (q[col] - q_ref[col]).abs() < 1e-9,
                "{}: q[{col}]",
                case.name
            );
        }
    }
}

#[test]
fn clarabel_solution_satisfies_kkt_and_matches_force_qp() {
    let r = feet();
    for case in cases() {
        let legs = legs_of(&case.stance);
        let (n, k) = (3 * legs.len(), legs.len());
        let (p, q) = reference_cost(&case, &legs, &r);
        let (g, h) = dense_constraints(&case, k);
        // Solve directly to read the duals.
        let p_csc = upper_csc(&p);
        let (a_csc, b) = (dense_csc(&g), h.as_slice().to_vec());
        let cones = [SupportedConeT::NonnegativeConeT(6 * k)];
        let mut tuned_x = DVector::zeros(n);
        // Tuned settings (as in the controller) and clarabel's tighter defaults.
        for (settings, rel_tol) in [(tuned_settings(), 1e-5), (default_settings(), 1e-8)] {
            let mut solver = DefaultSolver::new(&p_csc, q.as_slice(), &a_csc, &b, &cones, settings)
                .expect("setup");
            solver.solve();
            let sol = &solver.solution;
            let (x, z, s) = (
                DVector::from_column_slice(&sol.x),
                DVector::from_column_slice(&sol.z),
                DVector::from_column_slice(&sol.s),
            );
            let scale = 1.0 + q.amax();
            let stationarity = (&p * &x + &q + g.transpose() * &z).amax();
            let primal = (&g * &x + &s - &h).amax();
            let worst_slack = s.min();
            let worst_dual = z.min();
            let complementarity = s.component_mul(&z).amax();
            // Constraint violation measured on x itself (without the solver's slack).
            let violation = (&g * &x - &h).max();
            println!(
                "{}: stat {stationarity:.1e} prim {primal:.1e} s_min {worst_slack:.1e} \
             z_min {worst_dual:.1e} compl {complementarity:.1e} viol {violation:.1e} iters {}",
                case.name, sol.iterations
            );
            // Residuals relative to the problem's scale (|q| ~ 1e4, |cost| ~ 1e5 here), as
            // clarabel's own termination criteria are.
            assert!(
                stationarity < rel_tol * scale,
                "{}: stationarity {stationarity}",
                case.name
            );
            assert!(
                primal < rel_tol * scale,
                "{}: primal residual {primal}",
                case.name
            );
            assert!(
                worst_slack >= 0.0 && worst_dual >= 0.0,
                "{}: cone",
                case.name
            );
            assert!(
                violation < 1e-6 * scale,
                "{}: violation {violation}",
                case.name
            );
            assert!(
                complementarity < 10.0 * rel_tol * (1.0 + sol.obj_val.abs()),
                "{}: complementarity {complementarity}",
                case.name
            );
            let forces: Vec<Vector3<f64>> = (0..k)
                .map(|i| Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]))
                .collect();
            assert_feasible_and_active(&case, &forces, 1e-3, "clarabel");
            if rel_tol > 1e-6 {
                tuned_x = x;
            }
        }
        let x = tuned_x;

        // ForceQp (data-update path, zero x_pre on the first call) gives the same forces.
        let mut fqp = ForceQp::new(case.params, &tuned_settings()).expect("builds");
        let out = fqp.solve(&case.stance, &r, &case.b);
        assert_eq!(out.status, QpStatus::Solved, "{}", case.name);
        let stance_forces: Vec<Vector3<f64>> = legs.iter().map(|&l| out.forces[l]).collect();
        assert_feasible_and_active(&case, &stance_forces, 1e-3, "ForceQp");
        for (i, &leg) in legs.iter().enumerate() {
            let xi = Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
            assert!(
                (out.forces[leg] - xi).norm() < 1e-4,
                "{}: leg {leg}",
                case.name
            );
        }
        for leg in (0..4).filter(|l| !case.stance[*l]) {
            assert_eq!(
                out.forces[leg],
                Vector3::zeros(),
                "swing feet carry nothing"
            );
        }
    }
}

/// Exact solution of min 1/2 x'Px + q'x s.t. Gx <= h by trying every active set (small m only).
fn exhaustive(
    p: &DMatrix<f64>,
    q: &DVector<f64>,
    g: &DMatrix<f64>,
    h: &DVector<f64>,
) -> DVector<f64> {
    let (n, m) = (p.nrows(), g.nrows());
    let mut best: Option<(f64, DVector<f64>)> = None;
    for set in 0u32..(1 << m) {
        let active: Vec<usize> = (0..m).filter(|i| set & (1 << i) != 0).collect();
        if active.len() > n {
            continue;
        }
        let na = active.len();
        let mut kkt = DMatrix::zeros(n + na, n + na);
        let mut rhs = DVector::zeros(n + na);
        kkt.view_mut((0, 0), (n, n)).copy_from(p);
        rhs.rows_mut(0, n).copy_from(&(-q));
        for (k, &i) in active.iter().enumerate() {
            for j in 0..n {
                kkt[(n + k, j)] = g[(i, j)];
                kkt[(j, n + k)] = g[(i, j)];
            }
            rhs[n + k] = h[i];
        }
        let Some(sol) = kkt.lu().solve(&rhs) else {
            continue;
        };
        let x = sol.rows(0, n).into_owned();
        let feasible = (0..m).all(|i| (g.row(i) * &x)[0] <= h[i] + 1e-9);
        let duals_ok = (0..na).all(|k| sol[n + k] >= -1e-9);
        if feasible && duals_ok {
            let cost = 0.5 * (x.transpose() * p * &x)[0] + q.dot(&x);
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                best = Some((cost, x));
            }
        }
    }
    best.expect("a KKT point exists").1
}

#[test]
fn two_stance_matches_exhaustive_active_set() {
    let r = feet();
    for case in cases()
        .into_iter()
        .filter(|c| c.stance.iter().filter(|s| **s).count() == 2)
    {
        let legs = legs_of(&case.stance);
        let (p, q) = reference_cost(&case, &legs, &r);
        let (g, h) = dense_constraints(&case, legs.len());
        let exact = exhaustive(&p, &q, &g, &h);
        let exact_forces: Vec<Vector3<f64>> = (0..legs.len())
            .map(|i| Vector3::new(exact[3 * i], exact[3 * i + 1], exact[3 * i + 2]))
            .collect();
        assert_feasible_and_active(&case, &exact_forces, 1e-6, "exhaustive");
        let mut fqp = ForceQp::new(case.params, &tuned_settings()).expect("builds");
        let out = fqp.solve(&case.stance, &r, &case.b);
        let stance_forces: Vec<Vector3<f64>> = legs.iter().map(|&l| out.forces[l]).collect();
        assert_feasible_and_active(&case, &stance_forces, 1e-3, "ForceQp");
        for (i, &leg) in legs.iter().enumerate() {
            let xi = Vector3::new(exact[3 * i], exact[3 * i + 1], exact[3 * i + 2]);
            let err = (out.forces[leg] - xi).norm();
            println!(
                "{} leg {leg}: clarabel {:?} exact {:?}",
                case.name,
                out.forces[leg].as_slice(),
                xi.as_slice()
            );
            assert!(err < 0.05, "{}: leg {leg} differs by {err}", case.name);
        }
    }
}

#[test]
fn failures_fall_back_and_never_give_nan() {
    let r = feet();
    let mut fqp = ForceQp::new(QpParams::default(), &tuned_settings()).expect("builds");
    let good = fqp.solve(&[true; 4], &r, &Vector6::new(0.0, 0.0, MG, 0.0, 0.0, 0.0));
    assert_eq!(good.status, QpStatus::Solved);
    let nan = Vector6::new(f64::NAN, 0.0, MG, 0.0, 0.0, 0.0);
    let again = fqp.solve(&[true; 4], &r, &nan);
    assert_eq!(again.status, QpStatus::Previous);
    assert_eq!(again.forces, good.forces);
    assert_eq!(fqp.failures(), 1);
    // Previous solution unusable (those legs carried nothing): weight shared equally.
    let mut fresh = ForceQp::new(QpParams::default(), &tuned_settings()).expect("builds");
    let safe = fresh.solve(&[true, false, false, true], &r, &nan);
    assert_eq!(safe.status, QpStatus::Safe);
    assert!(safe.forces.iter().all(|f| f.iter().all(|v| v.is_finite())));
    assert!((safe.forces[0].z - MG / 2.0).abs() < 1e-9 && safe.forces[1].z == 0.0);
}

/// S is given in the heading frame: the same trot problem turned by a yaw, solved with that
/// heading, gives the same forces turned by it. In the world frame it would not, since S
/// weights roll above pitch (the friction pyramid is kept out of play by a large mu).
#[test]
fn s_weights_the_heading_frame_s_axes() {
    use nalgebra::Rotation3;
    let params = QpParams {
        mu: 5.0,
        ..QpParams::default()
    };
    assert!(
        params.s[3] != params.s[4],
        "the test needs roll and pitch weighted apart"
    );
    let stance = [true, false, false, true];
    let r = feet();
    let b = Vector6::new(10.0, -5.0, MG, 4.0, -2.0, 1.0);
    let mut straight = ForceQp::new(params, &tuned_settings()).expect("builds");
    let reference = straight.solve(&stance, &r, &b);
    let yaw = 1.1;
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    let r_turned = r.map(|v| turn * v);
    let f = turn * b.fixed_rows::<3>(0).into_owned();
    let t = turn * b.fixed_rows::<3>(3).into_owned();
    let b_turned = Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
    let mut turned = ForceQp::new(params, &tuned_settings()).expect("builds");
    turned.set_heading(yaw);
    let out = turned.solve(&stance, &r_turned, &b_turned);
    let mut world = ForceQp::new(params, &tuned_settings()).expect("builds");
    let unturned = world.solve(&stance, &r_turned, &b_turned);
    let mut world_frame_differs = 0.0_f64;
    for leg in [0, 3] {
        let expected = turn * reference.forces[leg];
        let err = (out.forces[leg] - expected).norm();
        assert!(err < 0.05, "leg {leg}: {err} N off the turned solution");
        world_frame_differs = world_frame_differs.max((unturned.forces[leg] - expected).norm());
    }
    assert!(
        world_frame_differs > 0.5,
        "S in the world frame gives the same forces ({world_frame_differs} N): the test shows nothing"
    );
}
