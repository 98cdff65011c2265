//! kennel's terrain evaluator, from proprioception only (never ground truth):
//!
//! - [`complexity`]: paper A's per-gait-cycle terrain complexity `C_m` per axis,
//! - [`tci`]: paper B's terrain complexity coefficient `S_TCI` over a sliding window,
//! - [`orientation`]: paper B's closed-form TAAC orientation,
//! - [`evaluator`]: all of them per tick, producing a [`shared_types::TerrainAssessment`].
//!
//! Formula choices are in `docs/papers.md`, section Terrain evaluator.

pub mod complexity;
pub mod config;
pub mod evaluator;
pub mod orientation;
mod ring;
pub mod tci;

pub use complexity::{ComplexityEstimator, CycleComplexity};
pub use config::{ComplexityConfig, ConfigError, TaacConfig, TerrainConfig};
pub use evaluator::{EvalError, Evaluator, EvaluatorStats};
pub use orientation::{optimal_angle, optimal_orientation};
pub use tci::TciEstimator;
