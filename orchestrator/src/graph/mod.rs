//! Graph files: which nodes to launch, at which rates, with which parameters. TOML, unknown
//! keys are errors, and every error names the file and the field.

use kennel_runtime::{ClockMode, WaitMode};
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

mod overrides;
mod producers;
pub use overrides::{Override, describe as describe_overrides};
use producers::{check_producers, needed, producers, unpublished_message};

/// The graph `kennel run` uses when no file is given.
pub const DEFAULT_GRAPH: &str = include_str!("../../../graphs/default.toml");
/// Name shown for the embedded default graph.
pub const DEFAULT_GRAPH_NAME: &str = "<embedded graphs/default.toml>";

/// Built-in node kinds and the executable each runs.
pub const KINDS: &[(&str, &str)] = &[
    ("sim_plant", "sim_plant"),
    ("estimator", "estimator"),
    ("terrain", "terrain"),
    ("controller", "controller"),
    ("recorder", "recorder"),
];
/// The kind that assesses the terrain.
pub const TERRAIN_KIND: &str = "terrain";
/// The kind that records the run; it is stopped last so it keeps every sample.
pub const RECORDER_KIND: &str = "recorder";
/// Longest time any field may give, s (115 days): far beyond a run, and far below what a
/// `Duration` or a deadline on the monotonic clock can hold.
const MAX_SECONDS: f64 = 1e7;
/// Longest node name: what its process can name its iceoryx2 node.
const MAX_NODE_NAME_LEN: usize = kennel_runtime::MAX_NODE_NAME_LEN;
// The node's config file is `<name>.toml` in the run's directory: it must fit a file name.
const _: () = assert!(MAX_NODE_NAME_LEN + ".toml".len() <= 255);
/// The kind whose node is the run's clock.
pub const PLANT_KIND: &str = "sim_plant";
/// The kind that publishes the estimate; restarted, it resumes from its predecessor's last.
pub const ESTIMATOR_KIND: &str = "estimator";
/// The kind that commands the joints; restarted, it takes over its predecessor's gait.
pub const CONTROLLER_KIND: &str = "controller";

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Graph {
    /// Human-readable name.
    #[serde(default)]
    pub name: String,
    pub clock: ClockMode,
    /// Run length in simulated (lockstep) or wall (realtime) seconds; 0 runs until Ctrl-C.
    pub duration_s: f64,
    #[serde(default)]
    pub seed: u64,
    /// The run's tick rate; defaults to the plant node's rate.
    pub tick_rate_hz: Option<f64>,
    #[serde(default = "default_wait")]
    pub wait: WaitMode,
    #[serde(default = "default_ready_timeout")]
    pub ready_timeout_s: f64,
    #[serde(default = "default_stall_timeout")]
    pub stall_timeout_s: f64,
    #[serde(default = "default_heartbeat")]
    pub heartbeat_s: f64,
    #[serde(rename = "node")]
    pub nodes: Vec<GraphNode>,
    /// Controller swaps at given times (realtime runs).
    #[serde(default, rename = "swap")]
    pub swaps: Vec<Swap>,
}

impl Graph {
    /// The graph with a lockstep clock, for the commands that need one whatever the file
    /// says (accuracy, replay, compare). Restart policies and live swaps are dropped: in
    /// lockstep a restarted or swapped-in process cannot join a running tick, so the check
    /// refuses them, and these commands run one controller from start to end.
    pub fn into_lockstep(mut self) -> Self {
        self.clock = ClockMode::Lockstep;
        for node in &mut self.nodes {
            node.restart = None;
        }
        self.swaps.clear();
        self
    }
}

/// A live controller swap: at `at_s` a new process of `node` with variant `to` takes over the
/// running one, runs in shadow for `shadow_s`, then becomes the plant's command source.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Swap {
    pub node: String,
    pub to: String,
    /// Run time of the swap's start, s (wall time since the start: realtime only).
    pub at_s: f64,
    /// Shadow time before the switch-over, s: at least half a gait cycle, so that a swing
    /// under way at the hand-over has ended and the new controller's own lift-off points hold.
    #[serde(default = "default_shadow")]
    pub shadow_s: f64,
}

fn default_shadow() -> f64 {
    0.3
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphNode {
    pub name: String,
    /// A built-in kind (see [`KINDS`]) ...
    pub kind: Option<String>,
    /// ... or an external command: program and arguments.
    pub command: Option<Vec<String>>,
    pub rate_hz: f64,
    /// Realtime: where in its period the node steps, s (default by kind: [`default_phase`]).
    pub phase_s: Option<f64>,
    /// Restart the node when it dies (realtime runs only).
    pub restart: Option<RestartPolicy>,
    #[serde(default)]
    pub params: toml::Table,
}

/// What the orchestrator does when a node dies during a run.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestartPolicy {
    /// Restarts allowed over the run; one more death ends the run with an error.
    pub limit: u32,
    /// Wait before each restart, s.
    #[serde(default = "default_backoff")]
    pub backoff_s: f64,
}

