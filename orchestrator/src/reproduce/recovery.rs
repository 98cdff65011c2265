//! Push recovery, paper B's measure: how long after a push the roll error (true minus
//! commanded) takes to come back within ±0.02 rad, on its gait-cycle mean and on the raw
//! error. `kennel reproduce paper-b` and `kennel compare` both report it.

use super::series::{Row, RunData};
use super::stats::centred_mean;
use serde::Serialize;
use shared_types::GroundTruth;

/// Paper B: the roll error is back "within +-0.02 rad".
pub const RECOVERY_BAND: f64 = 0.02;
/// The recovery is looked for this long after the push's start, s; the roll error must stay in
/// the band over the window's last `SETTLED_S` for the run to count as recovered.
pub const RECOVERY_WINDOW_S: f64 = 3.0;
pub const SETTLED_S: f64 = 0.5;
/// Where the roll error settles is its mean over the window's last this long, s (about two
/// gait cycles, so the rocking averages out).
pub const SETTLED_MEAN_S: f64 = 1.0;
/// A trace that ends this close to the window's end still covers it, s (5 ticks at 500 Hz).
const WINDOW_END_SLACK_S: f64 = 0.01;
/// The gait period for a recording whose diagnostics carry none (a standing controller), s.
pub const DEFAULT_STEP_PERIOD_S: f64 = 0.45;
/// The gait's own rocking is the largest |roll error| over this long before the push, s.
const ROCKING_S: f64 = 2.0;

/// How a run came back from one push.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PushRecovery {
    /// When the push started, s (from the recording).
    pub push_at_s: f64,
    /// From the push's start until the roll error, averaged over one gait cycle, stays within
    /// 0.02 rad, s (None: it did not settle within the window). See [`gait_cycle_mean`].
    pub recovery_s: Option<f64>,
    /// The same on the raw roll error, which the trot's own rocking can keep outside the band.
    pub recovery_raw_s: Option<f64>,
    /// From the push's start until the gait-cycle mean, having left the band, first comes back
    /// inside it, s (0: it never left; None: not back within the window). Paper B's "reduces
    /// roll error to within ±0.02 rad" read as the return rather than the settling: an
    /// overshoot that leaves the band again counts in `recovery_s`, not here.
    pub first_return_s: Option<f64>,
    /// Largest |roll error| over the 2 s before the push, rad: the gait's rocking.
    pub rocking_before_push_rad: f64,
    /// Whether the judged run goes on to the window's end. A run that ends sooner has no
    /// recovery and no settled error (it cannot show the error staying in the band), only a
    /// first return if it came back before it ended.
    pub window_observed: bool,
    /// Mean roll error over the window's last second (2-3 s after the push's start), rad:
    /// where the return settles. Negative is the push's side (a push along +y rolls the trunk
    /// negative), positive an overshoot; a settled error near the band's edge is what keeps
    /// a slow recovery outside it.
    pub settled_roll_error_rad: f64,
}

impl PushRecovery {
    /// Whether a robot that fell at `fell_at_s` fell within this push's window: then its
    /// trace ends at the fall, and it has no return to judge.
    pub fn fell_in_window(&self, fell_at_s: Option<f64>) -> bool {
        fell_at_s.is_some_and(|t| t < self.push_at_s + RECOVERY_WINDOW_S)
    }

    /// What a table or a legend says for a recovery time `t` of this push: the time, or why
    /// there is none (not within the window, a fall within it, or the run's end).
    pub fn describe(&self, t: Option<f64>, fell_in_window: bool) -> String {
        match t {
            Some(t) => format!("{t:.3}"),
            None if self.window_observed => format!("not within {RECOVERY_WINDOW_S} s"),
            None if fell_in_window => "fell".into(),
            None => "the run ended first".into(),
        }
    }
}

