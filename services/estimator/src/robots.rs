//! The robots shipped in robots/, embedded so the node needs no file at run time.

use robot_model::{ModelError, RobotModel};

const A1_URDF: &str = include_str!("../../../robots/a1.urdf");
const PAPER_B_URDF: &str = include_str!("../../../robots/paper-b.urdf");

/// `"a1"`, `"paper-b"` (embedded) or a path to a URDF file.
pub fn load_robot(name_or_path: &str) -> Result<RobotModel, ModelError> {
    match name_or_path {
        "a1" => RobotModel::from_urdf_str(A1_URDF),
        "paper-b" => RobotModel::from_urdf_str(PAPER_B_URDF),
        path => RobotModel::from_urdf_file(std::path::Path::new(path)),
    }
}
