//! The controller node: subscribes to what its variant needs and publishes joint commands.

use anyhow::Result;
use controller::course::CourseFollower;
use controller::node_params::{Built, NodeParams};
use controller::resume::ControllerResume;
use controller::stand::Stand;
use controller::{ControlInput, WholeBody};
use kennel_runtime::{InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError};
use shared_types::{
    ALL_NODES, ControllerDiagnostics, Estimate, JointCommand, MotionCommand, SensorSample,
    TerrainAssessment, topics,
};

kennel_runtime::count_allocations!();

/// Ticks without a new sample of the old controller after which a swap's hand-over is over.
const TAKEOVER_QUIET_TICKS: u32 = 10;

/// Joint damping commanded while there is no state to act on, N m s/rad: sim_plant's own safe
/// mode, sent explicitly so that a lockstep tick still gets its command.
const NO_STATE_KD: f64 = 4.0;

struct StandTask {
    stand: Stand,
    instance: u64,
    sensor: InputHandle<SensorSample>,
    command: OutputHandle<JointCommand>,
    /// Published as every controller's: a walking controller swapped in after a stand takes
    /// over from them, and without any it waited for them for good and never commanded.
    diagnostics: OutputHandle<ControllerDiagnostics>,
}

impl Task for StandTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let Some(sensor) = ctx.input(&self.sensor).copied() else {
            return Ok(());
        };
        let command = self.stand.command(ctx.sim_time(), &sensor, self.instance);
        ctx.publish(&self.command, command)?;
        ctx.publish(&self.diagnostics, Stand::diagnostics(self.instance))
    }
}

/// A restart's resume, as the step found it.
enum Notice {
    Resumed { instance: u64, gap_ns: u64 },
    ResumeIgnored,
}

/// A walking variant on the estimator's output, the joint encoders / contact switches and,
/// if it adapts to the terrain, the terrain evaluator's newest assessment.
struct WholeBodyTask<C: WholeBody> {
    controller: C,
    instance: u64,
    estimate: InputHandle<Estimate>,
    sensor: InputHandle<SensorSample>,
    terrain: Option<InputHandle<TerrainAssessment>>,
    /// A swap: the running instance's diagnostics, followed until it stops.
    takeover: Option<InputHandle<ControllerDiagnostics>>,
    /// A restart: the dead predecessor's state, taken over at the first tick with a state.
    resume: Option<ControllerResume>,
    /// The resume was taken over this tick: its gait timing ends after the tick.
    resumed: bool,
    /// What the step has to say once, written by `report` after it.
    notice: Option<Notice>,
    /// Seq of the last diagnostics sample taken over, and ticks since one arrived.
    taken_over_seq: Option<u64>,
    quiet_ticks: u32,
    /// `kennel command`: the operator's newest velocity and gait timing, and the seq of the
    /// one applied last (each is applied once).
    motion: InputHandle<MotionCommand>,
    motion_seq: Option<u64>,
    /// This node's index in the graph: commands name the node they are for.
    node_index: u32,
    course: Option<CourseFollower>,
    command: OutputHandle<JointCommand>,
    diagnostics: OutputHandle<ControllerDiagnostics>,
    rejected: u64,
}

impl<C: WholeBody> Task for WholeBodyTask<C> {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let (Some(estimate), Some(sensor)) = (
            ctx.input(&self.estimate).copied(),
            ctx.input(&self.sensor).copied(),
        ) else {
            return Ok(());
        };
        // A filter that has not levelled itself yet has no state to act on.
        if estimate.aligned != 1 {
            return self.damp(ctx);
        }
        if let Some(handle) = &self.takeover {
            let newest = ctx.input(handle).copied();
            match (newest, self.taken_over_seq) {
                // Nothing is published before the hand-over: a shadow that stood up from
                // scratch would not be a state the robot is in.
                (None, None) => return Ok(()),
                (Some(from), last) if Some(from.header.seq) != last => {
                    if !self.controller.take_over(&from) {
                        return Err(TaskError::Other(format!(
                            "this variant cannot take over a walking robot from instance {}",
                            from.controller_instance
                        )));
                    }
                    self.taken_over_seq = Some(from.header.seq);
                    self.quiet_ticks = 0;
                }
                _ => {
                    // The old controller has gone quiet: it was stopped after the switch-over.
                    self.quiet_ticks += 1;
                    if self.quiet_ticks > TAKEOVER_QUIET_TICKS {
                        self.controller.end_take_over();
                        self.takeover = None;
                    }
                }
            }
        }
        if let Some(r) = self.resume.take() {
            let now = ctx.sim_time_ns();
            let from = r.diagnostics_at(now, &sensor.foot_contact);
            self.resumed = self.controller.take_over(&from);
            self.notice = Some(if self.resumed {
                Notice::Resumed {
                    instance: r.controller_instance,
                    gap_ns: now.saturating_sub(r.sim_time_ns),
                }
            } else {
                Notice::ResumeIgnored
            });
        }
        self.apply_motion_commands(ctx);
        let terrain = self.terrain.as_ref().and_then(|t| ctx.input(t).copied());
        // A non-finite estimate is not acted on.
        let Some(input) = ControlInput::from_estimate(&estimate, &sensor) else {
            self.rejected += 1;
            return self.damp(ctx);
        };
        if let Some(course) = &mut self.course {
            let (_, _, yaw) = input.orientation.euler_angles();
            let c = course.command(&input.position, yaw);
            self.controller.set_command(c.velocity, c.yaw_rate);
        }
        let out = self
            .controller
            .tick(ctx.sim_time(), &input, terrain.as_ref(), self.instance);
        if std::mem::take(&mut self.resumed) {
            // The dead controller sends no more diagnostics to keep in step with.
            self.controller.end_take_over();
        }
        ctx.publish(&self.command, out.command)?;
        ctx.publish(&self.diagnostics, out.diagnostics)
    }

    fn report(&mut self) {
        match self.notice.take() {
            Some(Notice::Resumed { instance, gap_ns }) => eprintln!(
                "controller: resumed the gait of instance {instance} from {:.3} s before \
                 (params.resume)",
                gap_ns as f64 * 1e-9
            ),
            Some(Notice::ResumeIgnored) => eprintln!(
                "controller: this variant cannot take over a walking robot: params.resume \
                 ignored, it starts from a stand"
            ),
            None => {}
        }
    }

    fn rejected_inputs(&self) -> u64 {
        self.rejected
    }

    fn fault_events(&self) -> u64 {
        self.controller.qp_failures()
    }
}

