//! Counters of what the filter refused.

/// Rejected inputs and gated updates since the start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Sensor samples with a non-finite field, dropped whole.
    pub rejected_samples: u64,
    /// Foot velocity updates refused by the chi-square gate (slipping feet).
    pub gated_leg_updates: u64,
    /// GPS fixes refused by the chi-square gate (glitches).
    pub gated_gps_updates: u64,
    /// GPS fixes accepted despite the gate after too many rejections in a row.
    pub forced_gps_updates: u64,
    /// GPS fixes applied.
    pub gps_updates: u64,
    /// Foot velocity updates applied despite the gate after every stance foot had been gated
    /// for `leg.max_gated_s`.
    pub forced_leg_updates: u64,
    /// Samples before alignment whose specific force was not gravity (free fall, impacts).
    pub samples_awaiting_rest: u64,
    /// Level-ground tilt updates applied (`init.level_ground`).
    pub level_ground_updates: u64,
    /// Start windows in which the feet's plane disagreed with the accelerometer by more than
    /// `init.level_max_mismatch`, or the four feet were down for less than half of it, so
    /// the level-ground measurement was not used.
    pub level_ground_refused: u64,
    /// Set when the filter resumed from `init.resume`: how long before the first sample that
    /// state was taken, ns.
    pub resumed_after_ns: Option<u64>,
}

impl Stats {
    /// All gated updates (the `Estimate::gated_updates` field).
    pub fn gated_updates(&self) -> u64 {
        self.gated_leg_updates + self.gated_gps_updates
    }
}
