//! Control variants as plain libraries (testable without IPC), and the registry the
//! `controller` node picks from. A variant is registered only once it is really implemented.

pub mod stand;
pub mod variant;
