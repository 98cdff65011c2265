use serde::Deserialize;

/// The registered control variants (the graph's `params.variant`). A variant is added here only
/// once it is really implemented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Joint-space PD to a standing pose, ramped from the measured pose (no balance control).
    Stand,
}
