//! `kennel check` (and every run, before it launches anything) builds each built-in node from
//! its `[node.params]` with the node's own library code, so a misspelled field or a value out
//! of range is reported for the graph file, not by a process that dies at its start.

use serde::de::DeserializeOwned;

use crate::graph::{
    CONTROLLER_KIND, ESTIMATOR_KIND, PLANT_KIND, RECORDER_KIND, Swap, TERRAIN_KIND,
};

/// Builds a node of `kind` from `params` as it would start in a run of ticks of `tick_dt` s
/// and seed `seed`; a controller also with each variant `swaps` will start it as. External
/// commands (not a kind) have no parameter check.
pub fn check(
    kind: &str,
    params: &toml::Table,
    tick_dt: f64,
    seed: u64,
    swaps: &[&Swap],
) -> Result<(), String> {
    match kind {
        PLANT_KIND => parse::<sim_plant::node_params::PlantParams>(params)?
            .build(tick_dt, seed)
            .map(drop)
            .map_err(|e| e.to_string()),
        ESTIMATOR_KIND => parse::<estimator::NodeParams>(params)?
            .build()
            .map(drop)
            .map_err(|e| e.to_string()),
        TERRAIN_KIND => terrain::Evaluator::new(parse(params)?)
            .map(drop)
            .map_err(|e| format!("params: {e}")),
        CONTROLLER_KIND => {
            check_controller(params)?;
            for swap in swaps {
                let mut swapped = params.clone();
                swapped.insert("variant".into(), toml::Value::String(swap.to.clone()));
                check_controller(&swapped)
                    .map_err(|e| format!("its swap at {} s to \"{}\": {e}", swap.at_s, swap.to))?;
            }
            Ok(())
        }
        RECORDER_KIND => parse::<kennel_recorder::node_params::RecorderParams>(params)?
            .build("check")
            .map(drop)
            .map_err(|e| e.to_string()),
        _ => Ok(()),
    }
}

/// A controller node's params, as `kennel swap` also checks its target variant.
pub fn check_controller(params: &toml::Table) -> Result<(), String> {
    parse::<controller::node_params::NodeParams>(params)?
        .build()
        .map(drop)
        .map_err(|e| e.to_string())
}

/// The params as the node parses them (`kennel_runtime::NodeConfig::params`).
fn parse<P: DeserializeOwned>(params: &toml::Table) -> Result<P, String> {
    P::deserialize(params.clone()).map_err(|e| {
        let message: Vec<String> = e.to_string().lines().map(str::to_string).collect();
        format!("params: {}", message.join(" "))
    })
}
