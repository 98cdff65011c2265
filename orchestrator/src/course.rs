//! A controller's `params.course`: checked when the graph is, and, without `waypoints`, filled
//! in with the plant's terrain scenario from its start to its end. The controller process then
//! gets a complete course in its config; the recording's graph is the graph as written, from
//! which a replay fills in the same waypoints.

use crate::graph::{Graph, GraphNode};
use controller::course::CourseParams;
use serde::Deserialize;
use sim_plant::Scenario;

/// The plant's terrain scenario (`params.terrain.scenario`, default `flat`).
fn scenario_of(plant: &GraphNode) -> Result<Scenario, String> {
    let name = plant
        .params
        .get("terrain")
        .and_then(|t| t.get("scenario"))
        .and_then(|s| s.as_str())
        .unwrap_or("flat");
    name.parse::<Scenario>().map_err(|e| e.to_string())
}

/// Checks every controller's course and fills in the waypoints of those that leave them out.
pub fn resolve(graph: &mut Graph, plant: Option<usize>) -> Result<(), String> {
    let scenario = plant.map(|i| scenario_of(&graph.nodes[i])).transpose();
    for (i, node) in graph.nodes.iter_mut().enumerate() {
        if node.kind.as_deref() != Some("controller") {
            continue;
        }
        let Some(table) = node.params.get_mut("course") else {
            continue;
        };
        let at = format!("node[{i}] (name = \"{}\"): params.course", node.name);
        let mut course = CourseParams::deserialize(table.clone())
            .map_err(|e| format!("{at}: {}", e.message()))?;
        if course.waypoints.is_empty() {
            let scenario = match &scenario {
                Ok(Some(s)) => *s,
                Ok(None) => {
                    return Err(format!(
                        "{at}: no waypoints and no plant whose terrain they could follow"
                    ));
                }
                Err(e) => return Err(format!("{at}: {e}")),
            };
            let Some(end) = scenario.course_end_x() else {
                return Err(format!(
                    "{at}: no waypoints, and terrain scenario `{scenario}` has no end to walk \
                     to; give waypoints = [[x, y], ...]"
                ));
            };
            course.waypoints = vec![[0.0, 0.0], [end, 0.0]];
            let points = course
                .waypoints
                .iter()
                .map(|p| toml::Value::Array(vec![p[0].into(), p[1].into()]))
                .collect();
            if let Some(t) = table.as_table_mut() {
                t.insert("waypoints".into(), toml::Value::Array(points));
            }
        }
        course.validate().map_err(|e| format!("{at}: {e}"))?;
    }
    Ok(())
}
