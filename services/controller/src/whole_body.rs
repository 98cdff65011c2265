//! The interface every walking variant implements, so the node, the in-process tests and the
//! benches drive them all the same way.

use shared_types::{ControllerDiagnostics, JOINTS, JointCommand, TerrainAssessment};

use crate::error::ControllerError;
use crate::input::ControlInput;

/// What one tick produced.
#[derive(Debug, Clone, Copy)]
pub struct ControlOutput {
    pub command: JointCommand,
    pub diagnostics: ControllerDiagnostics,
}

impl ControlOutput {
    /// Nothing commanded yet, stamped with the controller's `instance`.
    pub fn blank(instance: u64) -> Self {
        Self {
            command: JointCommand {
                controller_instance: instance,
                ..JointCommand::default()
            },
            diagnostics: ControllerDiagnostics {
                controller_instance: instance,
                ..ControllerDiagnostics::default()
            },
        }
    }

    /// What a variant commands when it cannot control (a non-finite input or result): joint
    /// damping `kd` on every joint, no torque.
    pub fn damping_only(instance: u64, kd: f64) -> Self {
        let mut out = Self::blank(instance);
        out.command.kd = [kd; JOINTS];
        out
    }
}

/// A whole-body controller: one call per control tick, no allocation, never fails (a bad
/// input gives a damping-only command).
pub trait WholeBody {
    /// One tick at time `t` (s). `terrain` is the newest terrain assessment, if the variant
    /// reads one (see [`WholeBody::uses_terrain`]) and one has arrived.
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput;

    /// True if the variant adapts to the terrain evaluator's output (the node then
    /// subscribes to it).
    fn uses_terrain(&self) -> bool {
        false
    }

    /// QP / solver failures so far (each fell back to a previous or safe solution).
    fn qp_failures(&self) -> u64;

    /// Run-time command: body velocity (forward, left) in the heading frame, m/s, and yaw
    /// rate, rad/s. The variant ramps to it at its own acceleration limit. Non-finite values
    /// are ignored.
    fn set_command(&mut self, velocity: [f64; 2], yaw_rate: f64);

    /// The velocity and yaw rate [`WholeBody::set_command`] last set (or the parameters').
    fn walk_command(&self) -> ([f64; 2], f64);

    /// Run-time gait timing: period (s) and stance fraction. The cycle phase is kept, so the
    /// legs do not jump. A terrain-adapting variant takes `period` as the period before the
    /// terrain shortens it.
    fn set_gait_timing(&mut self, period: f64, duty: f64) -> Result<(), ControllerError>;

    /// The gait timing [`WholeBody::set_gait_timing`] last set (or the parameters'): period
    /// (s) and stance fraction.
    fn gait_timing(&self) -> (f64, f64);

    /// A live swap: continue where the running controller is, from its newest diagnostics
    /// (gait phase, foot forces, commanded momentum), instead of standing up first. Called on
    /// every new diagnostics sample of the old controller while this one is in shadow: the
    /// first call hands the state over, later ones keep the gait phase and period in step
    /// (the two variants may time their gaits differently). `false`: this variant cannot
    /// take over a walking robot.
    fn take_over(&mut self, _from: &ControllerDiagnostics) -> bool {
        false
    }

    /// The old controller has stopped: the gait goes back to this variant's own timing.
    fn end_take_over(&mut self) {}
}
