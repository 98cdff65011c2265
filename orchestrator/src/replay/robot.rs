//! The robot a replayed node models: the recording's own copy of the URDF the run loaded, so a
//! replay comes out the same wherever it runs and whatever became of the file since. A shipped
//! robot ("a1", "paper-b") is built into the nodes and needs no file.

use anyhow::{Context, Result, anyhow};
use kennel_recorder::playback::Playback;
use kennel_recorder::run_info::RobotFile;
use std::path::{Path, PathBuf};

/// The recording's URDF, written into a directory of its own for the replayed node to load;
/// the directory is removed when dropped.
pub struct RobotCopy {
    dir: PathBuf,
    path: PathBuf,
}

impl Drop for RobotCopy {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The recorded graph's text with every node's `params.robot` that names the run's robot (the
/// plant's, `kennel.run`'s `robot`) pointed at the recording's copy of its URDF, and the copy,
/// which must outlive the replay's run; the text as it is for a shipped robot.
pub fn use_recorded(playback: &Playback, text: &str) -> Result<(String, Option<RobotCopy>)> {
    let unchanged = || Ok((text.to_string(), None));
    let Some(robot) = playback.run.get("robot") else {
        return unchanged();
    };
    if robot_model::shipped_urdf(robot).is_some() {
        return unchanged();
    }
    let mut graph: toml::Table = text
        .parse()
        .with_context(|| format!("{}: the attached graph", playback.path))?;
    let params = graph
        .get_mut("node")
        .and_then(|n| n.as_array_mut())
        .into_iter()
        .flatten()
        .filter_map(|n| n.get_mut("params")?.as_table_mut())
        .filter(|p| p.get("robot").and_then(|r| r.as_str()) == Some(robot.as_str()))
        .collect::<Vec<_>>();
    if params.is_empty() {
        return unchanged();
    }
    let file = playback.robot.as_ref().ok_or_else(|| {
        anyhow!(
            "{}: the run's robot is \"{robot}\", but the recording holds no URDF of it (the \
             recorder could not read the file)",
            playback.path
        )
    })?;
    let copy = RobotCopy::write(file)?;
    let path = copy.path.to_str().ok_or_else(|| {
        anyhow!(
            "{}: the temporary directory is not UTF-8",
            copy.path.display()
        )
    })?;
    for p in params {
        p.insert("robot".into(), toml::Value::String(path.to_string()));
    }
    Ok((toml::to_string(&graph)?, Some(copy)))
}

/// The prefix of a copy's directory, which is followed by the replaying kennel's pid.
const COPY_PREFIX: &str = "kennel-replay-";

/// Removes the copies whose kennel is gone (a replay killed before its `Drop` ran).
fn remove_orphaned_copies(temp: &Path) {
    let Ok(entries) = std::fs::read_dir(temp) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let owner = name
            .to_str()
            .and_then(|n| n.strip_prefix(COPY_PREFIX))
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, _)| pid.parse::<i32>().ok());
        if owner.is_some_and(|pid| !crate::run_dir::pid_alive(pid)) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

impl RobotCopy {
    fn write(file: &RobotFile) -> Result<Self> {
        let temp = std::env::temp_dir();
        remove_orphaned_copies(&temp);
        let dir = temp.join(format!(
            "{COPY_PREFIX}{}-{:x}",
            std::process::id(),
            kennel_runtime::monotonic_ns()
        ));
        std::fs::create_dir(&dir).with_context(|| format!("creating {}", dir.display()))?;
        // The attachment's name is the run's file name; a name with a directory in it (not
        // one kennel wrote) stays inside the copy's directory.
        let name = Path::new(&file.name)
            .file_name()
            .unwrap_or("robot.urdf".as_ref());
        let copy = Self {
            path: dir.join(name),
            dir,
        };
        std::fs::write(&copy.path, &file.text)
            .with_context(|| format!("writing {}", copy.path.display()))?;
        Ok(copy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRAPH: &str = "[[node]]\nname = \"plant\"\n\
                         [node.params]\nrobot = \"robots/dog.urdf\"\n\
                         [[node]]\nname = \"controller\"\n\
                         [node.params]\nrobot = \"robots/dog.urdf\"\n\
                         [[node]]\nname = \"other\"\n";

    fn recorded(robot: &str, urdf: Option<&str>) -> Playback {
        Playback {
            robot: urdf.map(|text| RobotFile {
                name: "../dog.urdf".into(),
                text: text.into(),
            }),
            run: [("robot".to_string(), robot.to_string())].into(),
            path: "run.mcap".into(),
            ..Playback::default()
        }
    }

    /// A replay killed hard leaves its copy; the next replay removes it, and not a live one's.
    #[test]
    fn a_copy_whose_kennel_is_gone_is_removed_by_the_next_replay() {
        let temp = std::env::temp_dir().join(format!("kennel-orphans-{}", std::process::id()));
        std::fs::create_dir_all(&temp).expect("scratch");
        let mut child = std::process::Command::new("true").spawn().expect("true");
        let gone = child.id();
        child.wait().expect("reaped");
        let orphan = temp.join(format!("{COPY_PREFIX}{gone}-1f"));
        let live = temp.join(format!("{COPY_PREFIX}{}-2f", std::process::id()));
        let other = temp.join("kennel-replay-notes");
        for dir in [&orphan, &live, &other] {
            std::fs::create_dir_all(dir.join("sub")).expect("dir");
        }
        remove_orphaned_copies(&temp);
        assert!(!orphan.exists());
        assert!(live.exists() && other.exists());
        std::fs::remove_dir_all(&temp).expect("cleaned");
    }

    #[test]
    fn a_urdf_path_is_pointed_at_the_recorded_copy_which_is_removed_after() {
        let (text, copy) =
            use_recorded(&recorded("robots/dog.urdf", Some("<robot/>")), GRAPH).expect("written");
        let copy = copy.expect("a copy");
        let graph: toml::Table = text.parse().expect("TOML");
        let robots: Vec<Option<&str>> = graph["node"]
            .as_array()
            .expect("nodes")
            .iter()
            .map(|n| n.get("params").and_then(|p| p["robot"].as_str()))
            .collect();
        let path = copy.path.to_str().expect("utf-8");
        assert_eq!(robots, [Some(path), Some(path), None]);
        assert_eq!(copy.path.parent(), Some(copy.dir.as_path()));
        assert_eq!(copy.path.file_name(), Some("dog.urdf".as_ref()));
        assert_eq!(
            std::fs::read_to_string(&copy.path).expect("read"),
            "<robot/>"
        );
        let dir = copy.dir.clone();
        drop(copy);
        assert!(!dir.exists());

        // A shipped robot is left alone, and needs no URDF.
        let (text, copy) = use_recorded(&recorded("a1", None), GRAPH).expect("ok");
        assert!(copy.is_none() && text == GRAPH);
        // A URDF path in a recording without its URDF is refused, naming the file.
        let e = use_recorded(&recorded("robots/dog.urdf", None), GRAPH)
            .err()
            .expect("refused");
        let e = format!("{e:#}");
        assert!(e.contains("run.mcap") && e.contains("no URDF"), "{e}");
    }
}