/// How far into a gait cycle of `cycle_s` seconds seed `seed`'s push lands, s, to the plant's
/// millisecond: (seed - 1) times the golden ratio's fractional part, modulo 1, of the cycle.
/// **(choice)** A push's recovery depends on the gait phase it meets far more than on the
/// sensor noise. This sequence gives any number of seeds distinct phases spread evenly over
/// the cycle (seed 1 at 0, seed 2 at 0.618, seed 3 at 0.236, ...), so a mean over seeds is a
/// mean over the phase.
pub fn push_phase_offset_s(seed: u64, cycle_s: f64) -> f64 {
    let phase = (seed.saturating_sub(1) as f64 * GOLDEN_FRACTION).fract();
    (phase * cycle_s * 1000.0).round() / 1000.0
}

/// (sqrt(5) - 1) / 2.
const GOLDEN_FRACTION: f64 = 0.618_033_988_749_894_9;

/// The first instant the plant applied a push, s, read back from the recording.
pub fn first_push_start(data: &RunData) -> Option<f64> {
    first_push(data).map(|(start, _)| start)
}

/// The first and the last instant of the first push the plant applied, s. A ground-truth
/// sample's push is the one applied over the tick that ends at its stamp, so the push began
/// at the stamp before: a push the graph starts at 12 s is first seen on the 12.001 s sample.
pub fn first_push(data: &RunData) -> Option<(f64, f64)> {
    let pushing = |g: &GroundTruth| g.push_force.iter().any(|f| *f != 0.0);
    let t = |g: &GroundTruth| g.header.sim_time_ns as f64 * 1e-9;
    let start = data.truth.iter().position(pushing)?;
    let last = data.truth[start..]
        .iter()
        .take_while(|g| pushing(g))
        .last()?;
    let began = start
        .checked_sub(1)
        .map_or(0.0, |before| t(&data.truth[before]));
    Some((began, t(last)))
}

/// The roll error around one push, the series the recovery is measured on.
pub struct RecoveryTrace {
    /// (time after the push's start, roll error), from one gait cycle before the push to one
    /// after the window, enough for the centred mean at both ends.
    pub raw: Vec<(f64, f64)>,
    /// The raw error's gait-cycle mean ([`gait_cycle_mean`]) at the same instants.
    pub cycle_mean: Vec<(f64, f64)>,
    /// Largest |roll error| over the 2 s before the push, rad.
    pub rocking_before_push_rad: f64,
    /// The robot fell before the window's end, and the trace ends there.
    pub cut_by_fall: bool,
}

