//! Draws the height profile of every terrain scenario to `docs/terrain/<scenario>.svg`
//! (or to the directory given as the first argument) and prints the numbers quoted in
//! `docs/terrain.md` (height range, steepest slope on the robot's track).
//!
//! `cargo run -p sim_plant --example terrain_plots [OUT_DIR]`
//!
//! SVG, so the text is left to the viewer's fonts and no font file is needed here.

use std::error::Error;
use std::path::PathBuf;

use plotters::prelude::*;
use sim_plant::{Scenario, Terrain, TerrainConfig};

/// Seed of the plotted random scenarios (the docs show this seed).
const SEED: u64 = 1;
/// Lateral offset of the side profiles drawn for 2-D terrains, m.
const SIDE_Y: f64 = 0.3;

/// A shaded stretch of the course.
struct Band {
    x0: f64,
    x1: f64,
    colour: RGBColor,
    label: &'static str,
}

const GREY: RGBColor = RGBColor(200, 200, 200);
const GREEN: RGBColor = RGBColor(150, 210, 150);
const ORANGE: RGBColor = RGBColor(240, 170, 110);
const BLUE: RGBColor = RGBColor(150, 190, 240);

fn view(scenario: Scenario) -> ((f64, f64), Vec<Band>) {
    let band = |x0, x1, colour, label| Band {
        x0,
        x1,
        colour,
        label,
    };
    match scenario {
        Scenario::Flat => ((-1.0, 10.0), vec![]),
        Scenario::PaperARegions => (
            (-1.0, 25.0),
            vec![
                band(-1.0, 4.0, GREY, "region 1: flat"),
                band(4.0, 10.0, GREEN, "region 2: moderate"),
                band(10.0, 16.0, ORANGE, "region 3: high"),
                band(16.0, 22.0, BLUE, "region 4: mild"),
            ],
        ),
        Scenario::PaperBSlope => (
            (-1.0, 15.0),
            vec![
                band(2.0, 7.0, ORANGE, "0.4 rad"),
                band(7.0, 12.0, GREEN, "0.2 rad"),
            ],
        ),
        Scenario::PaperBRugged => (
            (-1.0, 52.0),
            vec![
                band(2.0, 6.0, GREEN, "structured 0.2 rad"),
                band(8.0, 48.0, ORANGE, "randomized, 1.6 m range"),
            ],
        ),
        Scenario::RandomRugged => ((-1.0, 20.0), vec![band(1.0, 3.0, GREY, "fade-in")]),
    }
}

/// Steepest slope angle (deg) on the track |y| <= SIDE_Y between x0 and x1.
fn max_slope_deg(t: &Terrain, x0: f64, x1: f64) -> f64 {
    let n = ((x1 - x0) / 0.01) as usize;
    let mut worst: f64 = 0.0;
    for i in 0..=n {
        for j in -3..=3 {
            let s = t.surface(x0 + 0.01 * i as f64, SIDE_Y * f64::from(j) / 3.0);
            worst = worst.max(s.gradient.norm().atan());
        }
    }
    worst.to_degrees()
}

fn draw(t: &Terrain, out: &PathBuf) -> Result<(), Box<dyn Error>> {
    let ((x0, x1), bands) = view(t.scenario());
    let n = 2000;
    let xs: Vec<f64> = (0..=n)
        .map(|i| x0 + (x1 - x0) * i as f64 / n as f64)
        .collect();
    let profile = |y: f64| -> Vec<(f64, f64)> { xs.iter().map(|&x| (x, t.height(x, y))).collect() };
    let centre = profile(0.0);
    let two_d = (0..200).any(|i| {
        let x = x0 + (x1 - x0) * f64::from(i) / 200.0;
        t.height(x, SIDE_Y) != t.height(x, 0.0)
    });
    let sides = if two_d {
        vec![(profile(SIDE_Y), BLUE), (profile(-SIDE_Y), RED)]
    } else {
        vec![]
    };
    let all = centre
        .iter()
        .chain(sides.iter().flat_map(|(p, _)| p.iter()));
    let (lo, hi) = all.fold((0.0_f64, 0.0_f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let pad = 0.1 * (hi - lo).max(0.5);
    let (y0, y1) = (lo - pad, hi + pad);

    let root = SVGBackend::new(out, (1400, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(15);
    builder
        .caption(
            match t.scenario() {
                Scenario::Flat | Scenario::PaperBSlope => {
                    format!("{}: height h(x, y), m", t.scenario())
                }
                s => format!("{s} (seed {SEED}): height h(x, y), m"),
            },
            ("sans-serif", 22),
        )
        .x_label_area_size(40)
        .y_label_area_size(60);
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
    chart.draw_series(
        bands
            .iter()
            .map(|b| Rectangle::new([(b.x0, y0), (b.x1, y1)], b.colour.mix(0.35).filled())),
    )?;
    chart
        .configure_mesh()
        .x_desc("x, m (course direction)")
        .y_desc("z, m")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for b in &bands {
        let at = (b.x0.max(x0) + 0.1, y1 - 0.04 * (y1 - y0));
        chart.draw_series(std::iter::once(Text::new(
            b.label,
            at,
            ("sans-serif", 15).into_font(),
        )))?;
    }
    for (p, colour) in &sides {
        chart.draw_series(LineSeries::new(p.iter().copied(), colour.stroke_width(1)))?;
    }
    chart.draw_series(LineSeries::new(centre, BLACK.stroke_width(2)))?;
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out_dir = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/terrain"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out_dir)?;
    println!(
        "| scenario | stretch | height min..max, m (y = 0) | steepest slope on |y| <= {SIDE_Y} m, deg |"
    );
    println!("|---|---|---|---|");
    for scenario in Scenario::ALL {
        let t = Terrain::new(&TerrainConfig::named(scenario, SEED))?;
        let out = out_dir.join(format!("{scenario}.svg"));
        draw(&t, &out)?;
        let ((x0, x1), bands) = view(scenario);
        let mut stretches = vec![(x0, x1, "whole plot")];
        // Bands are measured 0.25 m inside their ends, clear of the kink rounding that
        // blends into the neighbouring stretch.
        stretches.extend(bands.iter().map(|b| (b.x0 + 0.25, b.x1 - 0.25, b.label)));
        for (a, b, label) in stretches {
            let (lo, hi) = (0..=((b - a) / 0.01) as usize)
                .map(|i| t.height(a + 0.01 * i as f64, 0.0))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
                    (lo.min(h), hi.max(h))
                });
            println!(
                "| {scenario} | {label} [{a}, {b}] | {lo:.3}..{hi:.3} | {:.1} |",
                max_slope_deg(&t, a, b)
            );
        }
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
