//! An estimator node's `[node.params]`, parsed and built here, so that the node and
//! `kennel check` take the same path.

use robot_model::RobotParamError;
use serde::Deserialize;
use thiserror::Error;

use crate::config::EstimatorConfig;
use crate::error::EstimatorError;
use crate::filter::Filter;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeParams {
    /// Robot model: "a1", "paper-b" (embedded URDFs) or a URDF path. Must match the plant's.
    #[serde(default = "robot_model::default_robot")]
    pub robot: String,
    #[serde(default)]
    pub filter: EstimatorConfig,
}

/// A node parameter that does not build, named by its place in `[node.params]`.
#[derive(Debug, Error)]
pub enum NodeParamsError {
    #[error(transparent)]
    Robot(#[from] RobotParamError),
    #[error("params.filter: {0}")]
    Filter(#[from] EstimatorError),
}

impl NodeParams {
    /// The filter, exactly as the node starts it.
    pub fn build(&self) -> Result<Filter, NodeParamsError> {
        let model = robot_model::load_robot_param(&self.robot)?;
        Ok(Filter::new(self.filter, model)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_parse_with_defaults_and_reject_unknown_fields() {
        let p: NodeParams = toml::from_str("").expect("empty params");
        assert_eq!(p.robot, "a1");
        assert_eq!(p.filter, EstimatorConfig::default());
        let p: NodeParams = toml::from_str(
            "robot = \"paper-b\"\n[filter.gps]\ngate_chi2 = 11.34\n[filter.leg]\nforce_full = 40.0\n",
        )
        .expect("params");
        assert_eq!(p.filter.gps.gate_chi2, 11.34);
        assert_eq!(p.filter.leg.force_full, 40.0);
        assert!(p.build().is_ok());
        assert!(toml::from_str::<NodeParams>("robt = \"a1\"\n").is_err());
    }

    #[test]
    fn a_bad_value_or_robot_is_named_by_its_table() {
        let build = |text: &str| {
            let p: NodeParams = toml::from_str(text).expect("parses");
            p.build().err().map(|e| e.to_string()).unwrap_or_default()
        };
        let gate = build("[filter.gps]\ngate_chi2 = -1.0\n");
        assert!(
            gate.starts_with("params.filter: ") && gate.contains("gate_chi2"),
            "{gate}"
        );
        let guard = build("[filter.gps]\nmax_consecutive_rejections = 0\n");
        assert!(guard.contains("gps.max_consecutive_rejections"), "{guard}");
        let robot = build("robot = \"/nowhere/dog.urdf\"\n");
        assert!(
            robot.starts_with("params.robot = \"/nowhere/dog.urdf\""),
            "{robot}"
        );
    }
}
