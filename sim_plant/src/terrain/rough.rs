//! Seeded 2-D roughness: a fixed number of plane waves `F(x, y) = sum_k a_k sin(k_k . p + phi_k)`
//! with `sum_k a_k = 1`, so `|F| <= 1` and a layer of amplitude `A` never exceeds `A` in height.
//! Amplitudes are proportional to wavelength, so each wave contributes the same slope and
//! the gradient is bounded by `A * sum_k a_k |k_k|`. An envelope along x switches the layer
//! on and off smoothly (per region, or after a flat start). Evaluation is allocation-free.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

use super::smooth::{step, step_derivative};

/// Number of plane waves in a layer; fixed so evaluation cost is fixed.
pub(crate) const N_WAVES: usize = 12;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Wave {
    kx: f64,
    ky: f64,
    phase: f64,
    amplitude: f64,
}

/// One change of envelope amplitude, blended over `width` with a smoothstep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct EnvelopeStep {
    /// Centre of the change along x, m.
    pub x: f64,
    /// Change of amplitude, m.
    pub delta: f64,
    /// Blend width, m (> 0).
    pub width: f64,
}

/// Roughness layer: unit-bounded wave field times an amplitude envelope along x.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RoughLayer {
    waves: [Wave; N_WAVES],
    /// Amplitude is 0 before the first step, then the running sum of `delta`s.
    envelope: Vec<EnvelopeStep>,
}

impl RoughLayer {
    /// Draws the waves: direction uniform on the circle, wavelength uniform in
    /// `[lambda_min, lambda_max]` m, phase uniform. Deterministic for a given generator state.
    pub fn new(
        rng: &mut ChaCha8Rng,
        lambda_min: f64,
        lambda_max: f64,
        envelope: Vec<EnvelopeStep>,
    ) -> Self {
        let mut waves = [Wave {
            kx: 0.0,
            ky: 0.0,
            phase: 0.0,
            amplitude: 0.0,
        }; N_WAVES];
        let mut total = 0.0;
        for w in &mut waves {
            let direction = rng.random_range(0.0..TAU);
            let lambda = rng.random_range(lambda_min..=lambda_max);
            let k = TAU / lambda;
            w.kx = k * direction.cos();
            w.ky = k * direction.sin();
            w.phase = rng.random_range(0.0..TAU);
            w.amplitude = lambda;
            total += lambda;
        }
        for w in &mut waves {
            w.amplitude /= total;
        }
        Self { waves, envelope }
    }

    /// Envelope amplitude (m) and its x-derivative at `x`.
    #[inline]
    fn envelope(&self, x: f64) -> (f64, f64) {
        let mut a = 0.0;
        let mut da = 0.0;
        for s in &self.envelope {
            a += s.delta * step(x - s.x, s.width);
            da += s.delta * step_derivative(x - s.x, s.width);
        }
        (a, da)
    }

    /// Height and gradient (dh/dx, dh/dy) of the layer at `(x, y)`.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (a, da) = self.envelope(x);
        if a == 0.0 && da == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let mut f = 0.0;
        let mut fx = 0.0;
        let mut fy = 0.0;
        for w in &self.waves {
            let (s, c) = (w.kx * x + w.ky * y + w.phase).sin_cos();
            f += w.amplitude * s;
            fx += w.amplitude * w.kx * c;
            fy += w.amplitude * w.ky * c;
        }
        (a * f, da * f + a * fx, a * fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn layer_is_bounded_and_its_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let env = vec![EnvelopeStep {
            x: 1.0,
            delta: 0.05,
            width: 1.0,
        }];
        let layer = RoughLayer::new(&mut rng, 0.5, 2.0, env);
        assert_eq!(layer.eval(0.0, 0.3), (0.0, 0.0, 0.0));
        let e = 1e-6;
        for i in 0..500 {
            let x = 0.2 + f64::from(i) * 0.023;
            let y = -1.0 + f64::from(i % 37) * 0.05;
            let (h, gx, gy) = layer.eval(x, y);
            assert!(h.abs() <= 0.05 + 1e-12);
            let nx = (layer.eval(x + e, y).0 - layer.eval(x - e, y).0) / (2.0 * e);
            let ny = (layer.eval(x, y + e).0 - layer.eval(x, y - e).0) / (2.0 * e);
            assert!(
                (nx - gx).abs() < 1e-6 && (ny - gy).abs() < 1e-6,
                "x={x} y={y}"
            );
        }
    }
}
