//! One variant's figures over several seeds.

use super::judge::VariantResult;
use crate::reproduce::recovery::PushRecovery;
use crate::reproduce::seeds::{SeedSpread, spread};
use serde::Serialize;

/// One variant over the seeds. A seed on which it fell, or did not recover within the window,
/// has no recovery; the other figures count every seed.
#[derive(Debug, Serialize)]
pub struct VariantSpread {
    pub variant: String,
    /// Seeds on which it fell.
    pub falls: usize,
    pub final_x_m: SeedSpread,
    pub speed_m_s: SeedSpread,
    pub std_roll_deg: SeedSpread,
    pub std_pitch_deg: SeedSpread,
    pub std_yaw_deg: SeedSpread,
    pub std_y_momentum: SeedSpread,
    pub max_roll_deg: SeedSpread,
    pub max_pitch_deg: SeedSpread,
    /// The graph has a push: the recovery from it, over the seeds that recovered.
    pub recovery_s: Option<SeedSpread>,
    /// The first return into the band after the push, over the seeds that came back.
    pub first_return_s: Option<SeedSpread>,
    /// Seeds that recovered from the push.
    pub recovered: usize,
    /// QP failures over all the runs.
    pub qp_failures: u64,
}

/// One variant's results on every seed, as spreads.
pub fn over_seeds<'a>(
    variant: &str,
    runs: impl Iterator<Item = &'a VariantResult> + Clone,
) -> VariantSpread {
    let of = |f: fn(&VariantResult) -> f64| spread(&runs.clone().map(f).collect::<Vec<_>>());
    let push_times = |time: fn(&PushRecovery) -> Option<f64>| -> Vec<f64> {
        runs.clone()
            .filter_map(|r| r.push)
            .map(|p| time(&p).unwrap_or(f64::NAN))
            .collect()
    };
    let recoveries = push_times(|p| p.recovery_s);
    let first_returns = push_times(|p| p.first_return_s);
    VariantSpread {
        variant: variant.to_string(),
        falls: runs.clone().filter(|r| r.fell_at_s.is_some()).count(),
        final_x_m: of(|r| r.final_x_m),
        speed_m_s: of(|r| r.speed_m_s),
        std_roll_deg: of(|r| r.std_roll_deg),
        std_pitch_deg: of(|r| r.std_pitch_deg),
        std_yaw_deg: of(|r| r.std_yaw_deg),
        std_y_momentum: of(|r| r.std_y_momentum),
        max_roll_deg: of(|r| r.max_roll_deg),
        max_pitch_deg: of(|r| r.max_pitch_deg),
        recovery_s: (!recoveries.is_empty()).then(|| spread(&recoveries)),
        first_return_s: (!first_returns.is_empty()).then(|| spread(&first_returns)),
        recovered: recoveries.iter().filter(|t| t.is_finite()).count(),
        qp_failures: runs.map(|r| r.qp_failures).sum(),
    }
}