impl RecoveryTrace {
    /// The roll error of `rows` (the controller ticks the caller judges, in time order)
    /// around the push that starts at `push_at_s`, up to the robot's fall at `fell_at_s`: a
    /// fallen trunk's error (rolling through ±π, its wrapped mean near 0) is no return, so a
    /// run that fell in the window has no recovery and no settled error, as one cut short.
    pub fn of<'a>(
        rows: impl IntoIterator<Item = &'a Row<'a>>,
        push_at_s: f64,
        fell_at_s: Option<f64>,
    ) -> Self {
        let mut raw = Vec::new();
        let mut step_period = DEFAULT_STEP_PERIOD_S;
        let mut rocking = 0.0_f64;
        for r in rows {
            if fell_at_s.is_some_and(|fell| r.t >= fell) {
                break;
            }
            let roll = r.orientation_error()[0];
            let after_push = r.t - push_at_s;
            if (-ROCKING_S..0.0).contains(&after_push) {
                rocking = rocking.max(roll.abs());
                if r.diagnostics.step_period > 0.0 {
                    step_period = r.diagnostics.step_period;
                }
            }
            if (-step_period..RECOVERY_WINDOW_S + step_period).contains(&after_push) {
                raw.push((after_push, roll));
            }
        }
        Self {
            cycle_mean: gait_cycle_mean(&raw, step_period),
            raw,
            rocking_before_push_rad: rocking,
            cut_by_fall: fell_at_s.is_some_and(|fell| fell < push_at_s + RECOVERY_WINDOW_S),
        }
    }

    /// The recovery this trace shows, for the push that started at `push_at_s`.
    pub fn recovery(&self, push_at_s: f64) -> PushRecovery {
        let observed = self.window_observed();
        let settling = |samples: &[(f64, f64)]| recovery_time(samples).filter(|_| observed);
        PushRecovery {
            push_at_s,
            recovery_s: settling(&self.cycle_mean),
            recovery_raw_s: settling(&self.raw),
            // A fallen robot's only return is one it made before the fall: "never left the
            // band" (0) is no return for it, nor is a trace the fall ended before the push.
            first_return_s: first_return_time(&self.cycle_mean)
                .filter(|t| !self.cut_by_fall || *t > 0.0),
            rocking_before_push_rad: self.rocking_before_push_rad,
            window_observed: observed,
            settled_roll_error_rad: if observed {
                self.settled_mean()
            } else {
                f64::NAN
            },
        }
    }

    /// Whether the trace reaches the window's end (to within a few controller ticks).
    fn window_observed(&self) -> bool {
        self.raw
            .last()
            .is_some_and(|(t, _)| *t >= RECOVERY_WINDOW_S - WINDOW_END_SLACK_S)
    }

    /// Mean raw roll error over the window's last [`SETTLED_MEAN_S`] (NaN if the run ended
    /// before it).
    fn settled_mean(&self) -> f64 {
        let last = RECOVERY_WINDOW_S - SETTLED_MEAN_S..RECOVERY_WINDOW_S;
        let (sum, n) = self
            .raw
            .iter()
            .filter(|(t, _)| last.contains(t))
            .fold((0.0, 0usize), |(sum, n), (_, e)| (sum + e, n + 1));
        if n == 0 { f64::NAN } else { sum / n as f64 }
    }
}

/// The recovery from the push that starts at `push_at_s`, over `rows` (the controller ticks
/// the caller judges).
pub fn measure<'a>(
    rows: impl IntoIterator<Item = &'a Row<'a>>,
    push_at_s: f64,
    fell_at_s: Option<f64>,
) -> PushRecovery {
    RecoveryTrace::of(rows, push_at_s, fell_at_s).recovery(push_at_s)
}

/// Roll error averaged over one gait cycle: [`centred_mean`] over the step period.
///
/// **(choice)** Paper B's band is ±0.02 rad of roll error. Here, the trot alone rocks the
/// trunk by about that much every step: the largest |roll error| in the 2 s before the push
/// is 0.019-0.028 rad (seeds 1-3). The raw error then enters and leaves the band with the gait,
/// whatever the push did. One gait cycle's mean removes the rocking at the step frequency and
/// keeps the slower return from the push.
fn gait_cycle_mean(samples: &[(f64, f64)], period: f64) -> Vec<(f64, f64)> {
    centred_mean(samples, period)
}

/// Time after the push (samples' `t`) of the last roll error outside the band within the
/// window. It counts only if the error then stays inside for the window's last `SETTLED_S`.
fn recovery_time(samples: &[(f64, f64)]) -> Option<f64> {
    let last_outside = samples
        .iter()
        .filter(|(t, e)| (0.0..RECOVERY_WINDOW_S).contains(t) && e.abs() > RECOVERY_BAND)
        .map(|(t, _)| *t)
        .next_back();
    match last_outside {
        None => Some(0.0),
        Some(t) if t <= RECOVERY_WINDOW_S - SETTLED_S => Some(t),
        Some(_) => None,
    }
}

