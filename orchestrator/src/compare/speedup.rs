//! How much sooner the first variant recovers from the push than each other one: paper B's
//! figure (SI 33 % faster than SP), per seed (t_other - t_first) / t_other, and over the seeds
//! the mean of those, so that each push phase counts once whatever its recovery times.

use super::judge::VariantResult;
use crate::reproduce::seeds::{SeedSpread, spread};
use crate::reproduce::stats::improvement;
use serde::Serialize;

/// The first variant's recovery speed-up over one other.
#[derive(Debug, Serialize)]
pub struct RecoverySpeedup {
    pub variant: String,
    pub over: String,
    /// Per cent, over the seeds on which both recovered (one seed: its value, no interval).
    pub percent: SeedSpread,
    /// Seeds on which both recovered.
    pub seeds: usize,
    /// Seeds on which the other variant's roll error never left the band (a recovery of 0 s):
    /// no speed-up over it exists, and they are left out of `percent`, but said.
    pub other_never_left: usize,
}

/// Each seed's results in the order of the variants; none without a push or a second variant.
pub fn recovery_speedups<'a>(
    seeds: impl Iterator<Item = &'a [VariantResult]> + Clone,
) -> Vec<RecoverySpeedup> {
    let recovery = |r: &VariantResult| r.push.and_then(|p| p.recovery_s);
    let Some(first) = seeds.clone().next() else {
        return Vec::new();
    };
    if first.iter().all(|r| r.push.is_none()) {
        return Vec::new();
    }
    (1..first.len())
        .map(|other| {
            let per_seed: Vec<f64> = seeds
                .clone()
                .map(
                    |results| match (recovery(&results[0]), recovery(&results[other])) {
                        (Some(ours), Some(theirs)) if theirs > 0.0 => {
                            100.0 * improvement(theirs, ours)
                        }
                        _ => f64::NAN,
                    },
                )
                .collect();
            let other_never_left = seeds
                .clone()
                .filter(|results| {
                    recovery(&results[0]).is_some() && recovery(&results[other]) == Some(0.0)
                })
                .count();
            RecoverySpeedup {
                variant: first[0].variant.clone(),
                over: first[other].variant.clone(),
                seeds: per_seed.iter().filter(|v| v.is_finite()).count(),
                percent: spread(&per_seed),
                other_never_left,
            }
        })
        .collect()
}

/// One line for a table: `recovery speed-up of A: over B 12.3 % (...), over C ...`.
pub fn line(speedups: &[RecoverySpeedup], of_seeds: usize) -> Option<String> {
    let first = speedups.first()?;
    let parts: Vec<String> = speedups
        .iter()
        .map(|s| {
            let value = if s.seeds == 0 && s.other_never_left > 0 {
                format!(
                    "– ({} never left the band on {} of {of_seeds} seeds, and no other seed had both recover)",
                    s.over, s.other_never_left
                )
            } else if s.seeds == 0 {
                "– (no seed on which both recovered)".to_string()
            } else if of_seeds == 1 {
                format!("{:.1} %", s.percent.mean)
            } else if s.seeds == 1 {
                format!("{:.1} % (1 of {of_seeds} seeds)", s.percent.mean)
            } else {
                format!(
                    "{:.1} ± {:.1} % ({} of {of_seeds} seeds)",
                    s.percent.mean, s.percent.ci95, s.seeds
                )
            };
            let never_left = if s.seeds > 0 && s.other_never_left > 0 {
                format!(
                    "; {} never left the band on {} more, left out",
                    s.over, s.other_never_left
                )
            } else {
                String::new()
            };
            format!("over {} {value}{never_left}", s.over)
        })
        .collect();
    let how = if of_seeds == 1 {
        "(t_other - t) / t_other"
    } else {
        "the mean of each seed's (t_other - t) / t_other, where both recovered"
    };
    Some(format!(
        "recovery speed-up of {}, {how}: {}\n",
        first.variant,
        parts.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::judge::test_result;
    use crate::reproduce::recovery::PushRecovery;

    fn result(variant: &str, recovery_s: Option<f64>) -> VariantResult {
        test_result(
            variant,
            Some(PushRecovery {
                push_at_s: 12.0,
                recovery_s,
                recovery_raw_s: None,
                first_return_s: None,
                rocking_before_push_rad: 0.0,
                window_observed: true,
                settled_roll_error_rad: 0.0,
            }),
        )
    }

    /// A baseline that never left the band has no speed-up over it: such a seed is left out of
    /// the mean and said, not dropped as if one had not recovered (its (0 - t) / 0 was -inf).
    #[test]
    fn a_baseline_that_never_left_the_band_is_counted_and_said() {
        let seeds = [
            vec![result("a", Some(0.5)), result("b", Some(0.0))],
            vec![result("a", Some(1.0)), result("b", Some(2.0))],
        ];
        let s = recovery_speedups(seeds.iter().map(Vec::as_slice));
        assert_eq!((s[0].seeds, s[0].other_never_left), (1, 1));
        assert!(
            (s[0].percent.mean - 50.0).abs() < 1e-12,
            "{:?}",
            s[0].percent
        );
        let text = line(&s, 2).expect("a line");
        assert!(
            text.contains("b never left the band on 1 more, left out"),
            "{text}"
        );
        let only = [vec![result("a", Some(0.5)), result("b", Some(0.0))]];
        let text = line(&recovery_speedups(only.iter().map(Vec::as_slice)), 1).expect("a line");
        assert!(
            text.contains("b never left the band on 1 of 1 seeds"),
            "{text}"
        );
    }

    #[test]
    fn the_mean_is_over_the_seeds_on_which_both_recovered() {
        let seeds = [
            vec![
                result("a", Some(1.0)),
                result("b", Some(2.0)),
                result("c", Some(1.0)),
            ],
            vec![
                result("a", Some(1.5)),
                result("b", Some(2.0)),
                result("c", None),
            ],
            vec![
                result("a", None),
                result("b", Some(1.0)),
                result("c", Some(1.0)),
            ],
        ];
        let s = recovery_speedups(seeds.iter().map(Vec::as_slice));
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].variant.as_str(), s[0].over.as_str()), ("a", "b"));
        // Seeds 1 and 2: 50 % and 25 %; seed 3 has no recovery of a.
        assert_eq!(s[0].seeds, 2);
        assert!(
            (s[0].percent.mean - 37.5).abs() < 1e-12,
            "{:?}",
            s[0].percent
        );
        // Over c only seed 1 counts, where both took 1 s.
        assert_eq!((s[1].over.as_str(), s[1].seeds), ("c", 1));
        assert!(s[1].percent.mean.abs() < 1e-12);
        let text = line(&s, 3).expect("a line");
        assert!(text.contains("over b 37.5 ±"), "{text}");
        assert!(text.contains("(2 of 3 seeds)"), "{text}");
        assert!(text.contains("over c 0.0 % (1 of 3 seeds)"), "{text}");
    }

    #[test]
    fn nothing_without_a_push() {
        let mut a = result("a", None);
        let mut b = result("b", None);
        a.push = None;
        b.push = None;
        let seeds = [vec![a, b]];
        assert!(recovery_speedups(seeds.iter().map(Vec::as_slice)).is_empty());
        assert!(line(&[], 1).is_none());
    }
}
