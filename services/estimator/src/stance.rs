//! Per-foot stance weight: which feet leg odometry may treat as fixed in the world.
//!
//! A flagged foot is not fixed all through its stance. Walking, sim_plant's foot centre
//! slides forward for about 15 ms after touch-down (the swing's residual velocity, caught by
//! the compliant contact) and springs back over the next 20 ms; in the 10 ms before
//! lift-off the contact decompresses and the centre rises while the force falls. Those
//! windows move the foot at 0.05-0.26 m/s, and treated as stance they bias the measured
//! trunk velocity by about 7 mm/s, which the filter pays for with an accel-bias and pitch
//! offset (docs/papers.md, Estimator). So the weight is
//! - zero until the foot has been flagged for `settle_time`, or for `settle_fraction` of the
//!   longest of its last [`STANCE_HISTORY`] stances if that is shorter (a faster gait keeps
//!   part of its stance; a flag that drops for less than [`CHATTER_S`], noise about the
//!   threshold, does not start it again);
//! - zero while the force is unloading: the reading has fallen more than `unload_drop`
//!   below the highest of the last [`UNLOAD_SAMPLES`] readings;
//! - otherwise the force ramp from `force_min` to `force_full`.
//!
//! The gate then zeroes a foot whose velocity it rejects this tick.

use shared_types::LEGS;

use crate::config::LegConfig;

/// Readings the unloading test looks back over (4 ms at sim_plant's 1 kHz). An estimator
/// slower than the plant gives the tracker its steps, so there the look-back is longer (40 ms
/// at 100 Hz), which kept the slope's late-stance slides out better than the tracker fed
/// every reading did (docs/papers.md, Estimator).
pub const UNLOAD_SAMPLES: usize = 4;
/// Stances the settle time looks back over: it follows the longest, so a bounce at touch-down
/// (20-50 ms contacts on rough ground) does not shorten it, while a faster gait does within
/// this many steps.
pub const STANCE_HISTORY: usize = 4;
/// A flag that drops for less than this is chatter, not a lift-off, s. A swing lasts
/// 0.1 s or more; reading noise about the threshold flips the flag for a sample or two.
pub const CHATTER_S: f64 = 0.01;

/// Weight in [0, 1] from the flag and the force reading alone (0: do not use the foot).
pub fn force_weight(flag: bool, force: f64, cfg: &LegConfig) -> f64 {
    if !flag {
        return 0.0;
    }
    ((force - cfg.force_min) / (cfg.force_full - cfg.force_min)).clamp(0.0, 1.0)
}

/// What each foot's contact has done since touch-down. Fixed-size, allocation-free.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StanceTracker {
    /// Time since the flag rose, s; `None` once the foot has lifted off.
    flagged_for: [Option<f64>; LEGS],
    /// Time since the flag dropped, s (0 while flagged).
    unflagged_for: [f64; LEGS],
    /// Lengths of the foot's last [`STANCE_HISTORY`] stances, s (0: none yet), cyclic.
    stances: [[f64; STANCE_HISTORY]; LEGS],
    next_stance: [usize; LEGS],
    /// The last readings of each flagged foot, newest at `next - 1` (cyclic).
    recent: [[f64; UNLOAD_SAMPLES]; LEGS],
    /// How many entries of `recent` are this stance's readings (at most UNLOAD_SAMPLES).
    filled: [usize; LEGS],
    next: [usize; LEGS],
}

