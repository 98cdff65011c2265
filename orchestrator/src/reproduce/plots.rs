//! Line plots of a reproduction, as SVG (text is left to the viewer's fonts, so no font file
//! is needed here).

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

/// One line of a plot.
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

impl Line {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
        }
    }
}

/// One panel: a title, axis labels, its lines and x bands to shade (start, end, label).
#[derive(Default)]
pub struct Panel<'a> {
    pub title: String,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub lines: Vec<Line>,
    pub bands: &'a [(f64, f64, String)],
    /// Horizontal reference lines (e.g. a tolerance band's edges), grey, at these y values.
    pub y_rules: &'a [f64],
    /// Vertical marks (x, index of the line whose colour they take), e.g. each line's
    /// settling time.
    pub x_marks: Vec<(f64, usize)>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const BAND_COLORS: [RGBColor; 2] = [RGBColor(235, 235, 235), RGBColor(250, 250, 250)];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// An axis tick as plotters writes it, but a tick that rounds to zero from below reads 0,
/// not -0.0 (adding 0.0 turns -0.0 into 0.0).
fn tick_label(value: &f64) -> String {
    let label =
        <plotters::coord::types::RangedCoordf64 as plotters::coord::ranged1d::ValueFormatter<
            f64,
        >>::format(&(value + 0.0));
    match label.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => label,
    }
}

/// Writes the panels stacked vertically into one SVG file.
pub fn write_svg(path: &Path, panels: &[Panel<'_>]) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("plot {}: {e}", path.display());
    let height = 320 * panels.len() as u32;
    let root = SVGBackend::new(path, (960, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        let all = || panel.lines.iter().flat_map(|l| l.points.iter());
        let (x0, x1) = range(all().map(|p| p.0));
        let (y0, y1) = range(all().map(|p| p.1).chain(panel.y_rules.iter().copied()));
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label)
            .y_desc(panel.y_label)
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, (b0, b1, label)) in panel.bands.iter().enumerate() {
            let color = BAND_COLORS[i % BAND_COLORS.len()];
            let rect = Rectangle::new([(b0.max(x0), y0), (b1.min(x1), y1)], color.filled());
            chart
                .draw_series(std::iter::once(rect))
                .map_err(|e| err(&e))?;
            let text = Text::new(label.clone(), (b0.max(x0), y1), ("sans-serif", 13));
            chart
                .draw_series(std::iter::once(text))
                .map_err(|e| err(&e))?;
        }
        for &y in panel.y_rules {
            let rule = PathElement::new(vec![(x0, y), (x1, y)], RGBColor(120, 120, 120));
            chart
                .draw_series(std::iter::once(rule))
                .map_err(|e| err(&e))?;
        }
        for &(x, i) in &panel.x_marks {
            let color = COLORS[i % COLORS.len()];
            let mark = PathElement::new(vec![(x, y0), (x, y1)], color.stroke_width(1));
            chart
                .draw_series(std::iter::once(mark))
                .map_err(|e| err(&e))?;
        }
        for (i, line) in panel.lines.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(line.points.iter().copied(), color))
                .map_err(|e| err(&e))?
                .label(&line.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Every `step`-th point, so a 500 Hz series over a minute stays a readable file.
pub fn thin(points: impl Iterator<Item = (f64, f64)>, step: usize) -> Vec<(f64, f64)> {
    points.step_by(step.max(1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_at_zero_has_no_sign() {
        for zero in [-0.0, -1e-12] {
            assert!(!tick_label(&zero).starts_with('-'), "{}", tick_label(&zero));
        }
        assert!(
            tick_label(&-0.5).starts_with("-0.5"),
            "{}",
            tick_label(&-0.5)
        );
        assert_eq!(tick_label(&0.25), tick_label(&0.25000000001));
    }
}
