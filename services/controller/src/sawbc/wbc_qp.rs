//! Paper B's whole-body QP over u = [a, F] (reduced form, see the docs):
//!
//! min ||T_d - A F||_S^2 + alpha ||u||^2 + beta ||u - u_prev||^2
//! s.t. M_c a - A F = [m g; 0]                 (floating-base rows, centroidal)
//!      |a_j| <= a_max,j                       (Xi: stance joint accelerations are linear in a)
//!      friction pyramid in the support-plane frame, f_min <= n.f <= f_max   (Sigma)
//!      |tau| = |J^T R^T f| <= tau_max         (Xi: torque bounds of each stance joint)
//!
//! a = [p_com'', omega'] (world), F the ground reaction forces ON the robot of the stance
//! legs (world). One clarabel solver per stance pattern is built up front with a fixed
//! sparsity; a tick overwrites the values of P, q and A (data updates, no allocation).

use std::iter::zip;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, SupportedConeT};
use nalgebra::{Matrix3, Vector3, Vector6};
use serde::Deserialize;
use shared_types::LEGS;

use crate::clarabel_qp::{indices, legs_of, solve_accepted, updatable_solver};
use crate::error::ControllerError;
use crate::qp::QpStatus;

const GRAVITY: f64 = 9.81;
/// Rows of the equality block and of the acceleration box.
const EQ_ROWS: usize = 6;
const ACC_ROWS: usize = 12;
/// Inequality rows per stance foot: 4 pyramid faces, 2 normal bounds, 6 torque bounds.
const FOOT_ROWS: usize = 12;
/// Largest sizes (4 stance feet).
const MAX_N: usize = 6 + 3 * LEGS;
const MAX_P: usize = MAX_N * (MAX_N + 1) / 2;
const MAX_A: usize = 3 * 3 + 3 * 5 + 3 * LEGS * (1 + 3 + FOOT_ROWS);

/// Weights and limits of the QP.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WbcQpParams {
    /// Weight of the wrench-tracking residual, world frame: force rows (x, y, z), then moment
    /// rows. Unlike vmc's S (heading frame) it is not turned with the heading; the defaults
    /// weigh x and y alike, so for them the two frames are the same.
    pub s: [f64; 6],
    /// alpha on the acceleration and on the force part of u.
    pub alpha_acc: f64,
    pub alpha_force: f64,
    /// beta (smoothing towards the previous solution) on both parts.
    pub beta_acc: f64,
    pub beta_force: f64,
    /// Friction coefficient of the support-plane pyramid.
    pub mu: f64,
    /// Normal-force bounds along the support normal, N.
    pub f_min: f64,
    pub f_max: f64,
    /// Box on the centroidal accelerations: m/s^2 (x, y, z), rad/s^2.
    pub acc_limit: [f64; 6],
    /// Bound on every stance joint torque, N m.
    pub torque_limit: f64,
}

impl Default for WbcQpParams {
    fn default() -> Self {
        Self {
            s: [20.0, 20.0, 50.0, 450.0, 450.0, 450.0],
            alpha_acc: 1e-3,
            alpha_force: 0.01,
            beta_acc: 1e-3,
            beta_force: 0.3,
            mu: 0.55,
            f_min: 0.0,
            f_max: 180.0,
            acc_limit: [10.0, 10.0, 20.0, 100.0, 100.0, 60.0],
            torque_limit: 30.0,
        }
    }
}

impl WbcQpParams {
    pub fn validate(&self) -> Result<(), ControllerError> {
        let bad = |field, reason: &str| {
            Err(ControllerError::Param {
                field,
                reason: reason.into(),
            })
        };
        let weights = [
            self.alpha_acc,
            self.alpha_force,
            self.beta_acc,
            self.beta_force,
        ];
        if self
            .s
            .iter()
            .chain(&weights)
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return bad("qp.s / alpha / beta", "weights must be finite and >= 0");
        }
        if self.alpha_force + self.beta_force <= 0.0 || self.alpha_acc + self.beta_acc <= 0.0 {
            return bad(
                "qp.alpha / beta",
                "alpha + beta must be > 0 (strict convexity)",
            );
        }
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return bad("qp.mu", "must be > 0");
        }
        // f_min = 0 keeps F = 0 feasible, and with it the whole problem (a = -g then).
        if !(self.f_min == 0.0 && self.f_max > 0.0 && self.f_max.is_finite()) {
            return bad("qp.f_min / qp.f_max", "need f_min = 0 < f_max");
        }
        if self.acc_limit.iter().any(|v| !(v.is_finite() && *v > 0.0))
            || self.acc_limit[2] <= GRAVITY
        {
            return bad(
                "qp.acc_limit",
                "must be > 0, and > g on z (feasibility of F = 0)",
            );
        }
        if !(self.torque_limit.is_finite() && self.torque_limit > 0.0) {
            return bad("qp.torque_limit", "must be > 0");
        }
        Ok(())
    }
}

