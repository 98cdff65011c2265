//! Where faer would replace nalgebra: the 18 x 18 mass matrix's Cholesky solve (forward
//! dynamics by CRBA instead of ABA) and the error-state filter's 15 x 15 covariance products,
//! each in nalgebra's fixed-size types (stack, unrolled) and in faer's dynamic matrices
//! (preallocated, in place, so neither allocates in the timed loop).
//!
//!     cargo bench -p robot_model --bench dense_algebra --features dense-algebra-bench
//!
//! Each figure is the median over 15 batches of the mean time per call, cycling through 64
//! pre-generated random states, as in benches/dynamics.rs.

mod common;

use std::hint::black_box;

use common::{Rng, a1, random_states, time};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{Mat, Par};
use nalgebra::{SMatrix, SVector};
use robot_model::{DOF, RobotState};

/// The filter's state size: position, velocity, attitude, accelerometer and gyro biases.
const ERR: usize = 15;

fn main() {
    let (_, model) = a1();
    let mut rng = Rng(0x5eed);
    let states: Vec<RobotState> = random_states(&mut rng, 64);
    let masses: Vec<SMatrix<f64, DOF, DOF>> = states.iter().map(|s| model.mass_matrix(s)).collect();
    let rhs: Vec<SVector<f64, DOF>> = (0..64)
        .map(|_| SVector::from_fn(|_, _| rng.uniform(-20.0, 20.0)))
        .collect();
    // Covariances (symmetric positive definite) and transition matrices near identity.
    let covs: Vec<SMatrix<f64, ERR, ERR>> = (0..64)
        .map(|_| {
            let a = SMatrix::<f64, ERR, ERR>::from_fn(|_, _| rng.uniform(-0.1, 0.1));
            a * a.transpose() + SMatrix::identity() * 1e-3
        })
        .collect();
    let transitions: Vec<SMatrix<f64, ERR, ERR>> = (0..64)
        .map(|_| {
            SMatrix::<f64, ERR, ERR>::identity() + SMatrix::from_fn(|_, _| rng.uniform(-1e-3, 1e-3))
        })
        .collect();
    let n = 20_000;
    println!("dense algebra, release build, one thread:");

    time("18x18 Cholesky + solve, nalgebra (fixed)", n, |i| {
        let k = i % 64;
        black_box(masses[k])
            .cholesky()
            .map_or(0.0, |c| c.solve(&rhs[k])[17])
    });
    let mut m = Mat::<f64>::zeros(DOF, DOF);
    let mut x = Mat::<f64>::zeros(DOF, 1);
    let params = Default::default();
    let mut factor_buf = MemBuffer::new(llt::factor::cholesky_in_place_scratch::<f64>(
        DOF,
        Par::Seq,
        params,
    ));
    let mut solve_buf = MemBuffer::new(llt::solve::solve_in_place_scratch::<f64>(DOF, 1, Par::Seq));
    time("18x18 Cholesky + solve, faer (in place)", n, |i| {
        let k = i % 64;
        let mass = black_box(&masses[k]);
        for c in 0..DOF {
            for r in 0..DOF {
                m[(r, c)] = mass[(r, c)];
            }
            x[(c, 0)] = rhs[k][c];
        }
        let stack = MemStack::new(&mut factor_buf);
        if llt::factor::cholesky_in_place(m.as_mut(), Default::default(), Par::Seq, stack, params)
            .is_err()
        {
            return 0.0;
        }
        llt::solve::solve_in_place(
            m.as_ref(),
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut solve_buf),
        );
        x[(17, 0)]
    });

    time("15x15 F P F^T, nalgebra (fixed)", n, |i| {
        let k = i % 64;
        let p = black_box(&covs[k]);
        let f = &transitions[k];
        (f * p * f.transpose())[(14, 14)]
    });
    let to_faer = |a: &SMatrix<f64, ERR, ERR>| Mat::<f64>::from_fn(ERR, ERR, |r, c| a[(r, c)]);
    let covs_f: Vec<Mat<f64>> = covs.iter().map(to_faer).collect();
    let transitions_f: Vec<Mat<f64>> = transitions.iter().map(to_faer).collect();
    let mut fp = Mat::<f64>::zeros(ERR, ERR);
    let mut fpf = Mat::<f64>::zeros(ERR, ERR);
    time("15x15 F P F^T, faer (into preallocated)", n, |i| {
        let k = i % 64;
        let p = black_box(&covs_f[k]);
        let f = &transitions_f[k];
        faer::linalg::matmul::matmul(
            fp.as_mut(),
            faer::Accum::Replace,
            f.as_ref(),
            p.as_ref(),
            1.0,
            Par::Seq,
        );
        faer::linalg::matmul::matmul(
            fpf.as_mut(),
            faer::Accum::Replace,
            fp.as_ref(),
            f.transpose(),
            1.0,
            Par::Seq,
        );
        fpf[(14, 14)]
    });
}
