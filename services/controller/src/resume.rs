//! Resuming a walking controller that died. The swap hands a walking robot from one live
//! controller to the next through the old one's diagnostics (docs/architecture.md, Live
//! controller swap); a restarted controller has no live predecessor, so the supervisor keeps
//! the last diagnostics it published and hands them over in the params. Without it the new
//! process stood up from the walking pose, with its legs mid-stride, and the robot fell.

use serde::{Deserialize, Serialize};
use shared_types::{ControllerDiagnostics, LEGS};

/// Where the resume state goes in the controller node's params (`[node.params]`).
pub const RESUME_PARAM: &str = "resume";

/// What a restarted controller takes over: the gait where it was, the forces it applied and
/// the velocity it commanded, as of `sim_time_ns`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerResume {
    /// Sim time of the diagnostics, ns.
    pub sim_time_ns: u64,
    /// Instance that published them.
    pub controller_instance: u64,
    /// Gait phase of leg 0 (FR) in [0, 1).
    pub gait_phase: f64,
    /// Step period, s.
    pub step_period: f64,
    /// Commanded ground reaction forces, world, N (`3 * leg + axis`).
    pub foot_force: [f64; 3 * LEGS],
    /// Desired centroidal momentum: linear (kg m/s), angular (kg m^2/s).
    pub desired_momentum: [f64; 6],
}

impl ControllerResume {
    /// The state in `d`, stamped `sim_time_ns`; `None` if it is not a walking gait's (no
    /// finite phase or period) or a value is not finite.
    pub fn from_diagnostics(d: &ControllerDiagnostics, sim_time_ns: u64) -> Option<Self> {
        let r = Self {
            sim_time_ns,
            controller_instance: d.controller_instance,
            gait_phase: d.gait_phase[0],
            step_period: d.step_period,
            foot_force: d.foot_force,
            desired_momentum: d.desired_momentum,
        };
        r.is_valid().then_some(r)
    }

    /// Every value finite, a phase in [0, 1) and a period a gait can have.
    pub fn is_valid(&self) -> bool {
        self.foot_force.iter().all(|v| v.is_finite())
            && self.desired_momentum.iter().all(|v| v.is_finite())
            && (0.0..1.0).contains(&self.gait_phase)
            && self.step_period.is_finite()
            && self.step_period > 0.05
    }

    /// Diagnostics as the dead controller would have published them at `sim_time_ns`: its
    /// gait carried on at its period, the feet in `contact` in stance. A controller takes over
    /// from them as from a live predecessor's (`WholeBody::take_over`).
    pub fn diagnostics_at(&self, sim_time_ns: u64, contact: &[u8; LEGS]) -> ControllerDiagnostics {
        let gap = sim_time_ns.saturating_sub(self.sim_time_ns) as f64 * 1e-9;
        let mut d = ControllerDiagnostics {
            controller_instance: self.controller_instance,
            step_period: self.step_period,
            foot_force: self.foot_force,
            desired_momentum: self.desired_momentum,
            ..ControllerDiagnostics::default()
        };
        d.gait_phase[0] = (self.gait_phase + gap / self.step_period).rem_euclid(1.0);
        d.stance = contact.map(|c| u8::from(c != 0));
        for (leg, &c) in contact.iter().enumerate() {
            if c == 0 {
                d.foot_force[3 * leg..3 * leg + 3].fill(0.0);
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walking() -> ControllerDiagnostics {
        let mut d = ControllerDiagnostics {
            controller_instance: 1,
            step_period: 0.45,
            ..ControllerDiagnostics::default()
        };
        d.gait_phase[0] = 0.9;
        d.foot_force = [10.0; 12];
        d.desired_momentum[0] = 5.0;
        d
    }

    #[test]
    fn the_gait_carries_on_over_the_gap_and_the_feet_down_stand() {
        let r = ControllerResume::from_diagnostics(&walking(), 1_000_000_000).expect("walking");
        // 90 ms at 0.45 s per cycle: 0.2 of a cycle, past its end.
        let d = r.diagnostics_at(1_090_000_000, &[1, 0, 0, 1]);
        assert!((d.gait_phase[0] - 0.1).abs() < 1e-9, "{}", d.gait_phase[0]);
        assert_eq!(d.stance, [1, 0, 0, 1]);
        assert_eq!(&d.foot_force[0..3], &[10.0; 3]);
        assert_eq!(&d.foot_force[3..6], &[0.0; 3]);
        assert_eq!(d.desired_momentum[0], 5.0);
        assert_eq!(d.step_period, 0.45);
    }

    #[test]
    fn only_a_walking_finite_state_can_be_resumed_from() {
        let mut d = walking();
        d.step_period = 0.0;
        assert_eq!(ControllerResume::from_diagnostics(&d, 1), None);
        let mut d = walking();
        d.foot_force[4] = f64::NAN;
        assert_eq!(ControllerResume::from_diagnostics(&d, 1), None);
        let mut d = walking();
        d.gait_phase[0] = 1.0;
        assert_eq!(ControllerResume::from_diagnostics(&d, 1), None);
    }
}