/// One tick's data, world frame.
#[derive(Debug, Clone, Copy)]
pub struct WbcProblem {
    /// Desired wrench on the COM, T_com,d (force, then moment about the COM).
    pub target: Vector6<f64>,
    /// Centroidal rotational inertia, world axes.
    pub inertia: Matrix3<f64>,
    /// COM to foot, per leg.
    pub r: [Vector3<f64>; LEGS],
    /// Support-plane normal (unit) and a unit tangent orthogonal to it.
    pub normal: Vector3<f64>,
    pub tangent: Vector3<f64>,
    /// R J_leg per leg: joint rates of the leg to foot velocity in the world frame.
    pub jacobian_world: [Matrix3<f64>; LEGS],
}

/// The QP's answer.
#[derive(Debug, Clone, Copy)]
pub struct WbcOutput {
    /// Ground reaction force on each foot, world, N (zero for swing legs).
    pub forces: [Vector3<f64>; LEGS],
    /// Centroidal accelerations [p_com''; omega'] the forces produce.
    pub acc: Vector6<f64>,
    pub status: QpStatus,
    pub iterations: u32,
    pub solve_time_ns: u64,
}

/// Visits every structural entry of the constraint matrix, column by column with rows
/// ascending (clarabel's CSC order), as `(column, row, value)`. The same walk builds the
/// pattern at setup and fills the values each tick, so both always agree.
pub fn constraint_entries(
    params: &WbcQpParams,
    mass: f64,
    legs: &[usize],
    prob: &WbcProblem,
    mut emit: impl FnMut(usize, usize, f64),
) {
    for j in 0..6 {
        if j < 3 {
            emit(j, j, mass);
        } else {
            for r in 3..6 {
                emit(j, r, prob.inertia[(r - 3, j - 3)]);
            }
        }
        emit(j, EQ_ROWS + 2 * j, 1.0);
        emit(j, EQ_ROWS + 2 * j + 1, -1.0);
    }
    let (n, t1) = (prob.normal, prob.tangent);
    let t2 = n.cross(&t1);
    let mu = params.mu;
    for (i, &leg) in legs.iter().enumerate() {
        let rx = prob.r[leg].cross_matrix();
        let jw = &prob.jacobian_world[leg];
        let base = EQ_ROWS + ACC_ROWS + FOOT_ROWS * i;
        let faces = [t1 - mu * n, -t1 - mu * n, t2 - mu * n, -t2 - mu * n, -n, n];
        for c in 0..3 {
            let col = 6 + 3 * i + c;
            emit(col, c, -1.0);
            for r in 3..6 {
                emit(col, r, -rx[(r - 3, c)]);
            }
            for (k, face) in faces.iter().enumerate() {
                emit(col, base + k, face[c]);
            }
            // tau_m = -(R J)[:, m] . f
            for m in 0..3 {
                emit(col, base + 6 + 2 * m, -jw[(c, m)]);
                emit(col, base + 7 + 2 * m, jw[(c, m)]);
            }
        }
    }
}

/// Right-hand side b of `A x + s = b` for `k` stance feet.
pub fn constraint_rhs(params: &WbcQpParams, mass: f64, k: usize) -> Vec<f64> {
    let mut b = vec![0.0, 0.0, -mass * GRAVITY, 0.0, 0.0, 0.0];
    for lim in params.acc_limit {
        b.extend([lim, lim]);
    }
    for _ in 0..k {
        b.extend([0.0, 0.0, 0.0, 0.0, -params.f_min, params.f_max]);
        b.extend([params.torque_limit; 6]);
    }
    b
}

/// Cones of the rows: the 6 equalities, then every inequality.
pub fn cones(k: usize) -> [SupportedConeT<f64>; 2] {
    [
        SupportedConeT::ZeroConeT(EQ_ROWS),
        SupportedConeT::NonnegativeConeT(ACC_ROWS + FOOT_ROWS * k),
    ]
}

