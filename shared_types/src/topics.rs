//! Every topic of a run, with its payload type. No process spells a service name by hand: the
//! runtime turns a [`Topic`] into the run's service name `kennel/<run id>/<topic>`.

use crate::{
    Control, ControllerDiagnostics, Estimate, GroundTruth, JointCommand, MotionCommand, NodeStatus,
    SensorSample, TerrainAssessment, WireSample,
};
use core::marker::PhantomData;

/// A named topic carrying samples of type `T`.
pub struct Topic<T: WireSample> {
    /// Topic name, unique within a run.
    pub name: &'static str,
    _payload: PhantomData<fn() -> T>,
}

impl<T: WireSample> Topic<T> {
    /// A topic by name. Nodes use the constants below; this is for tools and tests that probe
    /// what happens when a process brings another layout to a topic.
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            _payload: PhantomData,
        }
    }

    /// The layout version of the topic's samples ([`crate::WireLayout::LAYOUT_HASH`]).
    pub const fn layout_hash(&self) -> u64 {
        T::LAYOUT_HASH
    }
}

impl<T: WireSample> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T: WireSample> Copy for Topic<T> {}

/// Plant to estimator, terrain evaluator, recorder.
pub const SENSOR: Topic<SensorSample> = Topic::new("sensor");
/// Plant to recorder and evaluation only.
pub const GROUND_TRUTH: Topic<GroundTruth> = Topic::new("ground_truth");
/// Estimator to controller, terrain evaluator.
pub const ESTIMATE: Topic<Estimate> = Topic::new("estimate");
/// Terrain evaluator to controller.
pub const TERRAIN: Topic<TerrainAssessment> = Topic::new("terrain");
/// Controller to plant.
pub const JOINT_COMMAND: Topic<JointCommand> = Topic::new("joint_command");
/// Controller to terrain evaluator, orchestrator, recorder.
pub const CONTROLLER_DIAGNOSTICS: Topic<ControllerDiagnostics> =
    Topic::new("controller_diagnostics");
/// Every node to the orchestrator: heartbeats and loop statistics.
pub const NODE_STATUS: Topic<NodeStatus> = Topic::new("node_status");
/// Orchestrator to every node.
pub const CONTROL: Topic<Control> = Topic::new("control");
/// Orchestrator (`kennel command`) to controllers: velocity and gait timing while walking.
pub const MOTION_COMMAND: Topic<MotionCommand> = Topic::new("motion_command");

/// Names of every topic, for tools that enumerate a run (recorder, cleanup, inspection).
pub const ALL: [&str; 9] = [
    SENSOR.name,
    GROUND_TRUTH.name,
    ESTIMATE.name,
    TERRAIN.name,
    JOINT_COMMAND.name,
    CONTROLLER_DIAGNOSTICS.name,
    NODE_STATUS.name,
    CONTROL.name,
    MOTION_COMMAND.name,
];

/// The layout version of every topic's samples, in [`ALL`]'s order (a recording names it).
pub const LAYOUTS: [u64; ALL.len()] = [
    SENSOR.layout_hash(),
    GROUND_TRUTH.layout_hash(),
    ESTIMATE.layout_hash(),
    TERRAIN.layout_hash(),
    JOINT_COMMAND.layout_hash(),
    CONTROLLER_DIAGNOSTICS.layout_hash(),
    NODE_STATUS.layout_hash(),
    CONTROL.layout_hash(),
    MOTION_COMMAND.layout_hash(),
];
