//! How a walk went, from the ground truth the plant publishes: how far the trunk went, whether
//! and when it fell, its lowest height above the terrain and its largest roll and pitch. The
//! plant logs it when its run ends (so `kennel run` says whether the robot walked), and
//! `kennel compare` and `kennel reproduce` judge their recordings by the same rule.

use serde::{Deserialize, Serialize};
use shared_types::GroundTruth;
use std::fmt;
use std::path::{Path, PathBuf};

/// The trunk's height above the terrain this long into the run is its standing height, s
/// (the stand-up is over by then); before it, the height it started at stands in.
pub const STANDING_AT_S: f64 = 1.5;
/// Fallen: the trunk below this fraction of its standing height ...
pub const FALL_HEIGHT_RATIO: f64 = 0.6;
/// ... or rolled or pitched further than this, rad.
pub const FALL_TILT_RAD: f64 = 0.6;

/// The walk so far; [`WalkLog::observe`] each ground-truth sample in tick order.
#[derive(Debug, Clone, Copy)]
pub struct WalkLog {
    start: Option<(f64, [f64; 2])>,
    start_height_m: f64,
    last: (f64, [f64; 2]),
    max_x_m: f64,
    standing_height_m: Option<f64>,
    fell_at_s: Option<f64>,
    min_height_m: f64,
    max_roll_rad: f64,
    max_pitch_rad: f64,
    /// Commands the plant rejected so far (a field not finite): a walk with any did not do what
    /// its controller asked. (Safe-mode entries are not said: a realtime plant enters it at
    /// its start, before the first command.)
    rejected_commands: u64,
}

impl Default for WalkLog {
    fn default() -> Self {
        Self {
            start: None,
            start_height_m: f64::NAN,
            last: (0.0, [0.0; 2]),
            max_x_m: f64::MIN,
            standing_height_m: None,
            fell_at_s: None,
            min_height_m: f64::INFINITY,
            max_roll_rad: 0.0,
            max_pitch_rad: 0.0,
            rejected_commands: 0,
        }
    }
}

impl WalkLog {
    /// Takes in one more sample, of simulated time `t` s (no allocation: it runs on the
    /// plant's tick, before the runtime stamps the sample's header).
    pub fn observe(&mut self, t: f64, truth: &GroundTruth) {
        let [x, y, z] = truth.base_position;
        let height = z - truth.terrain_height;
        if self.start.is_none() {
            self.start = Some((t, [x, y]));
            self.start_height_m = height;
        }
        self.last = (t, [x, y]);
        self.rejected_commands = truth.rejected_commands;
        // Progress ends at the fall: a fallen trunk's slide or tumble is none.
        if self.fell_at_s.is_none() {
            self.max_x_m = self.max_x_m.max(x);
        }
        self.min_height_m = self.min_height_m.min(height);
        if t >= STANDING_AT_S {
            self.standing_height_m.get_or_insert(height);
        }
        let [roll, pitch, _] = robot_model::attitude::roll_pitch_yaw(&truth.base_orientation);
        self.max_roll_rad = self.max_roll_rad.max(roll.abs());
        self.max_pitch_rad = self.max_pitch_rad.max(pitch.abs());
        let reference = self.standing_height_m.unwrap_or(self.start_height_m);
        let sunk = height < FALL_HEIGHT_RATIO * reference;
        let tipped = roll.abs() > FALL_TILT_RAD || pitch.abs() > FALL_TILT_RAD;
        // A state that is not finite is no walk (the comparisons above are all false on NaN).
        let lost = !(height.is_finite() && roll.is_finite() && pitch.is_finite());
        if (sunk || tipped || lost) && self.fell_at_s.is_none() {
            self.fell_at_s = Some(t);
        }
    }

    /// Simulated time of the first fallen sample, s.
    pub fn fell_at_s(&self) -> Option<f64> {
        self.fell_at_s
    }

    /// The furthest the trunk got along world x up to its fall (its first fallen sample
    /// included), m (`f64::MIN` before any sample).
    pub fn max_x_m(&self) -> f64 {
        self.max_x_m
    }

    /// Horizontal displacement of the trunk from the first sample to the last, m.
    pub fn displacement_m(&self) -> [f64; 2] {
        let start = self.start.map_or(self.last.1, |(_, p)| p);
        [self.last.1[0] - start[0], self.last.1[1] - start[1]]
    }

