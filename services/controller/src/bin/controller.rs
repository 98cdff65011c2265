//! The controller node: subscribes to what its variant needs and publishes joint commands.

use anyhow::{Context, Result};
use controller::course::{CourseFollower, CourseParams};
use controller::resume::ControllerResume;
use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use controller::stand::{Stand, StandParams};
use controller::variant::Variant;
use controller::zmp::Zmp;
use controller::zmp_params::ZmpParams;
use controller::{ControlInput, Vmc, VmcParams, WholeBody};
use kennel_runtime::{InputHandle, Lag, Node, OutputHandle, StepContext, Task, TaskError};
use robot_model::RobotModel;
use serde::Deserialize;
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

/// The node's parameters: the variant, the instance id, and one table per variant.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    variant: Variant,
    /// Id this instance stamps on its commands (the plant accepts only the active one).
    #[serde(default = "default_instance")]
    instance: u64,
    /// Set by the orchestrator for a live swap: the instance this one takes over from (its
    /// newest diagnostics give the gait phase, forces and commanded velocity).
    #[serde(default)]
    takeover_from: Option<u64>,
    /// Set by the orchestrator for a restart: the dead predecessor's last diagnostics (its
    /// gait, forces and commanded velocity), taken over as in a swap.
    #[serde(default)]
    resume: Option<ControllerResume>,
    /// Robot model: "a1", "paper-b" (embedded URDFs) or a URDF path. Must match the plant's.
    #[serde(default = "default_robot")]
    robot: String,
    /// Walk a path from its start to its end instead of the variant's fixed velocity command.
    #[serde(default)]
    course: Option<CourseParams>,
    #[serde(default)]
    stand: StandParams,
    #[serde(default)]
    vmc: VmcParams,
    #[serde(default)]
    zmp: ZmpParams,
    /// Shared by `sawbc`, `hp` and `sp` (they differ only in the stiffness mode).
    #[serde(default)]
    sawbc: SawbcParams,
}

fn default_instance() -> u64 {
    1
}
fn default_robot() -> String {
    "a1".into()
}

fn load_robot(robot: &str) -> Result<RobotModel> {
    let source = if robot_model::shipped_urdf(robot).is_some() {
        format!("robots/{robot}.urdf (embedded)")
    } else {
        format!("params.robot = \"{robot}\"")
    };
    robot_model::load_robot(robot).context(source)
}

struct StandTask {
    stand: Stand,
    instance: u64,
    sensor: InputHandle<SensorSample>,
    command: OutputHandle<JointCommand>,
}

impl Task for StandTask {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), TaskError> {
        let Some(sensor) = ctx.input(&self.sensor).copied() else {
            return Ok(());
        };
        let command = self.stand.command(ctx.sim_time(), &sensor, self.instance);
        ctx.publish(&self.command, command)
    }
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
            if self.controller.take_over(&from) {
                self.resumed = true;
                eprintln!(
                    "controller: resumed the gait of instance {} from {:.3} s before (params.resume)",
                    r.controller_instance,
                    now.saturating_sub(r.sim_time_ns) as f64 * 1e-9
                );
            } else {
                eprintln!(
                    "controller: this variant cannot take over a walking robot: params.resume \
                     ignored, it starts from a stand"
                );
            }
        }
        self.apply_motion_command(ctx);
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

    /// The newest operator command addressed to this node, once. One the orchestrator checked
    /// but this variant still refuses (or a velocity while a course sets it) counts as a
    /// rejected input and changes nothing.
    fn apply_motion_command(&mut self, ctx: &StepContext<'_>) {
        let Some(command) = ctx.input(&self.motion).copied() else {
            return;
        };
        if self.motion_seq == Some(command.header.seq)
            || !(command.target == self.node_index || command.target == ALL_NODES)
        {
            return;
        }
        self.motion_seq = Some(command.header.seq);
        let mut command = command;
        if self.course.is_some() {
            command.fields &= !shared_types::MOTION_VELOCITY;
        }
        if command.fields == 0 || controller::motion::apply(&mut self.controller, &command).is_err()
        {
            self.rejected += 1;
        }
    }
}

/// How one walking controller process is set up, besides its variant.
struct Setup {
    instance: u64,
    takeover_from: Option<u64>,
    resume: Option<ControllerResume>,
    course: Option<CourseParams>,
}

