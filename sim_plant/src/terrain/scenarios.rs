//! Geometry of each named scenario. The numbers here are the ones `docs/terrain.md` states;
//! change both together.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::{Scenario, TerrainConfig};
use super::profile::Profile;
use super::rough::{EnvelopeStep, RoughLayer};
use crate::error::ConfigError;

/// What a scenario is made of: a profile along x, an optional 2-D roughness layer, and the
/// x-boundaries of its regions (empty: the scenario has no regions, label 0).
pub(crate) struct Parts {
    pub profile: Profile,
    pub rough: Option<RoughLayer>,
    pub region_bounds: &'static [f64],
}

/// Random streams of a scenario's seed, kept apart so that changing one random part (e.g.
/// the knot count) does not reshuffle another.
const STREAM_KNOTS: u64 = 1;
const STREAM_WAVES: u64 = 2;

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

pub(crate) fn build(cfg: &TerrainConfig) -> Result<Parts, ConfigError> {
    Ok(match cfg.scenario {
        Scenario::Flat => Parts {
            profile: Profile::default(),
            rough: None,
            region_bounds: &[],
        },
        Scenario::PaperARegions => paper_a(cfg.seed),
        Scenario::PaperBSlope => paper_b_slope(cfg.kink_width()),
        Scenario::PaperBRugged => paper_b_rugged(cfg.seed, cfg.kink_width(), cfg.roughness())?,
        Scenario::RandomRugged => random_rugged(cfg.seed, cfg.roughness()),
    })
}

// ---------------------------------------------------------------------------------------
// paper-a-regions

/// Region boundaries along x, m: region 1 is x < 4, 2 is [4, 10), 3 is [10, 16), 4 is
/// [16, 22). 22 m is where region 4's ramp comes down; past it the ground keeps region 4's
/// light roughness but not its slope, and is no region (label 0), so that each region's
/// figures are over its own ground, not the run-out after the course.
pub(crate) const PAPER_A_BOUNDS: [f64; 4] = [4.0, 10.0, 16.0, 22.0];
/// Ramp angles of regions 2, 3, 4, rad (6, 10 and 3 degrees).
pub(crate) const PAPER_A_RAMP_DEG: [f64; 3] = [6.0, 10.0, 3.0];
/// Rounding of every ramp kink (crests, troughs, region joints), m.
pub(crate) const PAPER_A_ROUNDING: f64 = 0.4;
/// Roughness bound of regions 1..=4, m.
pub(crate) const PAPER_A_ROUGHNESS: [f64; 4] = [0.0, 0.03, 0.05, 0.015];
/// Roughness wavelengths, m.
const PAPER_A_LAMBDA: (f64, f64) = (1.0, 3.0);
/// Width of the roughness blend at region changes, m.
const PAPER_A_BLEND: f64 = 1.0;

fn paper_a(seed: u64) -> Parts {
    let [g2, g3, g4] = PAPER_A_RAMP_DEG.map(|d: f64| d.to_radians().tan());
    // Region 2: two up-down ramps of 1.5 m each way; region 3: the same at 10 degrees;
    // region 4: one 3 m up, 3 m down. Every region starts and ends at h = 0, then flat.
    let segments = [
        (4.0, g2),
        (5.5, -g2),
        (7.0, g2),
        (8.5, -g2),
        (10.0, g3),
        (11.5, -g3),
        (13.0, g3),
        (14.5, -g3),
        (16.0, g4),
        (19.0, -g4),
        (PAPER_A_BOUNDS[3], 0.0),
    ];
    let profile = Profile::from_segments(&segments, PAPER_A_ROUNDING);
    let [_, r2, r3, r4] = PAPER_A_ROUGHNESS;
    // The first blend sits inside region 2 so region 1 stays exactly flat.
    let envelope = vec![
        EnvelopeStep {
            x: PAPER_A_BOUNDS[0] + 0.5 * PAPER_A_BLEND,
            delta: r2,
            width: PAPER_A_BLEND,
        },
        EnvelopeStep {
            x: PAPER_A_BOUNDS[1],
            delta: r3 - r2,
            width: PAPER_A_BLEND,
        },
        EnvelopeStep {
            x: PAPER_A_BOUNDS[2],
            delta: r4 - r3,
            width: PAPER_A_BLEND,
        },
    ];
    let rough = RoughLayer::new(
        &mut rng(seed, STREAM_WAVES),
        PAPER_A_LAMBDA.0,
        PAPER_A_LAMBDA.1,
        envelope,
    );
    Parts {
        profile,
        rough: Some(rough),
        region_bounds: &PAPER_A_BOUNDS,
    }
}

// ---------------------------------------------------------------------------------------
// paper-b-slope

/// (start x in m, slope angle in rad) of paper B's slope course; flat before and after.
pub(crate) const PAPER_B_SLOPE: [(f64, f64); 3] = [(2.0, 0.4), (7.0, 0.2), (12.0, 0.0)];

fn paper_b_slope(kink_width: f64) -> Parts {
    let segments = PAPER_B_SLOPE.map(|(x, a)| (x, a.tan()));
    Parts {
        profile: Profile::from_segments(&segments, kink_width),
        rough: None,
        region_bounds: &[],
    }
}

// ---------------------------------------------------------------------------------------
// paper-b-rugged

