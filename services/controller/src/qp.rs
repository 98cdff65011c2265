//! Paper A's force-distribution QP, solved with clarabel:
//!
//! min (A x - b)' S (A x - b) + (x - x_pre)' G (x - x_pre) + x' W x
//! s.t. |f_x|, |f_y| <= mu f_z, f_min <= f_z <= f_max        (stance legs only)
//!
//! x holds the ground reaction forces on the robot (world frame) of the stance legs; swing
//! legs are exactly zero. One clarabel solver per stance pattern is built up front: the
//! constraint matrix of a pattern never changes, so a tick only overwrites the values of P and
//! q through clarabel's data-update interface (no allocation, no symbolic refactorisation).

use std::iter::zip;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, DefaultSolver, SupportedConeT};
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::Deserialize;
use shared_types::LEGS;

use crate::clarabel_qp::{indices, legs_of, solve_accepted, updatable_solver};
use crate::error::ControllerError;

/// Weights and limits of the QP (defaults: unitree_guide's A1 BalanceCtrl, see the docs).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpParams {
    /// S diagonal in the heading frame (x forward, y left, z up): force rows, then the
    /// moment rows (roll, pitch, yaw), so a weight means the same axis whichever way the
    /// robot walks.
    pub s: [f64; 6],
    /// W diagonal per foot (x, y, z): force magnitude penalty.
    pub w: [f64; 3],
    /// G = g I: smoothing towards the previous solution.
    pub g: f64,
    /// Friction coefficient of the pyramid.
    pub mu: f64,
    /// Normal force bounds of a stance foot, N.
    pub f_min: f64,
    pub f_max: f64,
}

impl Default for QpParams {
    fn default() -> Self {
        Self {
            // unitree_guide's S, but roll 10x: on a trot's diagonal the roll moment and the
            // lateral force compete, and 450 let the QP give up the roll (docs/papers.md).
            s: [20.0, 20.0, 50.0, 4500.0, 450.0, 450.0],
            w: [0.01, 0.01, 0.004],
            g: 0.3,
            mu: 0.4,
            f_min: 0.0,
            f_max: 150.0,
        }
    }
}

impl QpParams {
    pub fn validate(&self) -> Result<(), ControllerError> {
        let bad = |field, reason: &str| {
            Err(ControllerError::Param {
                field,
                reason: reason.into(),
            })
        };
        if self
            .s
            .iter()
            .chain(&self.w)
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return bad("qp.s / qp.w", "weights must be finite and >= 0");
        }
        if !(self.g.is_finite() && self.g >= 0.0) {
            return bad("qp.g", "must be finite and >= 0");
        }
        if self.w.iter().all(|&w| w + self.g <= 0.0) {
            return bad("qp.w", "w + g must be > 0 so the QP is strictly convex");
        }
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return bad("qp.mu", "must be > 0");
        }
        if !(self.f_min >= 0.0 && self.f_max > self.f_min && self.f_max.is_finite()) {
            return bad("qp.f_min / qp.f_max", "need 0 <= f_min < f_max");
        }
        Ok(())
    }
}

/// How the forces of a tick were obtained: a wire code, so defined with the samples.
pub use shared_types::QpStatus;

/// One tick's force distribution.
#[derive(Debug, Clone, Copy)]
pub struct QpOutput {
    /// Ground reaction force on each foot, world frame, N (zero for swing legs).
    pub forces: [Vector3<f64>; LEGS],
    pub status: QpStatus,
    pub iterations: u32,
    pub solve_time_ns: u64,
}

/// clarabel settings tuned for this 12-variable problem (benches/qp.rs measures each step):
/// no equilibration (the problem is well scaled), no presolve and structural zeros kept (both
/// required for data updates of a fixed sparsity), no iterative refinement (the KKT solves of a
/// 12x12 regularised system are already accurate: same answer, ~30 % faster), and tolerances of
/// 1e-5 relative, i.e. about 2 interior-point iterations and forces within ~0.03 N of the
/// tight-tolerance optimum, far below what a joint-torque loop resolves.
pub fn tuned_settings() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        equilibrate_enable: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        iterative_refinement_enable: false,
        tol_gap_abs: 1e-5,
        tol_gap_rel: 1e-5,
        tol_feas: 1e-5,
        tol_ktratio: 1e-4,
        max_iter: 50,
        ..DefaultSettings::default()
    }
}

