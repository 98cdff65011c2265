//! What paper A's force QP ([`crate::qp`]) and paper B's whole-body QP
//! ([`crate::sawbc::wbc_qp`]) do with clarabel alike: one preallocated solver per stance
//! pattern, updated in place each tick and accepted only when it solved to finite numbers.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use shared_types::LEGS;

use crate::error::ControllerError;

/// The stance legs of `mask` (bit `leg` set = stance), in leg order, and how many.
pub fn legs_of(mask: usize) -> ([usize; LEGS], usize) {
    let mut legs = [0; LEGS];
    let mut n = 0;
    for leg in 0..LEGS {
        if mask & (1 << leg) != 0 {
            legs[n] = leg;
            n += 1;
        }
    }
    (legs, n)
}

/// 0, 1, 2, ...: the positions of a matrix's or vector's entries for a full update (clarabel
/// takes (index, value) iterators, so an update copies nothing into a Vec).
pub const fn indices<const N: usize>() -> [usize; N] {
    let mut idx = [0; N];
    let mut i = 0;
    while i < N {
        idx[i] = i;
        i += 1;
    }
    idx
}

/// The solver of stance pattern `mask`, refused unless its settings allow the in-place
/// updates every tick makes.
pub fn updatable_solver(
    mask: usize,
    (p, q): (&CscMatrix<f64>, &[f64]),
    (a, b): (&CscMatrix<f64>, &[f64]),
    cones: &[SupportedConeT<f64>],
    settings: &DefaultSettings<f64>,
) -> Result<DefaultSolver<f64>, ControllerError> {
    let setup = |reason: String| ControllerError::QpSetup { mask, reason };
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings.clone())
        .map_err(|e| setup(e.to_string()))?;
    if !solver.is_data_update_allowed() {
        return Err(setup("settings do not allow data updates".into()));
    }
    // clarabel builds its timer tree on a solver's first solve (a few allocations; later
    // solves make one): solved once here, at setup, a pattern's first tick allocates no more
    // than any other. Each solve starts afresh, so this one leaves no trace in the next.
    solver.solve();
    Ok(solver)
}

/// Solves, and returns the iterations and whether the solution is one to use: solved (or
/// almost) and finite.
pub fn solve_accepted(solver: &mut DefaultSolver<f64>) -> (u32, bool) {
    solver.solve();
    let sol = &solver.solution;
    let accepted = matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) && sol.x.iter().all(|v| v.is_finite());
    (sol.iterations, accepted)
}
