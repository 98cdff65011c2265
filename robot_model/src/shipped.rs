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
