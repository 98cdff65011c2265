//! Compliant foot-ground contact: a sphere (the A1's 2 cm rubber foot) against the terrain.
//!
//! - Penetration is measured along the local normal: `delta = r - (p_z - h(p_x, p_y)) n_z`,
//!   the depth of the sphere below the terrain's tangent plane under its centre.
//! - Normal force `F_n = max(0, k delta + c min(delta / d_ramp, 1) d(delta)/dt)`: a spring
//!   plus a damper that ramps in with depth (Hunt-Crossley style, saturated so the explicit
//!   step limit does not depend on depth). Zero at touchdown, never pulling.
//! - Coulomb friction with stick and slip: a tangential spring-damper anchored where the foot
//!   touched down; when its force exceeds `mu F_n` the force is clamped to the cone and the
//!   anchor is dragged along so the spring sits exactly on the cone (slip).
//!
//! Defaults (see [`ContactParams`]) are chosen for the 12.45 kg A1 and a 0.5 ms explicit
//! (semi-implicit Euler) physics substep; `docs/terrain.md` gives the derivation.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, positive};
use crate::terrain::Terrain;

/// Contact model parameters, section `[contact]` of [`crate::PlantWorldConfig`].
///
/// Derivation of the defaults (g = 9.81, m = 12.5 kg, explicit step dt = 0.5 ms):
/// - static sinkage `m g / (n k)`: 0.61 mm standing on 4 feet, 1.23 mm trotting on 2;
/// - semi-implicit Euler on `m x'' = -k x - c x'` is stable iff `c dt / m < 2` and
///   `k dt^2 / m + 2 c dt / m < 4`: with these values any effective foot mass above
///   0.053 kg (normal) / 0.026 kg (tangential) is stable; the A1's lightest, the calf and
///   foot seen at the foot, is about 0.1 kg;
/// - normal damping ratio 1.0 for a 0.2 kg foot, 0.25 for a quarter of the trunk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactParams {
    /// Foot sphere radius, m (A1: 0.02). Not a `[contact]` key: the robot's URDF gives each
    /// foot's sphere, and the plant steps each foot with its own.
    #[serde(skip)]
    pub foot_radius: f64,
    /// Normal spring stiffness k, N/m.
    pub normal_stiffness: f64,
    /// Normal damping c once fully ramped in, N s/m.
    pub normal_damping: f64,
    /// Penetration at which the normal damping reaches `normal_damping`, m.
    pub damping_ramp_depth: f64,
    /// Tangential (stick) spring stiffness, N/m.
    pub tangential_stiffness: f64,
    /// Tangential damping, N s/m.
    pub tangential_damping: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            foot_radius: 0.02,
            normal_stiffness: 5.0e4,
            normal_damping: 200.0,
            damping_ramp_depth: 1.0e-3,
            tangential_stiffness: 2.0e4,
            tangential_damping: 100.0,
        }
    }
}

impl ContactParams {
    /// Checks every parameter is finite and > 0; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("contact.foot_radius", self.foot_radius)?;
        positive("contact.normal_stiffness", self.normal_stiffness)?;
        positive("contact.normal_damping", self.normal_damping)?;
        positive("contact.damping_ramp_depth", self.damping_ramp_depth)?;
        positive("contact.tangential_stiffness", self.tangential_stiffness)?;
        positive("contact.tangential_damping", self.tangential_damping)?;
        Ok(())
    }
}

/// Result of one contact evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactOutput {
    /// Force of the ground on the foot, world frame, N (zero when not in contact).
    pub force: Vector3<f64>,
    /// True when the sphere penetrates the terrain (`penetration > 0`).
    pub in_contact: bool,
    /// Magnitude of the normal force, N (>= 0).
    pub normal_force: f64,
    /// Depth below the tangent plane, m; negative is the clearance above the ground.
    pub penetration: f64,
    /// Terrain unit normal under the foot.
    pub normal: Vector3<f64>,
    /// Contact point on the terrain's tangent plane under the foot centre, world frame.
    pub point: Vector3<f64>,
    /// True when friction is saturated (the foot slides).
    pub slipping: bool,
}

/// Per-foot contact state: the stick anchor, set at touchdown and cleared at lift-off.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FootContact {
    anchor: Option<Vector3<f64>>,
}

impl FootContact {
    /// A foot not in contact.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the anchor (e.g. when the plant teleports the robot).
    pub fn reset(&mut self) {
        self.anchor = None;
    }

    /// The stick anchor, if the foot is in contact.
    pub fn anchor(&self) -> Option<Vector3<f64>> {
        self.anchor
    }

    /// Evaluates the contact of a foot with centre `p` and velocity `v` (world frame) and
    /// advances the anchor. Call once per physics substep, with the state the force is
    /// applied at. Allocation-free.
    pub fn step(
        &mut self,
        params: &ContactParams,
        terrain: &Terrain,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> ContactOutput {
        let s = terrain.surface(p.x, p.y);
        let n = s.normal;
        // Distance from the centre to the tangent plane through (p_x, p_y, h).
        let distance = (p.z - s.height) * n.z;
        let penetration = params.foot_radius - distance;
        let point = p - n * distance;
        if penetration <= 0.0 {
            self.anchor = None;
            return ContactOutput {
                force: Vector3::zeros(),
                in_contact: false,
                normal_force: 0.0,
                penetration,
                normal: n,
                point,
                slipping: false,
            };
        }

        // Normal: spring plus depth-ramped damper, clamped so the ground never pulls.
        let v_n = v.dot(&n);
        let ramp = (penetration / params.damping_ramp_depth).min(1.0);
        let normal_force =
            (params.normal_stiffness * penetration - params.normal_damping * ramp * v_n).max(0.0);

        // Tangential: spring from the anchor plus damper, limited by the friction cone.
        let anchor = *self.anchor.get_or_insert(point);
        let mut offset = point - anchor;
        offset -= n * offset.dot(&n);
        let v_t = v - n * v_n;
        let trial = -params.tangential_stiffness * offset - params.tangential_damping * v_t;
        let limit = terrain.friction() * normal_force;
        let trial_norm = trial.norm();
        let (tangential, slipping) = if trial_norm <= limit {
            (trial, false)
        } else {
            let clamped = if trial_norm > 0.0 {
                trial * (limit / trial_norm)
            } else {
                Vector3::zeros()
            };
            // Drag the anchor so the spring alone gives the clamped force.
            self.anchor = Some(point + clamped / params.tangential_stiffness);
            (clamped, true)
        };

        ContactOutput {
            force: n * normal_force + tangential,
            in_contact: true,
            normal_force,
            penetration,
            normal: n,
            point,
            slipping,
        }
    }
}

#[cfg(test)]
mod tests;