/// Dense cost ½ x'Px + q'x (P's upper triangle, CSC order) equal to the objective up to a
/// constant: P = 2 diag((alpha_a + beta_a) I, A'SA + (alpha_f + beta_f) I),
/// q = -2 [beta_a a_prev; A'S T_d + beta_f F_prev].
pub fn cost_terms(
    params: &WbcQpParams,
    legs: &[usize],
    prob: &WbcProblem,
    a_prev: &Vector6<f64>,
    f_prev: &[Vector3<f64>; LEGS],
    p_out: &mut [f64],
    q_out: &mut [f64],
) {
    p_out.fill(0.0);
    let upper = |row: usize, col: usize| col * (col + 1) / 2 + row;
    let wa = 2.0 * (params.alpha_acc + params.beta_acc);
    for j in 0..6 {
        p_out[upper(j, j)] = wa;
        q_out[j] = -2.0 * params.beta_acc * a_prev[j];
    }
    let sf = Matrix3::from_diagonal(&Vector3::new(params.s[0], params.s[1], params.s[2]));
    let st = Matrix3::from_diagonal(&Vector3::new(params.s[3], params.s[4], params.s[5]));
    let tf = prob.target.fixed_rows::<3>(0).into_owned();
    let tt = prob.target.fixed_rows::<3>(3).into_owned();
    let wf = params.alpha_force + params.beta_force;
    for (cj, &lj) in legs.iter().enumerate() {
        let rj = prob.r[lj].cross_matrix();
        for (ci, &li) in legs.iter().enumerate().take(cj + 1) {
            let ri = prob.r[li].cross_matrix();
            let mut block = sf + ri.transpose() * st * rj;
            if ci == cj {
                block += Matrix3::identity() * wf;
            }
            block *= 2.0;
            for c in 0..3 {
                let col = 6 + 3 * cj + c;
                for rr in 0..3 {
                    let row = 6 + 3 * ci + rr;
                    if row <= col {
                        p_out[upper(row, col)] = block[(rr, c)];
                    }
                }
            }
        }
        let qj = -2.0 * (sf * tf + rj.transpose() * st * tt + params.beta_force * f_prev[lj]);
        q_out[6 + 3 * cj..9 + 3 * cj].copy_from_slice(qj.as_slice());
    }
}

/// 0, 1, 2, ...: positions of the entries for a full data update.
const INDEX: [usize; MAX_A] = indices();

/// The preallocated QP of every stance pattern and the previous solution.
pub struct WbcQp {
    params: WbcQpParams,
    mass: f64,
    solvers: Vec<Option<DefaultSolver<f64>>>,
    p_buf: [f64; MAX_P],
    q_buf: [f64; MAX_N],
    a_buf: [f64; MAX_A],
    prev_acc: Vector6<f64>,
    prev_forces: [Vector3<f64>; LEGS],
    failures: u64,
}

/// A problem with plausible values, for building the solvers (any values do: only the
/// sparsity pattern is kept).
fn nominal_problem() -> WbcProblem {
    let r = [(0.2, -0.15), (0.2, 0.15), (-0.2, -0.15), (-0.2, 0.15)]
        .map(|(x, y)| Vector3::new(x, y, -0.25));
    WbcProblem {
        target: Vector6::zeros(),
        inertia: Matrix3::identity() * 0.3,
        r,
        normal: Vector3::z(),
        tangent: Vector3::x(),
        jacobian_world: [Matrix3::identity() * 0.2; LEGS],
    }
}

impl WbcQp {
    /// Sets the previous solution's forces (world, N), e.g. another controller's when taking
    /// over a walking robot; the previous accelerations stay.
    pub fn set_previous_forces(&mut self, forces: [Vector3<f64>; LEGS]) {
        if forces.iter().all(|f| f.iter().all(|v| v.is_finite())) {
            self.prev_forces = forces;
        }
    }

