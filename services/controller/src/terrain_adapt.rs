//! Paper A's terrain-complexity adaptation of the VMC (variant `terrain-vmc`): from the terrain
//! evaluator's C_m, D_sigma and d_sigma per axis of the walk's heading frame (forward, left,
//! up; shared_types' `TerrainAssessment`) it derives
//! - the disturbance compensation F_c = d_sigma (f_pre - M a_avg),
//! - the stance-force scaling (1 + D_sigma),
//! - the reduced desired velocity v_c = (1 - C_m) v_d,
//! - the gait period T_fc = (1 - mean C_m) T_f (the footholds follow from v_c and T_fc).
//!
//! Readings of the paper where it is vague are in docs/papers.md ("terrain-vmc").

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;
use shared_types::TerrainAssessment;

use crate::error::ControllerError;

const GRAVITY_Z: f64 = 9.81;

/// `[node.params.vmc.terrain]`: bounds on how far the terrain may change the controller.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainAdaptParams {
    /// C_m is clamped to [0, this] before it scales velocity and period: a complexity
    /// estimate near 1 would otherwise stop the robot or shrink its steps to nothing.
    pub max_complexity: f64,
    /// D_sigma and d_sigma are clamped to [0, this].
    pub max_sigma: f64,
    /// Shortest gait period as a fraction of the configured one.
    pub min_period_ratio: f64,
    /// Time constant of the average of f_pre - M a_avg that F_c scales, s.
    pub average_time_constant: f64,
    /// Bound on |F_c| per axis as a fraction of the robot's weight.
    pub max_compensation: f64,
}

impl Default for TerrainAdaptParams {
    fn default() -> Self {
        Self {
            max_complexity: 0.5,
            max_sigma: 1.0,
            min_period_ratio: 0.7,
            average_time_constant: 0.1,
            max_compensation: 0.3,
        }
    }
}

impl TerrainAdaptParams {
    pub fn validate(&self) -> Result<(), ControllerError> {
        let checks = [
            ("terrain.max_complexity", self.max_complexity, 0.0, 0.95),
            ("terrain.max_sigma", self.max_sigma, 0.0, 10.0),
            ("terrain.min_period_ratio", self.min_period_ratio, 0.2, 1.0),
            (
                "terrain.average_time_constant",
                self.average_time_constant,
                1e-3,
                10.0,
            ),
            ("terrain.max_compensation", self.max_compensation, 0.0, 1.0),
        ];
        for (field, v, lo, hi) in checks {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(ControllerError::Param {
                    field,
                    reason: format!("{v} must be in [{lo}, {hi}]"),
                });
            }
        }
        Ok(())
    }
}

/// What the terrain changes in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptation {
    /// Factor (1 - C_m) on the commanded (forward, left) velocity.
    pub velocity_scale: [f64; 2],
    /// Gait period to use, s.
    pub period: f64,
    /// (1 + D_sigma) per heading-frame axis on the virtual-model force.
    pub force_scale: Vector3<f64>,
    /// The same scaling on the virtual-model moment, per heading-frame axis: a moment about one
    /// axis comes from the foot forces along the other two, so it takes the mean of their
    /// factors.
    pub moment_scale: Vector3<f64>,
    /// Disturbance compensation F_c, world frame, N (d_sigma taken along the heading's axes).
    pub compensation: Vector3<f64>,
    /// The walk's heading the scales are along.
    pub heading: Rotation3<f64>,
}

impl Adaptation {
    /// The virtual wrench (world frame) with paper A's terrain terms: each heading axis of
    /// the force and moment scaled, and F_c added.
    pub fn apply(&self, force: &Vector3<f64>, torque: &Vector3<f64>) -> [Vector3<f64>; 2] {
        let along = |v: &Vector3<f64>, scale: &Vector3<f64>| {
            self.heading * (self.heading.inverse() * v).component_mul(scale)
        };
        [
            along(force, &self.force_scale) + self.compensation,
            along(torque, &self.moment_scale),
        ]
    }
}

/// The adaptation's state: the averaged disturbance and the newest assessment's coefficients.
#[derive(Debug, Clone, Copy)]
pub struct TerrainAdapt {
    params: TerrainAdaptParams,
    complexity: [f64; 3],
    foothold_sigma: [f64; 3],
    momentum_sigma: [f64; 3],
    previous_velocity: Option<Vector3<f64>>,
    /// f_pre - M a, both through one first-order average (so it is avg(f_pre) - M a_avg),
    /// world frame, N.
    disturbance: Vector3<f64>,
}

fn clamp01(v: f64, hi: f64) -> f64 {
    if v.is_finite() { v.clamp(0.0, hi) } else { 0.0 }
}

impl TerrainAdapt {
    pub fn new(params: TerrainAdaptParams) -> Result<Self, ControllerError> {
        params.validate()?;
        Ok(Self {
            params,
            complexity: [0.0; 3],
            foothold_sigma: [0.0; 3],
            momentum_sigma: [0.0; 3],
            previous_velocity: None,
            disturbance: Vector3::zeros(),
        })
    }

