//! QP solve time, clarabel defaults vs the controller's setup, on paper A's force QP with the
//! A1 (4 stance feet and a 2-foot trot stance), and the full `vmc` tick in a closed trot.
//!
//! `cargo bench -p controller --bench qp`
//! With `QP_DUMP=path` the problems are also written as JSON for quadprog_compare.py.

// Dense copies of the small CSC matrices are filled by (row, column) index.
#![allow(clippy::needless_range_loop)]

use std::path::PathBuf;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use controller::qp::{
    CostWeights, ForceQp, QpParams, constraint_rows, cost_terms, default_settings, tuned_settings,
};
use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use controller::zmp::Zmp;
use controller::zmp_params::ZmpParams;
use controller::{ControlInput, Vmc, VmcParams, WholeBody};
use nalgebra::{Vector3, Vector6};
use robot_model::RobotModel;
use sim_plant::{InitialState, PhysicsConfig, Plant, PlantWorldConfig};

const SAMPLES: usize = 3000;

struct Problem {
    name: &'static str,
    stance: [bool; 4],
    r: [Vector3<f64>; 4],
    b: Vector6<f64>,
}

fn problems() -> [Problem; 2] {
    // COM-to-foot vectors of the standing A1 and a trot wrench (values from a walk).
    let r = [(0.18, -0.13), (0.18, 0.13), (-0.18, -0.13), (-0.18, 0.13)]
        .map(|(x, y)| Vector3::new(x, y, -0.27));
    [
        Problem {
            name: "4 stance",
            stance: [true; 4],
            r,
            b: Vector6::new(2.0, -1.0, 127.0, 0.5, -1.0, 0.2),
        },
        Problem {
            name: "2 stance (trot)",
            stance: [true, false, false, true],
            r,
            b: Vector6::new(8.0, -3.0, 130.0, 2.0, -1.5, 0.5),
        },
    ]
}

/// A varied copy of `b` per sample, so no solve sees the same data twice.
fn jitter(b: &Vector6<f64>, i: usize) -> Vector6<f64> {
    let s = ((i * 7919) % 101) as f64 / 100.0 - 0.5;
    b + Vector6::new(s, -s, 5.0 * s, 0.1 * s, 0.2 * s, -0.1 * s)
}

fn percentiles(mut ns: Vec<u64>) -> (f64, f64) {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q) as usize] as f64 / 1000.0;
    (at(0.5), at(0.99))
}

fn report(label: &str, ns: Vec<u64>, iterations: u32) {
    let (p50, p99) = percentiles(ns);
    println!("{label:<58} p50 {p50:7.1} us  p99 {p99:7.1} us  iters {iterations}");
}

/// One problem in clarabel's form.
struct Qp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    h: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// Dense upper-triangle CSC of the stance-only problem, plus constraints.
fn stance_only(params: &QpParams, p: &Problem, b: &Vector6<f64>) -> Qp {
    let legs: Vec<usize> = (0..4).filter(|&l| p.stance[l]).collect();
    let n = 3 * legs.len();
    let (mut pv, mut q) = (vec![0.0; n * (n + 1) / 2], vec![0.0; n]);
    cost_terms(
        &CostWeights::new(params, 0.0),
        &legs,
        &p.r,
        b,
        &[Vector3::zeros(); 4],
        &mut pv,
        &mut q,
    );
    let (mut colptr, mut rowval) = (vec![0], vec![]);
    for c in 0..n {
        rowval.extend(0..=c);
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, pv);
    let (a, h) = constraint_rows(legs.len(), params.mu, params.f_min, params.f_max);
    Qp {
        p: pm,
        q,
        a,
        h,
        cones: vec![SupportedConeT::NonnegativeConeT(6 * legs.len())],
    }
}

