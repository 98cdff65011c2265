//! The ground under the feet, from the feet alone (no vision), for every node that needs it:
//!
//! - [`height_plane`]: the least-squares plane `z = c + s_x x + s_y y` through foot points.
//!   It gives a height at any (x, y), so it serves where a landing height is needed (the
//!   controllers' ground) and where the feet's tilt is read against the accelerometer (the
//!   estimator's level-ground start). It needs three feet not on one line.
//! - [`support_normal`]: the support plane's unit normal (pointing up) from the stance feet,
//!   a total-least-squares plane through >= 3 feet, or for 2 feet (a trot's diagonal pair) the
//!   normal perpendicular to their line that is closest to the body z axis. It is what the
//!   terrain evaluator's TAAC orientation needs on every tick of a trot.
//!
//! Both are frame-agnostic: the points and the result share one frame.

use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector2, Vector3};
use thiserror::Error;

/// Why no support normal could be computed (the caller keeps the previous one).
#[derive(Debug, Error, PartialEq)]
pub enum SupportError {
    /// Fewer than 2 stance feet: no plane.
    #[error("{count} stance feet: at least 2 are needed")]
    TooFewFeet {
        /// Stance feet given.
        count: usize,
    },
    /// Feet coincide, or the 2-foot line is parallel to the body z axis.
    #[error("stance feet are degenerate")]
    Degenerate,
    /// A foot position or the body axis is not finite.
    #[error("non-finite input")]
    NonFinite,
}

/// Squared distance (m^2) below which a spread is treated as zero.
const TINY: f64 = 1e-10;

/// Relative determinant below which the height plane's (centred) scatter counts as singular.
const SINGULAR: f64 = 1e-12;

/// The least-squares plane `z = c + s_x x + s_y y` through `points`, as `[c, s_x, s_y]`;
/// `None` if the points do not fix a plane (fewer than three, or all on one line) or are
/// not finite.
///
/// The fit is made about the points' centroid, so it is the same wherever the feet stand:
/// in raw world coordinates the normal equations' scale grows with the distance from the
/// origin while their determinant does not, and 30 m out every stance read as collinear.
pub fn height_plane(points: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    if points.len() < 3 {
        return None;
    }
    let centroid = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    // Normal equations of the slopes about the centroid, where the offset decouples.
    let mut scatter = Matrix2::zeros();
    let mut rhs = Vector2::zeros();
    for p in points {
        let d = p - centroid;
        let xy = Vector2::new(d.x, d.y);
        scatter += xy * xy.transpose();
        rhs += xy * d.z;
    }
    // Collinear points make the scatter singular, but rounding can leave a tiny determinant
    // that an exact-zero test would accept: compare it with the scatter's own scale.
    if scatter.determinant().abs() <= SINGULAR * scatter.trace().powi(2) {
        return None;
    }
    let slope = scatter.try_inverse()? * rhs;
    let beta = Vector3::new(
        centroid.z - slope.x * centroid.x - slope.y * centroid.y,
        slope.x,
        slope.y,
    );
    beta.iter().all(|v| v.is_finite()).then_some(beta)
}

/// Upward unit normal of the plane `z = c + s_x x + s_y y` with `slope = [s_x, s_y]`.
pub fn height_plane_normal(slope: [f64; 2]) -> Vector3<f64> {
    Vector3::new(-slope[0], -slope[1], 1.0).normalize()
}

/// Normal perpendicular to `line` closest to `body_z`: remove `body_z`'s component along it.
fn normal_from_line(
    line: Vector3<f64>,
    body_z: Vector3<f64>,
) -> Result<Vector3<f64>, SupportError> {
    let len = line.norm();
    if len * len < TINY {
        return Err(SupportError::Degenerate);
    }
    let d = line / len;
    let n = body_z - d * body_z.dot(&d);
    let norm = n.norm();
    if norm < 1e-6 {
        return Err(SupportError::Degenerate);
    }
    Ok(n / norm)
}

