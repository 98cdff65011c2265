//! The terrain evaluator node: reads the estimate, the sensor's contact flags and the
//! controller's diagnostics (never ground truth) and publishes a terrain assessment each step.
//! An operator's motion command, or another controller instance, is a new walk for paper A's
//! normalization (`Evaluator::restart_walk`).
//!
//! ```toml
//! [[node]]
//! name = "terrain"
//! kind = "terrain"
//! rate_hz = 500.0
//! [node.params.complexity]   # terrain::ComplexityConfig, every field optional
//! rho = [0.5, 0.5, 0.5]
//! [node.params.taac]         # terrain::TaacConfig, every field optional
//! window = 500
//! ```

use anyhow::{Context, Result};
use kennel_runtime::{InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError};
use shared_types::{
    ControllerDiagnostics, Estimate, MotionCommand, SensorSample, TerrainAssessment, topics,
};
use terrain::{Evaluator, TerrainConfig};

kennel_runtime::count_allocations!();

struct TerrainTask {
    evaluator: Evaluator,
    estimate: InputHandle<Estimate>,
    sensor: InputHandle<SensorSample>,
    diagnostics: InputHandle<ControllerDiagnostics>,
    /// Operator commands to the controllers (`kennel command`); the newest one's seq.
    motion: InputHandle<MotionCommand>,
    motion_seq: Option<u64>,
    terrain: OutputHandle<TerrainAssessment>,
}

impl Task for TerrainTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        // A commanded speed or gait is a new walk, whose sway is no terrain.
        if let Some(seq) = ctx.input(&self.motion).map(|m| m.header.seq)
            && self.motion_seq != Some(seq)
        {
            self.motion_seq = Some(seq);
            self.evaluator.restart_walk();
        }
        // An estimate from a filter that has not levelled itself yet is no estimate.
        let estimate = ctx
            .input(&self.estimate)
            .copied()
            .filter(|e| e.aligned == 1);
        let contact = ctx.input(&self.sensor).map(|s| s.foot_contact);
        let diagnostics = ctx.input(&self.diagnostics).copied();
        // Evaluate only with all three inputs; otherwise republish the last assessment so the
        // controller always has one. A refused (non-finite) input is counted in the stats.
        if let (Some(e), Some(c), Some(d)) = (estimate, contact, diagnostics) {
            let _ = self.evaluator.step(&e, &c, &d);
        }
        ctx.publish(&self.terrain, self.evaluator.assessment())
    }

    fn rejected_inputs(&self) -> u64 {
        self.evaluator.stats().rejected_inputs
    }

    fn fault_events(&self) -> u64 {
        self.evaluator.stats().support_fallbacks
    }
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<()> {
    let mut node = Node::from_env()?;
    // TerrainConfig denies unknown fields, so a misspelled parameter fails the start.
    let params: TerrainConfig = node.params()?;
    let evaluator = Evaluator::new(params).context("params")?;
    let estimate = node.input(topics::ESTIMATE, Lag::SameTick)?;
    let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
    // The assessment is computed from the estimate (as a controller's command is), so it
    // carries the estimate's origin, not a newer sensor sample's.
    node.origin_from(&estimate);
    // During a controller swap two instances publish diagnostics: only the active one's count
    // (the first controller is instance 1; the orchestrator's Activate moves it on).
    let diagnostics = node.input_of_instance(
        topics::CONTROLLER_DIAGNOSTICS,
        Lag::SameTick,
        |d: &ControllerDiagnostics| d.controller_instance,
        1,
    )?;
    // Not waited for: commands are rare, and none may come.
    let motion = node.input(topics::MOTION_COMMAND, Lag::Newest)?;
    let terrain = node.output(topics::TERRAIN)?;
    node.run(TerrainTask {
        evaluator,
        estimate,
        sensor,
        diagnostics,
        motion,
        motion_seq: None,
        terrain,
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_parse_with_defaults_and_reject_unknown_fields() {
        let p: TerrainConfig = toml::from_str("").expect("empty params");
        assert_eq!(p, TerrainConfig::default());
        let p: TerrainConfig =
            toml::from_str("[complexity]\nmomentum_window = 50\n[taac]\ngain = [2.0, 2.0, 0.0]\n")
                .expect("params");
        assert_eq!(p.complexity.momentum_window, 50);
        assert!(Evaluator::new(p).is_ok());
        assert!(toml::from_str::<TerrainConfig>("robot = \"a1\"\n").is_err());
        let bad: TerrainConfig = toml::from_str("[taac]\nwindow = 1\n").expect("parses");
        assert!(Evaluator::new(bad).is_err());
    }
}
