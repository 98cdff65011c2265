//! Periodic gait scheduler: one cycle phase, per-leg offsets, stance while the leg phase is
//! below the duty factor. Period and duty can change at run time without a phase jump; a new
//! duty factor reaches each leg at its next touch-down, so no foot in the air is put into
//! stance and no swing's progress jumps.

use crate::error::ControllerError;
use shared_types::LEGS;

/// A periodic gait.
#[derive(Debug, Clone, Copy)]
pub struct Gait {
    period: f64,
    /// The duty factor asked for: every leg's from its next touch-down.
    duty: f64,
    /// The duty factor each leg's current cycle runs on.
    leg_duty: [f64; LEGS],
    offsets: [f64; LEGS],
    /// Cycle phase in [0, 1).
    phase: f64,
    /// Before the first `start`, every leg stands.
    running: bool,
}

impl Gait {
    /// `period` s, `duty` = stance fraction, `offsets` = per-leg phase shift (FR, FL, RR, RL).
    pub fn new(period: f64, duty: f64, offsets: [f64; LEGS]) -> Result<Self, ControllerError> {
        let mut gait = Self {
            period: 1.0,
            duty: 0.5,
            leg_duty: [0.5; LEGS],
            offsets,
            phase: 0.0,
            running: false,
        };
        gait.set_timing(period, duty)?;
        Ok(gait)
    }

    /// The A1 trot of unitree_guide: 0.45 s, 50 % stance, diagonal pairs.
    pub fn trot() -> Self {
        Self {
            period: 0.45,
            duty: 0.5,
            leg_duty: [0.5; LEGS],
            offsets: [0.0, 0.5, 0.5, 0.0],
            phase: 0.0,
            running: false,
        }
    }

    /// Changes period and duty; the cycle phase is kept, so legs do not jump. The period holds
    /// at once. While walking, the duty factor holds for each leg from its next touch-down:
    /// at once, a longer stance would put a leg early in its swing back into stance with its
    /// foot in the air, and any change would move every swing's progress (and so its target).
    pub fn set_timing(&mut self, period: f64, duty: f64) -> Result<(), ControllerError> {
        Self::check_timing(period, duty)?;
        self.period = period;
        self.duty = duty;
        if !self.running {
            self.leg_duty = [duty; LEGS];
        }
        Ok(())
    }

    /// The timing a gait accepts: a period above 0.05 s, a duty factor in (0.05, 1).
    pub fn check_timing(period: f64, duty: f64) -> Result<(), ControllerError> {
        Self::check_period(period)?;
        Self::check_duty(duty)
    }

    /// A period a gait can have (the rule [`Self::check_period`] explains).
    pub fn period_ok(period: f64) -> bool {
        period.is_finite() && period > 0.05
    }

    /// A duty factor a gait can have (the rule [`Self::check_duty`] explains).
    pub fn duty_ok(duty: f64) -> bool {
        duty > 0.05 && duty < 1.0
    }

    pub fn check_period(period: f64) -> Result<(), ControllerError> {
        if !Self::period_ok(period) {
            return Err(ControllerError::Param {
                field: "gait_period",
                reason: if period.is_finite() {
                    format!("{period} s must be > 0.05")
                } else {
                    format!("{period} is not a finite number of seconds")
                },
            });
        }
        Ok(())
    }

    pub fn check_duty(duty: f64) -> Result<(), ControllerError> {
        if !Self::duty_ok(duty) {
            return Err(ControllerError::Param {
                field: "duty_factor",
                reason: if duty.is_finite() {
                    format!("{duty} must be in (0.05, 1)")
                } else {
                    format!("{duty} is not a finite number")
                },
            });
        }
        Ok(())
    }

    pub fn start(&mut self) {
        self.running = true;
    }

    /// Takes over a running gait: leg 0 at phase `leg0_phase` (as another controller's
    /// diagnostics report it), walking.
    pub fn resume_at(&mut self, leg0_phase: f64) {
        if leg0_phase.is_finite() {
            self.phase = (leg0_phase - self.offsets[0]).rem_euclid(1.0);
            self.running = true;
            // The whole gait is taken at once: no leg is mid-cycle of an older timing.
            self.leg_duty = [self.duty; LEGS];
        }
    }

    pub fn running(&self) -> bool {
        self.running
    }

