//! Paper B's terrain complexity coefficient S_TCI per angle over a sliding window of the
//! support plane's roll and pitch: `S_i = gain_i / (1 + var_i / sigma_ref^2)`. A steady
//! support plane (a slope) gets the full weight, so the body aligns with it; a jittering one
//! (rough ground) gets little, so the body keeps its reference: the jitter suppression TAAC is
//! for. The support angle fed to the QP is the window mean, itself low-pass.

use crate::config::{ConfigError, TaacConfig};
use crate::ring::Ring;

/// Roll and pitch (rad) of the support plane with unit normal `n` in a frame yawed by `yaw`:
/// the roll and pitch of a body, `R = Rz(yaw) Ry(pitch) Rx(roll)`, whose z axis is `n`.
pub fn support_angles(n: [f64; 3], yaw: f64) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    // Rotate the normal into the heading frame: Rz(-yaw) n.
    let hx = c * n[0] + s * n[1];
    let hy = -s * n[0] + c * n[1];
    let hz = n[2];
    // Body z = (cos(roll) sin(pitch), -sin(roll), cos(roll) cos(pitch)).
    let roll = (-hy).atan2((hx * hx + hz * hz).sqrt());
    let pitch = hx.atan2(hz);
    [roll, pitch]
}

/// Sliding-window S_TCI; the window is allocated in [`Self::new`].
#[derive(Debug, Clone)]
pub struct TciEstimator {
    cfg: TaacConfig,
    samples: Ring<[f64; 2]>,
    mean: [f64; 2],
    variance: [f64; 2],
}

impl TciEstimator {
    /// A new estimator; fails on an invalid configuration.
    pub fn new(cfg: TaacConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            samples: Ring::new(cfg.window),
            cfg,
            mean: [0.0; 2],
            variance: [0.0; 2],
        })
    }

    /// Adds one (roll, pitch) support-plane sample, rad; non-finite samples are ignored.
    pub fn push(&mut self, angles: [f64; 2]) {
        if !angles.iter().all(|a| a.is_finite()) {
            return;
        }
        self.samples.push(angles);
        // Two passes over the window: exact, and at most `window` samples per tick.
        let n = self.samples.len() as f64;
        let mut mean = [0.0; 2];
        for s in self.samples.iter() {
            mean[0] += s[0] / n;
            mean[1] += s[1] / n;
        }
        let mut var = [0.0; 2];
        for s in self.samples.iter() {
            var[0] += (s[0] - mean[0]).powi(2) / n;
            var[1] += (s[1] - mean[1]).powi(2) / n;
        }
        self.mean = mean;
        self.variance = var;
    }

    /// Samples in the window.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Window mean of the support roll and pitch, rad (0 before the first sample).
    pub fn mean_angles(&self) -> [f64; 2] {
        self.mean
    }

    /// Window variance of the support roll and pitch, rad^2.
    pub fn variance(&self) -> [f64; 2] {
        self.variance
    }

    /// S_TCI for (roll, pitch, yaw). Yaw has no support-plane information: its variance is
    /// taken as 0, so S_yaw is its gain (0 by default). All 0 before the first sample.
    pub fn index(&self) -> [f64; 3] {
        if self.samples.is_empty() {
            return [0.0; 3];
        }
        let r2 = self.cfg.reference_std.powi(2);
        [
            self.cfg.gain[0] / (1.0 + self.variance[0] / r2),
            self.cfg.gain[1] / (1.0 + self.variance[1] / r2),
            self.cfg.gain[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn support_angles_invert_the_body_z_axis() {
        for &(roll, pitch, yaw) in &[(0.1, -0.2, 0.0), (-0.3, 0.25, 1.2), (0.0, 0.0, -2.0)] {
            let (sr, cr) = f64::sin_cos(roll);
            let (sp, cp) = f64::sin_cos(pitch);
            let (sy, cy) = f64::sin_cos(yaw);
            let h = [cr * sp, -sr, cr * cp];
            let n = [cy * h[0] - sy * h[1], sy * h[0] + cy * h[1], h[2]];
            let a = support_angles(n, yaw);
            assert!(
                (a[0] - roll).abs() < 1e-12 && (a[1] - pitch).abs() < 1e-12,
                "{a:?}"
            );
        }
    }

    #[test]
    fn steady_plane_gets_full_weight_and_jitter_reduces_it() {
        let cfg = TaacConfig {
            window: 4,
            gain: [2.0, 1.0, 0.0],
            reference_std: 0.1,
            reference_roll_pitch: [0.0, 0.0],
        };
        let mut t = TciEstimator::new(cfg).expect("cfg");
        assert!(t.is_empty());
        assert_eq!(t.index(), [0.0; 3]);
        for _ in 0..4 {
            t.push([0.2, -0.1]);
        }
        assert_eq!(t.len(), 4);
        let s = t.index();
        assert!((s[0] - 2.0).abs() < 1e-12 && (s[1] - 1.0).abs() < 1e-12);
        assert!((t.mean_angles()[0] - 0.2).abs() < 1e-12);
        // Roll +-0.1 around 0: variance 0.01 = sigma_ref^2, so S halves.
        for r in [0.1, -0.1, 0.1, -0.1] {
            t.push([r, -0.1]);
        }
        t.push([f64::NAN, 0.0]);
        let s = t.index();
        assert!((t.variance()[0] - 0.01).abs() < 1e-12);
        assert!((s[0] - 1.0).abs() < 1e-12, "{s:?}");
        assert!((s[1] - 1.0).abs() < 1e-12);
        assert_eq!(s[2], 0.0);
    }
}
