//! A reproduction over several seeds (`--seed 1,2,3`): each seed's runs are a single sample of
//! a chaotic walk, so a paper's figure is reported as its spread over the seeds, and a finding
//! as the number of seeds in which it holds.

use super::Finding;
use serde::Serialize;
use std::fmt::Write as _;

/// One headline number of a seed's reproduction, beside the paper's.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    pub name: String,
    /// NaN when the seed has no value (e.g. a recovery that never settled).
    pub ours: f64,
    pub paper: f64,
}

/// A figure over the seeds.
#[derive(Debug, Serialize)]
pub struct FigureSpread {
    pub name: String,
    /// In the order of [`Summary::seeds`]; NaN where a seed has no value (null in JSON).
    pub per_seed: Vec<f64>,
    pub mean: f64,
    /// Half-width of the mean's 95 % confidence interval (Student's t over the seeds that have
    /// a value); NaN with fewer than two.
    pub ci95: f64,
    pub min: f64,
    pub max: f64,
    pub paper: f64,
}

/// A finding over the seeds.
#[derive(Debug, Serialize)]
pub struct FindingCount {
    pub claim: String,
    pub holds_in: usize,
    pub of: usize,
}

#[derive(Debug, Serialize)]
pub struct Summary {
    pub paper: String,
    pub seeds: Vec<u64>,
    pub figures: Vec<FigureSpread>,
    pub findings: Vec<FindingCount>,
}

/// Combines the seeds' figures and findings, which every seed lists in the same order.
pub fn summarize(
    paper: &str,
    seeds: &[u64],
    figures: &[Vec<Figure>],
    findings: &[&[Finding]],
) -> Summary {
    let spreads = figures
        .first()
        .map(|first| {
            first
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let per_seed: Vec<f64> = figures
                        .iter()
                        .map(|s| s.get(i).map_or(f64::NAN, |f| f.ours))
                        .collect();
                    let SeedSpread {
                        mean,
                        ci95,
                        min,
                        max,
                    } = spread(&per_seed);
                    FigureSpread {
                        name: f.name.clone(),
                        per_seed,
                        mean,
                        ci95,
                        min,
                        max,
                        paper: f.paper,
                    }
                })
                .collect()
        })
        .unwrap_or_default();
    let counts = findings
        .first()
        .map(|first| {
            first
                .iter()
                .enumerate()
                .map(|(i, f)| FindingCount {
                    claim: f.claim.clone(),
                    holds_in: findings
                        .iter()
                        .filter(|s| s.get(i).is_some_and(|g| g.holds))
                        .count(),
                    of: findings.len(),
                })
                .collect()
        })
        .unwrap_or_default();
    Summary {
        paper: paper.to_string(),
        seeds: seeds.to_vec(),
        figures: spreads,
        findings: counts,
    }
}

/// A value over the seeds that have one.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SeedSpread {
    /// NaN when no seed has a value.
    pub mean: f64,
    /// Half-width of the mean's 95 % confidence interval (Student's t); NaN with fewer than
    /// two values.
    pub ci95: f64,
    pub min: f64,
    pub max: f64,
}

