//! Terrain: a height field `z = h(x, y)` in the world frame (z up, x along the course), its
//! unit normal, a ground-truth region label and a Coulomb friction coefficient.
//!
//! A [`Terrain`] is built once from a [`TerrainConfig`]; queries are deterministic, cheap
//! (a few dozen flops plus at most 12 `sin_cos`) and never allocate, so they can run in
//! every physics substep.

mod config;
mod profile;
mod rough;
mod scenarios;
mod smooth;

pub use config::{MAX_KINK_WIDTH, Scenario, TerrainConfig};

use nalgebra::{Vector2, Vector3};

use crate::error::ConfigError;
use profile::Profile;
use rough::RoughLayer;

/// Height, gradient and normal at one point, computed together (contact needs all three).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Terrain height h(x, y), m.
    pub height: f64,
    /// (dh/dx, dh/dy).
    pub gradient: Vector2<f64>,
    /// Unit upward normal, `(-dh/dx, -dh/dy, 1) / |.|`.
    pub normal: Vector3<f64>,
}

/// A built terrain scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    scenario: Scenario,
    friction: f64,
    profile: Profile,
    rough: Option<RoughLayer>,
    region_bounds: &'static [f64],
}

impl Terrain {
    /// Builds the scenario described by `cfg` after validating it.
    pub fn new(cfg: &TerrainConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let parts = scenarios::build(cfg)?;
        Ok(Self {
            scenario: cfg.scenario,
            friction: cfg.friction(),
            profile: parts.profile,
            rough: parts.rough,
            region_bounds: parts.region_bounds,
        })
    }

    /// Level ground at z = 0 with the default friction.
    pub fn flat() -> Self {
        Self {
            scenario: Scenario::Flat,
            friction: Scenario::Flat.default_friction(),
            profile: Profile::default(),
            rough: None,
            region_bounds: &[],
        }
    }

    /// The scenario this terrain was built from.
    pub fn scenario(&self) -> Scenario {
        self.scenario
    }

    /// Coulomb friction coefficient between foot and ground.
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// Height, gradient and normal at `(x, y)`.
    #[inline]
    pub fn surface(&self, x: f64, y: f64) -> Surface {
        let (mut h, mut gx) = self.profile.eval(x);
        let mut gy = 0.0;
        if let Some(r) = &self.rough {
            let (rh, rx, ry) = r.eval(x, y);
            h += rh;
            gx += rx;
            gy += ry;
        }
        let normal = Vector3::new(-gx, -gy, 1.0).normalize();
        Surface {
            height: h,
            gradient: Vector2::new(gx, gy),
            normal,
        }
    }

    /// Terrain height at `(x, y)`, m.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.surface(x, y).height
    }

    /// Unit upward terrain normal at `(x, y)`.
    #[inline]
    pub fn normal(&self, x: f64, y: f64) -> Vector3<f64> {
        self.surface(x, y).normal
    }

    /// Ground-truth region label: 1..=4 on paper A's course, 0 past its last region and for
    /// scenarios without regions.
    #[inline]
    pub fn region(&self, x: f64, _y: f64) -> u8 {
        let passed = self.region_bounds.iter().filter(|b| x >= **b).count();
        if passed == self.region_bounds.len() {
            return 0;
        }
        // At most 4 bounds, so the label fits; saturate rather than wrap if that changes.
        u8::try_from(passed + 1).unwrap_or(u8::MAX)
    }

    /// Region boundaries along x, m: region k (1-based) ends at the k-th, region 1 is open
    /// behind; the last is the end of the last region (empty for scenarios without regions).
    pub fn region_bounds(&self) -> &'static [f64] {
        self.region_bounds
    }
}

#[cfg(test)]
mod tests;
