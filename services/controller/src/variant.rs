use serde::Deserialize;

/// The registered control variants (the graph's `params.variant`). A variant is added here only
/// once it is really implemented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Joint-space PD to a standing pose, ramped from the measured pose (no balance control).
    Stand,
    /// Paper A's baseline: trot with virtual model control and the force-distribution QP
    /// (walks >= 10 m on `flat` in tests/walk.rs).
    Vmc,
    /// Paper A's terrain-complexity VMC: the `vmc` core adapted by the terrain evaluator's
    /// C_m, D_sigma, d_sigma (needs a `terrain` node in the graph).
    TerrainVmc,
    /// Paper A's second baseline: ZMP criterion on the support polygon, closed-form force
    /// distribution (see docs/papers.md).
    Zmp,
    /// Paper B's stiffness-adaptive whole-body controller with the TAAC orientation.
    Sawbc,
    /// Paper B's baseline: the same controller with fixed high stiffness.
    Hp,
    /// Paper B's baseline: the same controller with fixed soft stiffness.
    Sp,
}

impl Variant {
    /// Whether the variant walks (balances, steps, and publishes `controller_diagnostics`);
    /// `stand` only holds a pose.
    pub fn walks(self) -> bool {
        self != Variant::Stand
    }

    /// The table of `[node.params]` the variant reads its parameters from.
    pub fn params_table(self) -> &'static str {
        match self {
            Variant::Stand => "stand",
            Variant::Vmc | Variant::TerrainVmc => "vmc",
            Variant::Zmp => "zmp",
            Variant::Sawbc | Variant::Hp | Variant::Sp => "sawbc",
        }
    }
}