/// unitree_guide's form: all 12 forces, swing feet held at zero by equality rows.
fn full_twelve(params: &QpParams, p: &Problem, b: &Vector6<f64>) -> Qp {
    let legs = [0, 1, 2, 3];
    let (mut pv, mut q) = (vec![0.0; 78], vec![0.0; 12]);
    cost_terms(
        &CostWeights::new(params, 0.0),
        &legs,
        &p.r,
        b,
        &[Vector3::zeros(); 4],
        &mut pv,
        &mut q,
    );
    let (mut colptr, mut rowval) = (vec![0], vec![]);
    for c in 0..12 {
        rowval.extend(0..=c);
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(12, 12, colptr, rowval, pv);
    let (ineq, h_ineq) = constraint_rows(4, params.mu, params.f_min, params.f_max);
    let swing: Vec<usize> = (0..4).filter(|&l| !p.stance[l]).collect();
    let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
    for (k, &leg) in swing.iter().enumerate() {
        for a in 0..3 {
            rows.push(3 * k + a);
            cols.push(3 * leg + a);
            vals.push(1.0);
        }
    }
    let m_eq = 3 * swing.len();
    // Stack [equalities; inequalities] (stance legs' inequalities only).
    let stance: Vec<usize> = (0..4).filter(|&l| p.stance[l]).collect();
    let mut h = vec![0.0; m_eq];
    let mut row = m_eq;
    for &leg in &stance {
        for col in 3 * leg..3 * leg + 3 {
            for idx in ineq.colptr[col]..ineq.colptr[col + 1] {
                let r = ineq.rowval[idx];
                if r / 6 == leg {
                    rows.push(row + (r - 6 * leg));
                    cols.push(col);
                    vals.push(ineq.nzval[idx]);
                }
            }
        }
        h.extend_from_slice(&h_ineq[6 * leg..6 * leg + 6]);
        row += 6;
    }
    let a = CscMatrix::new_from_triplets(row, 12, rows, cols, vals);
    let mut cones = vec![];
    if m_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(m_eq));
    }
    cones.push(SupportedConeT::NonnegativeConeT(row - m_eq));
    Qp {
        p: pm,
        q,
        a,
        h,
        cones,
    }
}

fn fresh(label: &str, settings: &DefaultSettings<f64>, p: &Problem, twelve: bool) {
    let params = QpParams::default();
    let mut times = Vec::with_capacity(SAMPLES);
    let mut iters = 0;
    for i in 0..SAMPLES {
        let b = jitter(&p.b, i);
        let start = Instant::now();
        let qp = if twelve {
            full_twelve(&params, p, &b)
        } else {
            stance_only(&params, p, &b)
        };
        let mut solver =
            DefaultSolver::new(&qp.p, &qp.q, &qp.a, &qp.h, &qp.cones, settings.clone())
                .expect("setup");
        solver.solve();
        times.push(start.elapsed().as_nanos() as u64);
        iters = solver.solution.iterations;
    }
    report(&format!("{}: {label}", p.name), times, iters);
}

fn reused(label: &str, settings: &DefaultSettings<f64>, p: &Problem) {
    let mut qp = ForceQp::new(QpParams::default(), settings).expect("setup");
    let mut times = Vec::with_capacity(SAMPLES);
    let mut iters = 0;
    for i in 0..SAMPLES + 100 {
        let out = qp.solve(&p.stance, &p.r, &jitter(&p.b, i));
        if i >= 100 {
            times.push(out.solve_time_ns);
        }
        iters = out.iterations;
    }
    report(&format!("{}: {label}", p.name), times, iters);
}

fn dump(path: &str) {
    let params = QpParams::default();
    let mut json = String::from("[");
    for (k, p) in problems().iter().enumerate() {
        let Qp { p: pm, q, a, h, .. } = stance_only(&params, p, &p.b);
        let n = pm.n;
        let mut dense_p = vec![vec![0.0; n]; n];
        for c in 0..n {
            for idx in pm.colptr[c]..pm.colptr[c + 1] {
                dense_p[pm.rowval[idx]][c] = pm.nzval[idx];
                dense_p[c][pm.rowval[idx]] = pm.nzval[idx];
            }
        }
        let mut dense_a = vec![vec![0.0; n]; a.m];
        for c in 0..n {
            for idx in a.colptr[c]..a.colptr[c + 1] {
                dense_a[a.rowval[idx]][c] = a.nzval[idx];
            }
        }
        let x = ForceQp::new(params, &tuned_settings())
            .expect("setup")
            .solve(&p.stance, &p.r, &p.b)
            .forces
            .iter()
            .zip(p.stance)
            .filter(|(_, s)| *s)
            .flat_map(|(f, _)| [f.x, f.y, f.z])
            .collect::<Vec<_>>();
        if k > 0 {
            json.push(',');
        }
        json += &format!(
            "{{\"name\":\"{}\",\"P\":{:?},\"q\":{:?},\"G\":{:?},\"h\":{:?},\"clarabel_x\":{:?}}}",
            p.name, dense_p, q, dense_a, h, x
        );
    }
    json.push(']');
    if let Err(e) = std::fs::write(path, json) {
        eprintln!("QP_DUMP {path}: {e}");
    }
}

