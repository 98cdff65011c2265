//! The whole-body QP of `sawbc` / `hp` / `sp` against references built here from the written
//! formulas (dense matrices, independent of `wbc_qp`'s CSC walk): clarabel's solution of the
//! reference problem satisfies the KKT conditions (stationarity, primal feasibility with the
//! equality rows, dual feasibility of the inequalities, complementarity), and `WbcQp` (the
//! data-update path the controller runs) returns the same forces and accelerations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver};
use controller::qp::{QpStatus, default_settings, tuned_settings};
use controller::sawbc::wbc_qp::{WbcProblem, WbcQp, WbcQpParams, cones};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

const MASS: f64 = 16.44;
const G: f64 = 9.81;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

struct Case {
    name: &'static str,
    stance: [bool; 4],
    prob: WbcProblem,
    params: WbcQpParams,
}

fn problem(slope: f64, target: Vector6<f64>) -> WbcProblem {
    // Feet on a plane pitched by `slope` about y (uphill along +x), COM 0.25 m above it.
    let n = Vector3::new(-slope.sin(), 0.0, slope.cos());
    let t = Vector3::new(slope.cos(), 0.0, slope.sin());
    let r = [(0.22, -0.17), (0.21, 0.16), (-0.23, -0.17), (-0.22, 0.18)]
        .map(|(x, y)| t * x + Vector3::new(0.0, y, 0.0) - n * 0.25);
    let jac = |k: f64| Matrix3::new(0.0, -0.25, -0.12, 0.25, 0.0, 0.0, 0.05 * k, 0.1, 0.13);
    WbcProblem {
        target,
        inertia: Matrix3::new(0.17, 0.0, 0.01, 0.0, 0.42, 0.0, 0.01, 0.0, 0.53),
        r,
        normal: n,
        tangent: t,
        jacobian_world: [jac(1.0), jac(-1.0), jac(1.0), jac(-1.0)],
    }
}

fn cases() -> Vec<Case> {
    let base = WbcQpParams::default();
    let mg = MASS * G;
    vec![
        Case {
            name: "4 stance, standing",
            stance: [true; 4],
            prob: problem(0.0, Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0)),
            params: base,
        },
        Case {
            name: "4 stance on the 0.4 rad slope (plane-frame pyramid, mu 0.55)",
            stance: [true; 4],
            prob: problem(0.4, Vector6::new(0.0, 0.0, mg, 0.0, -2.0, 0.0)),
            params: base,
        },
        Case {
            name: "trot FR+RL, lateral push: friction active",
            stance: [true, false, false, true],
            prob: problem(0.0, Vector6::new(10.0, 150.0, mg, 5.0, -3.0, 1.0)),
            params: base,
        },
        Case {
            name: "trot FL+RR on the slope, torque limit 8 N m active",
            stance: [false, true, true, false],
            prob: problem(0.4, Vector6::new(20.0, 0.0, mg, 0.0, 4.0, 0.0)),
            params: WbcQpParams {
                torque_limit: 8.0,
                ..base
            },
        },
        Case {
            name: "4 stance, f_max 35 N and acceleration box active",
            stance: [true; 4],
            prob: problem(0.0, Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0)),
            params: WbcQpParams {
                f_max: 35.0,
                acc_limit: [5.0, 5.0, 12.0, 20.0, 20.0, 20.0],
                ..base
            },
        },
    ]
}

/// Reference problem, dense, from the formulas: x = [a (6); f of the stance legs],
/// cost ½ x'Px + q'x with P = 2 blkdiag((α_a+β_a) I, A'SA + (α_f+β_f) I), q = [0; -2 A'S T_d]
/// (previous solution 0); rows: [M_c, -A] x = [m g; 0]; then G x <= h.
struct Reference {
    p: DMatrix<f64>,
    q: DVector<f64>,
    aeq: DMatrix<f64>,
    beq: DVector<f64>,
    g: DMatrix<f64>,
    h: DVector<f64>,
}

