use super::*;

fn build(scenario: Scenario, seed: u64) -> Terrain {
    Terrain::new(&TerrainConfig::named(scenario, seed)).expect("default config is valid")
}

/// Largest slope angle (rad) on a grid over x in [x0, x1), |y| <= 0.3 m (the robot's track).
fn max_slope(t: &Terrain, x0: f64, x1: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let n = ((x1 - x0) / 0.01) as usize;
    for i in 0..n {
        for j in -3..=3 {
            let s = t.surface(x0 + 0.01 * i as f64, 0.1 * f64::from(j));
            worst = worst.max(s.gradient.norm().atan());
        }
    }
    worst
}

#[test]
fn normals_are_unit_and_match_the_height_gradient_in_every_scenario() {
    let e = 1e-6;
    for scenario in Scenario::ALL {
        let t = build(scenario, 5);
        for i in 0..3000 {
            let x = -2.0 + 0.0173 * f64::from(i);
            let y = -1.0 + 0.0007 * f64::from(i);
            let n = t.normal(x, y);
            assert!((n.norm() - 1.0).abs() < 1e-12);
            let gx = (t.height(x + e, y) - t.height(x - e, y)) / (2.0 * e);
            let gy = (t.height(x, y + e) - t.height(x, y - e)) / (2.0 * e);
            let expect = Vector3::new(-gx, -gy, 1.0).normalize();
            assert!(
                (n - expect).norm() < 1e-6,
                "{scenario} at ({x}, {y}): {n:?} vs {expect:?}"
            );
        }
    }
}

#[test]
fn heights_are_continuous_and_normals_do_not_jump() {
    // 1 mm apart the height may differ by at most the slope times 1 mm, and the normal
    // turns by about a degree at most (the sharpest kink, 0.42 over 5 cm, turns it by at
    // most 1.5 * 0.42 / 0.05 rad/m): kinks are rounded.
    for scenario in Scenario::ALL {
        let t = build(scenario, 1);
        let mut prev = t.surface(-1.0, 0.0);
        for i in 1..70_000 {
            let s = t.surface(-1.0 + 1e-3 * f64::from(i), 0.0);
            assert!((s.height - prev.height).abs() < 1e-3, "{scenario} step {i}");
            assert!(s.normal.angle(&prev.normal) < 0.015, "{scenario} step {i}");
            prev = s;
        }
    }
}

#[test]
fn every_scenario_starts_flat_at_the_origin() {
    for scenario in Scenario::ALL {
        let t = build(scenario, 9);
        for i in 0..100 {
            let x = -0.5 + 0.01 * f64::from(i);
            for y in [-0.3, 0.0, 0.3] {
                assert_eq!(t.height(x, y), 0.0, "{scenario} at x={x}");
                assert_eq!(t.normal(x, y), Vector3::z(), "{scenario} at x={x}");
            }
        }
    }
}

#[test]
fn paper_b_slope_has_the_papers_angles_and_continuous_heights() {
    let t = build(Scenario::PaperBSlope, 0);
    let (a1, a2) = (0.4_f64.tan(), 0.2_f64.tan());
    assert!((t.height(4.5, 0.0) - 2.5 * a1).abs() < 1e-12);
    assert!((t.height(9.5, 0.3) - (5.0 * a1 + 2.5 * a2)).abs() < 1e-12);
    assert!((t.height(20.0, -1.0) - (5.0 * a1 + 5.0 * a2)).abs() < 1e-12);
    assert!((t.surface(4.5, 0.0).gradient.x - a1).abs() < 1e-12);
    assert!((t.surface(9.5, 0.0).gradient.x - a2).abs() < 1e-12);
    assert!((t.normal(4.5, 0.0).angle(&Vector3::z()) - 0.4).abs() < 1e-12);
    assert_eq!(t.region(4.5, 0.0), 0);
    assert!((t.friction() - 0.8).abs() < 1e-15);
}

#[test]
fn paper_a_regions_are_labelled_and_ordered_by_steepness() {
    let t = build(Scenario::PaperARegions, 0);
    assert_eq!(t.region(-3.0, 0.0), 1);
    assert_eq!(t.region(3.99, 0.0), 1);
    assert_eq!(t.region(4.0, 0.0), 2);
    assert_eq!(t.region(12.0, 5.0), 3);
    assert_eq!(t.region(16.0, 0.0), 4);
    assert_eq!(t.region(21.99, 0.0), 4);
    // Past region 4's ramp: the run-out after the course, no region.
    assert_eq!(t.region(22.0, 0.0), 0);
    assert_eq!(t.region(100.0, 0.0), 0);
    // Flat up to where the rounding of the first ramp begins.
    for x in [-5.0, 0.0, 2.0, 3.8] {
        assert_eq!(t.height(x, 0.2), 0.0);
    }
    let s2 = max_slope(&t, 4.0, 10.0);
    let s3 = max_slope(&t, 10.0, 16.0);
    let s4 = max_slope(&t, 16.5, 22.0);
    assert!(s3 > s2 && s2 > s4, "{s2} {s3} {s4}");
    // Walkable by a trotting A1 (documented bounds).
    assert!(s2 < 12f64.to_radians() && s3 < 20f64.to_radians() && s4 < 6f64.to_radians());
}

