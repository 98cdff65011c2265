//! Running statistics for the tables.

use serde::Serialize;

/// Mean and population standard deviation, accumulated one value at a time (Welford).
#[derive(Debug, Clone, Copy, Default)]
pub struct Spread {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Spread {
    pub fn push(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    pub fn count(&self) -> u64 {
        self.n
    }

    pub fn mean(&self) -> f64 {
        if self.n == 0 { f64::NAN } else { self.mean }
    }

    /// Population standard deviation (NaN without samples).
    pub fn std(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            (self.m2 / self.n as f64).sqrt()
        }
    }
}

/// Whether a run fell, judged as every walking test judges it: trunk below 60 % of its height
/// at the start of walking, or |roll| or |pitch| above 0.6 rad.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FallCheck {
    /// Simulated time of the first fall, s.
    pub fell_at_s: Option<f64>,
    /// Largest x reached, m.
    pub final_x_m: f64,
}

/// Relative improvement of `ours` over `baseline`: (baseline - ours) / baseline.
pub fn improvement(baseline: f64, ours: f64) -> f64 {
    (baseline - ours) / baseline
}

/// The mean of `(t, x)` over the `window` centred on each sample; `samples` in time order.
pub fn centred_mean(samples: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    let mut prefix = Vec::with_capacity(samples.len() + 1);
    prefix.push(0.0);
    for (_, x) in samples {
        prefix.push(prefix[prefix.len() - 1] + x);
    }
    let half = 0.5 * window;
    samples
        .iter()
        .map(|&(t, _)| {
            let a = samples.partition_point(|(u, _)| *u < t - half);
            let b = samples.partition_point(|(u, _)| *u <= t + half);
            (t, (prefix[b] - prefix[a]) / (b - a) as f64)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centred_mean_keeps_a_ramp_inside_and_averages_what_the_window_holds() {
        let ramp: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64 * 0.01, k as f64)).collect();
        let mean = centred_mean(&ramp, 0.2);
        // Inside, the window is symmetric: the mean of a ramp is its middle value.
        assert!((mean[50].1 - 50.0).abs() < 1e-9, "{:?}", mean[50]);
        // At the start it holds samples 0..=10 only.
        assert!((mean[0].1 - 5.0).abs() < 1e-9, "{:?}", mean[0]);
        assert_eq!(mean.len(), ramp.len());
    }

    #[test]
    fn spread_matches_the_two_pass_formula() {
        let xs = [1.0, 2.0, 4.0, 7.0, 11.0];
        let mut s = Spread::default();
        xs.iter().for_each(|&x| s.push(x));
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0;
        assert!((s.mean() - mean).abs() < 1e-12);
        assert!((s.std() - var.sqrt()).abs() < 1e-12);
        assert_eq!(s.count(), 5);
        s.push(f64::NAN);
        assert_eq!(s.count(), 5);
    }
}