    /// The period while the gait runs, 0 while it stands: what the diagnostics report, so a
    /// controller taking over or restarting from them does not trot off from a stand.
    pub fn walking_period(&self) -> f64 {
        if self.running { self.period() } else { 0.0 }
    }

    /// Advances the cycle by `dt` seconds (no-op while standing).
    pub fn advance(&mut self, dt: f64) {
        if self.running {
            let before: [f64; LEGS] = std::array::from_fn(|leg| self.leg_phase(leg));
            self.phase = (self.phase + dt / self.period).rem_euclid(1.0);
            for (leg, duty) in self.leg_duty.iter_mut().enumerate() {
                // A leg phase that wrapped is a touch-down: the leg's new cycle starts.
                if (self.phase + self.offsets[leg]).rem_euclid(1.0) < before[leg] {
                    *duty = self.duty;
                }
            }
        }
    }

    pub fn period(&self) -> f64 {
        self.period
    }
    /// The duty factor asked for (a leg mid-cycle may still run on the one before).
    pub fn duty(&self) -> f64 {
        self.duty
    }
    /// Length of `leg`'s stance in its current cycle (for a swinging leg: the one it lifted
    /// off from), s.
    pub fn stance_time(&self, leg: usize) -> f64 {
        self.leg_duty[leg] * self.period
    }
    /// Length of a stance that starts from now (a swinging leg's next), s.
    pub fn next_stance_time(&self) -> f64 {
        self.duty * self.period
    }
    /// Length of `leg`'s swing in its current cycle, s.
    pub fn swing_time(&self, leg: usize) -> f64 {
        (1.0 - self.leg_duty[leg]) * self.period
    }

    /// Phase of `leg` in its own cycle, [0, 1): stance first, then swing.
    pub fn leg_phase(&self, leg: usize) -> f64 {
        (self.phase + self.offsets[leg]).rem_euclid(1.0)
    }

    pub fn is_stance(&self, leg: usize) -> bool {
        !self.running || self.leg_phase(leg) < self.leg_duty[leg]
    }

    /// Progress through the current swing in [0, 1] (0 while in stance).
    pub fn swing_progress(&self, leg: usize) -> f64 {
        if self.is_stance(leg) {
            0.0
        } else {
            let duty = self.leg_duty[leg];
            ((self.leg_phase(leg) - duty) / (1.0 - duty)).clamp(0.0, 1.0)
        }
    }

    /// Stance flags of all legs.
    pub fn stance(&self) -> [bool; LEGS] {
        std::array::from_fn(|leg| self.is_stance(leg))
    }
}

/// Early touch-down: a foot past `after` of its swing (0..1) that senses contact has landed
/// (the ground is higher than predicted). It supports the body from then until its scheduled
/// stance, so the swing law does not pull a landed foot along the rest of its spline and
/// lift it off again. Latched per swing; `after` >= 1 keeps the contacts purely scheduled.
#[derive(Debug, Clone, Copy, Default)]
pub struct EarlyTouchdown {
    touched: [bool; LEGS],
}