impl<C: WholeBody> WholeBodyTask<C> {
    /// Joint damping and empty diagnostics, stamped with this instance: what the plant's safe
    /// mode would do, published so that consumers waiting in lockstep still get their tick.
    fn damp(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let command = JointCommand {
            kd: [NO_STATE_KD; shared_types::JOINTS],
            controller_instance: self.instance,
            ..JointCommand::default()
        };
        ctx.publish(&self.command, command)?;
        let diagnostics = ControllerDiagnostics {
            controller_instance: self.instance,
            ..ControllerDiagnostics::default()
        };
        ctx.publish(&self.diagnostics, diagnostics)
    }

    /// Every operator command addressed to this node that arrived since the last step, in
    /// order: the orchestrator may publish one for another process right after this one's
    /// (a swap's shadow has two), so the newest alone could be someone else's. One the
    /// orchestrator checked but this variant still refuses (or a velocity while a course sets
    /// it) counts as a rejected input and changes nothing.
    fn apply_motion_commands(&mut self, ctx: &StepContext<'_>) {
        for command in ctx.inputs_this_step(&self.motion) {
            if self.motion_seq == Some(command.header.seq)
                || !(command.target == self.node_index || command.target == ALL_NODES)
            {
                continue;
            }
            self.motion_seq = Some(command.header.seq);
            let mut command = *command;
            if self.course.is_some() {
                command.fields &= !(shared_types::MOTION_VELOCITY | shared_types::MOTION_YAW_RATE);
            }
            if command.fields == 0
                || controller::motion::apply(&mut self.controller, &command).is_err()
            {
                self.rejected += 1;
            }
        }
    }
}

/// How one walking controller process is set up, besides its variant.
struct Setup {
    instance: u64,
    takeover_from: Option<u64>,
    resume: Option<ControllerResume>,
    course: Option<CourseFollower>,
}

/// Wires `controller` to its topics and runs it until the orchestrator stops the node.
fn run_whole_body<C: WholeBody>(mut node: Node, controller: C, setup: Setup) -> Result<()> {
    let Setup {
        instance,
        takeover_from,
        resume,
        course,
    } = setup;
    // The waited-for inputs below are listed for `kennel check` by `Built::waits_for`: keep
    // the two in step.
    let motion = node.input_every_sample(topics::MOTION_COMMAND, Lag::Newest)?;
    let node_index = node.config().node_index;
    let estimate = node.input(topics::ESTIMATE, Lag::SameTick)?;
    let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
    // A command is computed from the estimate, so it carries the estimate's origin (a late
    // estimate's, not the newer sensor sample's).
    node.origin_from(&estimate);
    // The terrain evaluator reads this controller's diagnostics of the same tick, so its
    // assessment can only be the previous tick's (a same-tick input would deadlock).
    let terrain = if controller.uses_terrain() {
        Some(node.input(topics::TERRAIN, Lag::Ticks(1))?)
    } else {
        None
    };
    // The old controller's diagnostics, also after Activate has made this one the active
    // instance: until they stop coming, the robot may still walk on its forces.
    let takeover = match takeover_from {
        Some(from) => Some(node.input_of_one_instance(
            topics::CONTROLLER_DIAGNOSTICS,
            Lag::Newest,
            |d: &ControllerDiagnostics| d.controller_instance,
            from,
        )?),
        None => None,
    };
    let command = node.output(topics::JOINT_COMMAND)?;
    let diagnostics = node.output(topics::CONTROLLER_DIAGNOSTICS)?;
    let task = WholeBodyTask {
        takeover,
        resume,
        resumed: false,
        notice: None,
        taken_over_seq: None,
        quiet_ticks: 0,
        motion,
        motion_seq: None,
        node_index,
        course,
        controller,
        instance,
        estimate,
        sensor,
        terrain,
        command,
        diagnostics,
        rejected: 0,
    };
    node.run(task)?;
    Ok(())
}

fn main() -> std::process::ExitCode {
    kennel_runtime::exit_code(run())
}

fn run() -> Result<()> {
    let mut node = Node::from_env()?;
    let params: NodeParams = node.params()?;
    let (built, course) = params.build()?;
    let setup = Setup {
        instance: params.instance,
        takeover_from: params.takeover_from,
        resume: params.resume,
        course,
    };
    match built {
        Built::Stand(stand) => {
            let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
            let command = node.output(topics::JOINT_COMMAND)?;
            let diagnostics = node.output(topics::CONTROLLER_DIAGNOSTICS)?;
            let task = StandTask {
                stand,
                instance: params.instance,
                sensor,
                command,
                diagnostics,
            };
            node.run(task)?;
        }
        Built::Vmc(vmc) => run_whole_body(node, *vmc, setup)?,
        Built::Zmp(zmp) => run_whole_body(node, *zmp, setup)?,
        Built::Sawbc(sawbc) => run_whole_body(node, *sawbc, setup)?,
    }
    Ok(())
}
