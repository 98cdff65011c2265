//! One 3-dof measurement update: chi-square gate on the innovation, Kalman gain, Joseph-form
//! covariance update, error injection and covariance reset (Sola sec. 6).

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::state::{Cov, ErrVec, NominalState, TH, reset_covariance, symmetrize};

/// 3 x 15 measurement Jacobian w.r.t. the error state.
pub type Jac3 = SMatrix<f64, 3, 15>;

/// What an update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// Applied; `nis` is the normalized innovation squared `y^T S^-1 y`.
    Applied { nis: f64 },
    /// Rejected by the gate.
    Gated { nis: f64 },
    /// `S` was not invertible (cannot happen with a positive `R`; kept as a guard).
    Singular,
}

/// Chi-square gate of an update: reject when `y^T (H P H^T + noise)^-1 y > chi2`. `noise` is
/// the measurement's per-sample noise, which can exceed the noise the update uses when the
/// noise is correlated in time (leg odometry's differenced encoders).
#[derive(Debug, Clone, Copy)]
pub struct Gate<'a> {
    pub chi2: f64,
    pub noise: &'a Matrix3<f64>,
}

/// Innovation `y = z - h(x)` with Jacobian `h` and noise `r`; `gate`: see [`Gate`] (`None`:
/// always apply; the reported NIS then uses `r`).
pub fn update3(
    x: &mut NominalState,
    cov: &mut Cov,
    y: &Vector3<f64>,
    h: &Jac3,
    r: &Matrix3<f64>,
    gate: Option<Gate>,
) -> UpdateOutcome {
    let ph: SMatrix<f64, 15, 3> = *cov * h.transpose();
    let hph = h * ph;
    let s = hph + r;
    let Some(s_inv) = s.try_inverse() else {
        return UpdateOutcome::Singular;
    };
    let nis = match gate {
        Some(g) if g.noise != r => match (hph + g.noise).try_inverse() {
            Some(sg_inv) => (y.transpose() * sg_inv * y)[(0, 0)],
            None => return UpdateOutcome::Singular,
        },
        _ => (y.transpose() * s_inv * y)[(0, 0)],
    };
    if !nis.is_finite() {
        return UpdateOutcome::Singular;
    }
    if gate.is_some_and(|g| nis > g.chi2) {
        return UpdateOutcome::Gated { nis };
    }
    let k = ph * s_inv;
    let dx: ErrVec = k * y;
    // Joseph form (I - KH) P (I - KH)^T + K R K^T, expanded: P - K (PH^T)^T - (PH^T) K^T
    // + K S K^T. The expansion holds for any K (it does not assume the optimal gain, which the
    // short form P - K H P does), so it keeps the Joseph form's robustness to rounding in K,
    // with two 15x3x15 products instead of four.
    let kph = k * ph.transpose();
    *cov += k * s * k.transpose() - kph - kph.transpose();
    symmetrize(cov);
    x.inject(&dx);
    let dtheta: Vector3<f64> = dx.fixed_rows::<3>(TH).into();
    reset_covariance(cov, &dtheta);
    UpdateOutcome::Applied { nis }
}