    /// Takes the coefficients of a new assessment (non-finite values count as 0).
    pub fn set_assessment(&mut self, a: &TerrainAssessment) {
        let p = &self.params;
        self.complexity = a.complexity.map(|c| clamp01(c, p.max_complexity));
        self.foothold_sigma = a.foothold_sigma.map(|d| clamp01(d, p.max_sigma));
        self.momentum_sigma = a.momentum_sigma.map(|d| clamp01(d, p.max_sigma));
    }

    /// Updates the disturbance from the measured velocity and the net foot force applied
    /// last tick (`previous_foot_force`: sum of the stance forces on the robot).
    pub fn observe(
        &mut self,
        dt: f64,
        velocity: &Vector3<f64>,
        previous_foot_force: &Vector3<f64>,
        mass: f64,
    ) {
        if dt <= 0.0 {
            return;
        }
        let blend = (dt / self.params.average_time_constant).min(1.0);
        if let Some(v0) = self.previous_velocity {
            // The velocity change over the tick that force was applied in.
            let a = (velocity - v0) / dt;
            // f_pre: the force the feet applied beyond holding the weight (gravity is in b
            // separately), so f_pre - M a is the part of it the body did not follow. Both go
            // through the same average: averaging a alone (and then the difference) leaves
            // the trot's own sway in it, half its force at the step frequency.
            let f_pre = previous_foot_force - Vector3::new(0.0, 0.0, mass * GRAVITY_Z);
            self.disturbance += blend * (f_pre - mass * a - self.disturbance);
        }
        self.previous_velocity = Some(*velocity);
    }

    /// T_fc = (1 - mean C_m) T_f for a configured gait period `period` (s), at least
    /// `min_period_ratio` of it.
    pub fn period(&self, period: f64) -> f64 {
        let c = self.complexity;
        let mean_c = (c[0] + c[1] + c[2]) / 3.0;
        period * (1.0 - mean_c).max(self.params.min_period_ratio)
    }