/// The spread of the finite `values` (a NaN is a seed without a value).
pub fn spread(values: &[f64]) -> SeedSpread {
    let known: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if known.is_empty() {
        return SeedSpread {
            mean: f64::NAN,
            ci95: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
        };
    }
    let mean = known.iter().sum::<f64>() / known.len() as f64;
    SeedSpread {
        mean,
        ci95: confidence_half_width(&known, mean),
        min: known.iter().copied().fold(f64::INFINITY, f64::min),
        max: known.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// Student's t, two-sided 95 %, for `df` degrees of freedom (the usual table to 30, then the
/// first term of its expansion about the normal's 1.96, within 0.003 of the table).
fn t95(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => TABLE[df - 1],
        _ => 1.96 + 2.372 / df as f64,
    }
}

/// Half-width of the 95 % confidence interval of the mean of `values`: how far the mean of
/// this many seeds can be from the figure's true mean over all seeds.
fn confidence_half_width(values: &[f64], mean: f64) -> f64 {
    let n = values.len();
    if n < 2 {
        return f64::NAN;
    }
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    t95(n - 1) * (variance / n as f64).sqrt()
}

/// Three significant digits or so, whatever the unit (percent, degrees, metres).
fn cell(v: f64) -> String {
    match v.abs() {
        a if !a.is_finite() => "–".into(),
        a if a >= 10.0 => format!("{v:.1}"),
        a if a >= 1.0 => format!("{v:.2}"),
        a if a >= 0.1 => format!("{v:.3}"),
        _ => format!("{v:.4}"),
    }
}

impl Summary {
    pub fn markdown(&self) -> String {
        let seeds: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
        let mut md = format!(
            "# {} over seeds {}\n\nEach seed's own tables are in `seed-<N>/`. A figure is the mean \
             over the seeds that have it, with the half-width of its 95 % confidence interval \
             (Student's t) and its range; \"–\": none (e.g. no recovery, or one seed).\n\n\
             | figure |{} mean | ± 95 % | min | max | paper |\n|---|{}---|---|---|---|---|\n",
            self.paper,
            seeds.join(", "),
            seeds
                .iter()
                .map(|s| format!(" seed {s} |"))
                .collect::<String>(),
            "---|".repeat(self.seeds.len()),
        );
        for f in &self.figures {
            let per: String = f
                .per_seed
                .iter()
                .map(|v| format!(" {} |", cell(*v)))
                .collect();
            let _ = writeln!(
                md,
                "| {} |{per} {} | {} | {} | {} | {} |",
                f.name,
                cell(f.mean),
                cell(f.ci95),
                cell(f.min),
                cell(f.max),
                cell(f.paper)
            );
        }
        md.push_str("\n## The paper's findings over the seeds\n\n");
        for f in &self.findings {
            let _ = writeln!(md, "- {}: holds in {} of {}", f.claim, f.holds_in, f.of);
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fig(name: &str, ours: f64) -> Figure {
        Figure {
            name: name.into(),
            ours,
            paper: 0.5,
        }
    }

    #[test]
    fn figures_spread_and_findings_count_over_the_seeds() {
        let figures = vec![
            vec![fig("a", 0.2), fig("b", f64::NAN)],
            vec![fig("a", 0.4), fig("b", 1.0)],
            vec![fig("a", 0.9), fig("b", 3.0)],
        ];
        let f1 = [Finding::new("x", true), Finding::new("y", false)];
        let f2 = [Finding::new("x", true), Finding::new("y", true)];
        let f3 = [Finding::new("x", false), Finding::new("y", false)];
        let s = summarize("paper-a", &[1, 2, 3], &figures, &[&f1, &f2, &f3]);
        let a = &s.figures[0];
        assert!((a.mean - 0.5).abs() < 1e-12 && a.min == 0.2 && a.max == 0.9);
        // Sample sd sqrt(0.13), t = 4.303 for 2 degrees of freedom.
        assert!(
            (a.ci95 - 4.303 * (0.13f64 / 3.0).sqrt()).abs() < 1e-12,
            "{}",
            a.ci95
        );
        // A seed without a value is left out of the mean, not counted as zero.
        let b = &s.figures[1];
        assert!((b.mean - 2.0).abs() < 1e-12 && b.min == 1.0 && b.per_seed[0].is_nan());
        assert!(
            (b.ci95 - 12.706 * (2.0f64 / 2.0).sqrt()).abs() < 1e-12,
            "{}",
            b.ci95
        );
        assert_eq!((s.findings[0].holds_in, s.findings[0].of), (2, 3));
        assert_eq!(s.findings[1].holds_in, 1);
        let md = s.markdown();
        assert!(
            md.contains("| a | 0.200 | 0.400 | 0.900 | 0.500 | 0.896 | 0.200 | 0.900 | 0.500 |"),
            "{md}"
        );
        assert!(md.contains("| b | – | 1.00 | 3.00 | 2.00 | 12.7 |"), "{md}");
        assert!(md.contains("- x: holds in 2 of 3"), "{md}");
    }
}
