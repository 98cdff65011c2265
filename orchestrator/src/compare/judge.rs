//! How one variant walked in one recorded run, judged from the ground truth.

use crate::reproduce::recovery::{self, PushRecovery, RecoveryTrace};
use crate::reproduce::series::{Row, RunData};
use crate::reproduce::stats::Spread;
use anyhow::{Result, bail};
use serde::Serialize;
use std::path::Path;

/// How one variant walked, from `from_s` on. Angles in degrees.
#[derive(Debug, Serialize)]
pub struct VariantResult {
    pub variant: String,
    /// Simulated time of the first fall (trunk below 60 % of its standing height, or |roll| or
    /// |pitch| above 0.6 rad), s.
    pub fell_at_s: Option<f64>,
    /// Largest x reached before the fall (to the end without one), m.
    pub final_x_m: f64,
    /// Horizontal displacement over the judged time up to the fall (its tumble is no walk),
    /// divided by that time, m/s; 0 for a robot that fell before the judged time.
    pub speed_m_s: f64,
    /// Standard deviation of true minus commanded roll, pitch, yaw.
    pub std_roll_deg: f64,
    pub std_pitch_deg: f64,
    pub std_yaw_deg: f64,
    /// Standard deviation of the y momentum error (true minus desired, world y), kg m/s:
    /// paper A's second stability measure.
    pub std_y_momentum: f64,
    /// Largest |true minus commanded| roll and pitch.
    pub max_roll_deg: f64,
    pub max_pitch_deg: f64,
    /// QP failures over the whole run.
    pub qp_failures: u64,
    /// Plant safe-mode entries over the whole run.
    pub safe_mode_events: u64,
    /// The recovery from the graph's first push (paper B's measure), if it has one.
    pub push: Option<PushRecovery>,
    pub recording: String,
}

/// `variant`'s run `data` of a robot of `mass` kg, recorded at `path`, from `from_s` on;
/// `push` is its recovery from the first push, if the run has one ([`recovery_from_push`]).
pub fn judge(
    variant: &str,
    data: &RunData,
    path: &Path,
    from_s: f64,
    mass: f64,
    push: Option<PushRecovery>,
) -> Result<VariantResult> {
    let fall = data.fall_check();
    let rows: Vec<_> = data.rows().into_iter().filter(|r| r.t >= from_s).collect();
    if rows.is_empty() {
        bail!("{}: no controller tick after {from_s} s", path.display());
    };
    let mut spread = [Spread::default(); 3];
    let mut y_momentum = Spread::default();
    let (mut max_roll, mut max_pitch) = (0.0_f64, 0.0_f64);
    for r in &rows {
        let e = r.orientation_error();
        for (s, v) in spread.iter_mut().zip(e) {
            s.push(v);
        }
        y_momentum.push(r.y_momentum_error(mass));
        max_roll = max_roll.max(e[0].abs());
        max_pitch = max_pitch.max(e[1].abs());
    }
    let speed = walking_speed(&rows, fall.fell_at_s);
    Ok(VariantResult {
        variant: variant.to_string(),
        fell_at_s: fall.fell_at_s,
        final_x_m: fall.final_x_m,
        speed_m_s: speed,
        std_roll_deg: spread[0].std().to_degrees(),
        std_pitch_deg: spread[1].std().to_degrees(),
        std_yaw_deg: spread[2].std().to_degrees(),
        std_y_momentum: y_momentum.std(),
        max_roll_deg: max_roll.to_degrees(),
        max_pitch_deg: max_pitch.to_degrees(),
        qp_failures: data.diagnostics.last().map_or(0, |d| d.qp_failures),
        safe_mode_events: data.truth.last().map_or(0, |t| t.safe_mode_events),
        push,
        recording: path.display().to_string(),
    })
}

