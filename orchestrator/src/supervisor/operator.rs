//! Operator commands (`kennel command`): a new velocity, yaw rate or gait timing for a
//! walking controller of a realtime run, kept for any process that replaces it.

use anyhow::Result;
use kennel_runtime::ClockMode;
use shared_types::{MOTION_VELOCITY, MOTION_YAW_RATE, MotionCommand};

use super::Supervisor;
use crate::motion_request::{self, Request as MotionRequest};
use crate::request;

impl Supervisor {
    /// Sends the `kennel command` requests filed in the run directory to their controller.
    /// A request that cannot be sent is answered with the reason and the run goes on.
    pub(super) fn serve_command_requests(&mut self) -> Result<()> {
        for path in request::pending(&self.run.path, request::COMMAND) {
            let outcome = request::take::<MotionRequest>(&path, request::COMMAND)
                .map_err(|e| format!("{e:#}"))
                .and_then(|r| self.command(&r));
            request::answer(&path, outcome);
        }
        Ok(())
    }

    /// Publishes an operator's command to the running process of a controller node.
    fn command(&mut self, request: &MotionRequest) -> Result<String, String> {
        if self.graph.graph.clock != ClockMode::Realtime {
            return Err(
                "commands need clock = \"realtime\": in lockstep a command from outside \
                        would land on no defined tick, and the run would no longer be \
                        reproducible"
                    .into(),
            );
        }
        let command = request.command().map_err(|e| format!("{e:#}"))?;
        let Some(i) = self.running_process_of(&request.node) else {
            return Err(format!("no running node named '{}'", request.node));
        };
        let spec = &self.processes[i].node.spec;
        if spec.kind.as_deref() != Some("controller") {
            return Err(format!("node '{}' is not a controller", request.node));
        }
        if command.fields & (MOTION_VELOCITY | MOTION_YAW_RATE) != 0
            && spec.params.contains_key("course")
        {
            return Err(format!(
                "node '{}' follows its params.course, which sets the velocity; only \
                 --gait-period and --duty-factor apply",
                request.node
            ));
        }
        let merged = motion_request::merge(self.commanded.get(&request.node), &command);
        self.commanded.insert(request.node.clone(), merged);
        // During a swap's shadow the node has two processes: the old one drives and the new
        // one follows, and both walk what the operator asks from now on.
        let targets: Vec<u32> = self
            .processes
            .iter()
            .filter(|p| p.name() == request.node && p.exit.is_none())
            .map(|p| p.node.index)
            .collect();
        for &index in &targets {
            self.publish_motion(command, index)?;
        }
        let nodes: Vec<String> = targets.iter().map(u32::to_string).collect();
        Ok(format!(
            "kennel: sent to '{}' (node {}): {}",
            request.node,
            nodes.join(" and "),
            motion_request::describe(&command)
        ))
    }

    pub(super) fn publish_motion(
        &mut self,
        mut command: MotionCommand,
        target: u32,
    ) -> Result<(), String> {
        command.target = target;
        self.motion_tx
            .publish(command)
            .map(drop)
            .map_err(|e| format!("publishing the command: {e}"))
    }
}
