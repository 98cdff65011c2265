//! One run of a reproduction: a graph (edited from one of the shipped graph files) run in
//! lockstep to its end and recorded to MCAP.

use crate::{graph, record, supervisor};
use anyhow::{Context, Result, anyhow, bail};
use std::path::{Path, PathBuf};

/// What every reproduction sets in each run's graph, which a `--set` may not change, and why.
pub const SET_IN_EVERY_RUN: &[(&[&str], &str)] = &[
    (&["seed"], "give --seed"),
    (&["duration_s"], "--quick gives the short runs"),
    (&["name"], "it names each run"),
    (&["clock"], "every run is in lockstep"),
];

/// A named graph to run and record.
pub struct Experiment {
    /// File stem of the recording, e.g. `terrain-vmc`.
    pub name: String,
    /// What errors name the graph by.
    source: String,
    graph: toml::Table,
}

impl Experiment {
    /// From the TOML text of a graph file.
    pub fn from_graph_text(name: &str, text: &str) -> Result<Self> {
        let graph = text
            .parse::<toml::Table>()
            .with_context(|| format!("reproduction graph {name}"))?;
        Ok(Self {
            name: name.to_string(),
            source: format!("reproduction {name}"),
            graph,
        })
    }

    /// Names the graph in errors by `source` instead of the reproduction's name.
    pub fn with_source(mut self, source: String) -> Self {
        self.source = source;
        self
    }

    /// Validates the graph as `kennel check` does, without running it.
    pub fn check(&self) -> Result<()> {
        graph::parse(&self.source, &self.text()?)?;
        Ok(())
    }

    /// The seed and the length (s) the graph runs with, where it sets them.
    pub fn seed_and_duration(&self) -> (Option<u64>, Option<f64>) {
        let seed = self.graph.get("seed").and_then(toml::Value::as_integer);
        let duration = self
            .graph
            .get("duration_s")
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
        (seed.map(|s| s as u64), duration)
    }

    /// Sets a top-level key (`duration_s`, `seed`).
    pub fn set(&mut self, key: &str, value: impl Into<toml::Value>) {
        self.graph.insert(key.to_string(), value.into());
    }

    /// `params.<path>` of node `node`, if the graph sets it.
    pub fn param(&self, node: &str, path: &[&str]) -> Option<&toml::Value> {
        let spec = self
            .graph
            .get("node")?
            .as_array()?
            .iter()
            .filter_map(|n| n.as_table())
            .find(|n| n.get("name").and_then(|v| v.as_str()) == Some(node))?;
        path.iter()
            .try_fold(spec.get("params")?, |value, key| value.get(*key))
    }

    /// Sets `params.<path>` of node `node`, creating the tables on the way.
    pub fn set_param(
        &mut self,
        node: &str,
        path: &[&str],
        value: impl Into<toml::Value>,
    ) -> Result<()> {
        if path.is_empty() {
            bail!("empty parameter path");
        }
        graph::Override::node_param(node, path, value.into())
            .set(&mut self.graph)
            .map_err(|e| anyhow!("reproduction graph {}: {e}", self.name))
    }

    /// Applies `--set` overrides after the reproduction's own settings, refusing any that
    /// would change one of them (`fixed`: paths this reproduction sets besides
    /// [`SET_IN_EVERY_RUN`], `#` for any index, each with why). An override through an array element this graph lacks (a push's `pushes.0`
    /// in a graph without pushes) is left out here. Gives whether each was applied.
    pub fn apply(
        &mut self,
        overrides: &[graph::Override],
        fixed: &[(&[&str], &str)],
    ) -> Result<Vec<bool>> {
        let mut applied = Vec::with_capacity(overrides.len());
        for o in overrides {
            let clash = |(path, _): &&(&[&str], &str)| o.touches(path);
            if let Some((path, why)) = SET_IN_EVERY_RUN.iter().chain(fixed).find(clash) {
                bail!(
                    "{o}: the reproduction sets {} itself ({why})",
                    path.join(".").replace(".#.", "[i].")
                );
            }
            let reaches = o.reaches_elements(&mut self.graph);
            if reaches {
                o.apply(&mut self.graph)
                    .map_err(|e| anyhow!("reproduction graph {}: {e}", self.name))?;
            }
            applied.push(reaches);
        }
        if applied.contains(&true) {
            let used: Vec<_> = overrides
                .iter()
                .zip(&applied)
                .filter(|(_, a)| **a)
                .map(|(o, _)| o.clone())
                .collect();
            self.source = format!("{} {}", self.source, graph::describe_overrides(&used));
        }
        Ok(applied)
    }

    /// Sets a lockstep clock and drops every node's restart policy and the live swaps, as
    /// `graph::Graph::into_lockstep` does (this edits the graph's TOML, not the parsed graph).
    pub fn make_lockstep(&mut self) {
        self.set("clock", "lockstep");
        self.graph.remove("swap");
        let nodes = self.graph.get_mut("node").and_then(|n| n.as_array_mut());
        for node in nodes.into_iter().flatten() {
            if let Some(spec) = node.as_table_mut() {
                spec.remove("restart");
            }
        }
    }

    /// The graph file this experiment runs, as text (attached to its recording).
    pub fn text(&self) -> Result<String> {
        Ok(toml::to_string(&self.graph)?)
    }

    /// Runs the graph to its end in lockstep, recording every topic to `dir/<name>.mcap`.
    pub fn run_recorded(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join(format!("{}.mcap", self.name));
        let resolved = graph::parse(&self.source, &self.text()?)?;
        let mut resolved = record::append_recorder(resolved, &path)?;
        record::inject_graph(&mut resolved);
        supervisor::run_to_end(resolved, None)?;
        Ok(path)
    }
}