impl StanceTracker {
    /// Notes foot `leg`'s flag and force reading, `dt` after the previous sample, and returns
    /// its weight.
    pub fn weight(&mut self, leg: usize, flag: bool, force: f64, dt: f64, cfg: &LegConfig) -> f64 {
        if !flag {
            self.unflagged_for[leg] += dt;
            if self.unflagged_for[leg] >= CHATTER_S {
                if let Some(t) = self.flagged_for[leg].take() {
                    // The chatter window's samples after the drop are not stance.
                    self.stances[leg][self.next_stance[leg]] = t - (self.unflagged_for[leg] - dt);
                    self.next_stance[leg] = (self.next_stance[leg] + 1) % STANCE_HISTORY;
                }
                self.filled[leg] = 0;
            } else if let Some(t) = &mut self.flagged_for[leg] {
                *t += dt;
            }
            return 0.0;
        }
        self.unflagged_for[leg] = 0.0;
        let flagged_for = match self.flagged_for[leg] {
            Some(t) => t + dt,
            None => 0.0,
        };
        self.flagged_for[leg] = Some(flagged_for);
        let unloading = self.filled[leg] == UNLOAD_SAMPLES
            && self.recent[leg].iter().fold(f64::MIN, |a, &b| a.max(b)) - force > cfg.unload_drop;
        self.recent[leg][self.next[leg]] = force;
        self.next[leg] = (self.next[leg] + 1) % UNLOAD_SAMPLES;
        self.filled[leg] = (self.filled[leg] + 1).min(UNLOAD_SAMPLES);
        let longest = self.stances[leg].iter().fold(0.0, |a: f64, &b| a.max(b));
        let settle = if longest > 0.0 {
            cfg.settle_time.min(cfg.settle_fraction * longest)
        } else {
            cfg.settle_time
        };
        if flagged_for < settle || unloading {
            return 0.0;
        }
        force_weight(true, force, cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    fn cfg() -> LegConfig {
        LegConfig {
            settle_time: 0.02,
            unload_drop: 8.0,
            ..LegConfig::default()
        }
    }

    #[test]
    fn a_foot_counts_only_once_it_has_settled() {
        let (cfg, mut t) = (cfg(), StanceTracker::default());
        let weights: Vec<f64> = (0..30).map(|_| t.weight(0, true, 60.0, DT, &cfg)).collect();
        // 0 ms .. 19 ms settling, full weight from 20 ms on (1e-3 steps sum to just under 0.02
        // at the 20th, so allow one sample either way).
        assert!(weights[..19].iter().all(|&w| w == 0.0), "{weights:?}");
        assert!(weights[21..].iter().all(|&w| w == 1.0), "{weights:?}");
        // A flag dropping for a sample (noise about the threshold) is not a lift-off.
        assert_eq!(t.weight(0, false, 14.0, DT, &cfg), 0.0);
        assert_eq!(t.weight(0, true, 60.0, DT, &cfg), 1.0);
        // Lifting off and landing again starts the settling anew.
        for _ in 0..15 {
            assert_eq!(t.weight(0, false, 0.0, DT, &cfg), 0.0);
        }
        assert_eq!(t.weight(0, true, 60.0, DT, &cfg), 0.0);
    }

    #[test]
    fn each_foot_keeps_its_own_stance() {
        let (cfg, mut t) = (cfg(), StanceTracker::default());
        // Foot 1 settles while foot 0 is in the air.
        for _ in 0..30 {
            t.weight(0, false, 0.0, DT, &cfg);
            t.weight(1, true, 60.0, DT, &cfg);
        }
        assert_eq!(t.weight(1, true, 60.0, DT, &cfg), 1.0);
        // Foot 0 lands and settles, then lifts off: foot 1 stays trusted throughout.
        for k in 0..60 {
            t.weight(0, k < 40, if k < 40 { 60.0 } else { 0.0 }, DT, &cfg);
            assert_eq!(t.weight(1, true, 60.0, DT, &cfg), 1.0, "sample {k}");
        }
        // And foot 0's landing settles on its own clock, not on foot 1's.
        assert_eq!(t.weight(0, true, 60.0, DT, &cfg), 0.0);
    }

    /// Keeps foot 0 flagged for `more` samples after its last landing's 100, then lifts it
    /// off for 30 ms before each of `bounces` 10 ms touches and once more, and returns the
    /// weights of its next landing.
    fn land_again(t: &mut StanceTracker, cfg: &LegConfig, more: usize, bounces: usize) -> Vec<f64> {
        let mut flag = |on: bool, samples: usize| {
            for _ in 0..samples {
                t.weight(0, on, if on { 60.0 } else { 0.0 }, DT, cfg);
            }
        };
        flag(true, more);
        for _ in 0..bounces {
            flag(false, 30);
            flag(true, 10);
        }
        flag(false, 30);
        (0..100).map(|_| t.weight(0, true, 60.0, DT, cfg)).collect()
    }

    /// Samples before the first full weight.
    fn settling(weights: &[f64]) -> usize {
        weights
            .iter()
            .position(|&w| w == 1.0)
            .unwrap_or(weights.len())
    }

    #[test]
    fn a_short_stance_settles_for_a_fraction_of_it() {
        let cfg = LegConfig {
            settle_time: 0.08,
            settle_fraction: 0.4,
            unload_drop: 8.0,
            ..LegConfig::default()
        };
        let mut t = StanceTracker::default();
        // No stance seen yet: the whole settle time.
        let first: Vec<f64> = (0..100)
            .map(|_| t.weight(0, true, 60.0, DT, &cfg))
            .collect();
        assert!(
            (79..=81).contains(&settling(&first)),
            "{}",
            settling(&first)
        );
        // After a 0.14 s stance (a 0.3 s trot): 0.4 * 0.14 = 56 ms.
        let fast = land_again(&mut t, &cfg, 40, 0);
        assert!((55..=57).contains(&settling(&fast)), "{}", settling(&fast));
        // After a 0.21 s stance (the default trot): 84 ms, so the settle time's 80 ms.
        let slow = land_again(&mut t, &cfg, 110, 0);
        assert!((79..=81).contains(&settling(&slow)), "{}", settling(&slow));
        // A 0.21 s stance and a 10 ms bounce: the longest counts, still 80 ms.
        let bounced = land_again(&mut t, &cfg, 110, 1);
        assert!(
            (79..=81).contains(&settling(&bounced)),
            "{}",
            settling(&bounced)
        );
        // Once every remembered stance is 0.14 s, 56 ms again.
        for _ in 0..STANCE_HISTORY - 1 {
            land_again(&mut t, &cfg, 40, 0);
        }
        let fast_again = land_again(&mut t, &cfg, 40, 0);
        assert!(
            (55..=57).contains(&settling(&fast_again)),
            "{}",
            settling(&fast_again)
        );
    }

    #[test]
    fn an_unloading_foot_does_not_count_but_a_noisy_steady_one_does() {
        let (cfg, mut t) = (cfg(), StanceTracker::default());
        for k in 0..40 {
            // +-2 N of reading noise on a steady 60 N stays trusted.
            let noise = if k % 2 == 0 { 2.0 } else { -2.0 };
            let w = t.weight(2, true, 60.0 + noise, DT, &cfg);
            if k >= 21 {
                assert_eq!(w, 1.0, "sample {k}");
            }
        }
        // Lift-off: the force falls 5 N a sample. Two samples in, it is 12 N below the peak.
        let falling: Vec<f64> = (1..=6)
            .map(|k| t.weight(2, true, 60.0 - 5.0 * k as f64, DT, &cfg))
            .collect();
        assert!(falling[0] > 0.0, "{falling:?}");
        assert!(falling[1..].iter().all(|&w| w == 0.0), "{falling:?}");
    }

    #[test]
    fn the_force_ramp_still_applies() {
        let cfg = LegConfig::default();
        assert_eq!(force_weight(false, 100.0, &cfg), 0.0);
        assert_eq!(force_weight(true, cfg.force_min, &cfg), 0.0);
        assert_eq!(force_weight(true, cfg.force_full, &cfg), 1.0);
        let mid = 0.5 * (cfg.force_min + cfg.force_full);
        assert!((force_weight(true, mid, &cfg) - 0.5).abs() < 1e-12);
    }
}
