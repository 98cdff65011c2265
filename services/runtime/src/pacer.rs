//! Realtime pacing on an absolute schedule: step k is due at `start + k * period` on
//! CLOCK_MONOTONIC, and the node sleeps with `clock_nanosleep(TIMER_ABSTIME)` until then. A
//! node that woke or finished late runs the steps it owes at once, so over a run it makes
//! `rate_hz` steps a second and a realtime plant's simulated time keeps up with the wall
//! clock; each such late step is a deadline miss. After a stall longer than
//! [`MAX_CATCH_UP`] periods the owed steps are dropped instead of run as a burst.
//!
//! Why not iceoryx2's WaitSet interval: 0.10's epoll reactor rounds every timeout up to a
//! whole millisecond, so each wait lasted at least 1 ms after the step's work. A 1 kHz node
//! stepped at about 750 Hz (500 Hz: about 450 Hz), realtime runs ran a quarter slower than the
//! wall clock, and the periods lost were not counted as deadline misses.

use crate::clock::monotonic_ns;

/// Periods a node may fall behind and still catch up.
pub(crate) const MAX_CATCH_UP: u64 = 10;

/// The schedule of one node's steps.
pub(crate) struct Pacer {
    period_ns: u64,
    /// When the next step is due, ns (CLOCK_MONOTONIC).
    next_ns: u64,
}

impl Pacer {
    /// A schedule whose steps are due at `k * period_ns + phase_ns` of CLOCK_MONOTONIC, the
    /// first of them the earliest not before `now_ns`. Every node's schedule is laid on the
    /// same clock's zero, so nodes whose periods are multiples of the plant's tick keep a
    /// fixed phase to each other, whenever each was started or restarted.
    pub(crate) fn aligned(period_ns: u64, phase_ns: u64, now_ns: u64) -> Self {
        let period_ns = period_ns.max(1);
        let phase_ns = phase_ns % period_ns;
        let slots = now_ns.saturating_sub(phase_ns).div_ceil(period_ns);
        Self {
            period_ns,
            next_ns: slots * period_ns + phase_ns,
        }
    }

    /// When the next step is due, ns.
    pub(crate) fn next_due_ns(&self) -> u64 {
        self.next_ns
    }

    /// Sleeps until the next step is due (not at all if it is overdue) and returns when it
    /// was due, with how many due times were dropped after a stall of more than
    /// [`MAX_CATCH_UP`] periods. Never allocates.
    pub(crate) fn wait(&mut self) -> (u64, u64) {
        let behind = monotonic_ns().saturating_sub(self.next_ns) / self.period_ns;
        let mut dropped = 0;
        if behind > MAX_CATCH_UP {
            dropped = behind;
            self.next_ns += behind * self.period_ns;
        }
        let due = self.next_ns;
        sleep_until(due);
        self.next_ns += self.period_ns;
        (due, dropped)
    }
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (at once if it has); a signal's
/// interruption sleeps again.
fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; with TIMER_ABSTIME the remainder is not written, so
        // it may be null.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each step is due exactly one period after the one before, whatever the wake-up
    /// latency, and the wait never returns before it is due.
    #[test]
    fn steps_are_due_on_an_absolute_schedule_and_never_early() {
        let period = 1_000_000;
        let mut pacer = Pacer::aligned(period, 0, monotonic_ns());
        let start = pacer.next_due_ns();
        for k in 0..50 {
            let (due, _) = pacer.wait();
            assert!(monotonic_ns() >= due, "woke before step {k} was due");
            assert_eq!((due - start) % period, 0, "step {k} off the schedule");
        }
        assert_eq!((pacer.next_ns - start) % period, 0);
    }

    /// A step that overran a few periods is followed by the steps it owes, at once and due
    /// one period apart; after a longer stall the owed steps are dropped and counted.
    #[test]
    fn a_late_node_catches_up_and_a_stalled_one_drops_the_steps_it_owes() {
        // Long enough that this machine's own wake-up latency is not a stall.
        let period = 5_000_000;
        let mut pacer = Pacer::aligned(period, 0, monotonic_ns());
        let start = pacer.next_due_ns();
        // Step 0 and four and a half periods of work: steps 0 to 4 are overdue.
        sleep_until(start + 9 * period / 2);
        for k in 0..=4 {
            let (due, dropped) = pacer.wait();
            assert_eq!((due, dropped), (start + k * period, 0), "step {k}");
        }
        // A stall of 20 periods: more than MAX_CATCH_UP are owed, so they are dropped.
        let stalled = monotonic_ns() + 20 * period;
        sleep_until(stalled);
        let (due, dropped) = pacer.wait();
        assert!(dropped > MAX_CATCH_UP, "dropped {dropped}");
        assert!(due <= monotonic_ns() && due + period > stalled);
        assert_eq!(pacer.next_ns, due + period);
    }

    /// The first step is the earliest slot of the node's phase not before now, and every
    /// later one is on the same phase.
    #[test]
    fn a_schedule_keeps_its_phase_on_the_clocks_zero() {
        let (period, phase) = (2_000_000, 500_000);
        let at = |now| Pacer::aligned(period, phase, now).next_due_ns();
        assert_eq!(at(0), phase);
        assert_eq!(at(phase), phase);
        assert_eq!(at(phase + 1), period + phase);
        assert_eq!(at(7 * period + phase - 1), 7 * period + phase);
        assert_eq!(at(7 * period + phase), 7 * period + phase);
        assert_eq!(at(7 * period + phase + 1), 8 * period + phase);
        // A phase of a period or more wraps into the period.
        assert_eq!(
            Pacer::aligned(period, period + phase, 0).next_due_ns(),
            phase
        );

        let mut pacer = Pacer::aligned(period, phase, monotonic_ns());
        for k in 0..20 {
            let (due, _) = pacer.wait();
            assert_eq!(due % period, phase, "step {k} off its phase");
        }
    }
}