/// Structured part: flat to 2 m, 0.2 rad up to 6 m, a level platform to 8 m.
pub(crate) const RUGGED_SLOPE: [(f64, f64); 2] = [(2.0, 0.2), (6.0, 0.0)];
/// Randomized section: from 8 m to 48 m, straight ramps between knots every 4 m.
pub(crate) const RUGGED_START: f64 = 8.0;
pub(crate) const RUGGED_SPACING: f64 = 4.0;
pub(crate) const RUGGED_INTERVALS: usize = 10;
pub(crate) const RUGGED_END: f64 = RUGGED_START + RUGGED_SPACING * RUGGED_INTERVALS as f64;
/// Max minus min height of the randomized section's profile, m (paper B: "up to 1.6 m").
pub(crate) const RUGGED_RANGE: f64 = 1.6;
/// Largest height change between neighbouring knots, m: 0.8 m over 4 m keeps every ramp at
/// or below atan(0.2) = 11.3 degrees before rounding.
pub(crate) const RUGGED_MAX_STEP: f64 = 0.8;
/// Rounding of the knots' kinks, m; wide, so crests and troughs are gentle.
pub(crate) const RUGGED_ROUNDING: f64 = 1.5;
/// Fine roughness wavelengths, m.
const RUGGED_LAMBDA: (f64, f64) = (0.8, 2.5);
/// Seeded draws tried before giving up on a seed (acceptance is about one in two).
const RUGGED_TRIES: usize = 10_000;

/// Height steps between consecutive knots: a random walk with uniform steps, scaled so its
/// range is `RUGGED_RANGE`, redrawn until no step exceeds `RUGGED_MAX_STEP`.
fn rugged_steps(rng: &mut ChaCha8Rng) -> Option<[f64; RUGGED_INTERVALS]> {
    for _ in 0..RUGGED_TRIES {
        let mut steps = [0.0; RUGGED_INTERVALS];
        let (mut k, mut lo, mut hi) = (0.0_f64, 0.0_f64, 0.0_f64);
        for s in &mut steps {
            *s = rng.random_range(-1.0..=1.0);
            k += *s;
            lo = lo.min(k);
            hi = hi.max(k);
        }
        let range = hi - lo;
        if range <= 0.0 {
            continue;
        }
        let scale = RUGGED_RANGE / range;
        if steps.iter().all(|s| (s * scale).abs() <= RUGGED_MAX_STEP) {
            return Some(steps.map(|s| s * scale));
        }
    }
    None
}

fn paper_b_rugged(seed: u64, kink_width: f64, roughness: f64) -> Result<Parts, ConfigError> {
    let mut profile = Profile::from_segments(&RUGGED_SLOPE.map(|(x, a)| (x, a.tan())), kink_width);

    let steps = rugged_steps(&mut rng(seed, STREAM_KNOTS)).ok_or_else(|| ConfigError::Invalid {
        field: "terrain.seed".to_owned(),
        reason: format!("no admissible rugged section found for seed {seed}"),
    })?;
    let mut segments = [(0.0, 0.0); RUGGED_INTERVALS + 1];
    for (i, s) in steps.iter().enumerate() {
        segments[i] = (RUGGED_START + RUGGED_SPACING * i as f64, s / RUGGED_SPACING);
    }
    segments[RUGGED_INTERVALS] = (RUGGED_END, 0.0);
    let mut section = Profile::from_segments(&segments, RUGGED_ROUNDING);
    // Rounding lowers crests and lifts troughs a little; rescale so the stated range holds
    // for the profile actually walked on (sampled at 1 cm, done once at build time).
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = ((RUGGED_END - RUGGED_START + 2.0 * RUGGED_ROUNDING) / 0.01).ceil() as usize;
    for i in 0..=n {
        let h = section
            .eval(RUGGED_START - RUGGED_ROUNDING + 0.01 * i as f64)
            .0;
        lo = lo.min(h);
        hi = hi.max(h);
    }
    section.scale(RUGGED_RANGE / (hi - lo));
    profile.extend(&section);

    let envelope = vec![
        EnvelopeStep {
            x: RUGGED_START + 0.5,
            delta: roughness,
            width: 1.0,
        },
        EnvelopeStep {
            x: RUGGED_END - 0.5,
            delta: -roughness,
            width: 1.0,
        },
    ];
    let rough = (roughness > 0.0).then(|| {
        RoughLayer::new(
            &mut rng(seed, STREAM_WAVES),
            RUGGED_LAMBDA.0,
            RUGGED_LAMBDA.1,
            envelope,
        )
    });
    Ok(Parts {
        profile,
        rough,
        region_bounds: &[],
    })
}

// ---------------------------------------------------------------------------------------
// random-rugged

/// Roughness wavelengths, m.
const RANDOM_LAMBDA: (f64, f64) = (0.5, 2.0);
/// The roughness fades in between x = 1 m and x = 3 m, so the robot stands on flat ground.
const RANDOM_FADE: (f64, f64) = (2.0, 2.0);

fn random_rugged(seed: u64, roughness: f64) -> Parts {
    let envelope = vec![EnvelopeStep {
        x: RANDOM_FADE.0,
        delta: roughness,
        width: RANDOM_FADE.1,
    }];
    let rough = (roughness > 0.0).then(|| {
        RoughLayer::new(
            &mut rng(seed, STREAM_WAVES),
            RANDOM_LAMBDA.0,
            RANDOM_LAMBDA.1,
            envelope,
        )
    });
    Parts {
        profile: Profile::default(),
        rough,
        region_bounds: &[],
    }
}
