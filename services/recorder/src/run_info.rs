//! What a recording says about its run: metadata records (the run, the graph with every
//! node's parameters, the seeds, the program version) and attachments (the graph file and the
//! robot's URDF).

use std::collections::BTreeMap;

use robot_model::SHIPPED_URDFS;

/// The run being recorded.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    pub run_id: String,
    pub clock: String,
    pub seed: u64,
    pub tick_rate_hz: f64,
    /// The run's planned length (0: until stopped); what it came to is in `kennel.recording`.
    pub ticks: u64,
    /// Where the graph came from (a file path or the embedded default's name).
    pub graph_source: String,
    /// The graph's TOML text (empty when the orchestrator did not pass it).
    pub graph_text: String,
}

/// The media type of the robot's URDF attachment.
pub const URDF_MEDIA_TYPE: &str = "application/xml";

/// The robot's URDF: its file name in the recording and its text.
#[derive(Debug, Clone)]
pub struct RobotFile {
    pub name: String,
    pub text: String,
}

/// An attachment to write: name, media type, bytes.
pub struct AttachmentData {
    pub name: String,
    pub media_type: String,
    pub data: Vec<u8>,
}

impl RunInfo {
    fn graph(&self) -> Option<toml::Table> {
        self.graph_text.parse::<toml::Table>().ok()
    }

    /// The graph's `[[node]]` tables.
    fn nodes(&self) -> Vec<toml::Table> {
        self.graph()
            .and_then(|g| g.get("node").and_then(|n| n.as_array()).cloned())
            .unwrap_or_default()
            .into_iter()
            .filter_map(|n| n.as_table().cloned())
            .collect()
    }

    /// Nodes in the graph (0 when unknown).
    pub fn node_count(&self) -> usize {
        self.nodes().len()
    }

    /// The graph's `sim_plant` node.
    fn plant(&self) -> Option<toml::Table> {
        self.nodes()
            .into_iter()
            .find(|n| n.get("kind").and_then(|k| k.as_str()) == Some("sim_plant"))
    }

    /// The plant's `params.robot` (default `a1`), if the graph has a plant.
    pub fn robot(&self) -> Option<String> {
        let plant = self.plant()?;
        let robot = plant
            .get("params")
            .and_then(|p| p.get("robot"))
            .and_then(|r| r.as_str())
            .unwrap_or("a1");
        Some(robot.to_string())
    }

    /// The plant's terrain, built from its `params.terrain` as the plant builds it, and the
    /// robot's start `(x, y)` on it (`params.initial`), if the graph has a plant; `Err` says why
    /// it could not be.
    pub fn terrain(&self) -> Option<Result<(sim_plant::Terrain, [f64; 2]), String>> {
        let params = self
            .plant()?
            .get("params")
            .cloned()
            .unwrap_or_else(|| toml::Value::Table(toml::Table::new()));
        Some(
            params
                .try_into::<sim_plant::node_params::PlantParams>()
                .map_err(|e| format!("the plant's params: {e}"))
                .and_then(|p| {
                    sim_plant::Terrain::new(&p.terrain)
                        .map(|t| (t, [p.initial.x, p.initial.y]))
                        .map_err(|e| format!("the plant's params.terrain: {e}"))
                }),
        )
    }

    /// The world `(x, y)` waypoints of every controller's `params.course` (a course that
    /// follows the terrain has none): where the robot will walk besides the terrain's course.
    pub fn course_waypoints(&self) -> Vec<[f64; 2]> {
        let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        self.nodes()
            .iter()
            .filter(|n| n.get("kind").and_then(|k| k.as_str()) == Some("controller"))
            .filter_map(|n| {
                n.get("params")?
                    .get("course")?
                    .get("waypoints")?
                    .as_array()
                    .cloned()
            })
            .flatten()
            .filter_map(|p| match p.as_array()?.as_slice() {
                [x, y] => Some([number(x)?, number(y)?]),
                _ => None,
            })
            .collect()
    }