fn default_backoff() -> f64 {
    0.05
}

fn default_wait() -> WaitMode {
    WaitMode::default()
}
fn default_ready_timeout() -> f64 {
    10.0
}
fn default_stall_timeout() -> f64 {
    10.0
}
fn default_heartbeat() -> f64 {
    0.1
}

/// A graph error, already naming the file and the field.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct GraphError {
    pub file: String,
    pub message: String,
}

/// The phase in its period at which a realtime node of `kind` steps, as a fraction of the
/// plant's tick: each consumer a quarter tick after its producer, so it reads the sample of the
/// same tick (the plant's step, 2 substeps, takes well under that; docs/architecture.md,
/// Realtime). The terrain evaluator steps with the estimator: its assessment moves over gait
/// cycles, so one tick's age does not matter, and the estimator has the other core. The
/// recorder, which takes every queued sample whenever it steps, comes last, out of the loop's way.
pub fn default_phase(kind: Option<&str>) -> f64 {
    match kind {
        Some(ESTIMATOR_KIND | TERRAIN_KIND) => 0.25,
        Some(CONTROLLER_KIND) => 0.5,
        Some(RECORDER_KIND) => 0.75,
        _ => 0.0,
    }
}

/// A node ready to launch.
#[derive(Debug, Clone)]
pub struct ResolvedNode {
    pub index: u32,
    pub spec: GraphNode,
    /// Realtime: the node's phase in its period, s (the graph's or its kind's default).
    pub phase_s: f64,
    pub program: PathBuf,
    pub args: Vec<String>,
    pub is_plant: bool,
    pub is_recorder: bool,
}

/// A validated graph.
#[derive(Debug, Clone)]
pub struct ResolvedGraph {
    pub source: String,
    pub text: String,
    pub graph: Graph,
    pub tick_rate_hz: f64,
    pub nodes: Vec<ResolvedNode>,
    /// Every topic the graph's nodes publish (and the orchestrator feeds); `None` if an
    /// external `command` node's are unknown.
    pub producers: Option<Vec<&'static str>>,
}

