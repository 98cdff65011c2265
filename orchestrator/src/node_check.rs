//! `kennel check` (and every run, before it launches anything) builds each built-in node from
//! its `[node.params]` with the node's own library code, so a misspelled field or a value out
//! of range is reported for the graph file, not by a process that dies at its start.

use serde::de::DeserializeOwned;
use shared_types::topics;

use crate::graph::{
    CONTROLLER_KIND, ESTIMATOR_KIND, PLANT_KIND, RECORDER_KIND, Swap, TERRAIN_KIND,
};

/// What a built-in node publishes and what it waits for at every tick in lockstep, as its
/// binary wires its ports (the controller's from its built variant).
#[derive(Debug, Default)]
pub struct NodeTopics {
    pub publishes: Vec<&'static str>,
    pub waits_for: Vec<&'static str>,
    /// A controller's graph swaps: what each variant it becomes reads (`(at_s, to, topics)`).
    pub swaps: Vec<(f64, String, Vec<&'static str>)>,
}

/// Builds a node of `kind` from `params` as it would start in a run of ticks of `tick_dt` s
/// and seed `seed`; a controller also with each variant `swaps` will start it as. Returns its
/// topics, from the node as built. External commands (not a kind) have no parameter check.
pub fn check(
    kind: &str,
    params: &toml::Table,
    tick_dt: f64,
    seed: u64,
    swaps: &[&Swap],
) -> Result<NodeTopics, String> {
    let fixed = |publishes: &[&'static str], waits_for: &[&'static str]| NodeTopics {
        publishes: publishes.to_vec(),
        waits_for: waits_for.to_vec(),
        swaps: Vec::new(),
    };
    refuse_kennel_set(kind, params)?;
    match kind {
        PLANT_KIND => {
            let plant = parse::<sim_plant::node_params::PlantParams>(params)?;
            plant.build(tick_dt, seed).map_err(|e| e.to_string())?;
            let command: &[&str] = if plant.expect_command {
                &[topics::JOINT_COMMAND.name]
            } else {
                &[]
            };
            Ok(fixed(
                &[topics::SENSOR.name, topics::GROUND_TRUTH.name],
                command,
            ))
        }
        ESTIMATOR_KIND => {
            parse::<estimator::NodeParams>(params)?
                .build()
                .map_err(|e| e.to_string())?;
            Ok(fixed(&[topics::ESTIMATE.name], &[topics::SENSOR.name]))
        }
        TERRAIN_KIND => {
            terrain::Evaluator::new(parse(params)?).map_err(|e| format!("params: {e}"))?;
            Ok(fixed(
                &[topics::TERRAIN.name],
                &[
                    topics::ESTIMATE.name,
                    topics::SENSOR.name,
                    topics::CONTROLLER_DIAGNOSTICS.name,
                ],
            ))
        }
        CONTROLLER_KIND => {
            let built = check_controller(params)?;
            let mut swapped_topics = Vec::new();
            for swap in swaps {
                let mut swapped = params.clone();
                swapped.insert("variant".into(), toml::Value::String(swap.to.clone()));
                let built = check_controller(&swapped)
                    .map_err(|e| format!("its swap at {} s to \"{}\": {e}", swap.at_s, swap.to))?;
                swapped_topics.push((swap.at_s, swap.to.clone(), built.waits_for()));
            }
            Ok(NodeTopics {
                publishes: built.publishes().to_vec(),
                waits_for: built.waits_for(),
                swaps: swapped_topics,
            })
        }
        RECORDER_KIND => {
            parse::<kennel_recorder::node_params::RecorderParams>(params)?
                .build("check")
                .map_err(|e| e.to_string())?;
            Ok(NodeTopics::default())
        }
        _ => Ok(NodeTopics::default()),
    }
}

/// Every variant's parameter table, and the variants that read it.
const VARIANT_TABLES: [(&str, &str); 4] = [
    ("stand", "stand"),
    ("vmc", "vmc and terrain-vmc"),
    ("zmp", "zmp"),
    ("sawbc", "sawbc, hp and sp"),
];

/// What a controller node's params hold that its variant does not read: another variant's
/// table (say `[node.params.vmc]` with `variant = "zmp"`, whose walk is then zmp's own
/// default), unless a graph swap makes it that variant. Not an error: a table for a variant
/// that `kennel swap` may switch to is how that variant is configured.
pub fn unread_variant_tables(params: &toml::Table, swaps_to: &[&str]) -> Vec<String> {
    let table_of = |variant: &str| {
        toml::Value::String(variant.to_string())
            .try_into::<controller::variant::Variant>()
            .ok()
            .map(controller::variant::Variant::params_table)
    };
    let Some(variant) = params.get("variant").and_then(toml::Value::as_str) else {
        return Vec::new();
    };
    let read: Vec<&str> = std::iter::once(variant)
        .chain(swaps_to.iter().copied())
        .filter_map(table_of)
        .collect();
    VARIANT_TABLES
        .iter()
        .filter(|(table, _)| params.contains_key(*table) && !read.contains(table))
        .map(|(table, readers)| {
            format!(
                "params.{table} is not read by variant {variant} (only by {readers}, e.g. after \
                 a `kennel swap`); {variant} reads params.{}",
                table_of(variant).unwrap_or("?")
            )
        })
        .collect()
}

/// The params kennel itself gives a process it starts for a swap or a restart: who it is and
/// what it takes over. In a graph they made a controller stamp another instance's commands,
/// which the plant ignores (the run stalled, its error blaming a missing producer).
const KENNEL_SET: [(&str, &[&str]); 4] = [
    (CONTROLLER_KIND, &["instance"]),
    (CONTROLLER_KIND, &["takeover_from"]),
    (CONTROLLER_KIND, &["resume"]),
    (ESTIMATOR_KIND, &estimator::RESUME_PARAM_PATH),
];

fn refuse_kennel_set(kind: &str, params: &toml::Table) -> Result<(), String> {
    for (k, path) in KENNEL_SET {
        let Some((last, parents)) = path.split_last() else {
            continue;
        };
        let mut table = Some(params);
        for key in parents {
            table = table
                .and_then(|t| t.get(*key))
                .and_then(toml::Value::as_table);
        }
        if k == kind && table.is_some_and(|t| t.contains_key(*last)) {
            return Err(format!(
                "params.{}: set by kennel itself for a swap or a restart, not by a graph",
                path.join(".")
            ));
        }
    }
    Ok(())
}

/// A controller node's params, as `kennel swap` also checks its target variant.
pub fn check_controller(params: &toml::Table) -> Result<controller::node_params::Built, String> {
    parse::<controller::node_params::NodeParams>(params)?
        .build()
        .map(|(built, _)| built)
        .map_err(|e| e.to_string())
}

/// The params as the node parses them (`kennel_runtime::NodeConfig::params`).
pub(crate) fn parse<P: DeserializeOwned>(params: &toml::Table) -> Result<P, String> {
    P::deserialize(params.clone()).map_err(|e| {
        let message: Vec<String> = e.to_string().lines().map(str::to_string).collect();
        format!("params: {}", message.join(" "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_variants_table_is_named_unless_a_swap_reads_it() {
        let params: toml::Table =
            toml::from_str("variant = \"zmp\"\n[vmc]\nvelocity = [0.5, 0.0]\n[zmp]\n")
                .expect("params");
        let notes = unread_variant_tables(&params, &[]);
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].starts_with("params.vmc is not read by variant zmp")
                && notes[0].ends_with("zmp reads params.zmp"),
            "{notes:?}"
        );
        assert!(unread_variant_tables(&params, &["terrain-vmc"]).is_empty());
        let own: toml::Table =
            toml::from_str("variant = \"terrain-vmc\"\n[vmc]\n").expect("params");
        assert!(unread_variant_tables(&own, &[]).is_empty());
    }
}
