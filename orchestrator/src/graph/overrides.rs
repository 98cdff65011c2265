//! `--set PATH=VALUE`: one field of a graph changed from the command line, so a sweep over a
//! parameter needs no edited copy of the graph file. The path mirrors the file, with a node
//! named by its `name` instead of its `[[node]]` position: `plant.params.terrain.scenario=flat`,
//! `controller.rate_hz=250`, `plant.params.pushes.0.start=13.5`, `duration_s=5`.

use std::fmt;
use std::str::FromStr;

/// The graph's own keys (`Graph`'s fields apart from `node`, which is reached by node name).
const GRAPH_KEYS: &[&str] = &[
    "name",
    "clock",
    "duration_s",
    "seed",
    "tick_rate_hz",
    "wait",
    "ready_timeout_s",
    "stall_timeout_s",
    "heartbeat_s",
    "swap",
];

/// A node's own keys (`GraphNode`'s fields).
const NODE_KEYS: &[&str] = &[
    "name", "kind", "command", "rate_hz", "phase_s", "restart", "params",
];

/// One step of a path: a table key, or an array index (`pushes.0`).
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// One `--set PATH=VALUE` (or a command-line option that sets a graph key, `--seed 7`).
#[derive(Debug, Clone)]
pub struct Override {
    /// As given on the command line (`--set a.b=1`, `--seed 7`), for messages and sources.
    shown: String,
    path: Vec<Step>,
    value: toml::Value,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.shown)
    }
}

impl FromStr for Override {
    type Err = String;

