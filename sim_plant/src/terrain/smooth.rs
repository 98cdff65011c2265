//! Smooth primitives for rounding kinks. A slope change at `x_k` is spread over a window of
//! width `w` centred on `x_k` with a cubic smoothstep, so the slope (and hence the terrain
//! normal) is C1 and a foot crossing the kink sees no jump in contact direction. Outside the
//! window the exact piecewise-linear geometry is kept, which is what the docs state.

/// Smoothstep from 0 (at `u <= -w/2`) to 1 (at `u >= w/2`), `u` measured from the kink.
#[inline]
pub(crate) fn step(u: f64, w: f64) -> f64 {
    let t = u / w + 0.5;
    if t <= 0.0 {
        0.0
    } else if t >= 1.0 {
        1.0
    } else {
        t * t * (3.0 - 2.0 * t)
    }
}

/// Derivative of [`step`] with respect to `u`.
#[inline]
pub(crate) fn step_derivative(u: f64, w: f64) -> f64 {
    let t = u / w + 0.5;
    if t <= 0.0 || t >= 1.0 {
        0.0
    } else {
        6.0 * t * (1.0 - t) / w
    }
}

/// Integral of [`step`] from minus infinity to `u`: 0 before the window, `u` after it
/// (the unsmoothed ramp `max(u, 0)`), and the cubic blend's integral inside.
#[inline]
pub(crate) fn ramp(u: f64, w: f64) -> f64 {
    let t = u / w + 0.5;
    if t <= 0.0 {
        0.0
    } else if t >= 1.0 {
        u
    } else {
        w * t * t * t * (1.0 - 0.5 * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_continuous_and_its_derivative_is_step() {
        let w = 0.1;
        let h = 1e-7;
        for i in -200..=200 {
            let u = f64::from(i) * 1e-3;
            let numeric = (ramp(u + h, w) - ramp(u - h, w)) / (2.0 * h);
            assert!((numeric - step(u, w)).abs() < 1e-6, "u={u}");
            let numeric_d = (step(u + h, w) - step(u - h, w)) / (2.0 * h);
            assert!((numeric_d - step_derivative(u, w)).abs() < 1e-4, "u={u}");
        }
        assert_eq!(ramp(-0.05, w), 0.0);
        assert!((ramp(0.05, w) - 0.05).abs() < 1e-15);
    }
}
