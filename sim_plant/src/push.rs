//! Scheduled external pushes on the trunk, e.g. paper B's 100 N lateral push for 0.2 s.
//!
//! ```toml
//! [[pushes]]
//! start = 10.0              # s
//! duration = 0.2            # s
//! force = [0.0, 100.0, 0.0] # N, world frame
//! point = [0.0, 0.0, 0.0]   # m, base frame offset from the trunk origin (optional)
//! ```

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, finite3, non_negative};

/// One push: a constant world-frame force applied over `[start, start + duration)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start, s of sim time.
    pub start: f64,
    /// Length, s.
    pub duration: f64,
    /// Force, world frame, N.
    pub force: [f64; 3],
    /// Application point, base frame, relative to the trunk origin, m.
    #[serde(default)]
    pub point: [f64; 3],
}

impl Push {
    /// Paper B's disturbance: 100 N along world +y for 0.2 s at the trunk origin.
    pub fn paper_b_lateral(start: f64) -> Self {
        Self {
            start,
            duration: 0.2,
            force: [0.0, 100.0, 0.0],
            point: [0.0; 3],
        }
    }

    /// True while the push acts.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

/// The list of pushes, section `[[pushes]]` of [`crate::PlantWorldConfig`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct PushSchedule {
    pub pushes: Vec<Push>,
}

impl PushSchedule {
    /// Checks every push; the error names the push by index.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (i, p) in self.pushes.iter().enumerate() {
            non_negative(&format!("pushes[{i}].start"), p.start)?;
            non_negative(&format!("pushes[{i}].duration"), p.duration)?;
            finite3(&format!("pushes[{i}].force"), &p.force)?;
            finite3(&format!("pushes[{i}].point"), &p.point)?;
        }
        Ok(())
    }

    /// Sum of the active forces (world frame, N) and their application point (base frame,
    /// m). With several simultaneous pushes at different points the point is their
    /// force-magnitude-weighted mean, which is exact for the force but not for the moment:
    /// use [`PushSchedule::wrench_at`] to apply them exactly.
    pub fn force_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut force = Vector3::zeros();
        let mut weighted_point = Vector3::zeros();
        let mut weight = 0.0;
        for p in self.pushes.iter().filter(|p| p.active(t)) {
            let f = Vector3::from(p.force);
            force += f;
            weighted_point += Vector3::from(p.point) * f.norm();
            weight += f.norm();
        }
        let point = if weight > 0.0 {
            weighted_point / weight
        } else {
            Vector3::zeros()
        };
        (force, point)
    }

    /// Exact resultant of the active pushes: world-frame force (N) and world-frame moment
    /// about the trunk origin (N m), given the trunk orientation `world_from_base`.
    pub fn wrench_at(
        &self,
        t: f64,
        world_from_base: &UnitQuaternion<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for p in self.pushes.iter().filter(|p| p.active(t)) {
            let f = Vector3::from(p.force);
            force += f;
            moment += (world_from_base * Vector3::from(p.point)).cross(&f);
        }
        (force, moment)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pushes_act_in_their_window_and_sum() {
        let mut s = PushSchedule {
            pushes: vec![Push::paper_b_lateral(1.0)],
        };
        assert_eq!(s.force_at(0.999).0, Vector3::zeros());
        assert_eq!(s.force_at(1.0).0, Vector3::new(0.0, 100.0, 0.0));
        assert_eq!(s.force_at(1.199).0, Vector3::new(0.0, 100.0, 0.0));
        assert_eq!(s.force_at(1.2).0, Vector3::zeros());
        s.pushes.push(Push {
            start: 1.1,
            duration: 1.0,
            force: [50.0, 0.0, 0.0],
            point: [0.2, 0.0, 0.0],
        });
        let (f, p) = s.force_at(1.15);
        assert_eq!(f, Vector3::new(50.0, 100.0, 0.0));
        assert!((p - Vector3::new(0.2 / 3.0, 0.0, 0.0)).norm() < 1e-12);
        let (f, p) = s.force_at(1.5);
        assert_eq!(
            (f, p),
            (Vector3::new(50.0, 0.0, 0.0), Vector3::new(0.2, 0.0, 0.0))
        );
    }

    #[test]
    fn wrench_uses_the_point_rotated_into_the_world() {
        let s = PushSchedule {
            pushes: vec![Push {
                start: 0.0,
                duration: 1.0,
                force: [0.0, 100.0, 0.0],
                point: [0.1, 0.0, 0.0],
            }],
        };
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let (f, m) = s.wrench_at(0.5, &UnitQuaternion::identity());
        assert_eq!(f, Vector3::new(0.0, 100.0, 0.0));
        assert!((m - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
        // Yawed 90 degrees the point lies on world +y, parallel to the force: no moment.
        let (_, m) = s.wrench_at(0.5, &yaw);
        assert!(m.norm() < 1e-12);
    }

    #[test]
    fn invalid_push_names_its_index_and_field() {
        let s = PushSchedule {
            pushes: vec![
                Push::paper_b_lateral(1.0),
                Push {
                    duration: -0.1,
                    ..Push::paper_b_lateral(2.0)
                },
            ],
        };
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.starts_with("pushes[1].duration"), "{msg}");
    }
}
