//! The estimator node: reads the plant's sensor samples (never ground truth), runs paper B's
//! ErKF and publishes an estimate every step.
//!
//! ```toml
//! [[node]]
//! name = "estimator"
//! kind = "estimator"
//! rate_hz = 1000.0
//! [node.params]
//! robot = "a1"            # a1 | paper-b | path to a URDF
//! [node.params.filter]    # estimator::EstimatorConfig, every field optional
//! gps = { gate_chi2 = 16.27 }
//! ```

use anyhow::Result;
use estimator::{Filter, NodeParams, StepOutcome};
use kennel_runtime::{InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError};
use shared_types::{Estimate, SensorSample, topics};

kennel_runtime::count_allocations!();

struct EstimatorTask {
    filter: Filter,
    sensor: InputHandle<SensorSample>,
    estimate: OutputHandle<Estimate>,
    /// Sim time of the previous sample's step, ns (None before the first).
    last_ns: Option<u64>,
    /// Step length before the first pair of steps exists, s.
    nominal_dt: f64,
    /// The filter resumed in the last step: `report` says so.
    resumed: bool,
    /// Level-ground refusals `report` has told of.
    level_ground_refusals_told: u64,
}

impl Task for EstimatorTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let now = ctx.sim_time_ns();
        // Lockstep: dt from sim time, so the run is deterministic whatever the wall clock.
        let dt = match self.last_ns {
            Some(last) => now.saturating_sub(last) as f64 * 1e-9,
            None => self.nominal_dt,
        };
        // Every reading that arrived since the last step: at a lower rate than the plant's the
        // filter propagates with their mean and keeps a fix that fell between its steps. A
        // realtime step that ran before the next reading has none, and leaves the filter
        // alone (its measurements must not be used twice).
        let readings = ctx.inputs_this_step(&self.sensor);
        if !readings.is_empty() {
            if let StepOutcome::Resumed = self.filter.step_readings(readings, dt) {
                self.resumed = true;
            }
            self.last_ns = Some(now);
        }
        ctx.publish(&self.estimate, self.filter.estimate())
    }

    /// What a step found to say once, written after it (a step does no I/O).
    fn report(&mut self) {
        if std::mem::take(&mut self.resumed) {
            let gap_ns = self.filter.stats().resumed_after_ns.unwrap_or(0);
            eprintln!(
                "estimator: resumed from the estimate of {:.3} s before this sample \
                 (init.resume), not aligned at rest",
                gap_ns as f64 * 1e-9
            );
        }
        let refused = self.filter.stats().level_ground_refused;
        if refused > self.level_ground_refusals_told {
            self.level_ground_refusals_told = refused;
            // Once, at the start window's end: the graph said level ground, the legs not.
            eprintln!(
                "estimator: init.level_ground ignored: the feet's plane and the \
                 accelerometer disagree by more than init.level_max_mismatch, or the feet \
                 were not all down for half of init.level_window"
            );
        }
    }

    fn rejected_inputs(&self) -> u64 {
        self.filter.stats().rejected_samples
    }

    fn fault_events(&self) -> u64 {
        self.filter.stats().gated_updates()
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<()> {
    let mut node = Node::from_env()?;
    let params: NodeParams = node.params()?;
    let filter = params.build()?;
    let rate = node.config().rate_hz;
    let sensor = node.input_every_sample(topics::SENSOR, Lag::SameTick)?;
    let estimate = node.output(topics::ESTIMATE)?;
    node.run(EstimatorTask {
        filter,
        sensor,
        estimate,
        last_ns: None,
        nominal_dt: if rate > 0.0 { 1.0 / rate } else { 1e-3 },
        resumed: false,
        level_ground_refusals_told: 0,
    })?;
    Ok(())
}