    /// The adaptation for a configured gait period `period` (s), robot mass (kg) and the
    /// walk's heading (the commanded yaw), whose axes the assessment's coefficients are along.
    pub fn adaptation(&self, period: f64, mass: f64, heading: &Rotation3<f64>) -> Adaptation {
        let c = self.complexity;
        let limit = self.params.max_compensation * mass * GRAVITY_Z;
        let disturbance = heading.inverse() * self.disturbance;
        let compensation = *heading
            * Vector3::from_fn(|i, _| {
                (self.momentum_sigma[i] * disturbance[i]).clamp(-limit, limit)
            });
        let force_scale = Vector3::from_fn(|i, _| 1.0 + self.foothold_sigma[i]);
        let moment_scale =
            Vector3::from_fn(|i, _| 0.5 * (force_scale[(i + 1) % 3] + force_scale[(i + 2) % 3]));
        Adaptation {
            velocity_scale: [1.0 - c[0], 1.0 - c[1]],
            period: self.period(period),
            force_scale,
            moment_scale,
            compensation,
            heading: *heading,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assessment(c: [f64; 3], d: [f64; 3], ds: [f64; 3]) -> TerrainAssessment {
        TerrainAssessment {
            complexity: c,
            foothold_sigma: d,
            momentum_sigma: ds,
            ..TerrainAssessment::default()
        }
    }

    #[test]
    fn flat_terrain_changes_nothing() {
        let mut t = TerrainAdapt::new(TerrainAdaptParams::default()).expect("valid");
        t.set_assessment(&assessment([0.0; 3], [0.0; 3], [0.0; 3]));
        let a = t.adaptation(0.45, 12.0, &Rotation3::identity());
        assert_eq!(a.velocity_scale, [1.0, 1.0]);
        assert_eq!(a.period, 0.45);
        assert_eq!(a.force_scale, Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(a.moment_scale, Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(a.compensation, Vector3::zeros());
    }

    #[test]
    fn complexity_slows_and_shortens_within_bounds() {
        let mut t = TerrainAdapt::new(TerrainAdaptParams::default()).expect("valid");
        t.set_assessment(&assessment([0.2, 0.1, 0.3], [0.4, 0.0, 0.2], [0.0; 3]));
        let a = t.adaptation(0.5, 12.0, &Rotation3::identity());
        assert!((a.velocity_scale[0] - 0.8).abs() < 1e-12);
        assert!((a.velocity_scale[1] - 0.9).abs() < 1e-12);
        assert!(
            (a.period - 0.5 * 0.8).abs() < 1e-12,
            "T_fc = (1 - mean C_m) T_f"
        );
        assert!((a.force_scale - Vector3::new(1.4, 1.0, 1.2)).norm() < 1e-12);
        // Roll from the y and z forces, pitch from x and z, yaw from x and y.
        assert!((a.moment_scale - Vector3::new(1.1, 1.3, 1.2)).norm() < 1e-12);
        // Saturated: C_m clamped at 0.5, period at 70 %.
        t.set_assessment(&assessment([0.9, f64::NAN, 0.9], [5.0; 3], [0.0; 3]));
        let a = t.adaptation(0.5, 12.0, &Rotation3::identity());
        assert_eq!(a.velocity_scale, [0.5, 1.0]);
        assert!((a.period - 0.35).abs() < 1e-12);
        assert_eq!(a.force_scale, Vector3::new(2.0, 2.0, 2.0));
        assert_eq!(a.moment_scale, Vector3::new(2.0, 2.0, 2.0));
    }

    #[test]
    fn compensation_opposes_a_steady_external_force() {
        // The feet push +20 N beyond the weight along x, yet the body does not accelerate: an
        // external -20 N acts. F_c = d_sigma * (+20) adds to the command against it.
        let mut t = TerrainAdapt::new(TerrainAdaptParams::default()).expect("valid");
        t.set_assessment(&assessment([0.0; 3], [0.0; 3], [0.5, 0.0, 0.0]));
        let (m, dt) = (12.0, 0.002);
        let force = Vector3::new(20.0, 0.0, m * GRAVITY_Z);
        for _ in 0..1000 {
            t.observe(dt, &Vector3::new(0.3, 0.0, 0.0), &force, m);
        }
        let a = t.adaptation(0.45, m, &Rotation3::identity());
        assert!((a.compensation.x - 10.0).abs() < 1e-6, "{}", a.compensation);
        assert!(a.compensation.y.abs() < 1e-9 && a.compensation.z.abs() < 1e-9);
        // Bounded by max_compensation of the weight.
        let mut t2 = t;
        for _ in 0..1000 {
            t2.observe(dt, &Vector3::new(0.3, 0.0, 0.0), &(force * 10.0), m);
        }
        let limit = 0.3 * m * GRAVITY_Z;
        assert!(
            t2.adaptation(0.45, m, &Rotation3::identity())
                .compensation
                .x
                <= limit + 1e-9
        );
    }

    #[test]
    fn a_sway_the_feet_drive_is_no_disturbance() {
        // The trot's lateral sway at its step frequency, driven by the feet alone: every tick's
        // force is what the next velocity change needs, so nothing external acts and F_c must
        // stay 0 (averaging the acceleration but not the force left about half of it).
        let mut t = TerrainAdapt::new(TerrainAdaptParams::default()).expect("valid");
        t.set_assessment(&assessment([0.0; 3], [0.0; 3], [0.0, 1.0, 0.0]));
        let (m, dt) = (12.0, 0.002);
        let (amplitude, omega) = (0.05, 2.0 * std::f64::consts::PI * 2.2);
        let velocity = |k: usize| Vector3::new(0.4, amplitude * (omega * k as f64 * dt).sin(), 0.0);
        let mut largest: f64 = 0.0;
        for k in 1..2000 {
            let applied = m * (velocity(k) - velocity(k - 1)) / dt;
            let force = applied + Vector3::new(0.0, 0.0, m * GRAVITY_Z);
            t.observe(dt, &velocity(k), &force, m);
            if k > 500 {
                largest = largest.max(
                    t.adaptation(0.45, m, &Rotation3::identity())
                        .compensation
                        .y
                        .abs(),
                );
            }
        }
        let sway_force = m * amplitude * omega;
        assert!(
            largest < 1e-9 * sway_force,
            "F_c {largest} N against the sway's {sway_force} N"
        );
    }

    #[test]
    fn the_scales_act_along_the_heading() {
        // Facing world +y: the assessment's forward axis is world y, its left axis world -x.
        let mut t = TerrainAdapt::new(TerrainAdaptParams::default()).expect("valid");
        t.set_assessment(&assessment([0.0; 3], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]));
        let (m, dt) = (12.0, 0.002);
        // A steady push along world -y (against the walk): the feet push +20 N along y.
        let force = Vector3::new(0.0, 20.0, m * GRAVITY_Z);
        for _ in 0..1000 {
            t.observe(dt, &Vector3::new(0.0, 0.3, 0.0), &force, m);
        }
        let facing_y = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let a = t.adaptation(0.45, m, &facing_y);
        assert!(
            (a.compensation - Vector3::new(0.0, 20.0, 0.0)).norm() < 1e-6,
            "{}",
            a.compensation
        );
        // Facing world x, the same push is lateral, where d_sigma is 0.
        let a_x = t.adaptation(0.45, m, &Rotation3::identity());
        assert!(a_x.compensation.norm() < 1e-9, "{}", a_x.compensation);
        // D_sigma forward scales the world-y force, not world x.
        let [f, _] = a.apply(&Vector3::new(10.0, 10.0, 0.0), &Vector3::zeros());
        let expected = Vector3::new(10.0, 15.0, 0.0) + a.compensation;
        assert!((f - expected).norm() < 1e-9, "{f}");
    }

    #[test]
    fn bad_params_are_refused() {
        let p = TerrainAdaptParams {
            min_period_ratio: 0.0,
            ..TerrainAdaptParams::default()
        };
        assert!(TerrainAdapt::new(p).is_err());
    }
}
