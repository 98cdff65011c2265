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

/// One variant's orientation error over the judged time, thinned for the plot.
pub struct Errors {
    variant: String,
    /// (t, [roll, pitch, yaw] error in degrees).
    points: Vec<(f64, [f64; 3])>,
    /// The run's first push, start and end, s.
    push: Option<(f64, f64)>,
}

impl Errors {
    /// From `variant`'s run `data`, from `from_s` on (a few thousand points: the run itself
    /// can be dropped before the next is read).
    pub fn of(variant: &str, data: &RunData, from_s: f64) -> Self {
        let rows = data.rows();
        let judged = rows.iter().filter(|r| r.t >= from_s);
        let points = judged.map(|r| (r.t, r.orientation_error().map(f64::to_degrees)));
        Self {
            variant: variant.to_string(),
            points: points.step_by(THIN).collect(),
            push: recovery::first_push(data),
        }
    }
}

/// Writes `dir/orientation.svg` from each variant's errors and returns its path.
pub fn write(dir: &Path, runs: &[Errors]) -> Result<PathBuf> {
    let bands: Vec<(f64, f64, String)> = runs
        .first()
        .and_then(|e| e.push)
        .map(|(a, b)| (a, b, "push".to_string()))
        .into_iter()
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
                .map(|e| {
                    let points = e.points.iter().map(|(t, a)| (*t, a[axis])).collect();
                    Line::new(e.variant.clone(), points)
                })
                .collect(),
            bands: &bands,
            ..Default::default()
        })
        .collect();
    let path = dir.join(FILE);
    plots::write_svg(&path, &panels)?;
    Ok(path)
}