#[test]
fn paper_b_rugged_section_spans_exactly_the_stated_height_range_and_stays_walkable() {
    use super::scenarios::{RUGGED_END, RUGGED_RANGE, RUGGED_START};
    let mut previous = None;
    for seed in 0..20 {
        // Roughness off: the range is a property of the profile.
        let cfg = TerrainConfig {
            roughness: Some(0.0),
            ..TerrainConfig::named(Scenario::PaperBRugged, seed)
        };
        let t = Terrain::new(&cfg).expect("valid");
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..=40_000 {
            let h = t.height(RUGGED_START - 1.0 + 1e-3 * f64::from(i) * 1.05, 0.0);
            lo = lo.min(h);
            hi = hi.max(h);
        }
        let platform = 4.0 * 0.2_f64.tan();
        assert!((t.height(7.0, 0.0) - platform).abs() < 1e-12);
        // The section starts at platform height (a knot), so from the platform on the range
        // is the section's own: 1.6 m.
        assert!(
            (hi - lo - RUGGED_RANGE).abs() < 1e-4,
            "seed {seed}: {}",
            hi - lo
        );
        assert!(max_slope(&t, 0.0, RUGGED_END + 2.0) < 0.24, "seed {seed}");
        let h = t.height(30.0, 0.0);
        assert_ne!(Some(h), previous, "seeds must differ");
        previous = Some(h);
    }
    let with_rough = build(Scenario::PaperBRugged, 3);
    assert!(max_slope(&with_rough, 0.0, RUGGED_END + 2.0) < 0.30);
    assert_eq!(with_rough.height(5.0, 0.0), with_rough.height(5.0, 1.0));
    assert_ne!(with_rough.height(30.0, 0.0), with_rough.height(30.0, 1.0));
}

#[test]
fn random_rugged_is_seeded_bounded_and_deterministic() {
    let a = build(Scenario::RandomRugged, 11);
    let b = build(Scenario::RandomRugged, 11);
    let c = build(Scenario::RandomRugged, 12);
    assert_eq!(a, b);
    let mut differs = false;
    for i in 0..2000 {
        let (x, y) = (3.0 + 0.01 * f64::from(i), 0.37);
        let h = a.height(x, y);
        assert!(h.abs() <= 0.05 + 1e-12);
        assert_eq!(h, b.height(x, y));
        differs |= h != c.height(x, y);
    }
    assert!(differs);
    let cfg = TerrainConfig {
        roughness: Some(0.1),
        ..TerrainConfig::named(Scenario::RandomRugged, 11)
    };
    let big = Terrain::new(&cfg).expect("valid");
    assert!((big.height(5.0, 0.2) - 2.0 * a.height(5.0, 0.2)).abs() < 1e-12);
}

#[test]
fn config_errors_name_the_field() {
    let err = TerrainConfig::from_name("moon", 0).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("terrain.scenario") && msg.contains("`moon`"),
        "{msg}"
    );
    assert_eq!(
        TerrainConfig::from_name("paper-b-slope", 0).map(|c| c.scenario),
        Ok(Scenario::PaperBSlope)
    );

    let cfg = TerrainConfig {
        roughness: Some(0.1),
        ..TerrainConfig::named(Scenario::PaperBSlope, 0)
    };
    let msg = Terrain::new(&cfg).unwrap_err().to_string();
    assert!(
        msg.contains("terrain.roughness") && msg.contains("paper-b-slope"),
        "{msg}"
    );

    let cfg = TerrainConfig {
        friction: Some(-1.0),
        ..TerrainConfig::default()
    };
    assert!(
        Terrain::new(&cfg)
            .unwrap_err()
            .to_string()
            .contains("terrain.friction")
    );

    let cfg = TerrainConfig {
        kink_width: Some(2.0),
        ..TerrainConfig::named(Scenario::PaperBRugged, 0)
    };
    assert!(
        Terrain::new(&cfg)
            .unwrap_err()
            .to_string()
            .contains("terrain.kink_width")
    );
}

#[test]
fn every_course_ends_on_walkable_ground_past_its_features() {
    for scenario in Scenario::ALL {
        let Some(end) = scenario.course_end_x() else {
            continue;
        };
        let terrain = Terrain::new(&TerrainConfig::named(scenario, 1)).expect("terrain");
        // Past the last region boundary and the structured slopes.
        assert!(end > terrain.region_bounds().last().copied().unwrap_or(0.0));
        // The trunk's footprint around the end is at most mildly inclined (paper A's
        // region 4 keeps its light roughness; paper B's tops are level).
        let bound = match scenario {
            Scenario::PaperARegions => 5f64.to_radians().cos(),
            _ => 0.999,
        };
        for i in -25..=25 {
            let x = end + 0.02 * f64::from(i);
            for y in [-0.15, 0.0, 0.15] {
                let nz = terrain.normal(x, y).z;
                assert!(nz > bound, "{scenario}: normal z {nz} at ({x}, {y})");
            }
        }
    }
    assert_eq!(Scenario::Flat.course_end_x(), None);
}