fn reference(case: &Case) -> Reference {
    let legs: Vec<usize> = (0..4).filter(|&l| case.stance[l]).collect();
    let (k, pr, c) = (legs.len(), &case.prob, &case.params);
    let n = 6 + 3 * k;
    let mut a = DMatrix::zeros(6, 3 * k);
    for (i, &leg) in legs.iter().enumerate() {
        let rx = skew(&pr.r[leg]);
        for row in 0..3 {
            a[(row, 3 * i + row)] = 1.0;
            for col in 0..3 {
                a[(3 + row, 3 * i + col)] = rx[(row, col)];
            }
        }
    }
    let s = DMatrix::from_diagonal(&DVector::from_row_slice(&c.s));
    let mut p = DMatrix::zeros(n, n);
    let pff = (a.transpose() * &s * &a
        + DMatrix::identity(3 * k, 3 * k) * (c.alpha_force + c.beta_force))
        * 2.0;
    p.view_mut((6, 6), (3 * k, 3 * k)).copy_from(&pff);
    for j in 0..6 {
        p[(j, j)] = 2.0 * (c.alpha_acc + c.beta_acc);
    }
    let t = DVector::from_row_slice(pr.target.as_slice());
    let mut q = DVector::zeros(n);
    q.rows_mut(6, 3 * k)
        .copy_from(&(-(a.transpose() * &s * t) * 2.0));
    let mut aeq = DMatrix::zeros(6, n);
    for j in 0..3 {
        aeq[(j, j)] = MASS;
    }
    aeq.view_mut((3, 3), (3, 3)).copy_from(&pr.inertia);
    aeq.view_mut((0, 6), (6, 3 * k)).copy_from(&(-&a));
    let beq = DVector::from_row_slice(&[0.0, 0.0, -MASS * G, 0.0, 0.0, 0.0]);
    // Inequalities: acceleration box, then per foot pyramid faces, normal bounds, torques.
    let m = 12 + 12 * k;
    let mut g = DMatrix::zeros(m, n);
    let mut h = DVector::zeros(m);
    for j in 0..6 {
        g[(2 * j, j)] = 1.0;
        g[(2 * j + 1, j)] = -1.0;
        h[2 * j] = c.acc_limit[j];
        h[2 * j + 1] = c.acc_limit[j];
    }
    let (nn, t1) = (pr.normal, pr.tangent);
    let t2 = nn.cross(&t1);
    for (i, &leg) in legs.iter().enumerate() {
        let row0 = 12 + 12 * i;
        let mut rows: Vec<(Vector3<f64>, f64)> = vec![
            (t1 - c.mu * nn, 0.0),
            (-t1 - c.mu * nn, 0.0),
            (t2 - c.mu * nn, 0.0),
            (-t2 - c.mu * nn, 0.0),
            (-nn, -c.f_min),
            (nn, c.f_max),
        ];
        // tau = -J^T R^T f = -(R J)^T f per joint, both signs.
        let jt = -pr.jacobian_world[leg].transpose();
        for jnt in 0..3 {
            let row = jt.row(jnt).transpose();
            rows.push((row, c.torque_limit));
            rows.push((-row, c.torque_limit));
        }
        for (d, (coef, bound)) in rows.into_iter().enumerate() {
            for col in 0..3 {
                g[(row0 + d, 6 + 3 * i + col)] = coef[col];
            }
            h[row0 + d] = bound;
        }
    }
    Reference {
        p,
        q,
        aeq,
        beq,
        g,
        h,
    }
}