impl Setup {
    fn of(params: &Params) -> Self {
        Self {
            instance: params.instance,
            takeover_from: params.takeover_from,
            resume: params.resume,
            course: params.course.clone(),
        }
    }
}

/// Wires `controller` to its topics and runs it until the orchestrator stops the node.
fn run_whole_body<C: WholeBody>(mut node: Node, controller: C, setup: Setup) -> Result<()> {
    let Setup {
        instance,
        takeover_from,
        resume,
        course,
    } = setup;
    let course = course
        .map(CourseFollower::new)
        .transpose()
        .context("params.course")?;
    let motion = node.input(topics::MOTION_COMMAND, Lag::Newest)?;
    let node_index = node.config().node_index;
    let estimate = node.input(topics::ESTIMATE, Lag::SameTick)?;
    let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
    // The terrain evaluator reads this controller's diagnostics of the same tick, so its
    // assessment can only be the previous tick's (a same-tick input would deadlock).
    let terrain = if controller.uses_terrain() {
        Some(node.input(topics::TERRAIN, Lag::Ticks(1))?)
    } else {
        None
    };
    let takeover = match takeover_from {
        Some(from) => Some(node.input_of_instance(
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
    let params: Params = node.params()?;
    let setup = Setup::of(&params);
    match params.variant {
        Variant::Stand => {
            let sensor = node.input(topics::SENSOR, Lag::SameTick)?;
            let command = node.output(topics::JOINT_COMMAND)?;
            let task = StandTask {
                stand: Stand::new(params.stand),
                instance: params.instance,
                sensor,
                command,
            };
            node.run(task)?;
        }
        Variant::Vmc => {
            let model = load_robot(&params.robot)?;
            let vmc = Vmc::new(model, params.vmc).context("params.vmc")?;
            run_whole_body(node, vmc, setup)?;
        }
        Variant::TerrainVmc => {
            let model = load_robot(&params.robot)?;
            let vmc = Vmc::terrain_aware(model, params.vmc).context("params.vmc")?;
            run_whole_body(node, vmc, setup)?;
        }
        Variant::Zmp => {
            let model = load_robot(&params.robot)?;
            let zmp = Zmp::new(model, params.zmp).context("params.zmp")?;
            run_whole_body(node, zmp, setup)?;
        }
        Variant::Sawbc | Variant::Hp | Variant::Sp => {
            let mode = match params.variant {
                Variant::Hp => StiffnessMode::FixedHigh,
                Variant::Sp => StiffnessMode::FixedSoft,
                _ => StiffnessMode::Adaptive,
            };
            let model = load_robot(&params.robot)?;
            let sawbc = Sawbc::new(model, params.sawbc, mode).context("params.sawbc")?;
            run_whole_body(node, sawbc, setup)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vmc_params_parse_with_defaults_and_reject_unknown_fields() {
        let text = "variant = \"vmc\"\n[vmc]\nvelocity = [0.3, 0.0]\n[vmc.qp]\nmu = 0.5\n";
        let params: Params = toml::from_str(text).expect("parses");
        assert_eq!(params.variant, Variant::Vmc);
        assert_eq!(params.vmc.velocity, [0.3, 0.0]);
        assert_eq!(params.vmc.qp.mu, 0.5);
        assert_eq!(
            params.vmc.gait_period, 0.45,
            "unset fields keep unitree_guide's values"
        );
        assert_eq!(params.robot, "a1");
        assert!(load_robot(&params.robot).is_ok());
        let typo = "variant = \"vmc\"\n[vmc]\ngait_perid = 0.4\n";
        let err = toml::from_str::<Params>(typo).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("gait_perid")));
        let stand: Params = toml::from_str("variant = \"stand\"").expect("stand still parses");
        assert_eq!(stand.variant, Variant::Stand);
        let tv: Params =
            toml::from_str("variant = \"terrain-vmc\"\n[vmc.terrain]\nmax_complexity = 0.4\n")
                .expect("terrain-vmc parses");
        assert_eq!(tv.variant, Variant::TerrainVmc);
        assert_eq!(tv.vmc.terrain.max_complexity, 0.4);
    }
}