    /// Simulated time from the first sample to the last, s.
    pub fn duration_s(&self) -> f64 {
        self.last.0 - self.start.map_or(self.last.0, |(t, _)| t)
    }
}

/// How the walk went, as the plant writes it at its end for kennel's run summary (JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WalkReport {
    /// Horizontal displacement of the trunk from the first tick to the last, m.
    pub distance_m: f64,
    pub displacement_x_m: f64,
    pub displacement_y_m: f64,
    /// Simulated time from the first tick to the last, s.
    pub duration_s: f64,
    /// Simulated time of the first fallen tick, s (None: it did not fall).
    pub fell_at_s: Option<f64>,
    /// The furthest the trunk got along world x before a fall, m.
    pub max_x_m: f64,
    /// The trunk's lowest height above the terrain, m.
    pub min_height_m: f64,
    pub max_abs_roll_rad: f64,
    pub max_abs_pitch_rad: f64,
    /// Commands the plant rejected (a field not finite).
    pub rejected_commands: u64,
}

/// Where the plant node `node` of the run whose files are in `run_dir` writes its report.
pub fn report_file(run_dir: &Path, node: &str) -> PathBuf {
    run_dir.join(format!("{node}.walk.json"))
}

impl WalkLog {
    /// The report of the walk so far (None before any tick).
    pub fn report(&self) -> Option<WalkReport> {
        self.start?;
        let [dx, dy] = self.displacement_m();
        Some(WalkReport {
            distance_m: dx.hypot(dy),
            displacement_x_m: dx,
            displacement_y_m: dy,
            duration_s: self.duration_s(),
            fell_at_s: self.fell_at_s,
            max_x_m: self.max_x_m,
            min_height_m: self.min_height_m,
            max_abs_roll_rad: self.max_roll_rad,
            max_abs_pitch_rad: self.max_pitch_rad,
            rejected_commands: self.rejected_commands,
        })
    }
}