/// clarabel's defaults with only printing turned off and data updates allowed.
pub fn default_settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .build()
        .unwrap_or_default()
}

/// Upper triangle of a dense n x n matrix, column by column (clarabel's CSC for P).
fn dense_upper_csc(n: usize) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    colptr.push(0);
    for c in 0..n {
        rowval.extend(0..=c);
        colptr.push(rowval.len());
    }
    let nzval = (0..rowval.len()).map(|_| 0.0).collect();
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// Friction pyramid and normal bounds for `k` stance feet on level ground: 6 rows `a' f <= b`
/// per foot (see [`pyramid_rows`]).
pub fn constraint_rows(k: usize, mu: f64, f_min: f64, f_max: f64) -> (CscMatrix<f64>, Vec<f64>) {
    pyramid_rows(k, mu, f_min, f_max, &Vector3::z())
}

/// Tangent axes (t1, t2) of the ground with unit normal `n`: t1 is world x projected onto the
/// plane (world y if the plane is near vertical to x), t2 = n x t1.
pub fn ground_tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let along_x = Vector3::x() - n * n.x;
    let t1 = if along_x.norm() > 1e-6 {
        along_x.normalize()
    } else {
        (Vector3::y() - n * n.y).normalize()
    };
    (t1, n.cross(&t1))
}

/// The 6 x 3 block of one foot: t1 f - mu n f, -t1 f - mu n f, t2 f - mu n f, -t2 f - mu n f,
/// -n f <= -f_min, n f <= f_max. Column `c` of the block, top to bottom (clarabel's CSC order).
fn pyramid_column(mu: f64, n: &Vector3<f64>, c: usize) -> [f64; 6] {
    let (t1, t2) = ground_tangents(n);
    [
        t1[c] - mu * n[c],
        -t1[c] - mu * n[c],
        t2[c] - mu * n[c],
        -t2[c] - mu * n[c],
        -n[c],
        n[c],
    ]
}

/// Friction pyramid and normal bounds for `k` stance feet on ground of unit normal `n` (world
/// frame): the pyramid's axis is the ground normal, so a foot on a slope steeper than atan(mu)
/// is still held. Every block entry is stored (zeros too), so the same sparsity serves any
/// normal and a tick can change it with a values-only update.
pub fn pyramid_rows(
    k: usize,
    mu: f64,
    f_min: f64,
    f_max: f64,
    n: &Vector3<f64>,
) -> (CscMatrix<f64>, Vec<f64>) {
    let mut colptr = Vec::with_capacity(3 * k + 1);
    let (mut rowval, mut nzval) = (Vec::with_capacity(18 * k), Vec::with_capacity(18 * k));
    colptr.push(0);
    for foot in 0..k {
        for c in 0..3 {
            rowval.extend(6 * foot..6 * foot + 6);
            nzval.extend(pyramid_column(mu, n, c));
            colptr.push(rowval.len());
        }
    }
    let b = (0..k)
        .flat_map(|_| [0.0, 0.0, 0.0, 0.0, -f_min, f_max])
        .collect();
    (CscMatrix::new(6 * k, 3 * k, colptr, rowval, nzval), b)
}

/// The cost's weights in the world frame, for one heading: S turned from the heading frame,
/// and W + G. Rebuilt only when the heading changes (a straight walk keeps it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// S's force block.
    force: Matrix3<f64>,
    /// S's moment block.
    moment: Matrix3<f64>,
    /// W + G, per foot.
    regularization: Matrix3<f64>,
    /// g of G = g I.
    smoothing: f64,
}

impl CostWeights {
    /// `params`' weights with S given in the heading frame of yaw `heading` (rad).
    pub fn new(params: &QpParams, heading: f64) -> Self {
        let yaw = *Rotation3::from_axis_angle(&Vector3::z_axis(), heading).matrix();
        let in_world = |d: Vector3<f64>| yaw * Matrix3::from_diagonal(&d) * yaw.transpose();
        Self {
            force: in_world(Vector3::new(params.s[0], params.s[1], params.s[2])),
            moment: in_world(Vector3::new(params.s[3], params.s[4], params.s[5])),
            regularization: Matrix3::from_diagonal(&Vector3::new(
                params.w[0] + params.g,
                params.w[1] + params.g,
                params.w[2] + params.g,
            )),
            smoothing: params.g,
        }
    }
}