    /// Metadata records: `kennel.run`, `kennel.graph`, `kennel.seeds`.
    pub fn metadata(&self) -> Vec<(String, BTreeMap<String, String>)> {
        let mut run = BTreeMap::new();
        run.insert("run_id".into(), self.run_id.clone());
        run.insert("clock".into(), self.clock.clone());
        run.insert("seed".into(), self.seed.to_string());
        run.insert("tick_rate_hz".into(), self.tick_rate_hz.to_string());
        run.insert("ticks".into(), self.ticks.to_string());
        run.insert(
            "duration_s".into(),
            (self.ticks as f64 / self.tick_rate_hz).to_string(),
        );
        // Written before the run starts, so the length is the planned one; a reader of an
        // interrupted run's file is told where the real one is.
        run.insert(
            "planned".into(),
            "ticks and duration_s are the planned length (0: until stopped); kennel.recording \
             has ticks_recorded and ended_early"
                .into(),
        );
        run.insert("kennel_version".into(), env!("CARGO_PKG_VERSION").into());
        // The build's git commit (build.rs): the version alone does not tell two builds apart.
        run.insert("kennel_commit".into(), env!("KENNEL_COMMIT").into());
        run.insert(
            "log_time".into(),
            "sim_time_ns of the sample's plant tick; publish_time is CLOCK_MONOTONIC ns".into(),
        );
        if let Some(robot) = self.robot() {
            run.insert("robot".into(), robot);
        }

        let mut graph = BTreeMap::new();
        graph.insert("source".into(), self.graph_source.clone());
        if let Some(g) = self.graph() {
            for key in ["name", "clock", "duration_s", "seed", "tick_rate_hz"] {
                if let Some(v) = g.get(key) {
                    graph.insert(key.into(), plain(v));
                }
            }
        }
        let mut seeds = BTreeMap::new();
        seeds.insert("run".into(), self.seed.to_string());
        for node in self.nodes() {
            let name = node
                .get("name")
                .and_then(|n| n.as_str())
                .unwrap_or("?")
                .to_string();
            let json = serde_json::to_string(&node).unwrap_or_default();
            graph.insert(format!("node.{name}"), json);
            if let Some(params) = node.get("params") {
                collect_seeds(&name, params, &mut seeds);
            }
        }
        vec![
            ("kennel.run".into(), run),
            ("kennel.graph".into(), graph),
            ("kennel.seeds".into(), seeds),
        ]
    }

    /// The robot's URDF (shipped, or read from the plant's `robot` path), if the graph has a
    /// plant; `Err` says why it could not be read.
    pub fn robot_file(&self) -> Option<Result<RobotFile, String>> {
        let robot = self.robot()?;
        if let Some((_, text)) = SHIPPED_URDFS.iter().find(|(n, _)| *n == robot) {
            return Some(Ok(RobotFile {
                name: format!("{robot}.urdf"),
                text: (*text).to_string(),
            }));
        }
        Some(
            std::fs::read_to_string(&robot)
                .map(|text| RobotFile {
                    name: std::path::Path::new(&robot)
                        .file_name()
                        .and_then(|n| n.to_str())
                        .unwrap_or("robot.urdf")
                        .to_string(),
                    text,
                })
                .map_err(|e| format!("URDF {robot}: {e}")),
        )
    }

    /// The graph file and the robot's URDF, when it could be read.
    pub fn attachments(&self, robot: Option<&RobotFile>) -> Vec<AttachmentData> {
        let mut out = Vec::new();
        if !self.graph_text.is_empty() {
            // A changed graph's source is `<file> with ...` (a variant, `--set`s); the
            // attachment is named after the file.
            let file = self.graph_source.split(" with ").next().unwrap_or_default();
            let name = std::path::Path::new(file)
                .file_name()
                .and_then(|n| n.to_str())
                .filter(|_| !self.graph_source.starts_with('<'))
                .unwrap_or("default.toml");
            out.push(AttachmentData {
                name: name.to_string(),
                media_type: "application/toml".into(),
                data: self.graph_text.clone().into_bytes(),
            });
        }
        if let Some(robot) = robot {
            out.push(AttachmentData {
                name: robot.name.clone(),
                media_type: URDF_MEDIA_TYPE.into(),
                data: robot.text.clone().into_bytes(),
            });
        }
        out
    }
}