impl ResolvedGraph {
    /// What the graph holds that no node reads, for `kennel check` and `kennel run` to say
    /// (not errors): each controller's tables of other variants (see
    /// [`crate::node_check::unread_variant_tables`]), as `node 'NAME': ...`.
    pub fn notes(&self) -> Vec<String> {
        self.nodes
            .iter()
            .filter(|n| n.spec.kind.as_deref() == Some(CONTROLLER_KIND))
            .flat_map(|n| {
                let swaps_to: Vec<&str> = self
                    .graph
                    .swaps
                    .iter()
                    .filter(|s| s.node == n.spec.name)
                    .map(|s| s.to.as_str())
                    .collect();
                crate::node_check::unread_variant_tables(&n.spec.params, &swaps_to)
                    .into_iter()
                    .map(|note| format!("node '{}': {note}", n.spec.name))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// Plant ticks of the run (0: unbounded).
    pub fn ticks(&self) -> u64 {
        (self.graph.duration_s * self.tick_rate_hz).round() as u64
    }

    /// Why a controller of this graph that reads `reads` (a live swap's new variant) could not
    /// run as configured: the first topic it needs that no node publishes, with what to add.
    /// `None`: every one has a producer, or the graph has an external node (unknown topics).
    pub fn unpublished_input(&self, who: &str, reads: &[&'static str]) -> Option<String> {
        let producers = self.producers.as_ref()?;
        let clock = self.graph.clock;
        let topic = needed(reads, clock).find(|t| !producers.contains(t))?;
        Some(unpublished_message(who, topic, clock))
    }
}

/// Reads a graph file (or the embedded default), changes it by `overrides` (`--set`, none
/// for the file as it is), and validates the result. The changed graph is named `<file> with --set ...` in errors and
/// recordings, and its text is the changed one, so a recording holds the graph that ran.
pub fn load(path: Option<&Path>, overrides: &[Override]) -> Result<ResolvedGraph, GraphError> {
    let (source, text) = match path {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| GraphError {
                file: p.display().to_string(),
                message: format!("cannot read: {e}"),
            })?;
            (p.display().to_string(), text)
        }
        None => (DEFAULT_GRAPH_NAME.to_string(), DEFAULT_GRAPH.to_string()),
    };
    if overrides.is_empty() {
        return parse(&source, &text);
    }
    let changed = overrides::apply_all(&text, overrides).map_err(|message| GraphError {
        file: source.clone(),
        message,
    })?;
    if toml::from_str::<Graph>(&changed).is_err() {
        return Err(type_error(&source, &text, overrides));
    }
    parse(
        &format!("{source} {}", overrides::describe(overrides)),
        &changed,
    )
}

/// Why a graph changed by `--set`s does not read as a graph, told against what the user
/// wrote: the file's own error with its own lines, or else the first `--set` that breaks it
/// (the changed text is regenerated, so its line numbers are no one's).
fn type_error(source: &str, text: &str, overrides: &[Override]) -> GraphError {
    // Only whether the file reads as a graph: a value out of range there may be one a
    // `--set` changes, and would hide the `--set` that does not read.
    if toml::from_str::<Graph>(text).is_err()
        && let Err(e) = parse(source, text)
    {
        return e;
    }
    let breaking = overrides.iter().find_map(|o| {
        let changed = overrides::apply_all(text, std::slice::from_ref(o)).ok()?;
        let e = toml::from_str::<Graph>(&changed).err()?;
        Some(format!("{o}: {}", e.message()))
    });
    match breaking {
        Some(message) => GraphError {
            file: source.to_string(),
            message,
        },
        None => GraphError {
            file: format!("{source} {}", overrides::describe(overrides)),
            message: "the changes together do not make a graph".into(),
        },
    }
}

/// Parses and validates graph text; `source` names it in errors.
pub fn parse(source: &str, text: &str) -> Result<ResolvedGraph, GraphError> {
    let err = |message: String| GraphError {
        file: source.to_string(),
        message,
    };
    let graph: Graph =
        toml::from_str(text).map_err(|e| err(e.to_string().trim_end().to_string()))?;
    validate(graph, source, text, &[])
}

/// Validates a graph changed after parsing (e.g. a command-line override).
pub fn revalidate(source: &str, text: &str, graph: Graph) -> Result<ResolvedGraph, GraphError> {
    validate(graph, source, text, &[])
}

/// Validates a graph whose topics `fed` the orchestrator publishes itself (replay's feeder of
/// recorded samples), so no node needs to produce them.
pub fn revalidate_fed(
    source: &str,
    text: &str,
    graph: Graph,
    fed: &[&'static str],
) -> Result<ResolvedGraph, GraphError> {
    validate(graph, source, text, fed)
}

/// What is wrong with a run length (`duration_s`, `--duration`), if anything: it is zero
/// (until stopped) or positive, at most [`MAX_SECONDS`].
fn duration_problem(duration_s: f64) -> Option<String> {
    (!(0.0..=MAX_SECONDS).contains(&duration_s))
        .then(|| format!("must be zero or positive, at most {MAX_SECONDS} s"))
}

/// A `--duration` is held to the rule of a graph's `duration_s` and named as the flag: the
/// commands that set the length themselves called a negative one missing, or blamed the file.
pub fn check_duration_flag(duration_s: f64) -> anyhow::Result<()> {
    match duration_problem(duration_s) {
        Some(problem) => anyhow::bail!("--duration {duration_s}: {problem}"),
        None => Ok(()),
    }
}

/// The length of a run that `what` (a command) needs bounded: `--duration` if given, else the
/// graph's `duration_s` (from `source`); a 0 is refused naming whichever set it.
pub fn bounded_duration(
    what: &str,
    source: &str,
    flag: Option<f64>,
    duration_s: f64,
) -> anyhow::Result<f64> {
    if let Some(d) = flag {
        check_duration_flag(d)?;
        if d == 0.0 {
            anyhow::bail!("--duration 0: {what} needs a bounded run (0 runs until Ctrl-C)");
        }
        return Ok(d);
    }
    if duration_s <= 0.0 {
        anyhow::bail!(
            "{source}: duration_s = {duration_s}: {what} needs a bounded run; give --duration"
        );
    }
    Ok(duration_s)
}

/// Kinds that model the robot and take its `params.robot` (default "a1").
const ROBOT_KINDS: [&str; 3] = [PLANT_KIND, ESTIMATOR_KIND, CONTROLLER_KIND];

/// Every node that models the robot must model the plant's: an estimator or controller with
/// another robot's legs runs without an error but acts on wrong kinematics.
fn check_robots(graph: &Graph, plant: &GraphNode) -> Result<(), String> {
    let robot = |n: &GraphNode| {
        n.params
            .get("robot")
            .and_then(|v| v.as_str())
            .unwrap_or("a1")
            .to_string()
    };
    let plant_robot = robot(plant);
    for (i, node) in graph.nodes.iter().enumerate() {
        let models_robot = node
            .kind
            .as_deref()
            .is_some_and(|k| ROBOT_KINDS.contains(&k));
        if models_robot && robot(node) != plant_robot {
            return Err(format!(
                "node[{i}] (name = \"{}\"): params.robot = \"{}\" but the plant \"{}\" simulates \
                 \"{plant_robot}\" (a node without params.robot models \"a1\"; a URDF path is \
                 compared as written, so give every node the same path)",
                node.name,
                robot(node),
                plant.name
            ));
        }
    }
    Ok(())
}

/// Every estimator must start at the plant's heading, within its own prior: yaw is not
/// observable at rest, so a filter told 0 rad on a robot started at 0.5 rad tracks a turned
/// world (GPS takes it back only as the walk's direction shows it). Params that do not parse,
/// or a prior out of its range, are left to the node check, which names the field.
fn check_headings(graph: &Graph, plant: &GraphNode) -> Result<(), String> {
    let Ok(plant_params) =
        crate::node_check::parse::<sim_plant::node_params::PlantParams>(&plant.params)
    else {
        return Ok(());
    };
    let start = plant_params.initial.yaw;
    for (i, node) in graph.nodes.iter().enumerate() {
        if node.kind.as_deref() != Some(ESTIMATOR_KIND) {
            continue;
        }
        let Ok(params) = crate::node_check::parse::<estimator::NodeParams>(&node.params) else {
            continue;
        };
        let init = params.filter.init;
        if !(init.yaw_std > 0.0 && init.yaw_std.is_finite() && init.yaw.is_finite()) {
            continue;
        }
        let apart = (init.yaw - start + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        if init.resume.is_none() && apart.abs() > 3.0 * init.yaw_std {
            return Err(format!(
                "node[{i}] (name = \"{}\"): params.filter.init.yaw = {} but the plant \"{}\" \
                 starts at params.initial.yaw = {start}, more than 3 init.yaw_std ({} rad) \
                 apart: yaw is not observable at rest, so the estimate would start that far off \
                 (give both the same heading, or a wider init.yaw_std for a deliberate error)",
                node.name, init.yaw, plant.name, init.yaw_std
            ));
        }
    }
    Ok(())
}

fn validate(
    mut graph: Graph,
    source: &str,
    text: &str,
    fed: &[&'static str],
) -> Result<ResolvedGraph, GraphError> {
    let err = |message: String| GraphError {
        file: source.to_string(),
        message,
    };
    if graph.nodes.is_empty() {
        return Err(err("the graph has no [[node]]".into()));
    }
    if let Some(problem) = duration_problem(graph.duration_s) {
        return Err(err(format!("duration_s = {}: {problem}", graph.duration_s)));
    }
    for (field, value) in [
        ("ready_timeout_s", graph.ready_timeout_s),
        ("stall_timeout_s", graph.stall_timeout_s),
        ("heartbeat_s", graph.heartbeat_s),
    ] {
        if !(value > 0.0 && value <= MAX_SECONDS) {
            return Err(err(format!(
                "{field} = {value}: must be positive, at most {MAX_SECONDS} s"
            )));
        }
    }
    // A running node is killed after stall_timeout_s without a heartbeat: one shorter than two
    // heartbeats kills healthy nodes between two of theirs.
    if graph.stall_timeout_s < 2.0 * graph.heartbeat_s {
        return Err(err(format!(
            "stall_timeout_s = {} s: must be at least twice heartbeat_s = {} s, or nodes that \
             beat on time are killed as stalled",
            graph.stall_timeout_s, graph.heartbeat_s
        )));
    }
    let mut names = HashSet::new();
    for (i, node) in graph.nodes.iter().enumerate() {
        let at = format!("node[{i}] (name = \"{}\")", node.name);
        if node.name.is_empty()
            || !node
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(err(format!(
                "{at}: field name must be non-empty letters, digits, '-' or '_'"
            )));
        }
        // The node's process opens its iceoryx2 node under this name, and its config file is
        // `<name>.toml`: a longer name passed the check and failed the run.
        if node.name.len() > MAX_NODE_NAME_LEN {
            return Err(err(format!(
                "node[{i}]: field name is {} characters long, at most {MAX_NODE_NAME_LEN}",
                node.name.len()
            )));
        }
        if !names.insert(node.name.as_str()) {
            return Err(err(format!("{at}: duplicate node name \"{}\"", node.name)));
        }
        if !(node.rate_hz > 0.0 && node.rate_hz.is_finite()) {
            return Err(err(format!(
                "{at}: field rate_hz = {}: must be positive",
                node.rate_hz
            )));
        }
        if let Some(policy) = node.restart {
            check_restart(&policy, node, graph.clock)
                .map_err(|m| err(format!("{at}: field restart: {m}")))?;
        }
    }
    for (i, swap) in graph.swaps.iter().enumerate() {
        let at = format!("swap[{i}] (node = \"{}\")", swap.node);
        let Some(node) = graph.nodes.iter().find(|n| n.name == swap.node) else {
            return Err(err(format!("{at}: no node named \"{}\"", swap.node)));
        };
        if node.kind.as_deref() != Some(CONTROLLER_KIND) {
            return Err(err(format!(
                "{at}: only a node of kind \"controller\" can be swapped"
            )));
        }
        if graph.clock != ClockMode::Realtime {
            return Err(err(format!(
                "{at}: needs clock = \"realtime\": in lockstep a new process cannot join a running tick"
            )));
        }
        if !(swap.at_s >= 0.0 && swap.at_s <= MAX_SECONDS) {
            return Err(err(format!(
                "{at}: field at_s = {}: must be >= 0, at most {MAX_SECONDS} s",
                swap.at_s
            )));
        }
        if graph.duration_s > 0.0 && swap.at_s >= graph.duration_s {
            return Err(err(format!(
                "{at}: field at_s = {}: the run ends at duration_s = {} s, before the swap",
                swap.at_s, graph.duration_s
            )));
        }
        if !(swap.shadow_s >= 0.0 && swap.shadow_s <= MAX_SECONDS) {
            return Err(err(format!(
                "{at}: field shadow_s = {}: must be >= 0, at most {MAX_SECONDS} s",
                swap.shadow_s
            )));
        }
        if graph.duration_s > 0.0 && swap.at_s + swap.shadow_s >= graph.duration_s {
            return Err(err(format!(
                "{at}: field shadow_s = {}: the run ends at duration_s = {} s, before the \
                 shadow that starts at {} s is over",
                swap.shadow_s, graph.duration_s, swap.at_s
            )));
        }
        if swap.to.is_empty() {
            return Err(err(format!("{at}: field to must name a variant")));
        }
    }
    if graph.swaps.windows(2).any(|w| w[1].at_s < w[0].at_s) {
        return Err(err("swaps must be listed in order of at_s".to_string()));
    }
    let plants: Vec<&GraphNode> = graph
        .nodes
        .iter()
        .filter(|n| n.kind.as_deref() == Some(PLANT_KIND))
        .collect();
    if plants.len() > 1 {
        return Err(err(format!(
            "{} nodes of kind \"{PLANT_KIND}\": a run has one plant",
            plants.len()
        )));
    }
    if let Some(plant) = plants.first() {
        check_robots(&graph, plant).map_err(err)?;
        check_headings(&graph, plant).map_err(err)?;
    }
    let tick_rate_hz = match (graph.tick_rate_hz, plants.first()) {
        (Some(rate), Some(plant)) if rate != plant.rate_hz => {
            return Err(err(format!(
                "tick_rate_hz = {rate} differs from the plant's rate_hz = {}",
                plant.rate_hz
            )));
        }
        (Some(rate), _) if !(rate > 0.0 && rate.is_finite()) => {
            return Err(err(format!("tick_rate_hz = {rate}: must be positive")));
        }
        (Some(rate), _) => rate,
        (None, Some(plant)) => plant.rate_hz,
        (None, None) => {
            return Err(err(format!(
                "no node of kind \"{PLANT_KIND}\" and no tick_rate_hz: the run has no clock"
            )));
        }
    };
    let plant_index = graph
        .nodes
        .iter()
        .position(|n| n.kind.as_deref() == Some(PLANT_KIND));
    crate::course::resolve(&mut graph, plant_index).map_err(err)?;
    let ticks = graph.duration_s * tick_rate_hz;
    if (ticks - ticks.round()).abs() > 1e-6 {
        return Err(err(format!(
            "duration_s = {}: must be a whole number of ticks at {tick_rate_hz} Hz",
            graph.duration_s
        )));
    }
    check_recorder_paths(&graph).map_err(err)?;
    let mut nodes = Vec::new();
    // Built-in nodes' topics, for the producers check below; None: an external command.
    let mut node_topics: Vec<Option<crate::node_check::NodeTopics>> = Vec::new();
    for (i, node) in graph.nodes.iter().enumerate() {
        let at = format!("node[{i}] (name = \"{}\")", node.name);
        let divisor = tick_rate_hz / node.rate_hz;
        if (divisor - divisor.round()).abs() > 1e-9 || divisor < 1.0 - 1e-9 {
            return Err(err(format!(
                "{at}: field rate_hz = {}: must divide the plant's rate {tick_rate_hz} Hz (e.g. {} or {})",
                node.rate_hz,
                tick_rate_hz,
                tick_rate_hz / 2.0
            )));
        }
        // Every input is a producer at the plant's rate or slower, so a step takes at most
        // `divisor` samples of each.
        if graph.clock == ClockMode::Lockstep
            && divisor.round() > kennel_runtime::SUBSCRIBER_BUFFER as f64
        {
            return Err(err(format!(
                "{at}: field rate_hz = {}: in lockstep a node must step at least every {} plant \
                 ticks (at least {} Hz here): its inputs hold no more unread samples, and the \
                 run would stall",
                node.rate_hz,
                kennel_runtime::SUBSCRIBER_BUFFER,
                tick_rate_hz / kennel_runtime::SUBSCRIBER_BUFFER as f64
            )));
        }
        let period_s = divisor.round() / tick_rate_hz;
        let phase_s = match node.phase_s {
            Some(phase) if !(phase >= 0.0 && phase < period_s) => {
                return Err(err(format!(
                    "{at}: field phase_s = {phase}: must be in [0, {period_s}) s, the node's period"
                )));
            }
            Some(phase) => phase,
            None => default_phase(node.kind.as_deref()) / tick_rate_hz,
        };
        let (program, args) = match (&node.kind, &node.command) {
            (Some(_), Some(_)) => {
                return Err(err(format!("{at}: give either kind or command, not both")));
            }
            (None, None) => return Err(err(format!("{at}: needs a kind or a command"))),
            (Some(kind), None) => {
                let Some((_, exe)) = KINDS.iter().find(|(k, _)| k == kind) else {
                    let known: Vec<&str> = KINDS.iter().map(|(k, _)| *k).collect();
                    return Err(err(format!(
                        "{at}: unknown kind \"{kind}\" (known kinds: {})",
                        known.join(", ")
                    )));
                };
                let swaps: Vec<&Swap> =
                    graph.swaps.iter().filter(|s| s.node == node.name).collect();
                let topics = crate::node_check::check(
                    kind,
                    &node.params,
                    1.0 / tick_rate_hz,
                    graph.seed,
                    &swaps,
                )
                .map_err(|m| err(format!("{at}: {m}")))?;
                node_topics.push(Some(topics));
                let program = find_builtin(exe).ok_or_else(|| {
                    err(format!("{at}: executable \"{exe}\" of kind \"{kind}\" not found beside kennel or on PATH; build the workspace (cargo build --workspace)"))
                })?;
                (program, Vec::new())
            }
            (None, Some(command)) => {
                let Some((program, args)) = command.split_first() else {
                    return Err(err(format!("{at}: field command is empty")));
                };
                let path = find_program(program).ok_or_else(|| {
                    err(format!(
                        "{at}: field command: executable \"{program}\" not found"
                    ))
                })?;
                node_topics.push(None);
                (path, args.to_vec())
            }
        };
        nodes.push(ResolvedNode {
            index: i as u32,
            spec: node.clone(),
            phase_s,
            program,
            args,
            is_plant: node.kind.as_deref() == Some(PLANT_KIND),
            is_recorder: node.kind.as_deref() == Some(RECORDER_KIND),
        });
    }
    let producers = producers(&node_topics, fed);
    if let Some(producers) = &producers {
        check_producers(&graph, &node_topics, producers).map_err(err)?;
    }
    Ok(ResolvedGraph {
        source: source.to_string(),
        text: text.to_string(),
        graph,
        tick_rate_hz,
        nodes,
        producers,
    })
}

fn check_restart(policy: &RestartPolicy, node: &GraphNode, clock: ClockMode) -> Result<(), String> {
    if node.kind.as_deref() == Some(PLANT_KIND) {
        return Err(
            "the plant cannot be restarted: the robot's physical state would be lost".into(),
        );
    }
    if node.kind.as_deref() == Some(RECORDER_KIND) {
        return Err(
            "a recorder cannot be restarted: it would start its file again and lose what it \
             had recorded"
                .into(),
        );
    }
    if clock == ClockMode::Lockstep {
        return Err("needs clock = \"realtime\": in lockstep a restarted node cannot rejoin the tick it died in".into());
    }
    if policy.limit == 0 {
        return Err("limit must be at least 1 (omit restart for none)".into());
    }
    if !(policy.backoff_s >= 0.0 && policy.backoff_s <= MAX_SECONDS) {
        return Err(format!(
            "backoff_s = {}: must be zero or positive, at most {MAX_SECONDS} s",
            policy.backoff_s
        ));
    }
    Ok(())
}

/// Two recorders writing one file would write into each other's records.
fn check_recorder_paths(graph: &Graph) -> Result<(), String> {
    let mut seen: Vec<(PathBuf, usize)> = Vec::new();
    for (i, node) in graph.nodes.iter().enumerate() {
        if node.kind.as_deref() != Some(RECORDER_KIND) {
            continue;
        }
        let Some(path) = node.params.get("path").and_then(|p| p.as_str()) else {
            continue; // the recorder's own check names the missing field
        };
        let file = std::path::absolute(path).unwrap_or_else(|_| PathBuf::from(path));
        if let Some((_, first)) = seen.iter().find(|(f, _)| *f == file) {
            return Err(format!(
                "node[{i}] (name = \"{}\"): field params.path = \"{path}\": node[{first}] (name = \
                 \"{}\") records into the same file",
                node.name, graph.nodes[*first].name
            ));
        }
        seen.push((file, i));
    }
    Ok(())
}

/// Built-in node executables live beside the `kennel` binary (one cargo target dir), else on PATH.
fn find_builtin(exe: &str) -> Option<PathBuf> {
    let beside = std::env::current_exe().ok()?.parent()?.join(exe);
    if is_executable(&beside) {
        return Some(beside);
    }
    find_program(exe)
}

fn find_program(program: &str) -> Option<PathBuf> {
    let path = Path::new(program);
    if program.contains('/') {
        return is_executable(path).then(|| path.to_path_buf());
    }
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|dir| Path::new(dir).join(program))
        .find(|p| is_executable(p))
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    path.metadata()
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph_with(node_lines: &str) -> String {
        format!("clock = \"lockstep\"\nduration_s = 1.0\ntick_rate_hz = 100.0\n{node_lines}")
    }

    /// A realtime graph of a stand-in plant (`tick_rate_hz`) with `nodes` appended.
    fn realtime_with(duration_s: f64, nodes: &str) -> String {
        format!(
            "clock = \"realtime\"\nduration_s = {duration_s:?}\ntick_rate_hz = 100.0\n\
             [[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\n{nodes}"
        )
    }

    #[test]
    fn rejects_a_recorder_that_would_restart_or_share_a_file() {
        let recorder = |name: &str, path: &str, extra: &str| {
            format!(
                "[[node]]\nname = \"{name}\"\nkind = \"recorder\"\nrate_hz = 100.0\n{extra}\
                 [node.params]\npath = \"{path}\"\n"
            )
        };
        let restarted = realtime_with(
            2.0,
            &recorder("rec", "/tmp/x.mcap", "restart = { limit = 1 }\n"),
        );
        let e = parse("g.toml", &restarted).unwrap_err().to_string();
        assert!(
            e.contains("node[1] (name = \"rec\"): field restart") && e.contains("lose"),
            "{e}"
        );
        // The same file named relative to the working directory and absolutely.
        let here = std::env::current_dir().expect("cwd").join("x.mcap");
        let two = realtime_with(
            2.0,
            &format!(
                "{}{}",
                recorder("one", "x.mcap", ""),
                recorder("two", &here.display().to_string(), "")
            ),
        );
        let e = parse("g.toml", &two).unwrap_err().to_string();
        assert!(
            e.contains("node[2] (name = \"two\"): field params.path")
                && e.contains("node[1] (name = \"one\") records into the same file"),
            "{e}"
        );
    }

    #[test]
    fn rejects_times_a_deadline_cannot_hold_and_a_swap_after_the_end() {
        let huge = realtime_with(2.0, "").replace(
            "tick_rate_hz = 100.0",
            "tick_rate_hz = 100.0\nready_timeout_s = 1e20",
        );
        let e = parse("g.toml", &huge).unwrap_err().to_string();
        assert!(
            e.contains("ready_timeout_s = 100000000000000000000") && e.contains("at most"),
            "{e}"
        );
        let late = |at_s: f64| {
            realtime_with(
                2.0,
                &format!(
                    "[[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 100.0\n\
                     [[swap]]\nnode = \"controller\"\nto = \"zmp\"\nat_s = {at_s:?}\n"
                ),
            )
        };
        let e = parse("g.toml", &late(2.0)).unwrap_err().to_string();
        assert!(
            e.contains("swap[0]") && e.contains("field at_s = 2") && e.contains("before the swap"),
            "{e}"
        );
        // The default shadow of 0.3 s from 1.8 s would end after the run.
        let e = parse("g.toml", &late(1.8)).unwrap_err().to_string();
        assert!(
            e.contains("swap[0]") && e.contains("field shadow_s = 0.3") && e.contains("before the"),
            "{e}"
        );
        // (This graph's controller has no variant: only that is wrong with it.)
        let e = parse("g.toml", &late(1.6)).unwrap_err().to_string();
        assert!(!e.contains("shadow_s") && e.contains("variant"), "{e}");
    }

    #[test]
    fn rejects_a_lockstep_node_slower_than_its_inputs_can_wait_for() {
        let node = |rate: f64| {
            format!(
                "clock = \"lockstep\"\nduration_s = 1.0\ntick_rate_hz = 1000.0\n\
                 [[node]]\nname = \"slow\"\ncommand = [\"/bin/true\"]\nrate_hz = {rate:?}\n"
            )
        };
        let e = parse("g.toml", &node(25.0)).unwrap_err().to_string();
        assert!(
            e.contains("g.toml")
                && e.contains("node[0] (name = \"slow\")")
                && e.contains("rate_hz = 25")
                && e.contains("31.25 Hz"),
            "{e}"
        );
        assert!(parse("g.toml", &node(31.25)).is_ok());
        assert!(parse("g.toml", &node(50.0)).is_ok());
        let realtime = node(25.0).replace("lockstep", "realtime");
        assert!(parse("g.toml", &realtime).is_ok());
    }

    #[test]
    fn rejects_a_rate_that_does_not_divide_the_tick_rate() {
        let text =
            graph_with("[[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 30.0\n");
        let e = parse("g.toml", &text).unwrap_err().to_string();
        assert!(
            e.contains("g.toml") && e.contains("rate_hz = 30") && e.contains("must divide"),
            "{e}"
        );
    }

    #[test]
    fn a_phase_outside_the_nodes_period_is_refused_naming_the_node() {
        // 10 Hz at a 100 Hz tick: the period is 0.1 s.
        for phase in ["0.1", "-0.01", "nan"] {
            let text = graph_with(&format!(
                "[[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 10.0\nphase_s = {phase}\n"
            ));
            let e = parse("g.toml", &text).unwrap_err().to_string();
            assert!(
                e.contains("g.toml")
                    && e.contains("node[0] (name = \"a\")")
                    && e.contains("phase_s"),
                "{phase}: {e}"
            );
        }
        let text = graph_with(
            "[[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 10.0\nphase_s = 0.095\n",
        );
        let graph = parse("g.toml", &text).expect("a phase inside the period");
        assert_eq!(graph.nodes[0].phase_s, 0.095);
    }

    /// Each consumer of the control loop steps after its producer within the plant's tick.
    #[test]
    fn default_phases_follow_the_loop_from_plant_to_controller() {
        let phase = |kind| default_phase(Some(kind));
        assert_eq!(phase(PLANT_KIND), 0.0);
        assert!(phase(ESTIMATOR_KIND) > phase(PLANT_KIND));
        assert!(phase(CONTROLLER_KIND) > phase(ESTIMATOR_KIND));
        assert!(phase(CONTROLLER_KIND) > phase(TERRAIN_KIND));
        assert!(phase(RECORDER_KIND) > phase(CONTROLLER_KIND) && phase(RECORDER_KIND) < 1.0);
        assert_eq!(default_phase(None), 0.0);
    }

    /// A `--set` of the wrong type is named, not a line of the regenerated text (whose
    /// numbers were off from the user's file); an error of the file itself keeps its line.
    #[test]
    fn a_set_of_the_wrong_type_is_named_not_a_line() {
        let dir = std::env::temp_dir().join(format!("kennel-set-type-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let graph = dir.join("g.toml");
        let text = "# a comment the regenerated text drops\n\nclock = \"lockstep\"\n\
                    duration_s = 1.0\ntick_rate_hz = 100.0\n\
                    [[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 100.0\n";
        std::fs::write(&graph, text).expect("graph");
        let set = |spec: &str| spec.parse::<Override>().expect("a --set");
        let e = load(Some(&graph), &[set("seed=2"), set("duration_s=abc")])
            .expect_err("a string duration")
            .to_string();
        assert!(
            e.contains("--set duration_s=abc: invalid type: string \"abc\", expected f64")
                && !e.contains("line"),
            "{e}"
        );
        // A value out of range in the file, which a --set fixes, does not hide the bad one.
        std::fs::write(
            &graph,
            text.replace("duration_s = 1.0", "duration_s = -1.0"),
        )
        .expect("graph");
        let e = load(
            Some(&graph),
            &[set("duration_s=2"), set("tick_rate_hz=fast")],
        )
        .expect_err("a string rate")
        .to_string();
        assert!(e.contains("--set tick_rate_hz=fast: invalid type"), "{e}");
        std::fs::write(&graph, text.replace("1.0", "\"one\"")).expect("graph");
        let e = load(Some(&graph), &[set("seed=2")])
            .expect_err("the file's own error")
            .to_string();
        assert!(e.contains("line 4") && !e.contains("--set"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Every name the check passes is one a node runs with: iceoryx2 refused a 200-letter one
    /// at `kennel run`, and a 300-letter one could not name its config file.
    #[test]
    fn a_node_name_is_at_most_what_its_process_can_open() {
        let named = |len: usize| {
            let node = format!(
                "[[node]]\nname = \"{}\"\ncommand = [\"/bin/true\"]\nrate_hz = 10.0\n",
                "e".repeat(len)
            );
            parse("g.toml", &graph_with(&node))
        };
        assert!(named(MAX_NODE_NAME_LEN).is_ok());
        let e = named(MAX_NODE_NAME_LEN + 1).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "g.toml: node[0]: field name is {} characters long, at most {MAX_NODE_NAME_LEN}",
                MAX_NODE_NAME_LEN + 1
            )
        );
        // iceoryx2 takes the longest such name and no longer one.
        let iceoryx = |len: usize| iceoryx2::prelude::NodeName::new(&"e".repeat(len)).is_ok();
        assert!(iceoryx(MAX_NODE_NAME_LEN) && !iceoryx(MAX_NODE_NAME_LEN + 1));
    }

    #[test]
    fn unknown_keys_name_the_line() {
        let text = graph_with(
            "[[node]]\nname = \"a\"\ncommand = [\"/bin/true\"]\nrate_hz = 10.0\nrat_hz = 1\n",
        );
        let e = parse("g.toml", &text).unwrap_err().to_string();
        assert!(e.contains("rat_hz") && e.contains("line 8"), "{e}");
    }

    #[test]
    fn the_default_graph_parses() {
        let graph: Graph = toml::from_str(DEFAULT_GRAPH).expect("embedded default graph");
        assert!(!graph.nodes.is_empty());
    }
}
