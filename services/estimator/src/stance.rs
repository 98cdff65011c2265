//! Per-foot stance weight: the contact flag, ramped by the force reading so that touch-down
//! and lift-off (where feet slip and roll) count less, and zeroed when the gate rejected the
//! foot's velocity this tick.

use crate::config::LegConfig;

/// Weight in [0, 1] from the flag and the force reading (0: do not use the foot).
pub fn force_weight(flag: bool, force: f64, cfg: &LegConfig) -> f64 {
    if !flag {
        return 0.0;
    }
    ((force - cfg.force_min) / (cfg.force_full - cfg.force_min)).clamp(0.0, 1.0)
}