/// Time after the push of the last sample outside the band before the error first comes back
/// inside it, within the window (measured as [`recovery_time`] is, so a return that stays in
/// gives both the same time); 0 if it never left.
fn first_return_time(samples: &[(f64, f64)]) -> Option<f64> {
    let mut last_outside = None;
    for (t, e) in samples
        .iter()
        .filter(|(t, _)| (0.0..RECOVERY_WINDOW_S).contains(t))
    {
        match (e.abs() > RECOVERY_BAND, last_outside) {
            (true, _) => last_outside = Some(*t),
            (false, Some(_)) => return last_outside,
            (false, None) => {}
        }
    }
    last_outside.map_or(Some(0.0), |_| None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1 kHz run pushed from 12 s for 0.1 s: the plant stamps each sample at the end of its
    /// tick, so the samples 12.001 .. 12.100 s carry the push.
    fn pushed_run() -> RunData {
        let truth = (1..=13_000u64)
            .map(|k| {
                let mut g = GroundTruth::default();
                g.header.sim_time_ns = k * 1_000_000;
                if (12_001..=12_100).contains(&k) {
                    g.push_force = [0.0, 100.0, 0.0];
                }
                g
            })
            .collect();
        RunData::of_samples(truth, Vec::new())
    }

    #[test]
    fn a_push_starts_at_the_tick_before_the_first_sample_that_carries_it() {
        let (start, end) = first_push(&pushed_run()).expect("a push");
        assert!((start - 12.0).abs() < 1e-9, "{start}");
        assert!((end - start - 0.1).abs() < 1e-9, "lasts {} s", end - start);
    }

    /// A trot's rocking (±0.025 rad at the gait period) on top of a push response that decays
    /// from 0.2 rad with a 0.3 s time constant: it is inside 0.02 rad from 0.3 ln 10 = 0.69 s.
    fn rocking_walk(period: f64) -> Vec<(f64, f64)> {
        (-500..3500)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let push = if t >= 0.0 {
                    0.2 * (-t / 0.3).exp()
                } else {
                    0.0
                };
                (t, 0.025 * (std::f64::consts::TAU * t / period).sin() + push)
            })
            .collect()
    }

    #[test]
    fn the_gait_cycle_mean_removes_the_rocking_and_keeps_the_return() {
        let samples = rocking_walk(0.45);
        // The rocking alone keeps the raw error leaving the band until the end.
        assert_eq!(recovery_time(&samples), None);
        let t = recovery_time(&gait_cycle_mean(&samples, 0.45)).expect("recovers");
        // The mean of the decay over a centred cycle lags the decay itself a little.
        assert!((0.6..0.85).contains(&t), "{t}");
    }

    #[test]
    fn the_settled_error_is_the_last_second_s_mean_without_the_rocking() {
        // The rocking walk's decay is gone by 2 s; a lean of -0.007 rad stays.
        let leaning: Vec<(f64, f64)> = rocking_walk(0.45)
            .into_iter()
            .map(|(t, e)| (t, e - 0.007))
            .collect();
        let trace = RecoveryTrace {
            cycle_mean: gait_cycle_mean(&leaning, 0.45),
            raw: leaning,
            rocking_before_push_rad: 0.025,
            cut_by_fall: false,
        };
        let settled = trace.recovery(0.0).settled_roll_error_rad;
        // One second holds 2.2 rocking cycles: their remainder is below a millirad.
        assert!((settled + 0.007).abs() < 1e-3, "{settled}");
        let empty = RecoveryTrace {
            raw: Vec::new(),
            cycle_mean: Vec::new(),
            rocking_before_push_rad: 0.0,
            cut_by_fall: false,
        };
        assert!(empty.recovery(0.0).settled_roll_error_rad.is_nan());
    }

    #[test]
    fn the_first_return_is_before_an_overshoot_and_the_settling_after_it() {
        // Out on the push's side until 0.4 s, across the band to an overshoot from 0.6 s to
        // 1.2 s, then inside.
        let overshoot: Vec<(f64, f64)> = (0..3000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let e = match t {
                    t if t < 0.4 => -0.05,
                    t if (0.6..1.2).contains(&t) => 0.03,
                    _ => 0.0,
                };
                (t, e)
            })
            .collect();
        assert_eq!(first_return_time(&overshoot), Some(0.399));
        assert_eq!(recovery_time(&overshoot), Some(1.199));
        // A return without an overshoot gives both the same time.
        let plain: Vec<(f64, f64)> = overshoot
            .iter()
            .map(|&(t, e)| (t, if t < 0.4 { e } else { 0.0 }))
            .collect();
        assert_eq!(first_return_time(&plain), recovery_time(&plain));
        let out: Vec<(f64, f64)> = (0..3000).map(|k| (k as f64 * 1e-3, 0.05)).collect();
        assert_eq!(first_return_time(&out), None);
        let calm: Vec<(f64, f64)> = (0..3000).map(|k| (k as f64 * 1e-3, 0.01)).collect();
        assert_eq!(first_return_time(&calm), Some(0.0));
    }

    #[test]
    fn a_run_that_ends_inside_the_window_has_no_recovery_but_its_first_return() {
        // Back in the band at 0.69 s, but the run ends 1.5 s after the push: whether it stays
        // in cannot be seen.
        let walk: Vec<(f64, f64)> = rocking_walk(0.45)
            .into_iter()
            .filter(|(t, _)| *t < 1.5)
            .collect();
        let trace = RecoveryTrace {
            cycle_mean: gait_cycle_mean(&walk, 0.45),
            raw: walk,
            rocking_before_push_rad: 0.025,
            cut_by_fall: false,
        };
        let cut = trace.recovery(0.0);
        assert!(!cut.window_observed);
        assert_eq!((cut.recovery_s, cut.recovery_raw_s), (None, None));
        assert!(cut.settled_roll_error_rad.is_nan());
        let back = cut.first_return_s.expect("back before the run ended");
        assert!((0.6..0.85).contains(&back), "{back}");
        // The whole window: the same return, now also a recovery.
        let whole = RecoveryTrace {
            cycle_mean: gait_cycle_mean(&rocking_walk(0.45), 0.45),
            raw: rocking_walk(0.45),
            rocking_before_push_rad: 0.025,
            cut_by_fall: false,
        }
        .recovery(0.0);
        assert!(whole.window_observed);
        assert_eq!(whole.recovery_s, whole.first_return_s);
    }

    /// A robot that fell has no return but one it made before the fall: not "never left the
    /// band" (0), which a trace the fall ended before the push also read as.
    #[test]
    fn a_fallen_robot_s_only_return_is_one_before_the_fall() {
        let trace = |raw: Vec<(f64, f64)>| RecoveryTrace {
            cycle_mean: gait_cycle_mean(&raw, 0.45),
            raw,
            rocking_before_push_rad: 0.0,
            cut_by_fall: true,
        };
        let before_the_push = trace((-450..-100).map(|k| (k as f64 * 1e-3, 0.0)).collect());
        assert_eq!(before_the_push.recovery(0.0).first_return_s, None);
        let calm_until_it_fell = trace((0..800).map(|k| (k as f64 * 1e-3, 0.0)).collect());
        assert_eq!(calm_until_it_fell.recovery(0.0).first_return_s, None);
        let back_then_fell = trace(
            (0..1500)
                .map(|k| (k as f64 * 1e-3, if k < 500 { -0.05 } else { 0.0 }))
                .collect(),
        );
        let back = back_then_fell.recovery(0.0);
        assert!(back.first_return_s.is_some_and(|t| t > 0.0), "{back:?}");
        assert_eq!(back.recovery_s, None);
    }

    #[test]
    fn an_error_that_stays_out_does_not_recover_and_one_never_out_recovers_at_once() {
        let out: Vec<(f64, f64)> = (0..3000).map(|k| (k as f64 * 1e-3, 0.05)).collect();
        assert_eq!(recovery_time(&gait_cycle_mean(&out, 0.45)), None);
        let calm: Vec<(f64, f64)> = (0..3000).map(|k| (k as f64 * 1e-3, 0.01)).collect();
        assert_eq!(recovery_time(&calm), Some(0.0));
    }
}
