//! Paper B's Table 1 for a run: max, min, mean and RMSE of the X, Y, Z, roll, pitch and yaw
//! errors (estimate minus ground truth; angles as wrapped differences of ZYX Euler angles).

use std::fmt;

use crate::error::EstimatorError;

/// A pose on the wire conventions: world position, quaternion `[w, x, y, z]` base to world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

/// One row of Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    pub max: f64,
    pub min: f64,
    pub mean: f64,
    pub rmse: f64,
}

/// The six rows, in the paper's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1 {
    pub x: ErrorStats,
    pub y: ErrorStats,
    pub z: ErrorStats,
    pub roll: ErrorStats,
    pub pitch: ErrorStats,
    pub yaw: ErrorStats,
    pub samples: u64,
}

impl Table1 {
    /// Rows with their names and units.
    pub fn rows(&self) -> [(&'static str, &'static str, ErrorStats); 6] {
        [
            ("E_X", "m", self.x),
            ("E_Y", "m", self.y),
            ("E_Z", "m", self.z),
            ("E_roll", "rad", self.roll),
            ("E_pitch", "rad", self.pitch),
            ("E_yaw", "rad", self.yaw),
        ]
    }
}

impl fmt::Display for Table1 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "| Variable | Max Error | Min Error | Mean Error | RMSE |"
        )?;
        writeln!(f, "|---|---|---|---|---|")?;
        for (name, unit, s) in self.rows() {
            writeln!(
                f,
                "| {name} | {:.4} {unit} | {:.4} {unit} | {:.4} {unit} | {:.4} |",
                s.max, s.min, s.mean, s.rmse
            )?;
        }
        write!(f, "({} samples)", self.samples)
    }
}

#[derive(Debug, Clone, Copy)]
struct Running {
    max: f64,
    min: f64,
    sum: f64,
    sum_sq: f64,
}

impl Running {
    const EMPTY: Self = Self {
        max: f64::NEG_INFINITY,
        min: f64::INFINITY,
        sum: 0.0,
        sum_sq: 0.0,
    };
    fn add(&mut self, e: f64) {
        self.max = self.max.max(e);
        self.min = self.min.min(e);
        self.sum += e;
        self.sum_sq += e * e;
    }
    fn stats(&self, n: f64) -> ErrorStats {
        ErrorStats {
            max: self.max,
            min: self.min,
            mean: self.sum / n,
            rmse: (self.sum_sq / n).sqrt(),
        }
    }
}

/// Accumulates Table 1 one pair at a time (no storage of the run).
#[derive(Debug, Clone, Copy)]
pub struct Table1Accumulator {
    rows: [Running; 6],
    n: u64,
}

impl Default for Table1Accumulator {
    fn default() -> Self {
        Self {
            rows: [Running::EMPTY; 6],
            n: 0,
        }
    }
}

impl Table1Accumulator {
    /// Adds one estimate / ground-truth pair; a non-finite pair is an error.
    pub fn add(&mut self, estimate: &PoseSample, truth: &PoseSample) -> Result<(), EstimatorError> {
        let e = pose_error(estimate, truth)?;
        for (row, v) in self.rows.iter_mut().zip(e) {
            row.add(v);
        }
        self.n += 1;
        Ok(())
    }

    /// The table so far; an error when no pair was added.
    pub fn table(&self) -> Result<Table1, EstimatorError> {
        if self.n == 0 {
            return Err(EstimatorError::Accuracy("no samples".into()));
        }
        let n = self.n as f64;
        let r = self.rows.map(|row| row.stats(n));
        Ok(Table1 {
            x: r[0],
            y: r[1],
            z: r[2],
            roll: r[3],
            pitch: r[4],
            yaw: r[5],
            samples: self.n,
        })
    }
}

/// Table 1 of paired sequences (same length, same instants).
pub fn table1(estimates: &[PoseSample], truth: &[PoseSample]) -> Result<Table1, EstimatorError> {
    if estimates.len() != truth.len() {
        return Err(EstimatorError::Accuracy(format!(
            "{} estimates but {} ground-truth samples",
            estimates.len(),
            truth.len()
        )));
    }
    let mut acc = Table1Accumulator::default();
    for (e, t) in estimates.iter().zip(truth) {
        acc.add(e, t)?;
    }
    acc.table()
}

/// `[dx, dy, dz, droll, dpitch, dyaw]`, estimate minus truth, angles wrapped to (-pi, pi].
pub fn pose_error(estimate: &PoseSample, truth: &PoseSample) -> Result<[f64; 6], EstimatorError> {
    let (re, pe, ye) = euler(&estimate.orientation)?;
    let (rt, pt, yt) = euler(&truth.orientation)?;
    let d = |a: f64, b: f64| a - b;
    let out = [
        d(estimate.position[0], truth.position[0]),
        d(estimate.position[1], truth.position[1]),
        d(estimate.position[2], truth.position[2]),
        wrap(re - rt),
        wrap(pe - pt),
        wrap(ye - yt),
    ];
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(EstimatorError::Accuracy("non-finite pose".into()))
    }
}

fn euler(q: &[f64; 4]) -> Result<(f64, f64, f64), EstimatorError> {
    robot_model::attitude::from_wire(q, 1e-9)
        .map(|r| r.euler_angles())
        .ok_or_else(|| EstimatorError::Accuracy(format!("invalid quaternion {q:?}")))
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a.rem_euclid(t);
    if w > std::f64::consts::PI { w - t } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn pose(p: [f64; 3], rpy: (f64, f64, f64)) -> PoseSample {
        let q = UnitQuaternion::from_euler_angles(rpy.0, rpy.1, rpy.2);
        PoseSample {
            position: p,
            orientation: [q.w, q.i, q.j, q.k],
        }
    }

    #[test]
    fn table_of_known_errors() {
        let truth = [pose([0.0; 3], (0.0, 0.0, 3.1)); 2];
        // Errors +0.1/-0.3 in x, yaw across the +-pi seam (+0.1 and -0.1 rad).
        let est = [
            pose([0.1, 0.0, 0.0], (0.0, 0.0, 3.2)),
            pose([-0.3, 0.0, 0.0], (0.0, 0.0, 3.0)),
        ];
        let t = table1(&est, &truth).expect("table");
        assert_eq!(t.samples, 2);
        assert!((t.x.max - 0.1).abs() < 1e-12 && (t.x.min + 0.3).abs() < 1e-12);
        assert!((t.x.mean + 0.1).abs() < 1e-12);
        assert!((t.x.rmse - (0.05f64).sqrt()).abs() < 1e-12);
        assert!((t.yaw.max - 0.1).abs() < 1e-9 && (t.yaw.min + 0.1).abs() < 1e-9);
        assert!(t.yaw.mean.abs() < 1e-9 && (t.yaw.rmse - 0.1).abs() < 1e-9);
        assert!(t.roll.rmse < 1e-12 && t.y.rmse == 0.0);
        assert!(t.to_string().contains("| E_yaw |"));
    }

    #[test]
    fn mismatched_or_empty_input_is_an_error() {
        let p = pose([0.0; 3], (0.0, 0.0, 0.0));
        assert!(table1(&[p], &[]).is_err());
        assert!(table1(&[], &[]).is_err());
        let bad = PoseSample {
            position: [f64::NAN; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        };
        assert!(table1(&[bad], &[p]).is_err());
    }
}