/// The dense cost of one stance pattern: `P` (upper triangle, CSC order) and `q` such that
/// 1/2 x'Px + q'x equals paper A's cost up to a constant (P = 2(A'SA + G + W)), everything in
/// the world frame.
pub fn cost_terms(
    weights: &CostWeights,
    legs: &[usize],
    r: &[Vector3<f64>; LEGS],
    b: &Vector6<f64>,
    x_pre: &[Vector3<f64>; LEGS],
    p_out: &mut [f64],
    q_out: &mut [f64],
) {
    let (sf, st, reg) = (weights.force, weights.moment, weights.regularization);
    let bf = b.fixed_rows::<3>(0).into_owned();
    let bt = b.fixed_rows::<3>(3).into_owned();
    for (cj, &lj) in legs.iter().enumerate() {
        let rj = r[lj].cross_matrix();
        for (ci, &li) in legs.iter().enumerate().take(cj + 1) {
            let ri = r[li].cross_matrix();
            let mut block = sf + ri.transpose() * st * rj;
            if ci == cj {
                block += reg;
            }
            block *= 2.0;
            // Column 3cj+c of P, rows 3ci+r <= that column.
            for c in 0..3 {
                let col = 3 * cj + c;
                for rr in 0..3 {
                    let row = 3 * ci + rr;
                    if row <= col {
                        p_out[col * (col + 1) / 2 + row] = block[(rr, c)];
                    }
                }
            }
        }
        let qj = -2.0 * (sf * bf + rj.transpose() * st * bt + weights.smoothing * x_pre[lj]);
        q_out[3 * cj..3 * cj + 3].copy_from_slice(qj.as_slice());
    }
}

/// The positions of P's, q's and A's entries for a full update.
const INDEX: [usize; 78] = indices();

/// Change of the ground normal (unit vector, ~rad) that rewrites a pattern's pyramid.
const NORMAL_UPDATE: f64 = 2e-3;

/// The preallocated QP of every stance pattern, and the previous solution.
pub struct ForceQp {
    params: QpParams,
    /// Indexed by stance mask; `None` for the empty pattern.
    solvers: Vec<Option<DefaultSolver<f64>>>,
    p_buf: [f64; 78],
    q_buf: [f64; 12],
    a_buf: [f64; 72],
    /// Ground normal the solvers' pyramids are built for (per pattern).
    normals: [Vector3<f64>; 1 << LEGS],
    previous: [Vector3<f64>; LEGS],
    /// Yaw of the heading frame S is given in, rad, and the cost's weights for it.
    heading: f64,
    weights: CostWeights,
    failures: u64,
}

impl ForceQp {
    /// Builds the 15 solvers (allocates; call once, not in the tick).
    pub fn new(params: QpParams, settings: &DefaultSettings<f64>) -> Result<Self, ControllerError> {
        params.validate()?;
        let mut solvers = Vec::with_capacity(1 << LEGS);
        solvers.push(None);
        for mask in 1..(1usize << LEGS) {
            let (_, k) = legs_of(mask);
            let n = 3 * k;
            let mut p = dense_upper_csc(n);
            for c in 0..n {
                p.nzval[c * (c + 1) / 2 + c] = 1.0;
            }
            let q = vec![0.0; n];
            let (a, b) = constraint_rows(k, params.mu, params.f_min, params.f_max);
            let cones = [SupportedConeT::NonnegativeConeT(6 * k)];
            let solver = updatable_solver(mask, (&p, &q), (&a, &b), &cones, settings)?;
            solvers.push(Some(solver));
        }
        Ok(Self {
            params,
            solvers,
            p_buf: [0.0; 78],
            q_buf: [0.0; 12],
            a_buf: [0.0; 72],
            normals: [Vector3::z(); 1 << LEGS],
            previous: [Vector3::zeros(); LEGS],
            heading: 0.0,
            weights: CostWeights::new(&params, 0.0),
            failures: 0,
        })
    }

    pub fn params(&self) -> &QpParams {
        &self.params
    }

    /// Seeds x_pre (a controller taking over another's forces, world frame, N).
    pub fn set_previous(&mut self, forces: [Vector3<f64>; LEGS]) {
        if forces.iter().all(|f| f.iter().all(|v| v.is_finite())) {
            self.previous = forces;
        }
    }