/// The support-plane normal of the feet with `stance[i]` set. `feet` are world positions
/// (`3 * leg + axis`, m); `body_z` is the body z axis in the world (needs not be unit).
pub fn support_normal(
    feet: &[f64; 12],
    stance: &[bool; 4],
    body_z: [f64; 3],
) -> Result<[f64; 3], SupportError> {
    let bz = Vector3::from(body_z);
    if !feet.iter().all(|v| v.is_finite()) || !body_z.iter().all(|v| v.is_finite()) {
        return Err(SupportError::NonFinite);
    }
    let bz_norm = bz.norm();
    if bz_norm < 1e-9 {
        return Err(SupportError::NonFinite);
    }
    let bz = bz / bz_norm;
    let mut pts = [Vector3::zeros(); 4];
    let mut count = 0;
    for leg in 0..4 {
        if stance[leg] {
            pts[count] = Vector3::new(feet[3 * leg], feet[3 * leg + 1], feet[3 * leg + 2]);
            count += 1;
        }
    }
    let n = match count {
        0 | 1 => return Err(SupportError::TooFewFeet { count }),
        2 => normal_from_line(pts[1] - pts[0], bz)?,
        _ => {
            let centroid = pts[..count].iter().sum::<Vector3<f64>>() / count as f64;
            let mut cov = Matrix3::zeros();
            for p in &pts[..count] {
                let d = p - centroid;
                cov += d * d.transpose();
            }
            // Fixed-size 3x3 eigen solve: no heap.
            let eig = SymmetricEigen::new(cov);
            let mut order = [0usize, 1, 2];
            order.sort_by(|a, b| eig.eigenvalues[*a].total_cmp(&eig.eigenvalues[*b]));
            if eig.eigenvalues[order[1]] < TINY {
                // Collinear feet: only their line is known, treat them like a 2-foot support.
                normal_from_line(eig.eigenvectors.column(order[2]).into_owned(), bz)?
            } else {
                let n = eig.eigenvectors.column(order[0]).into_owned();
                n / n.norm()
            }
        }
    };
    // Pointing up in the world; a vertical plane has no "up", orient it like the body z.
    let up = if n.z.abs() > 1e-9 { n.z } else { n.dot(&bz) };
    let n = if up < 0.0 { -n } else { n };
    Ok([n.x, n.y, n.z])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feet_on_plane(normal: Vector3<f64>, offset: f64) -> [f64; 12] {
        // Plane n . p = offset, sampled at a 0.4 x 0.3 rectangle of (x, y).
        let xy = [(0.2, 0.15), (0.2, -0.15), (-0.2, 0.15), (-0.2, -0.15)];
        let mut f = [0.0; 12];
        for (leg, (x, y)) in xy.iter().enumerate() {
            f[3 * leg] = *x;
            f[3 * leg + 1] = *y;
            f[3 * leg + 2] = (offset - normal.x * x - normal.y * y) / normal.z;
        }
        f
    }

    fn assert_close(a: [f64; 3], b: Vector3<f64>) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-9, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn feet_on_a_known_plane_give_its_heights_and_normal() {
        let n = Vector3::new(0.2, -0.3, 1.0).normalize();
        let f = feet_on_plane(n, 0.05);
        let points: Vec<Vector3<f64>> = (0..4)
            .map(|leg| Vector3::new(f[3 * leg], f[3 * leg + 1], f[3 * leg + 2]))
            .collect();
        let beta = height_plane(&points).expect("plane");
        // n . p = 0.05 solved for z: c = 0.05 / n_z, s = -n_xy / n_z.
        assert_close(
            [beta.x, beta.y, beta.z],
            Vector3::new(0.05 / n.z, -n.x / n.z, -n.y / n.z),
        );
        assert_close(height_plane_normal([beta.y, beta.z]).into(), n);
        // Three feet fix it too; two, or four on a line, do not.
        assert!(height_plane(&points[..3]).is_some());
        assert!(height_plane(&points[..2]).is_none());
        let line = [0.0, 0.1, 0.2, 0.3].map(|x| Vector3::new(x, 0.0, -0.3));
        assert!(height_plane(&line).is_none());
        let mut nan = points.clone();
        nan[1].z = f64::NAN;
        assert!(height_plane(&nan).is_none());
    }

    /// The same stance gives the same slopes wherever it stands: the fit used to read every
    /// stance more than about 30 m from the origin as collinear.
    #[test]
    fn a_plane_far_from_the_origin_is_fitted_as_near_it() {
        let feet = [(0.2, 0.15), (0.23, -0.14), (-0.18, 0.13), (-0.2, -0.16)];
        for (x0, y0) in [
            (0.0, 0.0),
            (30.0, 0.0),
            (48.0, 0.0),
            (25.0, 25.0),
            (-700.0, 300.0),
        ] {
            let points: Vec<Vector3<f64>> = feet
                .iter()
                .map(|(x, y)| {
                    let (x, y) = (x0 + x, y0 + y);
                    Vector3::new(x, y, 0.3 + 0.2 * x - 0.05 * y)
                })
                .collect();
            let beta = height_plane(&points).unwrap_or_else(|| panic!("a plane at {x0}, {y0}"));
            assert!((beta.y - 0.2).abs() < 1e-9, "{x0}, {y0}: {beta}");
            assert!((beta.z + 0.05).abs() < 1e-9, "{x0}, {y0}: {beta}");
            assert!((beta.x - 0.3).abs() < 1e-6, "{x0}, {y0}: {beta}");
            // Collinear stays collinear out there too.
            let line = [0.0, 0.1, 0.2, 0.3].map(|d| Vector3::new(x0 + d, y0 + 2.0 * d, 0.1));
            assert!(height_plane(&line).is_none(), "{x0}, {y0}");
        }
    }

    #[test]
    fn feet_on_a_known_plane_give_its_normal() {
        let n = Vector3::new(0.2, -0.3, 1.0).normalize();
        let feet = feet_on_plane(n, 0.05);
        let body_z = [0.1, 0.0, 1.0];
        assert_close(
            support_normal(&feet, &[true; 4], body_z).expect("4 feet"),
            n,
        );
        for skip in 0..4 {
            let mut stance = [true; 4];
            stance[skip] = false;
            assert_close(support_normal(&feet, &stance, body_z).expect("3 feet"), n);
        }
        // Upside-down body: still points up.
        assert_close(
            support_normal(&feet, &[true; 4], [0.0, 0.0, -1.0]).expect("up"),
            n,
        );
    }

    #[test]
    fn two_diagonal_feet_give_the_normal_closest_to_body_z() {
        // Legs 0 and 3 diagonal, on flat ground: body z (0.1, 0.2, 1) projected off their line.
        let feet = feet_on_plane(Vector3::z(), 0.0);
        let stance = [true, false, false, true];
        let bz = Vector3::new(0.1, 0.2, 1.0);
        let n = support_normal(&feet, &stance, [bz.x, bz.y, bz.z]).expect("diagonal");
        let line = Vector3::new(feet[9] - feet[0], feet[10] - feet[1], 0.0).normalize();
        let expected = (bz - line * bz.dot(&line)).normalize();
        assert_close(n, expected);
        assert!(Vector3::from(n).dot(&line).abs() < 1e-12);
        // Level body: the flat-ground normal.
        let n = support_normal(&feet, &stance, [0.0, 0.0, 1.0]).expect("level");
        assert_close(n, Vector3::z());
    }

    #[test]
    fn degenerate_supports_are_errors() {
        let feet = feet_on_plane(Vector3::z(), 0.0);
        assert_eq!(
            support_normal(&feet, &[true, false, false, false], [0.0, 0.0, 1.0]),
            Err(SupportError::TooFewFeet { count: 1 })
        );
        let mut same = feet;
        same[9..12].copy_from_slice(&feet[0..3]);
        assert_eq!(
            support_normal(&same, &[true, false, false, true], [0.0, 0.0, 1.0]),
            Err(SupportError::Degenerate)
        );
        let mut nan = feet;
        nan[4] = f64::NAN;
        assert_eq!(
            support_normal(&nan, &[true; 4], [0.0, 0.0, 1.0]),
            Err(SupportError::NonFinite)
        );
        // Three collinear feet fall back to the line rule.
        let mut line = [0.0; 12];
        for leg in 0..3 {
            line[3 * leg] = 0.1 * leg as f64;
        }
        let n = support_normal(&line, &[true, true, true, false], [0.0, 0.3, 1.0]).expect("line");
        assert_close(n, Vector3::new(0.0, 0.3, 1.0).normalize());
    }
}
