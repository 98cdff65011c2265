//! Nominal state (16 numbers) and error-state layout (15), Sola's local-attitude convention:
//! `R_true = R_nominal Exp(dtheta)`, dtheta in the base frame.

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

/// Error-state dimension.
pub const N: usize = 15;
/// Error-state covariance.
pub type Cov = SMatrix<f64, N, N>;
/// Error-state vector.
pub type ErrVec = SVector<f64, N>;

/// Offsets of the error-state blocks: position, velocity, attitude, accel bias, gyro bias.
pub const P: usize = 0;
pub const V: usize = 3;
pub const TH: usize = 6;
pub const BA: usize = 9;
pub const BG: usize = 12;

/// Position and velocity in the world frame, base-to-world orientation, IMU biases in the
/// base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalState {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub accel_bias: Vector3<f64>,
    pub gyro_bias: Vector3<f64>,
}

impl Default for NominalState {
    fn default() -> Self {
        Self {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            accel_bias: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
        }
    }
}

impl NominalState {
    /// Adds an error-state correction (Sola eq. 282): additive except the attitude, which is
    /// composed on the right.
    pub fn inject(&mut self, dx: &ErrVec) {
        self.position += dx.fixed_rows::<3>(P);
        self.velocity += dx.fixed_rows::<3>(V);
        let dtheta: Vector3<f64> = dx.fixed_rows::<3>(TH).into();
        self.orientation = UnitQuaternion::new_normalize(
            (self.orientation * UnitQuaternion::from_scaled_axis(dtheta)).into_inner(),
        );
        self.accel_bias += dx.fixed_rows::<3>(BA);
        self.gyro_bias += dx.fixed_rows::<3>(BG);
    }
}

/// Skew-symmetric matrix: `skew(a) b = a x b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Covariance reset after injection (Sola eq. 287): `P <- G P G^T` with
/// `G = blockdiag(I, I, I - [dtheta/2]x, I, I)`. Only the attitude rows and columns change,
/// so they are updated in place instead of two full 15x15 products.
pub fn reset_covariance(cov: &mut Cov, dtheta: &Vector3<f64>) {
    let g = Matrix3::identity() - skew(&(0.5 * dtheta));
    let rows: SMatrix<f64, 3, N> = g * cov.fixed_rows::<3>(TH);
    cov.fixed_rows_mut::<3>(TH).copy_from(&rows);
    let cols: SMatrix<f64, N, 3> = cov.fixed_columns::<3>(TH) * g.transpose();
    cov.fixed_columns_mut::<3>(TH).copy_from(&cols);
}

/// `P <- (P + P^T) / 2`: removes the asymmetry rounding leaves.
pub fn symmetrize(cov: &mut Cov) {
    for i in 0..N {
        for j in (i + 1)..N {
            let m = 0.5 * (cov[(i, j)] + cov[(j, i)]);
            cov[(i, j)] = m;
            cov[(j, i)] = m;
        }
    }
}
