//! `kennel run --record PATH`: a recorder node appended to the graph, and every recorder node
//! told where the graph came from (for the recording's metadata and attachments).

use crate::graph::{self, GraphNode, RECORDER_KIND, ResolvedGraph};
use anyhow::Result;
use serde::Deserialize;
use std::path::Path;

/// Appends a recorder writing `path` and revalidates the graph.
pub fn append_recorder(resolved: ResolvedGraph, path: &Path) -> Result<ResolvedGraph> {
    let mut g = resolved.graph.clone();
    let taken = |name: &str| g.nodes.iter().any(|n| n.name == name);
    let name = std::iter::once("recorder".to_string())
        .chain((1..).map(|i| format!("recorder-{i}")))
        .find(|n| !taken(n))
        .unwrap_or_else(|| "recorder".into());
    let mut params = toml::Table::new();
    // Absolute, so the file lands where the user meant whatever directory a node runs in.
    let path = std::path::absolute(path)?;
    params.insert("path".into(), path.display().to_string().into());
    // Built through serde, so fields other crates add to GraphNode keep their defaults.
    let mut spec = toml::Table::new();
    spec.insert("name".into(), name.into());
    spec.insert("kind".into(), RECORDER_KIND.into());
    // At the plant's rate, so its "steps" in the summary are the plant ticks it recorded.
    spec.insert("rate_hz".into(), resolved.tick_rate_hz.into());
    spec.insert("params".into(), params.into());
    g.nodes.push(GraphNode::deserialize(spec)?);
    Ok(graph::revalidate(&resolved.source, &resolved.text, g)?)
}

/// Gives every recorder node the graph's source and text.
pub fn inject_graph(resolved: &mut ResolvedGraph) {
    let (source, text) = (resolved.source.clone(), resolved.text.clone());
    for node in resolved.nodes.iter_mut().filter(|n| n.is_recorder) {
        node.spec
            .params
            .insert("graph_source".into(), source.clone().into());
        node.spec
            .params
            .insert("graph_text".into(), text.clone().into());
    }
}
