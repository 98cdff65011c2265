//! What a walking controller fixes at its first tick (a fresh start or a take-over), and the
//! clock of its ticks.

use nalgebra::{Matrix3, Vector3};
use shared_types::LEGS;

/// Longest time step one tick integrates, s: after a longer gap (a stalled input) the gait
/// and the ramps go on from where they were instead of jumping.
const MAX_TICK_STEP_S: f64 = 0.02;

/// References fixed at the first tick.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Anchor {
    /// When the controller started, s (a take-over's: a stand phase earlier, so it walks at
    /// once).
    pub t_start: f64,
    /// The last tick's time, s.
    pub t_last: f64,
    /// Desired height, m: vmc's and sawbc's base above the ground under it, zmp's COM along
    /// the support plane's normal.
    pub height: f64,
    /// Nominal (standing) foot positions in the base frame.
    pub nominal_foot: [Vector3<f64>; LEGS],
    /// Composite inertia about the COM, base axes.
    pub inertia: Matrix3<f64>,
}

impl Anchor {
    /// The time step of the tick at `t`, s, which becomes the last tick.
    pub fn advance(&mut self, t: f64) -> f64 {
        let dt = (t - self.t_last).clamp(0.0, MAX_TICK_STEP_S);
        self.t_last = t;
        dt
    }

    /// Whether the stand phase of `stand_time` s is over at `t`.
    pub fn stood(&self, t: f64, stand_time: f64) -> bool {
        t - self.t_start >= stand_time
    }
}
