//! Every topic a built-in node needs must have a producer in the graph: in lockstep the run
//! would stall at its first tick, in realtime the node would run as something else than the
//! graph says (`terrain-vmc` without a terrain evaluator walks as `vmc`).

use kennel_runtime::ClockMode;

use super::Graph;

/// Every topic a node of the graph publishes, and those the orchestrator feeds; `None` when
/// the graph has an external `command` node, whose topics are not known before it runs.
pub(super) fn producers(
    topics: &[Option<crate::node_check::NodeTopics>],
    fed: &[&'static str],
) -> Option<Vec<&'static str>> {
    let mut all = fed.to_vec();
    for t in topics {
        all.extend(&t.as_ref()?.publishes);
    }
    Some(all)
}

/// The topics of `reads` a node cannot do its job without in a run on `clock`. In lockstep
/// that is every one (the node waits for each at every tick, so a missing one stalls the
/// run). A realtime node waits for nothing, but without its inputs it still is not what the
/// graph says (`terrain-vmc` without assessments is `vmc`, a controller without an estimate
/// never walks), except the plant's command: a realtime plant holds its safe damping until
/// one comes, so a graph of a plant alone is a run of its own.
pub(super) fn needed<'a>(
    reads: &'a [&'static str],
    clock: ClockMode,
) -> impl Iterator<Item = &'static str> + 'a {
    reads.iter().copied().filter(move |topic| {
        clock == ClockMode::Lockstep || *topic != shared_types::topics::JOINT_COMMAND.name
    })
}

/// Every topic a built-in node needs ([`needed`]) must have a producer: in lockstep the run
/// would stall at its first tick, in realtime the node would run as something else than its
/// kind or variant says. The same for each variant a controller's `[[swap]]` makes it.
pub(super) fn check_producers(
    graph: &Graph,
    topics: &[Option<crate::node_check::NodeTopics>],
    producers: &[&str],
) -> Result<(), String> {
    let clock = graph.clock;
    for (i, (node, t)) in graph.nodes.iter().zip(topics).enumerate() {
        let Some(t) = t else { continue };
        let variant = match node.params.get("variant").and_then(|v| v.as_str()) {
            Some(variant) => format!(", variant = \"{variant}\""),
            None => String::new(),
        };
        let at = format!("node[{i}] (name = \"{}\"{variant})", node.name);
        if let Some(topic) = needed(&t.waits_for, clock).find(|t| !producers.contains(t)) {
            return Err(unpublished_message(&at, topic, clock));
        }
        for (at_s, to, reads) in &t.swaps {
            if let Some(topic) = needed(reads, clock).find(|t| !producers.contains(t)) {
                let at = format!("{at}: its swap at {at_s} s to \"{to}\"");
                return Err(unpublished_message(&at, topic, clock));
            }
        }
    }
    Ok(())
}

/// `who` needs `topic` and no node publishes it: why that matters on `clock`, and what to add.
pub(super) fn unpublished_message(who: &str, topic: &str, clock: ClockMode) -> String {
    let why = match clock {
        ClockMode::Lockstep => format!("waits for topic '{topic}' at every tick in lockstep"),
        ClockMode::Realtime => format!(
            "reads topic '{topic}' at every step (in realtime it would run without it, not as \
             configured)"
        ),
    };
    format!(
        "{who} {why}, and no node of the graph publishes it: {}",
        producer_hint(topic)
    )
}

/// What to add to a graph for `topic`.
pub(super) fn producer_hint(topic: &str) -> String {
    use shared_types::topics;
    let kind = [
        (topics::SENSOR.name, "a node of kind \"sim_plant\""),
        (topics::GROUND_TRUTH.name, "a node of kind \"sim_plant\""),
        (topics::ESTIMATE.name, "a node of kind \"estimator\""),
        (topics::TERRAIN.name, "a node of kind \"terrain\""),
        (
            topics::JOINT_COMMAND.name,
            "a node of kind \"controller\" (or set the plant's expect_command = false)",
        ),
        (
            topics::CONTROLLER_DIAGNOSTICS.name,
            "a node of kind \"controller\" with a walking variant",
        ),
    ]
    .iter()
    .find(|(t, _)| *t == topic)
    .map_or("a node that publishes it", |(_, kind)| kind);
    format!("add {kind}")
}
