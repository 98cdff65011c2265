//! Paper A's online terrain complexity: per gait cycle `m`, the spread `D_m` of the swing
//! feet's touch-down errors (x, y vs the desired foothold, z vs the leg's previous touch-down), the spread `d_m` of the centroidal linear-momentum error over the
//! last `q + 1` ticks, their min-max normalized values `D_sigma`, `d_sigma` over a window of
//! cycles, and `C_m = rho D_sigma + theta d_sigma`.

use crate::config::{ComplexityConfig, ConfigError};
use crate::ring::Ring;

/// The result of one gait cycle, per axis (x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleComplexity {
    /// D_m: spread of the normalized foothold errors (dimensionless).
    pub foothold_spread: [f64; 3],
    /// d_m: spread of the momentum error, kg m/s.
    pub momentum_spread: [f64; 3],
    /// D_sigma in [0, 1].
    pub foothold_sigma: [f64; 3],
    /// d_sigma in [0, 1].
    pub momentum_sigma: [f64; 3],
    /// C_m in [0, 1].
    pub complexity: [f64; 3],
    /// Touch-downs that contributed to the x / y spread of this cycle.
    pub touchdowns: usize,
}

/// One touch-down's errors, as [`ComplexityEstimator::touchdown`] measured them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Landing {
    /// Normalized x, y error against the desired foothold.
    xy: [f64; 2],
    /// The leg had touched down before (see `ComplexityEstimator::xy_known`).
    known: bool,
    /// Normalized z change against the leg's previous touch-down, if it had one.
    z: Option<f64>,
}

/// Accumulates one gait cycle at a time; all storage is allocated in [`Self::new`].
#[derive(Debug, Clone)]
pub struct ComplexityEstimator {
    cfg: ComplexityConfig,
    /// Normalized x, y error of this cycle's first touch-down per leg.
    xy_error: [[f64; 2]; 4],
    xy_valid: [bool; 4],
    /// The leg had touched down before this cycle's touch-down. Its first one ends the swing
    /// out of the stand, planned from the standing pose during the speed ramp: no evidence of
    /// the terrain.
    xy_known: [bool; 4],
    /// Whether each leg has touched down yet.
    stepped: [bool; 4],
    /// Normalized z change vs the leg's previous touch-down.
    z_error: [f64; 4],
    z_valid: [bool; 4],
    /// Height of each leg's last touch-down, m (None before the first).
    last_touchdown_z: [Option<f64>; 4],
    /// A leg's second touch-down in a cycle, held for the next one (see `touchdown`).
    next_cycle: [Option<Landing>; 4],
    momentum_error: Ring<[f64; 3]>,
    /// Momentum ticks pushed since the last start-up cycle (`startup_cycles`, at least the
    /// first cycle with foothold evidence; saturating), so a momentum spread counts only once
    /// its window holds the walk alone, not the stand-up or the start-up steps.
    stepping_ticks: Option<usize>,
    /// Cycles with foothold evidence so far (saturating).
    evidence_cycles: usize,
    /// D_m of the last cycles, per axis `None` where the cycle had no evidence.
    foothold_history: Ring<[Option<f64>; 3]>,
    momentum_history: Ring<[Option<f64>; 3]>,
    /// Cycles scored on walking evidence since the walk (re)started (saturating).
    walking_cycles: usize,
    /// The last score before a restart, given until the new walk's window holds two walking
    /// cycles: a window of one scores 0 by itself, and the ground has not changed.
    held: Option<CycleComplexity>,
    last: CycleComplexity,
}

/// Population mean and standard deviation of `values[i]` where `valid[i]`, with weights.
fn weighted_mean_std(values: &[f64; 4], valid: &[bool; 4], weights: &[f64; 4]) -> (f64, f64) {
    let mut wsum = 0.0;
    let mut sum = 0.0;
    for i in 0..4 {
        if valid[i] {
            wsum += weights[i];
            sum += weights[i] * values[i];
        }
    }
    // No (weighted) sample: no evidence of roughness this cycle.
    if wsum <= 0.0 {
        return (0.0, 0.0);
    }
    let mean = sum / wsum;
    let mut var = 0.0;
    for i in 0..4 {
        if valid[i] {
            var += weights[i] * (values[i] - mean).powi(2);
        }
    }
    (mean, (var / wsum).sqrt())
}

