//! kennel's state estimator: paper B's error-state Kalman filter (ErKF) over IMU, leg
//! odometry and GPS, with Sola's error-state formulation for what the paper leaves out
//! (docs/papers.md, section Estimator, has the formula -> code -> assumption table).
//!
//! Nominal state (16): position, velocity (world), orientation quaternion (base to world),
//! accelerometer and gyro biases (base). Error state (15): the same with a 3-vector local
//! attitude error. [`Filter::step`] propagates with each IMU sample, applies a velocity update
//! per stance foot and a position update per GPS fix (chi-square gated, Joseph form, injection
//! and reset), and never allocates.

pub mod accuracy;
pub mod config;
pub mod error;
pub mod filter;
pub mod leg_odometry;
pub mod level;
pub mod node_params;
pub mod propagate;
pub mod readings;
pub mod resume;
pub mod stance;
pub mod state;
pub mod stats;
pub mod update;

pub use accuracy::{ErrorStats, PoseSample, Table1, Table1Accumulator, pose_error, table1};
pub use config::{EstimatorConfig, GpsConfig, ImuNoise, InitConfig, LegConfig};
pub use error::EstimatorError;
pub use filter::{Filter, StepOutcome, sample_is_finite};
pub use node_params::{NodeParams, NodeParamsError};
pub use readings::merge;
pub use resume::{RESUME_PARAM_PATH, ResumeState};
pub use state::{Cov, ErrVec, NominalState};
pub use stats::Stats;
