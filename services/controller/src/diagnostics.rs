//! Filling a tick's `ControllerDiagnostics`: the slots every walking variant writes the same way.

use nalgebra::{Rotation3, Vector3};
use shared_types::ControllerDiagnostics;

/// One leg's part of the diagnostics (world frame).
pub struct LegDiagnostics<'a> {
    pub foothold: &'a Vector3<f64>,
    pub foot: &'a Vector3<f64>,
    pub force: &'a Vector3<f64>,
    pub phase: f64,
    pub stance: bool,
}

/// Writes leg `leg`'s desired foothold, foot position, commanded force, phase and stance flag.
pub fn write_leg(diagnostics: &mut ControllerDiagnostics, leg: usize, d: &LegDiagnostics<'_>) {
    let slot = 3 * leg..3 * leg + 3;
    diagnostics.desired_foothold[slot.clone()].copy_from_slice(d.foothold.as_slice());
    diagnostics.foot_position[slot.clone()].copy_from_slice(d.foot.as_slice());
    diagnostics.foot_force[slot].copy_from_slice(d.force.as_slice());
    diagnostics.gait_phase[leg] = d.phase;
    diagnostics.stance[leg] = u8::from(d.stance);
}

/// The trunk's part of the diagnostics (world frame).
pub struct TrunkDiagnostics<'a> {
    pub mass: f64,
    /// Desired and actual linear velocity (of the trunk or the CoM, as the variant tracks it).
    pub velocity: (&'a Vector3<f64>, &'a Vector3<f64>),
    /// Desired and actual angular momentum, kg m^2/s.
    pub angular_momentum: (&'a Vector3<f64>, &'a Vector3<f64>),
    /// The commanded trunk orientation.
    pub orientation: &'a Rotation3<f64>,
    /// The variant's estimate of the external force on the trunk (zero if it has none), N.
    pub disturbance: &'a Vector3<f64>,
    pub step_period: f64,
}

/// Writes the momenta, the commanded orientation, the external-force estimate and the period.
pub fn write_trunk(diagnostics: &mut ControllerDiagnostics, d: &TrunkDiagnostics<'_>) {
    let (v_des, v_act) = d.velocity;
    let (h_des, h_act) = d.angular_momentum;
    for axis in 0..3 {
        diagnostics.desired_momentum[axis] = d.mass * v_des[axis];
        diagnostics.desired_momentum[3 + axis] = h_des[axis];
        diagnostics.actual_momentum[axis] = d.mass * v_act[axis];
        diagnostics.actual_momentum[3 + axis] = h_act[axis];
        diagnostics.disturbance_force[axis] = d.disturbance[axis];
    }
    let (roll, pitch, yaw) = d.orientation.euler_angles();
    diagnostics.desired_orientation = [roll, pitch, yaw];
    diagnostics.step_period = d.step_period;
}