/// `(value - min) / max(max - min, floor)` over the window's values, clamped to [0, 1]: where
/// the value sits in the window's range, so a steady level (gait sway, tracking offset) scores 0.
/// `None` entries (cycles without evidence on that axis) are not part of the range, and a
/// current cycle without evidence scores 0: its spread (the stand-up's or the first steps')
/// says nothing about the terrain.
fn normalize(history: &Ring<[Option<f64>; 3]>, value: [Option<f64>; 3], floor: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (axis, o) in out.iter_mut().enumerate() {
        let Some(value) = value[axis] else {
            continue;
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in history.iter().filter_map(|h| h[axis]) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let (lo, range) = if lo <= hi { (lo, hi - lo) } else { (0.0, 0.0) };
        *o = ((value - lo) / range.max(floor)).clamp(0.0, 1.0);
    }
    out
}

impl ComplexityEstimator {
    /// A new estimator; fails on an invalid configuration.
    pub fn new(cfg: ComplexityConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            momentum_error: Ring::new(cfg.momentum_window + 1),
            stepping_ticks: None,
            evidence_cycles: 0,
            foothold_history: Ring::new(cfg.normalization_cycles),
            momentum_history: Ring::new(cfg.normalization_cycles),
            cfg,
            xy_error: [[0.0; 2]; 4],
            xy_valid: [false; 4],
            xy_known: [false; 4],
            stepped: [false; 4],
            z_error: [0.0; 4],
            z_valid: [false; 4],
            last_touchdown_z: [None; 4],
            next_cycle: [None; 4],
            walking_cycles: 0,
            held: None,
            last: CycleComplexity::default(),
        })
    }

    /// A touch-down of `leg` (0..4) at `actual`, planned at `desired` (world, m), that ends a
    /// swing (the caller tells chatter and scuffs apart). A leg lands once per cycle, but the
    /// legs whose stance starts with the cycle land just before its end when the ground comes
    /// early (rising ground): a second touch-down in a cycle is the next cycle's, and is held
    /// for it. Returns false where it is not counted (a third, or an out-of-range leg).
    pub fn touchdown(&mut self, leg: usize, actual: [f64; 3], desired: [f64; 3]) -> bool {
        if leg >= 4 || self.next_cycle[leg].is_some() {
            return false;
        }
        let l = self.cfg.length_scale;
        let landing = Landing {
            xy: [
                (actual[0] - desired[0]) / l[0],
                (actual[1] - desired[1]) / l[1],
            ],
            known: self.stepped[leg],
            z: self.last_touchdown_z[leg].map(|prev| (actual[2] - prev) / l[2]),
        };
        self.stepped[leg] = true;
        self.last_touchdown_z[leg] = Some(actual[2]);
        if self.xy_valid[leg] {
            self.next_cycle[leg] = Some(landing);
        } else {
            self.record(leg, landing);
        }
        true
    }

    fn record(&mut self, leg: usize, landing: Landing) {
        self.xy_error[leg] = landing.xy;
        self.xy_valid[leg] = true;
        self.xy_known[leg] = landing.known;
        if let Some(z) = landing.z {
            self.z_error[leg] = z;
            self.z_valid[leg] = true;
        }
    }

    /// One tick's centroidal linear momentum, desired and actual (kg m/s).
    pub fn push_momentum(&mut self, desired: [f64; 3], actual: [f64; 3]) {
        if let Some(n) = &mut self.stepping_ticks {
            *n = n.saturating_add(1);
        }
        self.momentum_error.push([
            desired[0] - actual[0],
            desired[1] - actual[1],
            desired[2] - actual[2],
        ]);
    }

    /// Closes the current gait cycle: computes D_m, d_m, the normalized spreads and C_m, and
    /// starts the next cycle.
    pub fn end_cycle(&mut self) -> CycleComplexity {
        let ones = [1.0; 4];
        let mut d_big = [0.0; 3];
        for (axis, d) in d_big.iter_mut().enumerate().take(2) {
            let values = [
                self.xy_error[0][axis],
                self.xy_error[1][axis],
                self.xy_error[2][axis],
                self.xy_error[3][axis],
            ];
            *d = weighted_mean_std(&values, &self.xy_valid, &ones).1;
        }
        d_big[2] = weighted_mean_std(&self.z_error, &self.z_valid, &self.cfg.leg_weights).1;

        let mut d_small = [0.0; 3];
        let n = self.momentum_error.len();
        if n > 0 {
            let mut mean = [0.0; 3];
            for e in self.momentum_error.iter() {
                for a in 0..3 {
                    mean[a] += e[a] / n as f64;
                }
            }
            for e in self.momentum_error.iter() {
                for a in 0..3 {
                    d_small[a] += (e[a] - mean[a]).powi(2) / n as f64;
                }
            }
            for d in &mut d_small {
                *d = d.sqrt();
            }
        }

        // The current cycle is part of its own normalization window, on an axis only with
        // evidence: a spread needs two touch-downs of walking (for x, y not a leg's first,
        // out of the stand; for z one with a previous touch-down height to compare with). A
        // cycle without it (the first steps) would set the window's range from the stand-up,
        // not the terrain, for the next normalization_cycles cycles. So would the start-up
        // cycles after it (`startup_cycles`), whose steps were planned in the speed ramp.
        let count =
            |valid: &[bool; 4], other: &[bool; 4]| (0..4).filter(|&l| valid[l] && other[l]).count();
        let xy_evidence = count(&self.xy_valid, &self.xy_known) >= 2;
        let weighted: [bool; 4] = std::array::from_fn(|l| self.cfg.leg_weights[l] > 0.0);
        let z_evidence = count(&self.z_valid, &weighted) >= 2;
        if xy_evidence {
            self.evidence_cycles = self.evidence_cycles.saturating_add(1);
        }
        let walking =
            self.cfg.startup_cycles == 0 || self.evidence_cycles > self.cfg.startup_cycles;
        let foothold_entry = [
            (walking && xy_evidence).then_some(d_big[0]),
            (walking && xy_evidence).then_some(d_big[1]),
            (walking && z_evidence).then_some(d_big[2]),
        ];
        self.foothold_history.push(foothold_entry);
        let momentum_evidence = self
            .stepping_ticks
            .is_some_and(|n| n > self.cfg.momentum_window);
        let momentum_entry = d_small.map(|d| momentum_evidence.then_some(d));
        self.momentum_history.push(momentum_entry);
        if self.stepping_ticks.is_none() && self.evidence_cycles >= self.cfg.startup_cycles.max(1) {
            self.stepping_ticks = Some(0);
        }
        let fs = normalize(
            &self.foothold_history,
            foothold_entry,
            self.cfg.foothold_range_floor,
        );
        let ms = normalize(
            &self.momentum_history,
            momentum_entry,
            self.cfg.momentum_range_floor,
        );
        let mut c = [0.0; 3];
        for a in 0..3 {
            c[a] = (self.cfg.rho[a] * fs[a] + self.cfg.theta[a] * ms[a]).clamp(0.0, 1.0);
        }
        self.last = CycleComplexity {
            foothold_spread: d_big,
            momentum_spread: d_small,
            foothold_sigma: fs,
            momentum_sigma: ms,
            complexity: c,
            touchdowns: self.xy_valid.iter().filter(|v| **v).count(),
        };
        if walking && xy_evidence {
            self.walking_cycles = self.walking_cycles.saturating_add(1);
        }
        if let Some(held) = self.held {
            if self.walking_cycles < 2 {
                self.last.foothold_sigma = held.foothold_sigma;
                self.last.momentum_sigma = held.momentum_sigma;
                self.last.complexity = held.complexity;
            } else {
                self.held = None;
            }
        }
        self.xy_valid = [false; 4];
        self.xy_known = [false; 4];
        self.z_valid = [false; 4];
        for leg in 0..4 {
            if let Some(landing) = self.next_cycle[leg].take() {
                self.record(leg, landing);
            }
        }
        self.last
    }

    /// The walk changed (a new gait or speed commanded, another controller active): its sway
    /// and landings have a new steady level, which the old cycles must not be the range of.
    /// The windows start again with a start-up of `startup_cycles`; each leg's previous
    /// touch-down stays, so the next cycle is evidence again.
    /// Until the new window holds two walking cycles the last score stands (the walk changed,
    /// not the ground), where there was one; at a run's start there is none and it is 0.
    pub fn restart_walk(&mut self) {
        self.foothold_history.clear();
        self.momentum_history.clear();
        self.evidence_cycles = 0;
        self.stepping_ticks = None;
        if self.walking_cycles > 0 || self.held.is_some() {
            self.held = Some(self.held.unwrap_or(self.last));
        }
        self.walking_cycles = 0;
    }

    /// The last completed cycle (all zero before the first).
    pub fn last(&self) -> CycleComplexity {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> ComplexityConfig {
        ComplexityConfig {
            rho: [0.5, 0.5, 0.5],
            theta: [0.5, 0.5, 0.5],
            leg_weights: [1.0; 4],
            momentum_window: 3,
            startup_cycles: 0,
            length_scale: [0.1, 0.1, 0.1],
            normalization_cycles: 3,
            foothold_range_floor: 1e-3,
            momentum_range_floor: 1e-3,
            min_air_time: 0.05,
        }
    }

    /// One cycle whose legs land `dx[leg]` (m) off the desired foothold in x; y exact.
    fn cycle_x(est: &mut ComplexityEstimator, dx: [f64; 4]) -> CycleComplexity {
        for (leg, e) in dx.iter().enumerate() {
            est.touchdown(leg, [*e, 0.0, 0.0], [0.0, 0.0, 0.0]);
        }
        est.push_momentum([0.0; 3], [0.0; 3]);
        est.end_cycle()
    }

    #[test]
    fn a_steady_spread_across_legs_scores_nothing_and_a_change_of_it_does() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        // Normalized errors 0.2, -0.2, 0.1, -0.1 every cycle (the swing controller's steady
        // per-leg tracking offsets): a spread of sqrt(0.025) across legs, D_m, which the
        // window's minimum takes out, so D_sigma = 0. The first cycle is each leg's first
        // touch-down and no evidence.
        let steady = [0.02, -0.02, 0.01, -0.01];
        let spread = 0.025f64.sqrt();
        for _ in 0..2 {
            let c = cycle_x(&mut est, steady);
            assert!((c.foothold_spread[0] - spread).abs() < 1e-12, "{c:?}");
            assert_eq!(c.foothold_sigma[0], 0.0);
        }
        // Leg 0 lands 3 cm further: 0.5, -0.2, 0.1, -0.1, spread sqrt(0.071875), the top of the
        // window {spread, that}: D_sigma = 1, C_m = 0.5.
        let c3 = cycle_x(&mut est, [0.05, -0.02, 0.01, -0.01]);
        assert!(
            (c3.foothold_spread[0] - 0.071875f64.sqrt()).abs() < 1e-12,
            "{c3:?}"
        );
        assert!((c3.foothold_sigma[0] - 1.0).abs() < 1e-12);
        assert!((c3.complexity[0] - 0.5).abs() < 1e-12);
        assert_eq!(c3.touchdowns, 4);
        // Back to the steady landings: the window's minimum, D_sigma = 0; y was exact.
        let c4 = cycle_x(&mut est, steady);
        assert_eq!(c4.foothold_sigma[0], 0.0);
        assert_eq!(c4.foothold_spread[1], 0.0);
        assert_eq!(est.last(), c4);
    }

    /// Two cycles of steady steps: the first is each leg's first touch-down, the second the
    /// first with foothold evidence, from which on momentum spreads count.
    fn start_stepping(est: &mut ComplexityEstimator) {
        for _ in 0..2 {
            cycle_x(est, [0.02, -0.02, 0.01, -0.01]);
        }
    }

    #[test]
    fn the_stand_before_walking_sets_no_momentum_minimum() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        let sway = |est: &mut ComplexityEstimator, a: f64| {
            for v in [a, -a, a, -a] {
                est.push_momentum([v, 0.0, 0.0], [0.0; 3]);
            }
        };
        // Standing: no sway, no steps.
        sway(&mut est, 0.0);
        assert_eq!(est.end_cycle().momentum_sigma[0], 0.0);
        start_stepping(&mut est);
        // Walking sways by 1: the first full window of it is the steady level, not the top of
        // a range that starts at the stand's 0. A larger sway then stands out.
        sway(&mut est, 1.0);
        let walking = est.end_cycle();
        assert!((walking.momentum_spread[0] - 1.0).abs() < 1e-12);
        assert_eq!(walking.momentum_sigma[0], 0.0);
        sway(&mut est, 1.5);
        assert_eq!(est.end_cycle().momentum_sigma[0], 1.0);
    }

    #[test]
    fn the_start_up_cycles_set_no_minimum_for_the_walk() {
        let cfg = ComplexityConfig {
            startup_cycles: 2,
            normalization_cycles: 20,
            foothold_range_floor: 0.2,
            momentum_range_floor: 1.0,
            ..cfg()
        };
        let mut est = ComplexityEstimator::new(cfg).expect("cfg");
        // `scale` scales the landings' spread across legs, `sway` the vertical momentum error.
        let cycle = |est: &mut ComplexityEstimator, scale: f64, sway: f64| {
            for v in [sway, -sway, sway, -sway] {
                est.push_momentum([0.0, 0.0, v], [0.0; 3]);
            }
            for (leg, dx) in [0.02, -0.02, 0.01, -0.01].into_iter().enumerate() {
                est.touchdown(leg, [scale * dx, 0.0, 0.0], [0.0; 3]);
            }
            est.end_cycle()
        };
        // Each leg's first touch-down, then the two start-up cycles, whose steps (planned in
        // the speed ramp) land closer together and sway less than the steady trot's.
        cycle(&mut est, 1.0, 0.0);
        for (scale, sway) in [(0.5, 0.4), (0.75, 0.5)] {
            let c = cycle(&mut est, scale, sway);
            assert_eq!(c.foothold_sigma, [0.0; 3], "{c:?}");
            assert_eq!(c.momentum_sigma, [0.0; 3], "{c:?}");
        }
        // The steady trot is the level: it scores 0 (against the start-up as the minimum it
        // would score D_sigma 0.4 and d_sigma 0.1 for 20 cycles).
        for _ in 0..3 {
            let c = cycle(&mut est, 1.0, 0.6);
            assert!(
                (c.foothold_spread[0] - 0.025f64.sqrt()).abs() < 1e-12,
                "{c:?}"
            );
            assert!((c.momentum_spread[2] - 0.6).abs() < 1e-12, "{c:?}");
            assert_eq!(c.foothold_sigma[0], 0.0, "{c:?}");
            assert_eq!(c.momentum_sigma[2], 0.0, "{c:?}");
            assert_eq!(c.complexity, [0.0; 3], "{c:?}");
        }
        // What rises above it stands out.
        let c = cycle(&mut est, 1.0, 0.8);
        assert!((c.momentum_sigma[2] - 0.2).abs() < 1e-12, "{c:?}");
        let c = cycle(&mut est, 2.0, 0.6);
        assert!(c.foothold_sigma[0] > 0.5, "{c:?}");
    }

    #[test]
    fn a_new_walk_is_scored_against_itself_after_its_start_up() {
        let cfg = ComplexityConfig {
            startup_cycles: 2,
            normalization_cycles: 20,
            momentum_range_floor: 1.0,
            ..cfg()
        };
        let cycle = |est: &mut ComplexityEstimator, sway: f64| {
            for v in [sway, -sway, sway, -sway] {
                est.push_momentum([0.0, 0.0, v], [0.0; 3]);
            }
            for (leg, dx) in [0.02, -0.02, 0.01, -0.01].into_iter().enumerate() {
                est.touchdown(leg, [dx, 0.0, 0.0], [0.0; 3]);
            }
            est.end_cycle()
        };
        // A slow walk swaying by 0.4, then a faster one by 0.6: without a restart the faster
        // walk scores d_sigma 0.2 against the slow one for 20 cycles.
        let walk = |restart: bool| {
            let mut est = ComplexityEstimator::new(cfg.clone()).expect("cfg");
            for _ in 0..8 {
                cycle(&mut est, 0.4);
            }
            if restart {
                est.restart_walk();
            }
            (0..6)
                .map(|_| cycle(&mut est, 0.6).momentum_sigma[2])
                .collect::<Vec<_>>()
        };
        let kept = walk(false);
        assert!(kept.iter().all(|d| (d - 0.2).abs() < 1e-12), "{kept:?}");
        // With it: two start-up cycles, then the new walk is its own level.
        assert_eq!(walk(true), [0.0; 6]);
        let mut est = ComplexityEstimator::new(cfg).expect("cfg");
        for _ in 0..8 {
            cycle(&mut est, 0.4);
        }
        est.restart_walk();
        for _ in 0..3 {
            cycle(&mut est, 0.6);
        }
        let c = cycle(&mut est, 0.8);
        assert!((c.momentum_sigma[2] - 0.2).abs() < 1e-12, "{c:?}");
    }

    #[test]
    fn a_cycle_without_evidence_scores_no_complexity() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        // The speed ramp before the first steps: a large momentum error, but no window of
        // it after stepping began, so nothing to compare it with.
        for v in [3.0, -3.0, 3.0, -3.0] {
            est.push_momentum([v, v, v], [0.0; 3]);
        }
        let ramp = est.end_cycle();
        assert!(ramp.momentum_spread[0] > 2.0, "{ramp:?}");
        assert_eq!(ramp.momentum_sigma, [0.0; 3]);
        assert_eq!(ramp.complexity, [0.0; 3]);
    }

    #[test]
    fn the_first_steps_set_no_minimum_for_the_cycles_after_them() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        // Each leg's first touch-down, out of the stand: its spread is no evidence.
        let first = cycle_x(&mut est, [0.02, -0.02, 0.01, -0.01]);
        assert!(first.foothold_spread[0] > 0.1, "{first:?}");
        assert_eq!(first.foothold_sigma[0], 0.0);
        assert_eq!(first.complexity, [0.0; 3]);
        // The first measured spread is the window's only value, so it is the steady level
        // (D_sigma 0), not the top of a range that starts at the first cycle's 0.
        let second = cycle_x(&mut est, [0.03, -0.02, 0.01, -0.01]);
        assert!(second.foothold_spread[0] > 0.04, "{second:?}");
        assert_eq!(second.foothold_sigma[0], 0.0);
        // z: the first cycle had no previous heights, the second is z's first evidence.
        assert_eq!(second.foothold_sigma[2], 0.0);
    }

    #[test]
    fn momentum_spread_matches_hand_computation() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        start_stepping(&mut est);
        // q = 3: the window holds 4 ticks.
        for _ in 0..4 {
            est.push_momentum([0.0; 3], [0.0; 3]);
        }
        let c1 = est.end_cycle();
        assert_eq!(c1.momentum_spread, [0.0; 3]);
        for v in [2.0, -2.0, 2.0, -2.0] {
            est.push_momentum([v, 0.0, 0.0], [0.0; 3]);
        }
        let c2 = est.end_cycle();
        assert!((c2.momentum_spread[0] - 2.0).abs() < 1e-12);
        assert_eq!(c2.momentum_sigma[0], 1.0);
        // Error = desired - actual: actual -1, +1 gives +-1, spread 1; window {0, 2, 1}.
        for v in [-1.0, 1.0, -1.0, 1.0] {
            est.push_momentum([0.0; 3], [0.0, 0.0, v]);
        }
        let c3 = est.end_cycle();
        assert!((c3.momentum_spread[2] - 1.0).abs() < 1e-12);
        assert_eq!(c3.momentum_spread[0], 0.0);
        // z window {0, 0, 1}: 1 / 1 = 1; x window {0, 2, 0}: 0 / 2 = 0.
        assert_eq!(c3.momentum_sigma[2], 1.0);
        assert_eq!(c3.momentum_sigma[0], 0.0);
        assert!((c3.complexity[2] - 0.5).abs() < 1e-12);
        // No touch-downs at all: D = 0.
        assert_eq!(c3.foothold_sigma, [0.0; 3]);
        // x spreads 1, 1.5, 1.2: windows {0, 1, 1.5} -> 1.5 / 1.5; {1, 1.5, 1.2} -> the
        // minimum is subtracted: (1.2 - 1) / 0.5 = 0.4 (not 1.2 / 0.5 clamped to 1).
        let mut x_cycle = |a: f64| {
            for v in [a, -a, a, -a] {
                est.push_momentum([v, 0.0, 0.0], [0.0; 3]);
            }
            est.end_cycle()
        };
        assert!((x_cycle(1.0).momentum_sigma[0] - 0.5).abs() < 1e-12);
        assert!((x_cycle(1.5).momentum_sigma[0] - 1.0).abs() < 1e-12);
        assert!((x_cycle(1.2).momentum_sigma[0] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn z_uses_the_previous_touchdown_height_and_leg_weights() {
        let mut c = cfg();
        c.leg_weights = [1.0, 1.0, 2.0, 0.0];
        let mut est = ComplexityEstimator::new(c).expect("cfg");
        for leg in 0..4 {
            est.touchdown(leg, [0.0, 0.0, 0.0], [0.0; 3]);
        }
        // First cycle: no previous height, z spread 0.
        assert_eq!(est.end_cycle().foothold_spread[2], 0.0);
        // Heights change by 0.01, 0.03, 0.02, 5.0 (leg 3 has weight 0): normalized 0.1, 0.3,
        // 0.2; weighted mean (0.1 + 0.3 + 0.4) / 4 = 0.2; variance (0.01 + 0.01 + 0) / 4.
        for (leg, z) in [0.01, 0.03, 0.02, 5.0].iter().enumerate() {
            assert!(est.touchdown(leg, [0.0, 0.0, *z], [0.0; 3]));
        }
        assert!(!est.touchdown(7, [0.0; 3], [0.0; 3]));
        let c2 = est.end_cycle();
        assert!((c2.foothold_spread[2] - (0.02f64 / 4.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_landing_before_the_cycle_ends_is_the_next_cycles() {
        let mut est = ComplexityEstimator::new(cfg()).expect("cfg");
        for leg in 0..4 {
            est.touchdown(leg, [0.0; 3], [0.0; 3]);
        }
        est.end_cycle();
        // Legs 0 and 3 land at the cycle's start, 1 and 2 in its middle, then 0 and 3 again
        // just before its end: that is their landing of the next cycle.
        for leg in 0..4 {
            est.touchdown(leg, [0.0, 0.0, 0.01], [0.0; 3]);
        }
        for leg in [0, 3] {
            assert!(est.touchdown(leg, [0.05, 0.0, 0.05], [0.0; 3]));
        }
        // A third landing in one cycle is nobody's.
        assert!(!est.touchdown(0, [9.0; 3], [0.0; 3]));
        let c = est.end_cycle();
        assert_eq!(c.touchdowns, 4);
        assert_eq!(c.foothold_spread[0], 0.0, "the early landings stayed out");
        // The next cycle has them without a new touch-down of legs 0 and 3; its z change is
        // against the landing before (0.04 m over the 0.1 m length scale).
        for leg in [1, 2] {
            est.touchdown(leg, [0.0, 0.0, 0.01], [0.0; 3]);
        }
        let next = est.end_cycle();
        assert_eq!(next.touchdowns, 4);
        // x errors 0.5, 0, 0, 0.5 (normalized): spread 0.25.
        assert!((next.foothold_spread[0] - 0.25).abs() < 1e-12, "{next:?}");
        // z changes 0.4, 0, 0, 0.4: spread 0.2.
        assert!((next.foothold_spread[2] - 0.2).abs() < 1e-12, "{next:?}");
    }
}
