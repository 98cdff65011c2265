//! The comparison's plot: each variant's roll, pitch and yaw error over the judged time, one
//! line per variant, the first push shaded. One SVG per comparison (per seed with several).

use anyhow::Result;
use std::path::{Path, PathBuf};

use crate::reproduce::plots::{self, Line, Panel};
use crate::reproduce::series::RunData;

/// File name of the plot in the comparison's folder.
pub const FILE: &str = "orientation.svg";

/// Points kept per second of a 500 Hz controller: 50 (every 10th tick).
const THIN: usize = 10;

/// Writes `dir/orientation.svg` from each variant's run, from `from_s` on, and returns its path.
pub fn write(dir: &Path, runs: &[(&str, &RunData)], from_s: f64) -> Result<PathBuf> {
    let band = runs.first().and_then(|(_, data)| first_push(data));
    let bands: Vec<(f64, f64, String)> = band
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
                .map(|(variant, data)| {
                    let rows = data.rows();
                    let points = rows
                        .iter()
                        .filter(|r| r.t >= from_s)
                        .map(|r| (r.t, r.orientation_error()[axis].to_degrees()));
                    Line::new(*variant, plots::thin(points, THIN))
                })
                .collect(),
            bands: &bands,
        })
        .collect();
    let path = dir.join(FILE);
    plots::write_svg(&path, &panels)?;
    Ok(path)
}

/// Start and end of the run's first push (the plant's ground truth shows its force), s.
fn first_push(data: &RunData) -> Option<(f64, f64)> {
    let pushing = |g: &shared_types::GroundTruth| g.push_force.iter().any(|f| *f != 0.0);
    let t = |g: &shared_types::GroundTruth| g.header.sim_time_ns as f64 * 1e-9;
    let start = data.truth.iter().position(pushing)?;
    let end = data.truth[start..]
        .iter()
        .position(|g| !pushing(g))
        .map_or(data.truth.len() - 1, |n| start + n);
    Some((t(&data.truth[start]), t(&data.truth[end])))
}