    fn from_str(spec: &str) -> Result<Self, String> {
        let (path, value) = spec.split_once('=').ok_or_else(|| {
            format!("`{spec}`: expected PATH=VALUE, e.g. plant.params.terrain.scenario=flat")
        })?;
        let path = path.trim();
        let steps = path
            .split('.')
            .map(|part| match part.parse::<usize>() {
                Ok(i) => Ok(Step::Index(i)),
                Err(_) if !part.is_empty() => Ok(Step::Key(part.to_string())),
                Err(_) => Err(format!("`{spec}`: the path `{path}` has an empty part")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if !matches!(steps.first(), Some(Step::Key(_))) {
            return Err(format!(
                "`{spec}`: the path must start with a node or graph key"
            ));
        }
        Ok(Self {
            shown: format!("--set {spec}"),
            path: steps,
            value: parse_value(value.trim()).map_err(|e| format!("`{spec}`: {e}"))?,
        })
    }
}

/// A TOML value (`0.35`, `true`, `[0.0, 100.0, 0.0]`, `"a b"`, `{ mode = "event" }`), or a bare
/// word taken as a string (`flat`, `paper-b`, `graphs/a1.urdf`).
fn parse_value(text: &str) -> Result<toml::Value, String> {
    if let Ok(mut table) = format!("v = {text}").parse::<toml::Table>()
        && let Some(value) = table.remove("v")
    {
        return Ok(value);
    }
    let bare = |c: char| c.is_ascii_alphanumeric() || "_-./+:".contains(c);
    if !text.is_empty() && text.chars().all(bare) {
        return Ok(toml::Value::String(text.to_string()));
    }
    Err(format!(
        "`{text}` is not a TOML value (a string with spaces or other signs needs quotes: \
         'PATH=\"a b\"')"
    ))
}

/// `with --set a=1 --set b=2`, to name a changed graph in errors and recordings.
pub fn describe(overrides: &[Override]) -> String {
    let parts: Vec<String> = overrides.iter().map(ToString::to_string).collect();
    format!("with {}", parts.join(" "))
}

impl Override {
    /// Whether this override would change `path` (keys, `#` for any index): the same field,
    /// a table holding it, or a field inside it. For a command that refuses to let a `--set`
    /// change what it sets itself.
    pub fn touches(&self, path: &[&str]) -> bool {
        self.path.iter().zip(path).all(|(step, key)| match step {
            Step::Key(k) => k == key || *key == "#",
            Step::Index(_) => true,
        })
    }

    /// `params.<path>` of node `node` set to `value`: a command's own setting of its runs
    /// (a variant, a push's start), applied with [`Self::set`].
    pub fn node_param(node: &str, path: &[&str], value: toml::Value) -> Self {
        let mut steps = vec![Step::Key(node.to_string()), Step::Key("params".into())];
        steps.extend(path.iter().map(|k| Step::Key((*k).to_string())));
        Self {
            shown: format!("--set {node}.params.{}={value}", path.join(".")),
            path: steps,
            value,
        }
    }

    /// The graph's own key `key` set to `value` by the command-line option `option`, given as
    /// `given` (`kennel run --seed 7`): applied like a `--set` and named as the option, so the
    /// recorded graph holds what ran and its source says why.
    pub fn option(option: &str, given: &str, key: &str, value: toml::Value) -> Self {
        Self {
            shown: format!("{option} {given}"),
            path: vec![Step::Key(key.to_string())],
            value,
        }
    }

    /// Sets the value in `graph` (a graph file's TOML), creating the tables on the way (not
    /// arrays: an index needs an existing element); errors name the `--set`.
    pub fn apply(&self, graph: &mut toml::Table) -> Result<(), String> {
        self.set(graph).map_err(|e| format!("{self}: {e}"))
    }

    /// [`Self::apply`] with errors that do not name a `--set`.
    pub fn set(&self, graph: &mut toml::Table) -> Result<(), String> {
        let (table, rest, at) = self.start(graph)?;
        set_in(table, rest, &self.value, &at)
    }

    /// Whether every array element the path goes through exists in `graph` (a push's
    /// `pushes.0` in a graph without pushes does not).
    pub fn reaches_elements(&self, graph: &mut toml::Table) -> bool {
        match self.start(graph) {
            Ok((table, rest, _)) => elements_exist(table, rest),
            Err(_) => true,
        }
    }

    /// The table the path starts in (a node's, or the graph's own), the rest of the path, and
    /// how the start is named in messages.
    fn start<'a>(
        &'a self,
        graph: &'a mut toml::Table,
    ) -> Result<(&'a mut toml::Table, &'a [Step], String), String> {
        let Some(Step::Key(first)) = self.path.first() else {
            return Err("the path must start with a node or graph key".into());
        };
        let names = node_names(graph);
        if GRAPH_KEYS.contains(&first.as_str()) && !names.contains(first) {
            return Ok((graph, &self.path[..], String::new()));
        }
        if !names.contains(first) {
            return Err(format!(
                "no node `{first}` (nodes: {}), and not a graph key ({})",
                names.join(", "),
                GRAPH_KEYS.join(", ")
            ));
        }
        let rest = &self.path[1..];
        match rest.first() {
            None => Err(format!(
                "names node `{first}`; give one of its fields, e.g. {first}.params.<name>"
            )),
            Some(Step::Key(k)) if NODE_KEYS.contains(&k.as_str()) => {
                let table = node_table(graph, first).ok_or("no such node")?;
                Ok((table, rest, first.clone()))
            }
            Some(step) => Err(format!(
                "a node has no field `{0}` (fields: {1}); its parameters are under params, \
                 e.g. {first}.params.{0}",
                step_text(step),
                NODE_KEYS.join(", "),
            )),
        }
    }
}

/// Sets `path` (starting with a key) in `table` to `value`; `at` names `table` in messages.
fn set_in(
    table: &mut toml::Table,
    path: &[Step],
    value: &toml::Value,
    at: &str,
) -> Result<(), String> {
    let Some((Step::Key(key), rest)) = path.split_first() else {
        return Err(format!("{} is a table, not an array", shown(at)));
    };
    let here = join(at, &Step::Key(key.clone()));
    if rest.is_empty() {
        table.insert(key.clone(), value.clone());
        return Ok(());
    }
    // A number, even one no index can be (`pushes.-1`), steps into an array: made a table
    // where none exists, it turned the graph's array into a map.
    let indexes = match &rest[0] {
        Step::Index(_) => true,
        Step::Key(k) => k.parse::<i64>().is_ok(),
    };
    let next = if indexes {
        table
            .get_mut(key)
            .ok_or_else(|| format!("{here} does not exist (an index needs an existing array)"))?
    } else {
        table.entry(key.clone()).or_insert_with(empty_table)
    };
    set_in_value(next, rest, value, &here)
}

fn set_in_value(
    target: &mut toml::Value,
    path: &[Step],
    value: &toml::Value,
    at: &str,
) -> Result<(), String> {
    match path.first() {
        Some(Step::Index(i)) => {
            let array = target
                .as_array_mut()
                .ok_or_else(|| format!("{at} is not an array"))?;
            let len = array.len();
            let slot = array
                .get_mut(*i)
                .ok_or_else(|| format!("{at} has {len} element(s), so no index {i}"))?;
            if path.len() == 1 {
                *slot = value.clone();
                Ok(())
            } else {
                set_in_value(slot, &path[1..], value, &format!("{at}.{i}"))
            }
        }
        Some(Step::Key(key)) => {
            // A key that is no index (`-1`, `first`) on an array: say how arrays are indexed.
            if let Some(array) = target.as_array() {
                return Err(format!(
                    "{at} is an array of {} element(s), indexed by a number from 0: no `{key}`",
                    array.len()
                ));
            }
            let table = target
                .as_table_mut()
                .ok_or_else(|| format!("{at} is not a table"))?;
            set_in(table, path, value, at)
        }
        None => Ok(()),
    }
}

/// Whether every index step of `path` (from `table`) finds its element.
fn elements_exist(table: &toml::Table, path: &[Step]) -> bool {
    let mut current: Option<&toml::Value> = None;
    for step in path {
        let next = match (current, step) {
            (None, Step::Key(k)) => table.get(k),
            (Some(v), Step::Key(k)) => v.get(k.as_str()),
            (Some(v), Step::Index(i)) => v.as_array().and_then(|a| a.get(*i)),
            (None, Step::Index(_)) => None,
        };
        match (next, step) {
            (Some(v), _) => current = Some(v),
            // A missing table is made on the way; a missing element is not.
            (None, Step::Key(_)) => return !path.iter().any(|s| matches!(s, Step::Index(_))),
            (None, Step::Index(_)) => return false,
        }
    }
    true
}

fn shown(at: &str) -> &str {
    if at.is_empty() { "the graph" } else { at }
}

fn empty_table() -> toml::Value {
    toml::Value::Table(toml::Table::new())
}

fn step_text(step: &Step) -> String {
    match step {
        Step::Key(k) => k.clone(),
        Step::Index(i) => i.to_string(),
    }
}

fn join(at: &str, step: &Step) -> String {
    if at.is_empty() {
        step_text(step)
    } else {
        format!("{at}.{}", step_text(step))
    }
}

fn nodes(graph: &toml::Table) -> impl Iterator<Item = &toml::Table> {
    graph
        .get("node")
        .and_then(|n| n.as_array())
        .into_iter()
        .flatten()
        .filter_map(|n| n.as_table())
}

fn node_names(graph: &toml::Table) -> Vec<String> {
    nodes(graph)
        .filter_map(|n| n.get("name").and_then(|v| v.as_str()).map(str::to_string))
        .collect()
}

fn node_table<'a>(graph: &'a mut toml::Table, name: &str) -> Option<&'a mut toml::Table> {
    graph
        .get_mut("node")?
        .as_array_mut()?
        .iter_mut()
        .filter_map(|n| n.as_table_mut())
        .find(|n| n.get("name").and_then(|v| v.as_str()) == Some(name))
}

