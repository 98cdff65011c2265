//! Paper B's TAAC orientation: per angle, `phi* = argmin |phi - phi_Rd|^2 + S |phi - phi_sup|^2`,
//! whose closed form (set the derivative to zero) is `phi* = (phi_Rd + S phi_sup) / (1 + S)`.

use std::f64::consts::PI;

/// Wraps an angle difference to [-pi, pi) so the blend takes the short way round.
fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Optimal angle between the reference `phi_rd` and the support-plane angle `phi_sup` with
/// weight `s` (S_TCI). A negative or non-finite `s` is treated as 0 (keep the reference).
pub fn optimal_angle(phi_rd: f64, phi_sup: f64, s: f64) -> f64 {
    let s = if s.is_finite() && s > 0.0 { s } else { 0.0 };
    // (phi_rd + s phi_sup) / (1 + s) written as a step from phi_rd, with the step wrapped.
    phi_rd + s * wrap(phi_sup - phi_rd) / (1.0 + s)
}

/// [`optimal_angle`] for (roll, pitch, yaw).
pub fn optimal_orientation(reference: [f64; 3], support: [f64; 3], s: [f64; 3]) -> [f64; 3] {
    [
        optimal_angle(reference[0], support[0], s[0]),
        optimal_angle(reference[1], support[1], s[1]),
        optimal_angle(reference[2], support[2], s[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn omega(phi: f64, rd: f64, sup: f64, s: f64) -> f64 {
        (phi - rd).powi(2) + s * (phi - sup).powi(2)
    }

    #[test]
    fn closed_form_equals_a_brute_force_minimizer() {
        for &(rd, sup, s) in &[
            (0.0, 0.2, 1.0),
            (0.05, -0.3, 0.25),
            (-0.1, 0.4, 4.0),
            (0.3, 0.3, 2.0),
            (0.1, -0.2, 0.0),
        ] {
            // Grid search over [-1, 1] rad at 1e-5 rad.
            let (mut best, mut best_val) = (0.0, f64::INFINITY);
            for k in 0..=200_000 {
                let phi = -1.0 + k as f64 * 1e-5;
                let v = omega(phi, rd, sup, s);
                if v < best_val {
                    best = phi;
                    best_val = v;
                }
            }
            let closed = optimal_angle(rd, sup, s);
            assert!(
                (closed - best).abs() < 1e-5,
                "{rd} {sup} {s}: {closed} vs {best}"
            );
            assert!((closed - (rd + s * sup) / (1.0 + s)).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_weights_keep_the_reference_and_angles_wrap() {
        assert_eq!(optimal_angle(0.1, 0.5, -1.0), 0.1);
        assert_eq!(optimal_angle(0.1, 0.5, f64::NAN), 0.1);
        // Blending 3.1 and -3.1 goes through pi, not through 0.
        let y = optimal_angle(3.1, -3.1, 1.0);
        assert!((wrap(y - PI)).abs() < 1e-9, "{y}");
        let o = optimal_orientation([0.0; 3], [0.2, 0.4, 1.0], [1.0, 1.0, 0.0]);
        for (a, b) in o.iter().zip([0.1, 0.2, 0.0]) {
            assert!((a - b).abs() < 1e-12, "{o:?}");
        }
    }
}