    /// Builds the 15 solvers for a robot of `mass` kg (allocates; call once).
    pub fn new(
        params: WbcQpParams,
        mass: f64,
        settings: &DefaultSettings<f64>,
    ) -> Result<Self, ControllerError> {
        params.validate()?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(ControllerError::Param {
                field: "mass",
                reason: format!("{mass} must be > 0"),
            });
        }
        let prob = nominal_problem();
        let mut solvers = Vec::with_capacity(1 << LEGS);
        solvers.push(None);
        for mask in 1..(1usize << LEGS) {
            let (legs, k) = legs_of(mask);
            let n = 6 + 3 * k;
            let mut p_val = vec![0.0; n * (n + 1) / 2];
            let mut q = vec![0.0; n];
            cost_terms(
                &params,
                &legs[..k],
                &prob,
                &Vector6::zeros(),
                &[Vector3::zeros(); LEGS],
                &mut p_val,
                &mut q,
            );
            let (mut colptr, mut rowval) = (vec![0], Vec::new());
            for c in 0..n {
                rowval.extend(0..=c);
                colptr.push(rowval.len());
            }
            let p = CscMatrix::new(n, n, colptr, rowval, p_val);
            let m = EQ_ROWS + ACC_ROWS + FOOT_ROWS * k;
            let (mut colptr, mut rowval, mut nzval) = (vec![0; n + 1], Vec::new(), Vec::new());
            constraint_entries(&params, mass, &legs[..k], &prob, |col, row, v| {
                colptr[col + 1] += 1;
                rowval.push(row);
                nzval.push(v);
            });
            for c in 0..n {
                colptr[c + 1] += colptr[c];
            }
            let a = CscMatrix::new(m, n, colptr, rowval, nzval);
            let b = constraint_rhs(&params, mass, k);
            let solver = updatable_solver(mask, (&p, &q), (&a, &b), &cones(k), settings)?;
            solvers.push(Some(solver));
        }
        Ok(Self {
            params,
            mass,
            solvers,
            p_buf: [0.0; MAX_P],
            q_buf: [0.0; MAX_N],
            a_buf: [0.0; MAX_A],
            prev_acc: Vector6::zeros(),
            prev_forces: [Vector3::zeros(); LEGS],
            failures: 0,
        })
    }

    pub fn params(&self) -> &WbcQpParams {
        &self.params
    }

    /// Solver failures so far.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// Solves the QP of this tick for the given stance flags.
    pub fn solve(&mut self, stance: &[bool; LEGS], prob: &WbcProblem) -> WbcOutput {
        let start = Instant::now();
        let mask = (0..LEGS)
            .filter(|&l| stance[l])
            .fold(0usize, |m, l| m | (1 << l));
        let (legs, k) = legs_of(mask);
        let legs = &legs[..k];
        let mut out = WbcOutput {
            forces: [Vector3::zeros(); LEGS],
            acc: Vector6::new(0.0, 0.0, -GRAVITY, 0.0, 0.0, 0.0),
            status: QpStatus::Solved,
            iterations: 0,
            solve_time_ns: 0,
        };
        let Some(Some(solver)) = self.solvers.get_mut(mask) else {
            // No stance foot: nothing to distribute, the trunk falls freely.
            self.prev_forces = out.forces;
            self.prev_acc = out.acc;
            return out;
        };
        let finite = prob.target.iter().all(|v| v.is_finite())
            && prob.inertia.iter().all(|v| v.is_finite())
            && prob
                .normal
                .iter()
                .chain(prob.tangent.iter())
                .all(|v| v.is_finite())
            && legs.iter().all(|&l| {
                prob.r[l].iter().all(|v| v.is_finite())
                    && prob.jacobian_world[l].iter().all(|v| v.is_finite())
            });
        let n = 6 + 3 * k;
        let mut solved = false;
        if finite {
            let np = n * (n + 1) / 2;
            cost_terms(
                &self.params,
                legs,
                prob,
                &self.prev_acc,
                &self.prev_forces,
                &mut self.p_buf[..np],
                &mut self.q_buf[..n],
            );
            let mut na = 0;
            let a_buf = &mut self.a_buf;
            constraint_entries(&self.params, self.mass, legs, prob, |_, _, v| {
                a_buf[na] = v;
                na += 1;
            });
            // clarabel takes (index, value) iterators without copying them into a Vec.
            let updated = solver
                .update_P(&zip(INDEX[..np].iter(), self.p_buf[..np].iter()))
                .is_ok()
                && solver
                    .update_q(&zip(INDEX[..n].iter(), self.q_buf[..n].iter()))
                    .is_ok()
                && solver
                    .update_A(&zip(INDEX[..na].iter(), self.a_buf[..na].iter()))
                    .is_ok();
            if updated {
                (out.iterations, solved) = solve_accepted(solver);
                if solved {
                    let sol = &solver.solution;
                    out.acc = Vector6::from_column_slice(&sol.x[..6]);
                    for (i, &leg) in legs.iter().enumerate() {
                        out.forces[leg] =
                            Vector3::new(sol.x[6 + 3 * i], sol.x[7 + 3 * i], sol.x[8 + 3 * i]);
                    }
                }
            }
        }
        if !solved {
            self.failures += 1;
            let usable = legs.iter().all(|&l| self.prev_forces[l].z > 0.0);
            if usable {
                out.status = QpStatus::Previous;
                out.acc = self.prev_acc;
                for &leg in legs {
                    out.forces[leg] = self.prev_forces[leg];
                }
            } else {
                // Weight shared vertically over the stance feet.
                out.status = QpStatus::Safe;
                let fz = (self.mass * GRAVITY / k as f64).min(self.params.f_max);
                for &leg in legs {
                    out.forces[leg] = Vector3::new(0.0, 0.0, fz);
                }
            }
        }
        self.prev_forces = out.forces;
        self.prev_acc = out.acc;
        out.solve_time_ns = start.elapsed().as_nanos() as u64;
        out
    }
}