/// Applies every override in order to the graph text, giving the changed graph's text.
pub fn apply_all(text: &str, overrides: &[Override]) -> Result<String, String> {
    let mut graph = text.parse::<toml::Table>().map_err(|e| e.to_string())?;
    for o in overrides {
        o.apply(&mut graph)?;
    }
    toml::to_string(&graph).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRAPH: &str = "clock = \"lockstep\"\nduration_s = 1.0\n\
        [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
        [node.params.terrain]\nscenario = \"flat\"\n\
        [[node.params.pushes]]\nstart = 3.0\nduration = 0.2\nforce = [0.0, 100.0, 0.0]\n\
        [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n";

    fn applied(specs: &[&str]) -> Result<toml::Table, String> {
        let overrides = specs
            .iter()
            .map(|s| s.parse::<Override>())
            .collect::<Result<Vec<_>, _>>()?;
        let text = apply_all(GRAPH, &overrides)?;
        Ok(text.parse::<toml::Table>().expect("valid TOML"))
    }

    fn node<'a>(graph: &'a toml::Table, name: &str) -> &'a toml::Table {
        nodes(graph)
            .find(|n| n.get("name").and_then(|v| v.as_str()) == Some(name))
            .expect("the node")
    }

    #[test]
    fn values_are_toml_or_bare_words() {
        let value = |s: &str| parse_value(s).expect("a value");
        assert_eq!(value("0.35").as_float(), Some(0.35));
        assert_eq!(value("3").as_integer(), Some(3));
        assert_eq!(value("true").as_bool(), Some(true));
        assert_eq!(value("flat").as_str(), Some("flat"));
        assert_eq!(value("paper-b").as_str(), Some("paper-b"));
        assert_eq!(value("robots/a1.urdf").as_str(), Some("robots/a1.urdf"));
        assert_eq!(value("\"a b\"").as_str(), Some("a b"));
        let force = value("[0.0, 50.0, 0.0]");
        assert_eq!(force.as_array().map(Vec::len), Some(3));
        assert!(value("{ mode = \"event\" }").is_table());
        assert!(parse_value("a b").is_err());
        assert!(parse_value("").is_err());
    }

    /// The error's example is one the default graph takes (it named `plant.params.seed`, a
    /// field the plant does not have).
    #[test]
    fn the_example_a_bad_spec_is_shown_is_a_good_one() {
        let message = "controller.rate_hz"
            .parse::<Override>()
            .expect_err("no value");
        let example = message
            .split("e.g. ")
            .nth(1)
            .expect("an example")
            .to_string();
        let set: Override = example.parse().expect("the example parses");
        let text = apply_all(crate::graph::DEFAULT_GRAPH, &[set]).expect("the path exists");
        let graph: toml::Table = text.parse().expect("TOML");
        let plant = graph["node"].as_array().expect("nodes")[0]["params"]
            .as_table()
            .expect("the plant's params");
        crate::node_check::check(crate::graph::PLANT_KIND, plant, 1e-3, 1, &[])
            .expect("the plant takes the example");
    }

    #[test]
    fn specs_need_a_path_and_a_value() {
        assert!("plant.params.seed".parse::<Override>().is_err());
        assert!("plant..seed=1".parse::<Override>().is_err());
        assert!("0.start=1".parse::<Override>().is_err());
        assert!("=1".parse::<Override>().is_err());
    }

    #[test]
    fn a_node_parameter_is_set_and_missing_tables_are_made() {
        let graph = applied(&[
            "plant.params.terrain.scenario=paper-b-rugged",
            "controller.params.vmc.qp.mu=0.5",
            "controller.params.variant=hp",
        ])
        .expect("applies");
        let plant = node(&graph, "plant");
        assert_eq!(
            plant["params"]["terrain"]["scenario"].as_str(),
            Some("paper-b-rugged")
        );
        let ctl = node(&graph, "controller");
        assert_eq!(ctl["params"]["vmc"]["qp"]["mu"].as_float(), Some(0.5));
        assert_eq!(ctl["params"]["variant"].as_str(), Some("hp"));
    }

    #[test]
    fn node_fields_graph_keys_and_array_elements_are_reached() {
        let graph = applied(&[
            "controller.rate_hz=250.0",
            "duration_s=5.0",
            "wait.mode=event",
            "plant.params.pushes.0.start=13.5",
        ])
        .expect("applies");
        assert_eq!(
            node(&graph, "controller")["rate_hz"].as_float(),
            Some(250.0)
        );
        assert_eq!(graph["duration_s"].as_float(), Some(5.0));
        assert_eq!(graph["wait"]["mode"].as_str(), Some("event"));
        let push = &node(&graph, "plant")["params"]["pushes"][0];
        assert_eq!(push["start"].as_float(), Some(13.5));
        assert_eq!(push["duration"].as_float(), Some(0.2), "the rest kept");
    }

    #[test]
    fn later_overrides_win_and_the_rest_of_the_graph_is_kept() {
        let graph = applied(&["seed=1", "seed=2"]).expect("applies");
        assert_eq!(graph["seed"].as_integer(), Some(2));
        assert_eq!(graph["clock"].as_str(), Some("lockstep"));
        assert_eq!(nodes(&graph).count(), 2);
    }

    #[test]
    fn bad_paths_are_named_with_what_exists() {
        let message = |spec: &str| applied(&[spec]).expect_err(spec);
        let unknown = message("contoller.params.variant=hp");
        assert!(
            unknown.contains("--set contoller.params.variant=hp"),
            "{unknown}"
        );
        assert!(unknown.contains("no node `contoller`"), "{unknown}");
        assert!(unknown.contains("plant, controller"), "{unknown}");
        let field = message("controller.variant=hp");
        assert!(field.contains("controller.params.variant"), "{field}");
        assert!(message("plant=1").contains("give one of its fields"));
        let index = message("plant.params.pushes.1.start=1");
        assert!(
            index.contains("plant.params.pushes has 1 element(s)"),
            "{index}"
        );
        // Before, an index that is no number said the array was no table.
        let negative = message("plant.params.pushes.-1.start=3");
        assert!(
            negative.contains(
                "plant.params.pushes is an array of 1 element(s), indexed by a number from 0: \
                 no `-1`"
            ),
            "{negative}"
        );
        let missing = message("controller.params.pushes.-1.start=3");
        assert!(
            missing.contains("controller.params.pushes does not exist"),
            "{missing}"
        );
        let scalar = message("plant.rate_hz.x=1");
        assert!(scalar.contains("plant.rate_hz is not a table"), "{scalar}");
    }

    #[test]
    fn an_option_sets_a_graph_key_and_is_named_as_given() {
        let seed = Override::option("--seed", "7", "seed", 7.into());
        let duration = Override::option("--duration", "1", "duration_s", 1.0.into());
        let text = apply_all(GRAPH, &[seed.clone(), duration.clone()]).expect("applies");
        let graph = text.parse::<toml::Table>().expect("valid TOML");
        assert_eq!(graph["seed"].as_integer(), Some(7));
        assert_eq!(graph["duration_s"].as_float(), Some(1.0));
        let set: Override = "plant.params.terrain.scenario=flat".parse().expect("valid");
        assert_eq!(
            describe(&[set, duration, seed]),
            "with --set plant.params.terrain.scenario=flat --duration 1 --seed 7"
        );
    }

    #[test]
    fn describe_lists_every_override() {
        let overrides: Vec<Override> = ["seed=3", "plant.params.terrain.scenario=flat"]
            .iter()
            .map(|s| s.parse().expect("valid"))
            .collect();
        assert_eq!(
            describe(&overrides),
            "with --set seed=3 --set plant.params.terrain.scenario=flat"
        );
    }
}
