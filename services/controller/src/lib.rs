//! Control variants as plain libraries (testable without IPC), and the registry the
//! `controller` node picks from. A variant is registered only once it is really implemented.
//!
//! The whole-body core (issue 6): [`gait`] scheduler, [`swing`] trajectory and foothold,
//! [`qp`] force distribution (clarabel), and the [`vmc`] controller that combines them.

mod anchor;
pub mod attitude;
pub mod axes;
pub mod clarabel_qp;
pub mod course;
pub mod diagnostics;
pub mod error;
pub mod gait;
pub mod ground;
pub mod input;
pub mod leg_command;
pub mod motion;
pub mod node_params;
pub mod param_check;
pub mod qp;
pub mod resume;
pub mod sawbc;
pub mod stand;
pub mod stepping;
pub mod swing;
pub mod takeover;
pub mod terrain_adapt;
pub mod variant;
pub mod vmc;
pub mod vmc_params;
pub mod whole_body;
pub mod zmp;
pub mod zmp_params;

pub use error::ControllerError;
pub use input::ControlInput;
pub use vmc::Vmc;
pub use vmc_params::VmcParams;
pub use whole_body::{ControlOutput, WholeBody};
