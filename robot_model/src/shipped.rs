//! The robots shipped in `robots/`, embedded so no process needs the files at run time.

use std::path::Path;

use crate::{ModelError, RobotModel};

/// Name and URDF text of every shipped robot.
pub const SHIPPED_URDFS: [(&str, &str); 2] = [
    ("a1", include_str!("../../robots/a1.urdf")),
    ("paper-b", include_str!("../../robots/paper-b.urdf")),
];

/// The URDF text of a shipped robot.
pub fn shipped_urdf(name: &str) -> Option<&'static str> {
    SHIPPED_URDFS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// A shipped robot by name (`"a1"`, `"paper-b"`), or else a URDF file at that path.
pub fn load_robot(name_or_path: &str) -> Result<RobotModel, ModelError> {
    match shipped_urdf(name_or_path) {
        Some(text) => RobotModel::from_urdf_str(text),
        None => RobotModel::from_urdf_file(Path::new(name_or_path)),
    }
}

/// The robot a node models when its params name none.
pub fn default_robot() -> String {
    "a1".into()
}

/// A node's `params.robot` that does not load.
#[derive(Debug, thiserror::Error)]
#[error("params.robot = \"{robot}\": {source}{}", not_shipped_either(source))]
pub struct RobotParamError {
    pub robot: String,
    pub source: ModelError,
}

/// A name that is no file may be a misspelled shipped robot: say which names are shipped.
fn not_shipped_either(source: &ModelError) -> String {
    if !matches!(source, ModelError::Io { .. }) {
        return String::new();
    }
    let names: Vec<String> = SHIPPED_URDFS
        .iter()
        .map(|(name, _)| format!("\"{name}\""))
        .collect();
    format!("; nor is it a shipped robot ({})", names.join(", "))
}

/// [`load_robot`] for a node's `params.robot`, the error naming the parameter.
pub fn load_robot_param(robot: &str) -> Result<RobotModel, RobotParamError> {
    load_robot(robot).map_err(|source| RobotParamError {
        robot: robot.to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_that_is_no_file_and_no_shipped_robot_lists_the_shipped_ones() {
        let Err(error) = load_robot_param("a2") else {
            panic!("a2 is no robot");
        };
        let message = error.to_string();
        assert!(
            message.starts_with("params.robot = \"a2\": cannot read URDF file a2"),
            "{message}"
        );
        assert!(
            message.ends_with("; nor is it a shipped robot (\"a1\", \"paper-b\")"),
            "{message}"
        );
        // A file that exists but is no URDF is a parse error, with no list.
        let Err(error) = load_robot_param("Cargo.toml") else {
            panic!("Cargo.toml is no URDF");
        };
        let message = error.to_string();
        assert!(!message.contains("shipped"), "{message}");
        assert!(load_robot_param("paper-b").is_ok());
    }
}
