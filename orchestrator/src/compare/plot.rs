//! The comparison's plot: each variant's roll, pitch and yaw error over the judged time, one
//! line per variant, the first push shaded. One SVG per comparison (per seed with several).

use anyhow::Result;
use std::path::{Path, PathBuf};

use crate::reproduce::plots::{self, Line, Panel};
use crate::reproduce::recovery;
use crate::reproduce::series::RunData;

/// File name of the plot in the comparison's folder.
const FILE: &str = "orientation.svg";

/// Points kept per second of a 500 Hz controller: 50 (every 10th tick).
const THIN: usize = 10;

/// Writes `dir/orientation.svg` from each variant's run, from `from_s` on, and returns its path.
pub fn write(dir: &Path, runs: &[(&str, &RunData)], from_s: f64) -> Result<PathBuf> {
    let band = runs
        .first()
        .and_then(|(_, data)| recovery::first_push(data));
    let bands: Vec<(f64, f64, String)> = band
        .map(|(a, b)| (a, b, "push".to_string()))
        .into_iter()
        .collect();
    // (t, roll, pitch, yaw error in degrees) per variant, thinned.
    let errors: Vec<Vec<(f64, [f64; 3])>> = runs
        .iter()
        .map(|(_, data)| {
            let rows = data.rows();
            let judged = rows.iter().filter(|r| r.t >= from_s);
            let points = judged.map(|r| (r.t, r.orientation_error().map(f64::to_degrees)));
            points.step_by(THIN).collect()
        })
        .collect();
    let panels: Vec<Panel<'_>> = ["roll", "pitch", "yaw"]
        .iter()
        .enumerate()
        .map(|(axis, name)| Panel {
            title: format!("{name}: true minus commanded"),
            x_label: "simulated time (s)",
            y_label: "deg",
            lines: runs
                .iter()
                .zip(&errors)
                .map(|((variant, _), e)| {
                    Line::new(*variant, e.iter().map(|(t, a)| (*t, a[axis])).collect())
                })
                .collect(),
            bands: &bands,
        })
        .collect();
    let path = dir.join(FILE);
    plots::write_svg(&path, &panels)?;
    Ok(path)
}