impl fmt::Display for WalkLog {
    /// One line for the run's log (what a fall is: docs/plant.md, or the constants above).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.start.is_none() {
            return write!(f, "no tick was simulated");
        }
        let [dx, dy] = self.displacement_m();
        write!(
            f,
            "the trunk went {:.2} m (x {dx:+.2} m, y {dy:+.2} m) in {:.1} s; ",
            dx.hypot(dy),
            self.duration_s()
        )?;
        match self.fell_at_s {
            Some(t) => write!(f, "FELL at {t:.3} s, at x {:+.2} m at most", self.max_x_m)?,
            None => write!(f, "did not fall")?,
        }
        write!(
            f,
            "; lowest {:.3} m above the terrain; largest |roll| {:.3} rad, |pitch| {:.3} rad",
            self.min_height_m, self.max_roll_rad, self.max_pitch_rad
        )?;
        if self.rejected_commands > 0 {
            write!(
                f,
                "; REJECTED {} commands (a field not finite)",
                self.rejected_commands
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample with the trunk at (x, 0, z) over flat ground, rolled by `roll` rad.
    fn sample(x: f64, z: f64, roll: f64) -> GroundTruth {
        let (s, c) = (0.5 * roll).sin_cos();
        GroundTruth {
            base_position: [x, 0.0, z],
            base_orientation: [c, s, 0.0, 0.0],
            ..GroundTruth::default()
        }
    }

    #[test]
    fn a_steady_walk_does_not_fall_and_its_distance_is_the_trunk_s() {
        let mut log = WalkLog::default();
        for k in 0..=300 {
            let t = k as f64 * 0.01;
            log.observe(t, &sample(0.4 * t, 0.3, 0.05 * (7.0 * t).sin()));
        }
        assert_eq!(log.fell_at_s(), None);
        assert!((log.displacement_m()[0] - 1.2).abs() < 1e-9);
        assert!((log.duration_s() - 3.0).abs() < 1e-9);
        assert!((log.max_x_m() - 1.2).abs() < 1e-9);
        let line = log.to_string();
        assert!(
            line.contains("went 1.20 m") && line.contains("did not fall"),
            "{line}"
        );
        assert!(
            !line.contains("REJECTED") && !line.contains("safe mode"),
            "{line}"
        );
    }

    /// A controller whose commands the plant throws away (a NaN gain) looked like a plain
    /// fall in the run's log; the line now says why.
    #[test]
    fn rejected_commands_are_said() {
        let mut log = WalkLog::default();
        let mut truth = sample(0.0, 0.3, 0.0);
        truth.rejected_commands = 1999;
        log.observe(0.0, &truth);
        let line = log.to_string();
        assert!(
            line.ends_with("; REJECTED 1999 commands (a field not finite)"),
            "{line}"
        );
    }

    /// A push that throws the fallen robot 3 m on was counted as progress.
    #[test]
    fn progress_ends_at_the_fall() {
        let mut log = WalkLog::default();
        for k in 0..=200 {
            let t = k as f64 * 0.01;
            log.observe(t, &sample(0.5 * t, 0.3, 0.0));
        }
        // Tipped over at 2.01 s, then tumbling forward.
        for k in 201..=300 {
            let t = k as f64 * 0.01;
            log.observe(t, &sample(1.0 + 3.0 * (t - 2.0), 0.1, 1.2));
        }
        assert!((log.fell_at_s().expect("fell") - 2.01).abs() < 1e-9);
        assert!((log.max_x_m() - 1.03).abs() < 1e-9, "{}", log.max_x_m());
        let line = log.to_string();
        assert!(
            line.contains("FELL at 2.010 s, at x +1.03 m at most"),
            "{line}"
        );
    }

    #[test]
    fn the_report_holds_what_the_line_says_and_reads_back() {
        assert_eq!(WalkLog::default().report(), None);
        let mut log = WalkLog::default();
        for k in 0..=100 {
            let t = k as f64 * 0.01;
            log.observe(t, &sample(0.5 * t, 0.3, 0.0));
        }
        log.observe(1.01, &sample(0.5, 0.1, 1.0));
        let report = log.report().expect("ticks");
        assert!((report.distance_m - 0.5).abs() < 1e-12, "{report:?}");
        assert!((report.fell_at_s.expect("fell") - 1.01).abs() < 1e-12);
        assert!((report.max_abs_roll_rad - 1.0).abs() < 1e-12);
        let text = serde_json::to_string(&report).expect("serializes");
        assert_eq!(
            serde_json::from_str::<WalkReport>(&text).expect("reads"),
            report
        );
    }

    #[test]
    fn a_state_that_is_not_finite_is_a_fall_and_no_tick_says_so() {
        let mut log = WalkLog::default();
        assert_eq!(log.to_string(), "no tick was simulated");
        log.observe(0.0, &sample(0.0, 0.3, 0.0));
        log.observe(0.1, &sample(0.0, f64::NAN, 0.0));
        assert_eq!(log.fell_at_s(), Some(0.1));
        let mut tilted = WalkLog::default();
        tilted.observe(0.0, &sample(0.0, 0.3, f64::NAN));
        assert_eq!(tilted.fell_at_s(), Some(0.0));
    }

    #[test]
    fn sinking_below_60_percent_of_the_standing_height_or_tipping_is_a_fall() {
        // Standing up from 0.28 m to 0.3 m by 1.5 s, then judged against 0.3 m.
        let mut sunk = WalkLog::default();
        sunk.observe(0.0, &sample(0.0, 0.28, 0.0));
        sunk.observe(1.0, &sample(0.0, 0.17, 0.0));
        assert_eq!(
            sunk.fell_at_s(),
            None,
            "0.17 m is above 60 % of the 0.28 m start"
        );
        sunk.observe(1.5, &sample(0.0, 0.3, 0.0));
        sunk.observe(2.0, &sample(0.0, 0.181, 0.0));
        assert_eq!(sunk.fell_at_s(), None);
        sunk.observe(2.5, &sample(0.0, 0.179, 0.0));
        assert_eq!(sunk.fell_at_s(), Some(2.5));
        assert!(sunk.to_string().contains("FELL at 2.500 s"));

        // Collapsing before the standing height is taken is a fall too.
        let mut collapsed = WalkLog::default();
        collapsed.observe(0.0, &sample(0.0, 0.28, 0.0));
        collapsed.observe(0.4, &sample(0.0, 0.16, 0.0));
        assert_eq!(collapsed.fell_at_s(), Some(0.4));

        let mut tipped = WalkLog::default();
        tipped.observe(0.0, &sample(0.0, 0.3, 0.59));
        assert_eq!(tipped.fell_at_s(), None);
        tipped.observe(0.5, &sample(0.0, 0.3, -0.61));
        assert_eq!(tipped.fell_at_s(), Some(0.5));
        // The first fall is kept.
        tipped.observe(0.6, &sample(0.0, 0.3, 1.0));
        assert_eq!(tipped.fell_at_s(), Some(0.5));
    }
}
