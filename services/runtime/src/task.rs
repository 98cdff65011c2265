use crate::ports::{ErasedInput, ErasedOutput, InputPort, OutputPort, Stamp};
use crate::{InputHandle, OutputHandle, TaskError};
use iceoryx2::prelude::ZeroCopySend;
use shared_types::WireSample;

/// One node's algorithm. The runtime calls [`Task::step`] once per acting tick, after the
/// required inputs for that tick have arrived (lockstep) or at the node's period (realtime).
/// A step must not allocate, lock or do I/O: the runtime counts its allocations.
pub trait Task {
    /// Computes and publishes this tick's outputs.
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError>;

    /// Inputs this task rejected so far (non-finite values, wrong source), for the status.
    fn rejected_inputs(&self) -> u64 {
        0
    }

    /// Task-specific fault events so far (e.g. safe-mode entries), for the status.
    fn fault_events(&self) -> u64 {
        0
    }

    /// Writes what the steps since the last call have to say once (a resume, a start-up
    /// choice refused), off the step's timed work: the runtime calls it after every step, so a
    /// step itself does no I/O. Default: nothing to say.
    fn report(&mut self) {}

    /// Called once after the last step, before the node exits (not on the hot path).
    fn finish(&mut self) -> Result<(), TaskError> {
        Ok(())
    }
}

/// What a step sees: its tick, simulated time, inputs and outputs.
pub struct StepContext<'a> {
    pub(crate) inputs: &'a [Box<dyn ErasedInput>],
    pub(crate) outputs: &'a mut [Box<dyn ErasedOutput>],
    /// What the step's outputs are stamped with (their origin, [`crate::Node::origin_from`]).
    pub(crate) stamp: Stamp,
    /// The step's own tick and simulated time: the newest of its same-tick inputs.
    pub(crate) tick: u64,
    pub(crate) sim_time_ns: u64,
    pub(crate) step_index: u64,
}

impl StepContext<'_> {
    /// Plant tick this step acts on.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time of the tick, s.
    pub fn sim_time(&self) -> f64 {
        self.sim_time_ns as f64 * 1e-9
    }

    /// Simulated time of the tick, ns.
    pub fn sim_time_ns(&self) -> u64 {
        self.sim_time_ns
    }

    /// The step's index among this node's steps, from 0.
    pub fn step_index(&self) -> u64 {
        self.step_index
    }

    /// The input sample in use for this tick (`None` before the producer's first sample).
    pub fn input<T: WireSample + ZeroCopySend>(&self, handle: &InputHandle<T>) -> Option<&T> {
        self.inputs[handle.index]
            .as_any()
            .downcast_ref::<InputPort<T>>()
            .and_then(|port| port.latest())
    }

    /// Every sample of an input opened with [`crate::Node::input_every_sample`] taken for this
    /// step, oldest first; its last is [`StepContext::input`]'s. Empty for other inputs and
    /// where nothing new arrived.
    pub fn inputs_this_step<T: WireSample + ZeroCopySend>(&self, handle: &InputHandle<T>) -> &[T] {
        self.inputs[handle.index]
            .as_any()
            .downcast_ref::<InputPort<T>>()
            .map_or(&[], |port| port.spanned())
    }

    /// Wall time (`CLOCK_MONOTONIC`, ns) at which this node took the input's current sample
    /// from shared memory (0 before the first), for latency tracing.
    pub fn input_received_wall_ns<T: WireSample + ZeroCopySend>(
        &self,
        handle: &InputHandle<T>,
    ) -> u64 {
        self.inputs[handle.index]
            .as_any()
            .downcast_ref::<InputPort<T>>()
            .map_or(0, |port| port.received_wall_ns())
    }

    /// Publishes `sample`; the runtime stamps its header.
    pub fn publish<T: WireSample + ZeroCopySend>(
        &mut self,
        handle: &OutputHandle<T>,
        sample: T,
    ) -> Result<(), TaskError> {
        let stamp = self.stamp;
        match self.outputs[handle.index]
            .as_any_mut()
            .downcast_mut::<OutputPort<T>>()
        {
            Some(port) => {
                let published = port.send(sample, stamp)?;
                if stamp.origin_at_publish {
                    // The step's later samples (the plant's ground truth) name the same instant.
                    self.stamp.origin_wall_ns = published;
                    self.stamp.origin_at_publish = false;
                }
                Ok(())
            }
            None => Err(TaskError::Other(
                "output handle does not match its port type".into(),
            )),
        }
    }
}