    /// The heading (yaw, rad) whose frame S is given in; a non-finite one is ignored.
    pub fn set_heading(&mut self, yaw: f64) {
        if yaw.is_finite() && yaw != self.heading {
            self.heading = yaw;
            self.weights = CostWeights::new(&self.params, yaw);
        }
    }

    /// Solver failures so far.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// Forces for the wrench `b` (world frame, about the COM) with feet at `r` (COM to foot,
    /// world frame) and the given stance flags, on level ground.
    pub fn solve(
        &mut self,
        stance: &[bool; LEGS],
        r: &[Vector3<f64>; LEGS],
        b: &Vector6<f64>,
    ) -> QpOutput {
        self.solve_on(stance, r, b, &Vector3::z())
    }

    /// [`Self::solve`] with the friction pyramids about the ground's unit normal `normal`.
    pub fn solve_on(
        &mut self,
        stance: &[bool; LEGS],
        r: &[Vector3<f64>; LEGS],
        b: &Vector6<f64>,
        normal: &Vector3<f64>,
    ) -> QpOutput {
        let start = Instant::now();
        let mask = (0..LEGS)
            .filter(|&l| stance[l])
            .fold(0usize, |m, l| m | (1 << l));
        let (legs, k) = legs_of(mask);
        let legs = &legs[..k];
        let mut out = QpOutput {
            forces: [Vector3::zeros(); LEGS],
            status: QpStatus::Solved,
            iterations: 0,
            solve_time_ns: 0,
        };
        let finite = b.iter().all(|v| v.is_finite())
            && r.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && normal.iter().all(|x| x.is_finite())
            && normal.z > 0.1;
        let Some(Some(solver)) = self.solvers.get_mut(mask) else {
            self.previous = out.forces;
            return out;
        };
        let n = 3 * k;
        let mut solved = false;
        if finite {
            let np = n * (n + 1) / 2;
            cost_terms(
                &self.weights,
                legs,
                r,
                b,
                &self.previous,
                &mut self.p_buf[..np],
                &mut self.q_buf[..n],
            );
            // A new ground normal rewrites the pyramid's values (same sparsity). The filtered
            // normal creeps every tick; below ~0.1 deg the pyramid is not worth the update
            // (it doubles the solve time).
            let mut updated = true;
            if (self.normals[mask] - normal).norm() > NORMAL_UPDATE {
                let mu = self.params.mu;
                for c in 0..n {
                    let column = pyramid_column(mu, normal, c % 3);
                    self.a_buf[6 * c..6 * c + 6].copy_from_slice(&column);
                }
                let na = 6 * n;
                updated = solver
                    .update_A(&zip(INDEX[..na].iter(), self.a_buf[..na].iter()))
                    .is_ok();
                if updated {
                    self.normals[mask] = *normal;
                }
            }
            // clarabel takes (index, value) iterators without copying them into a Vec.
            let updated = updated
                && solver
                    .update_P(&zip(INDEX[..np].iter(), self.p_buf[..np].iter()))
                    .is_ok()
                && solver
                    .update_q(&zip(INDEX[..n].iter(), self.q_buf[..n].iter()))
                    .is_ok();
            if updated {
                (out.iterations, solved) = solve_accepted(solver);
                if solved {
                    let sol = &solver.solution;
                    for (i, &leg) in legs.iter().enumerate() {
                        out.forces[leg] =
                            Vector3::new(sol.x[3 * i], sol.x[3 * i + 1], sol.x[3 * i + 2]);
                    }
                }
            }
        }
        if !solved {
            self.failures += 1;
            let f_min = self.params.f_min;
            let usable = legs
                .iter()
                .all(|&l| self.previous[l].z >= f_min && self.previous[l].z > 0.0);
            if usable {
                out.status = QpStatus::Previous;
                for &leg in legs {
                    out.forces[leg] = self.previous[leg];
                }
            } else {
                out.status = QpStatus::Safe;
                let fz = if b[2].is_finite() {
                    b[2] / k as f64
                } else {
                    0.0
                };
                let fz = fz.clamp(self.params.f_min, self.params.f_max);
                for &leg in legs {
                    out.forces[leg] = Vector3::new(0.0, 0.0, fz);
                }
            }
        }
        self.previous = out.forces;
        out.solve_time_ns = start.elapsed().as_nanos() as u64;
        out
    }
}