fn plain(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Every parameter named `seed` (at any depth) of a node, as `<node>.<path>`.
fn collect_seeds(prefix: &str, value: &toml::Value, seeds: &mut BTreeMap<String, String>) {
    if let Some(table) = value.as_table() {
        for (key, v) in table {
            let path = format!("{prefix}.{key}");
            if key == "seed" || key.ends_with("_seed") {
                seeds.insert(path.clone(), plain(v));
            }
            collect_seeds(&path, v, seeds);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_robot_and_the_seeds() {
        let info = RunInfo {
            seed: 7,
            graph_source: "g.toml".into(),
            graph_text: "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
                         [node.params.sensors]\nseed = 3\n"
                .into(),
            ..RunInfo::default()
        };
        assert_eq!(info.robot().as_deref(), Some("a1"));
        let meta = info.metadata();
        let seeds = &meta[2].1;
        assert_eq!(seeds["run"], "7");
        assert_eq!(seeds["plant.sensors.seed"], "3");
        let robot = info.robot_file().expect("a plant").expect("the shipped A1");
        let attachments = info.attachments(Some(&robot));
        let names: Vec<&str> = attachments.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["g.toml", "a1.urdf"]);
        // A changed graph's attachment keeps the file's name, whatever the change says.
        let changed = RunInfo {
            graph_source: "graphs/g.toml with --set plant.params.robot=robots/a1.urdf".into(),
            ..info
        };
        assert_eq!(changed.attachments(None)[0].name, "g.toml");
    }

    #[test]
    fn builds_the_plant_s_terrain_or_says_why_not() {
        let with_terrain = |table: &str| RunInfo {
            graph_text: format!(
                "[[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n{table}"
            ),
            ..RunInfo::default()
        };
        let (built, start) = with_terrain(
            "[node.params.terrain]\nscenario = \"paper-b-slope\"\n\
             [node.params.initial]\nx = 1.5\n",
        )
        .terrain()
        .expect("a plant")
        .expect("a valid terrain");
        assert_eq!(built.scenario(), sim_plant::Scenario::PaperBSlope);
        assert_eq!(start, [1.5, 0.0]);
        // No params: the plant's default, level ground.
        let (level, _) = with_terrain("").terrain().expect("a plant").expect("valid");
        assert_eq!(level.scenario(), sim_plant::Scenario::Flat);
        let why =
            with_terrain("[node.params.terrain]\nscenario = \"paper-b-slope\"\nroughness = 0.1\n")
                .terrain()
                .expect("a plant")
                .expect_err("roughness is not the slope's");
        assert!(why.contains("roughness"), "{why}");
        assert!(RunInfo::default().terrain().is_none());
    }

    #[test]
    fn reads_the_controllers_course_waypoints() {
        let info = RunInfo {
            graph_text: "[[node]]\nname = \"ctl\"\nkind = \"controller\"\nrate_hz = 500.0\n\
                         [node.params.course]\nwaypoints = [[0.0, 0.0], [3, 2.5]]\n\
                         [[node]]\nname = \"other\"\nkind = \"estimator\"\nrate_hz = 500.0\n\
                         [node.params.course]\nwaypoints = [[9.0, 9.0]]\n"
                .into(),
            ..RunInfo::default()
        };
        assert_eq!(info.course_waypoints(), [[0.0, 0.0], [3.0, 2.5]]);
        assert!(RunInfo::default().course_waypoints().is_empty());
    }
}