impl EarlyTouchdown {
    /// This tick's support legs: scheduled stance, or landed early.
    pub fn support(&mut self, gait: &Gait, contact: &[bool; LEGS], after: f64) -> [bool; LEGS] {
        let scheduled = gait.stance();
        for (i, touched) in self.touched.iter_mut().enumerate() {
            if scheduled[i] {
                *touched = false;
            } else if contact[i] && gait.swing_progress(i) > after {
                *touched = true;
            }
        }
        std::array::from_fn(|i| scheduled[i] || self.touched[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_swing_contact_supports_until_the_scheduled_stance() {
        let mut gait = Gait::trot();
        gait.start();
        let mut early = EarlyTouchdown::default();
        let swinging = |g: &Gait| (0..LEGS).find(|&i| !g.is_stance(i)).expect("a swing leg");
        let leg = swinging(&gait);
        let mut contact = [true; LEGS];
        contact[leg] = false;
        // Contact early in the swing is a scuff, not a landing.
        let mut scuff = contact;
        scuff[leg] = true;
        assert!(!early.support(&gait, &scuff, 0.5)[leg]);
        // Late in the swing it is a landing, and it stays one after the contact flickers.
        while gait.swing_progress(leg) <= 0.6 {
            gait.advance(0.005);
        }
        assert!(early.support(&gait, &scuff, 0.5)[leg]);
        assert!(early.support(&gait, &contact, 0.5)[leg]);
        assert!(!EarlyTouchdown::default().support(&gait, &scuff, 1.0)[leg]);
        // Through the scheduled stance and into the next swing the latch is gone.
        while !gait.is_stance(leg) {
            gait.advance(0.005);
        }
        assert!(early.support(&gait, &contact, 0.5)[leg]);
        while gait.is_stance(leg) {
            gait.advance(0.005);
        }
        assert!(!early.support(&gait, &contact, 0.5)[leg]);
    }

    #[test]
    fn trot_alternates_diagonal_pairs() {
        let mut gait = Gait::trot();
        assert_eq!(gait.stance(), [true; 4], "stands before start");
        gait.start();
        gait.advance(0.1);
        assert_eq!(gait.stance(), [true, false, false, true]);
        gait.advance(0.225);
        assert_eq!(gait.stance(), [false, true, true, false]);
        assert!((gait.swing_progress(0) - 0.1 / 0.225).abs() < 1e-9);
    }

    #[test]
    fn resume_takes_over_the_phase_and_walks() {
        let mut old = Gait::trot();
        old.start();
        old.advance(0.3);
        let mut new = Gait::trot();
        new.resume_at(old.leg_phase(0));
        assert!(new.running());
        assert_eq!(new.stance(), old.stance());
        assert!((new.leg_phase(3) - old.leg_phase(3)).abs() < 1e-12);
    }

    #[test]
    fn a_duty_change_reaches_each_leg_at_its_touch_down() {
        for (from, to) in [(0.5, 0.7), (0.5, 0.3), (0.6, 0.4), (0.4, 0.65)] {
            for k in 0..90 {
                let mut gait = Gait::new(0.45, from, [0.0, 0.5, 0.5, 0.0]).expect("gait");
                gait.start();
                gait.advance(k as f64 * 0.005);
                let (stance, progress) = (gait.stance(), gait.swing_progress(1));
                gait.set_timing(0.45, to).expect("timing");
                // Nothing moves at the change: no foot in the air is put into stance, and no
                // swing's progress (its spline target) jumps.
                assert_eq!(gait.stance(), stance, "{from} -> {to} at step {k}");
                assert_eq!(
                    gait.swing_progress(1),
                    progress,
                    "{from} -> {to} at step {k}"
                );
                // A swing under way keeps going forward, and ends in a touch-down (within
                // the cycle these 0.5 s hold).
                let mut landed = stance;
                for _ in 0..1000 {
                    let before: Vec<f64> = (0..LEGS).map(|i| gait.swing_progress(i)).collect();
                    let was_stance = gait.stance();
                    gait.advance(0.0005);
                    for i in 0..LEGS {
                        if !was_stance[i] && !gait.is_stance(i) {
                            assert!(gait.swing_progress(i) >= before[i], "leg {i}, step {k}");
                        }
                        landed[i] |= gait.is_stance(i);
                    }
                }
                assert_eq!(landed, [true; LEGS], "{from} -> {to} at step {k}");
                // After a cycle every leg runs on the new duty factor.
                (0..900).for_each(|_| gait.advance(0.0005));
                let stance_steps = (0..900)
                    .filter(|_| {
                        gait.advance(0.0005);
                        gait.is_stance(2)
                    })
                    .count();
                assert!(
                    (stance_steps as f64 / 900.0 - to).abs() < 0.01,
                    "{from} -> {to}: {stance_steps} of 900 in stance"
                );
                assert!((gait.stance_time(2) - to * 0.45).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn timing_change_keeps_phase_and_rejects_bad_values() {
        let mut gait = Gait::trot();
        gait.start();
        gait.advance(0.1);
        let before = gait.leg_phase(0);
        assert!(gait.set_timing(0.3, 0.6).is_ok());
        assert_eq!(gait.leg_phase(0), before);
        assert!(gait.set_timing(0.0, 0.5).is_err());
        let told = |e: Result<(), ControllerError>| e.err().map(|e| e.to_string());
        assert!(
            told(Gait::check_period(f64::INFINITY)).is_some_and(|e| e.contains("not a finite"))
        );
        assert!(told(Gait::check_duty(f64::NAN)).is_some_and(|e| e.contains("not a finite")));
        assert!(gait.set_timing(0.4, 1.0).is_err());
    }
}
