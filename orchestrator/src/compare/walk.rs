//! Every variant of a comparison walks the same command. Each variant reads its own table of
//! `[node.params]` (`vmc`, `zmp`, `sawbc`), so a graph that sets `[node.params.vmc] velocity`
//! would otherwise have zmp walk its own default: a comparison at two speeds, shown only in
//! the speed column. The graph's own variant's velocity and yaw rate (or `--velocity`) are
//! written into each compared variant's table.

use anyhow::{Result, anyhow, bail};
use controller::node_params::{NodeParams, WalkCommand};
use controller::variant::Variant;

use crate::graph::ResolvedGraph;
use crate::node_check;
use crate::reproduce::experiment::Experiment;

/// The walk every variant is commanded: the velocity and yaw rate of the graph's own variant
/// (its table's, or that variant's defaults), the velocity replaced by `velocity` if given.
/// `None`: nothing to align, because the node follows a `course` (one table for every
/// variant) or stands.
pub fn shared_walk(
    resolved: &ResolvedGraph,
    node: &str,
    velocity: Option<[f64; 2]>,
) -> Result<Option<WalkCommand>> {
    let at = |what: String| anyhow!("{}: node \"{node}\": {what}", resolved.source);
    let spec = resolved
        .graph
        .nodes
        .iter()
        .find(|n| n.name == node)
        .ok_or_else(|| at("not in the graph".into()))?;
    let params: NodeParams = node_check::parse(&spec.params).map_err(at)?;
    if params.course.is_some() {
        if velocity.is_some() {
            bail!(at(
                "--velocity: the node follows its params.course, which sets the velocity".into()
            ));
        }
        return Ok(None);
    }
    // The rule an operator's `kennel command` meets: one rule for a commanded walk.
    if let Some(velocity) = velocity {
        let command = shared_types::MotionCommand {
            fields: shared_types::MOTION_VELOCITY,
            velocity,
            ..shared_types::MotionCommand::default()
        };
        controller::motion::check(&command).map_err(|e| anyhow!("--velocity: {e}"))?;
    }
    Ok(match (params.walk_command(), velocity) {
        (Some(walk), Some(velocity)) => Some(WalkCommand { velocity, ..walk }),
        (None, Some(velocity)) => Some(WalkCommand {
            velocity,
            yaw_rate: 0.0,
        }),
        (walk, None) => walk,
    })
}

/// Writes `walk` into the table `variant` reads, in `e` (the graph with the variant set). A
/// table that sets a different velocity or yaw rate itself is refused unless `forced`
/// (`--velocity`, which then wins): the graph would ask for two walks at once.
pub fn command_walk(
    e: &mut Experiment,
    node: &str,
    variant: &str,
    walk: &WalkCommand,
    forced: bool,
) -> Result<()> {
    // A variant that does not parse is refused by the graph's check, with the node's message.
    let Ok(parsed) = toml::Value::String(variant.to_string()).try_into::<Variant>() else {
        return Ok(());
    };
    if parsed == Variant::Stand {
        return Ok(());
    }
    let table = parsed.params_table();
    let velocity = toml::Value::Array(walk.velocity.iter().map(|&v| v.into()).collect());
    let fields = [
        ("velocity", velocity),
        ("yaw_rate", toml::Value::from(walk.yaw_rate)),
    ];
    for (field, value) in fields {
        let forced_here = forced && field == "velocity";
        if let Some(own) = e.param(node, &[table, field])
            && !same_number(own, &value)
            && !forced_here
        {
            bail!(
                "variant \"{variant}\": [node.params.{table}] {field} = {own} differs from the \
                 graph's own variant's {value}: kennel compare commands every variant the same \
                 walk; set one (or give --velocity)"
            );
        }
        e.set_param(node, &[table, field], value)?;
    }
    Ok(())
}

/// A TOML number as a float (a graph may write `12` for 12.0 s).
pub fn toml_number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Whether two TOML numbers (or arrays of them) are equal, integers read as floats.
fn same_number(a: &toml::Value, b: &toml::Value) -> bool {
    match (a, b) {
        (toml::Value::Array(a), toml::Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| same_number(a, b))
        }
        _ => toml_number(a).is_some_and(|x| toml_number(b) == Some(x)),
    }
}