fn csc(d: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0], vec![], vec![]);
    for c in 0..d.ncols() {
        for r in 0..d.nrows() {
            if (!upper || r <= c) && d[(r, c)] != 0.0 {
                rowval.push(r);
                nzval.push(d[(r, c)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(d.nrows(), d.ncols(), colptr, rowval, nzval)
}

#[test]
fn reference_solution_satisfies_kkt_and_matches_wbc_qp() {
    for case in cases() {
        let rf = reference(&case);
        let k = case.stance.iter().filter(|s| **s).count();
        let n = rf.p.ncols();
        let mut stacked = DMatrix::zeros(6 + rf.g.nrows(), n);
        stacked.view_mut((0, 0), (6, n)).copy_from(&rf.aeq);
        stacked.view_mut((6, 0), (rf.g.nrows(), n)).copy_from(&rf.g);
        let mut b = rf.beq.as_slice().to_vec();
        b.extend(rf.h.iter());
        let mut tight = DVector::zeros(n);
        for (settings, tol) in [(default_settings(), 1e-7), (tuned_settings(), 1e-4)] {
            let mut solver = DefaultSolver::new(
                &csc(&rf.p, true),
                rf.q.as_slice(),
                &csc(&stacked, false),
                &b,
                &cones(k),
                settings,
            )
            .expect("setup");
            solver.solve();
            let sol = &solver.solution;
            let x = DVector::from_column_slice(&sol.x);
            let z = DVector::from_column_slice(&sol.z);
            let (y, zi) = (
                z.rows(0, 6).into_owned(),
                z.rows(6, rf.g.nrows()).into_owned(),
            );
            let scale = 1.0 + rf.q.amax() + MASS * G;
            let stationarity =
                (&rf.p * &x + &rf.q + rf.aeq.transpose() * &y + rf.g.transpose() * &zi).amax();
            let equality = (&rf.aeq * &x - &rf.beq).amax();
            let violation = (&rf.g * &x - &rf.h).max().max(0.0);
            let complementarity = (&rf.h - &rf.g * &x).component_mul(&zi).amax();
            let active = (&rf.h - &rf.g * &x)
                .iter()
                .filter(|s| s.abs() < 1e-3)
                .count();
            println!(
                "{}: stat {stationarity:.1e} eq {equality:.1e} viol {violation:.1e} \
                 z_min {:.1e} compl {complementarity:.1e} active {active} iters {}",
                case.name,
                zi.min(),
                sol.iterations
            );
            assert!(stationarity < tol * scale, "{}: stationarity", case.name);
            assert!(equality < tol * scale, "{}: equality", case.name);
            assert!(
                violation < tol * scale,
                "{}: violation {violation}",
                case.name
            );
            assert!(zi.min() >= -1e-9, "{}: dual feasibility", case.name);
            assert!(
                complementarity < 10.0 * tol * (1.0 + sol.obj_val.abs()),
                "{}: complementarity {complementarity}",
                case.name
            );
            if tol < 1e-6 {
                tight = x;
                // Every case but the plain standing ones has an active inequality.
                if !case.name.contains("standing") {
                    assert!(active > 0, "{}: no active constraint", case.name);
                }
            }
        }

        let mut wbc = WbcQp::new(case.params, MASS, &tuned_settings()).expect("builds");
        let out = wbc.solve(&case.stance, &case.prob);
        assert_eq!(out.status, QpStatus::Solved, "{}", case.name);
        let legs: Vec<usize> = (0..4).filter(|&l| case.stance[l]).collect();
        for (i, &leg) in legs.iter().enumerate() {
            let xi = Vector3::new(tight[6 + 3 * i], tight[7 + 3 * i], tight[8 + 3 * i]);
            let err = (out.forces[leg] - xi).norm();
            // Tuned tolerances (1e-5 relative, ~3 IPM iterations) against the tight optimum.
            assert!(err < 0.5, "{}: leg {leg} differs by {err} N", case.name);
        }
        for j in 0..6 {
            assert!(
                (out.acc[j] - tight[j]).abs() < 0.02,
                "{}: acc {j}",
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

/// Standing on the 0.4 rad slope needs tan 0.4 = 0.42 of tangential per normal force in the
/// plane frame; the support-plane pyramid with mu 0.55 supplies it, and the robot stands.
/// (Which frame the pyramid is taken in is the next test's.)
#[test]
fn plane_frame_pyramid_holds_the_robot_on_the_slope() {
    let mg = MASS * G;
    let prob = problem(0.4, Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0));
    let mut wbc = WbcQp::new(WbcQpParams::default(), MASS, &tuned_settings()).expect("builds");
    let out = wbc.solve(&[true; 4], &prob);
    let total: Vector3<f64> = out.forces.iter().sum();
    println!("slope: total force {total:?}, acc {:?}", out.acc);
    assert!((total - Vector3::new(0.0, 0.0, mg)).norm() < 1.0, "{total}");
    for f in &out.forces {
        let fn_ = f.dot(&prob.normal);
        let ft = (f - prob.normal * fn_).norm();
        assert!(fn_ > 0.0 && ft <= 0.55 * fn_ * std::f64::consts::SQRT_2 + 1e-3);
    }
    let fn_sum = total.dot(&prob.normal);
    let ratio = (total - prob.normal * fn_sum).norm() / fn_sum;
    assert!(ratio > 0.4, "plane-frame ratio of the sum {ratio}");
}

/// With mu = 0.3 < tan 0.4 the robot cannot stand still on the 0.4 rad slope: each foot's
/// force stays inside the support plane's pyramid, so the net force leans off the vertical
/// and the trunk accelerates down the slope. A pyramid about world z would take vertical
/// forces (tangential 0 in its own frame) and stand, so this tells the two frames apart.
#[test]
fn the_pyramid_is_taken_about_the_support_plane() {
    let mg = MASS * G;
    let mu = 0.3;
    let prob = problem(0.4, Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0));
    let params = WbcQpParams {
        mu,
        ..WbcQpParams::default()
    };
    let mut wbc = WbcQp::new(params, MASS, &tuned_settings()).expect("builds");
    let out = wbc.solve(&[true; 4], &prob);
    assert_eq!(out.status, QpStatus::Solved);
    let uphill = prob.tangent;
    let across = prob.normal.cross(&uphill);
    for f in &out.forces {
        let fn_ = f.dot(&prob.normal);
        for axis in [uphill, across] {
            assert!(
                f.dot(&axis).abs() <= mu * fn_ + 1e-2,
                "{f} leaves the pyramid"
            );
        }
    }
    let total: Vector3<f64> = out.forces.iter().sum();
    let fn_sum = total.dot(&prob.normal);
    let ratio = total.dot(&uphill) / fn_sum;
    println!("mu {mu}: total force {total:?}, acc {:?}", out.acc);
    assert!(ratio < mu + 1e-3, "plane-frame ratio of the sum {ratio}");
    let lean = total.x.atan2(total.z);
    assert!(lean < -0.05, "the net force stays vertical: {total}");
}

#[test]
fn failures_fall_back_and_never_give_nan() {
    let mg = MASS * G;
    let good_prob = problem(0.0, Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0));
    let mut wbc = WbcQp::new(WbcQpParams::default(), MASS, &tuned_settings()).expect("builds");
    let good = wbc.solve(&[true; 4], &good_prob);
    assert_eq!(good.status, QpStatus::Solved);
    let mut bad = good_prob;
    bad.target[0] = f64::NAN;
    let again = wbc.solve(&[true; 4], &bad);
    assert_eq!(again.status, QpStatus::Previous);
    assert_eq!(again.forces, good.forces);
    assert_eq!(wbc.failures(), 1);
    let mut fresh = WbcQp::new(WbcQpParams::default(), MASS, &tuned_settings()).expect("builds");
    let safe = fresh.solve(&[true, false, false, true], &bad);
    assert_eq!(safe.status, QpStatus::Safe);
    assert!(safe.forces.iter().all(|f| f.iter().all(|v| v.is_finite())));
    assert!((safe.forces[0].z - mg / 2.0).abs() < 1e-9 && safe.forces[1].z == 0.0);
}
