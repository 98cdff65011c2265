//! A height profile along x built from straight slopes joined at rounded kinks.
//! `h(x) = h0 + s0 x + sum_k ds_k ramp(x - x_k, w_k)`: each kink adds a change of gradient
//! `ds_k`, blended over `w_k`. Evaluation is a short loop with no allocation.

use super::smooth::{ramp, step};

/// One slope change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Kink {
    /// Centre of the kink along x, m.
    pub x: f64,
    /// Change of gradient dh/dx across the kink (dimensionless).
    pub ds: f64,
    /// Width of the rounding window, m (> 0).
    pub width: f64,
}

/// Piecewise-linear profile with rounded kinks, flat (gradient 0) before the first kink.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Profile {
    /// Kinks sorted by `x - width/2`, so evaluation can stop at the first kink not yet reached.
    kinks: Vec<Kink>,
}

impl Profile {
    /// Builds a profile from consecutive segments `(x_start, gradient)`: the gradient is 0
    /// before the first `x_start`, and `gradient` from each `x_start` to the next one.
    /// Every kink is rounded over `width`. Heights start at 0.
    pub fn from_segments(segments: &[(f64, f64)], width: f64) -> Self {
        let mut profile = Self::default();
        let mut previous = 0.0;
        for &(x, gradient) in segments {
            profile.push(Kink {
                x,
                ds: gradient - previous,
                width,
            });
            previous = gradient;
        }
        profile
    }

    /// Adds a kink, keeping the evaluation order.
    pub fn push(&mut self, kink: Kink) {
        self.kinks.push(kink);
        self.kinks
            .sort_by(|a, b| (a.x - 0.5 * a.width).total_cmp(&(b.x - 0.5 * b.width)));
    }

    /// Appends all kinks of `other` (profiles add: heights and gradients sum).
    pub fn extend(&mut self, other: &Profile) {
        for k in &other.kinks {
            self.push(*k);
        }
    }

    /// Multiplies every gradient change, and therefore every height, by `factor`.
    pub fn scale(&mut self, factor: f64) {
        for k in &mut self.kinks {
            k.ds *= factor;
        }
    }

    /// Height and gradient dh/dx at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let mut h = 0.0;
        let mut g = 0.0;
        for k in &self.kinks {
            let u = x - k.x;
            if u <= -0.5 * k.width {
                // Sorted by window start: no later kink is reached either.
                break;
            }
            h += k.ds * ramp(u, k.width);
            g += k.ds * step(u, k.width);
        }
        (h, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_reproduce_the_piecewise_linear_heights_away_from_kinks() {
        let p = Profile::from_segments(&[(2.0, 0.5), (4.0, 0.0)], 0.1);
        assert_eq!(p.eval(1.0), (0.0, 0.0));
        let (h, g) = p.eval(3.0);
        assert!((h - 0.5).abs() < 1e-12 && (g - 0.5).abs() < 1e-12);
        let (h, g) = p.eval(10.0);
        assert!((h - 1.0).abs() < 1e-12 && g.abs() < 1e-12);
    }
}