/// Tick time of `controller` trotting on flat ground (the plant's true state), QP included.
fn tick_timing(label: &str, robot: &str, controller: &mut dyn WholeBody) {
    let mut plant = Plant::new(
        model(robot),
        &PlantWorldConfig::default(),
        PhysicsConfig::default(),
        &InitialState::default(),
        0.001,
    )
    .expect("plant");
    let (mut tick_ns, mut qp_ns) = (Vec::new(), Vec::new());
    let mut max_iterations = 0;
    for tick in 0..5000 {
        let s = *plant.state();
        let input = ControlInput {
            position: s.base_pos,
            orientation: s.base_quat,
            velocity: s.base_lin_vel,
            angular_velocity: s.base_ang_vel,
            q: s.q,
            qd: s.qd,
            contact: std::array::from_fn(|i| plant.contacts()[i].in_contact),
        };
        let start = Instant::now();
        let out = controller.tick(plant.time(), &input, None, 1);
        let elapsed = start.elapsed().as_nanos() as u64;
        if tick > 500 {
            tick_ns.push(elapsed);
            qp_ns.push(out.diagnostics.qp_solve_wall_ns);
            max_iterations = max_iterations.max(out.diagnostics.qp_iterations);
        }
        let act = sim_plant::wire::actuation(&out.command);
        plant.advance(Some(&act));
        plant.advance(Some(&act));
    }
    report(
        &format!("{label} tick (trotting, 4500 ticks; QP included)"),
        tick_ns,
        0,
    );
    if qp_ns.iter().any(|&ns| ns > 0) {
        report(
            "  of which QP solve (iters: the most)",
            qp_ns,
            max_iterations,
        );
    }
}

fn model(file: &str) -> RobotModel {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../robots/{file}"));
    RobotModel::from_urdf_file(&path).expect("urdf")
}

fn every_variant_tick() {
    let mut vmc = Vmc::new(model("a1.urdf"), VmcParams::default()).expect("vmc");
    tick_timing("vmc", "a1.urdf", &mut vmc);
    let mut tvmc = Vmc::terrain_aware(model("a1.urdf"), VmcParams::default()).expect("vmc");
    tick_timing("terrain-vmc (no assessment)", "a1.urdf", &mut tvmc);
    let mut zmp = Zmp::new(model("a1.urdf"), ZmpParams::default()).expect("zmp");
    tick_timing("zmp", "a1.urdf", &mut zmp);
    for mode in [
        StiffnessMode::Adaptive,
        StiffnessMode::FixedHigh,
        StiffnessMode::FixedSoft,
    ] {
        let mut c = Sawbc::new(model("paper-b.urdf"), SawbcParams::default(), mode).expect("sawbc");
        tick_timing(mode.variant_name(), "paper-b.urdf", &mut c);
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` lists benchmarks; nothing to list.
    }
    let mut tuned = tuned_settings();
    tuned.max_iter = 50;
    // clarabel exactly as shipped (only printing off) for the fresh-setup baselines.
    let shipped = DefaultSettings::<f64> {
        verbose: false,
        ..DefaultSettings::default()
    };
    for p in &problems() {
        fresh(
            "default settings, fresh setup, 12 vars + swing equalities",
            &shipped,
            p,
            true,
        );
        fresh(
            "default settings, fresh setup, stance legs only",
            &shipped,
            p,
            false,
        );
        fresh(
            "tuned settings, fresh setup, stance legs only",
            &tuned,
            p,
            false,
        );
        reused(
            "defaults (presolve off), reused solver + data update",
            &default_settings(),
            p,
        );
        reused(
            "tuned settings, reused solver + data update (controller)",
            &tuned,
            p,
        );
    }
    every_variant_tick();
    if let Ok(path) = std::env::var("QP_DUMP") {
        dump(&path);
        println!("problems written to {path}");
    }
}