/// The trunk's horizontal speed over `rows` (in tick order) before the fall at `fell_at_s`,
/// m/s: a fallen body's slide moves the trunk metres, and is no walk.
fn walking_speed(rows: &[Row<'_>], fell_at_s: Option<f64>) -> f64 {
    let walked = match fell_at_s {
        Some(fell) => &rows[..rows.partition_point(|r| r.t < fell)],
        None => rows,
    };
    let (Some(first), Some(last)) = (walked.first(), walked.last()) else {
        return 0.0;
    };
    let walked_s = last.t - first.t;
    if walked_s <= 0.0 {
        return 0.0;
    }
    let [x0, y0, _] = first.truth.base_position;
    let [x1, y1, _] = last.truth.base_position;
    (x1 - x0).hypot(y1 - y0) / walked_s
}

/// The roll error around the run's first push, with its start and length, s (None: the run
/// has no push): what the judged recovery and the recovery plot both read. The push's own
/// window (the rocking before it, the return after it), whatever `--from` cuts off the
/// other figures: cut there, a push at 12 s judged from 13 s showed a recovery of 0 s.
pub fn recovery_from_push(data: &RunData) -> Option<(RecoveryTrace, f64, f64)> {
    let (start, end) = recovery::first_push(data)?;
    let rows = data.rows();
    let fell_at = data.fall_check().fell_at_s;
    Some((
        RecoveryTrace::of(rows.iter(), start, fell_at),
        start,
        end - start,
    ))
}

/// A result with every figure 0 and the given push recovery, for the tables' and the speed-ups'
/// tests.
#[cfg(test)]
pub fn test_result(variant: &str, push: Option<PushRecovery>) -> VariantResult {
    VariantResult {
        variant: variant.into(),
        fell_at_s: None,
        final_x_m: 0.0,
        speed_m_s: 0.0,
        std_roll_deg: 0.0,
        std_pitch_deg: 0.0,
        std_yaw_deg: 0.0,
        std_y_momentum: 0.0,
        max_roll_deg: 0.0,
        max_pitch_deg: 0.0,
        qp_failures: 0,
        safe_mode_events: 0,
        push,
        recording: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::{ControllerDiagnostics, GroundTruth};

    /// A 100 Hz walk at 0.5 m/s along x for 6 s, then fallen (trunk at 0.1 m) and thrown 3 m
    /// sideways over the next second.
    fn walked_then_fell() -> RunData {
        let (mut truth, mut diagnostics) = (Vec::new(), Vec::new());
        for k in 0..=700u64 {
            let t = k as f64 * 0.01;
            let mut g = GroundTruth::default();
            g.header.sim_time_ns = k * 10_000_000;
            g.header.origin_seq = k;
            g.base_orientation = [1.0, 0.0, 0.0, 0.0];
            g.base_position = if t <= 6.0 {
                [0.5 * t, 0.0, 0.3]
            } else {
                [3.0, 3.0 * (t - 6.0), 0.1]
            };
            let d = ControllerDiagnostics {
                header: g.header,
                ..ControllerDiagnostics::default()
            };
            truth.push(g);
            diagnostics.push(d);
        }
        RunData::of_samples(truth, diagnostics)
    }

    /// A robot pushed over read 0.54 m/s, above its commanded 0.5, from its tumble.
    #[test]
    fn a_fallen_robot_s_speed_and_distance_end_at_its_fall() {
        let data = walked_then_fell();
        let r = judge("v", &data, Path::new("run.mcap"), 3.0, 12.0, None).expect("judged");
        let fell = r.fell_at_s.expect("fell");
        assert!((fell - 6.01).abs() < 1e-9, "{fell}");
        assert!((r.speed_m_s - 0.5).abs() < 1e-9, "{}", r.speed_m_s);
        assert!((r.final_x_m - 3.0).abs() < 1e-9, "{}", r.final_x_m);
        // Judged from after the fall, there was no walk to time.
        let late = judge("v", &data, Path::new("run.mcap"), 6.5, 12.0, None).expect("judged");
        assert_eq!(late.speed_m_s, 0.0);
    }
}
