//! Serde configuration of the terrain: which scenario, its seed and its few parameters.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

use crate::error::{ConfigError, non_negative, positive};

/// The built-in terrain scenarios; their geometry is documented in `docs/terrain.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Level ground at z = 0.
    #[default]
    Flat,
    /// Paper A's course: region 1 flat, 2 moderate slopes, 3 high slopes, 4 mild slopes.
    PaperARegions,
    /// Paper B's slope: 0.4 rad for 2 < x < 7 m, 0.2 rad for 7 < x < 12 m.
    PaperBSlope,
    /// Paper B's rugged terrain: a structured slope, then a seeded section with 1.6 m of
    /// height variation.
    PaperBRugged,
    /// Seeded 2-D roughness after a flat start; amplitude from `roughness`.
    RandomRugged,
}

impl Scenario {
    /// Every scenario, in documentation order.
    pub const ALL: [Scenario; 5] = [
        Scenario::Flat,
        Scenario::PaperARegions,
        Scenario::PaperBSlope,
        Scenario::PaperBRugged,
        Scenario::RandomRugged,
    ];

    /// The name used in configuration files and file names.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Flat => "flat",
            Scenario::PaperARegions => "paper-a-regions",
            Scenario::PaperBSlope => "paper-b-slope",
            Scenario::PaperBRugged => "paper-b-rugged",
            Scenario::RandomRugged => "random-rugged",
        }
    }

    /// Coulomb friction coefficient used when the config does not override it. 0.6 matches
    /// the A1 foot friction of the MuJoCo model; the steep paper-B slope gets 0.8 so that
    /// tan(0.4 rad) = 0.42 leaves margin for the tangential forces of a trot.
    pub fn default_friction(self) -> f64 {
        match self {
            Scenario::PaperBSlope => 0.8,
            _ => 0.6,
        }
    }

    /// Where the scenario's course ends along x, m (it starts at the origin, along y = 0):
    /// past its last designed feature with the whole trunk on level ground after it. `None`
    /// for the open scenarios, which have no end.
    pub fn course_end_x(self) -> Option<f64> {
        match self {
            // Region 4's last ramp comes down at 22 m.
            Scenario::PaperARegions => Some(23.0),
            // The top of the slope starts at 12 m.
            Scenario::PaperBSlope => Some(13.0),
            // The randomized section ends at 48 m.
            Scenario::PaperBRugged => Some(49.0),
            Scenario::Flat | Scenario::RandomRugged => None,
        }
    }

    fn uses_kink_width(self) -> bool {
        matches!(self, Scenario::PaperBSlope | Scenario::PaperBRugged)
    }

    fn uses_roughness(self) -> bool {
        matches!(self, Scenario::PaperBRugged | Scenario::RandomRugged)
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scenario {
    type Err = ConfigError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Scenario::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| ConfigError::UnknownScenario {
                field: "terrain.scenario".to_owned(),
                name: name.to_owned(),
                expected: Scenario::ALL.map(Scenario::name).join(", "),
            })
    }
}

/// Largest accepted `kink_width`, m: wider windows would start to merge neighbouring kinks
/// (segments are 4-5 m long) and the documented geometry would no longer hold.
pub const MAX_KINK_WIDTH: f64 = 1.0;

/// Terrain section of [`crate::PlantWorldConfig`].
///
/// ```toml
/// [terrain]
/// scenario = "paper-b-rugged"   # flat | paper-a-regions | paper-b-slope | paper-b-rugged | random-rugged
/// seed = 7                      # paper-a-regions, paper-b-rugged, random-rugged
/// friction = 0.6                # optional override of the scenario's Coulomb coefficient
/// kink_width = 0.05             # m, paper-b-* only: width over which slope kinks are rounded
/// roughness = 0.02              # m, paper-b-rugged / random-rugged only: bound of |fine roughness|
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainConfig {
    /// Which scenario to build.
    pub scenario: Scenario,
    /// Seed of the scenario's random parts (ignored by `flat` and `paper-b-slope`).
    pub seed: u64,
    /// Coulomb friction coefficient; `None` takes [`Scenario::default_friction`].
    pub friction: Option<f64>,
    /// Rounding width of the structured slope kinks, m; `None` is 0.05 m.
    pub kink_width: Option<f64>,
    /// Height bound of the seeded fine roughness, m; `None` is 0.02 (paper-b-rugged) or
    /// 0.05 (random-rugged).
    pub roughness: Option<f64>,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        Self::named(Scenario::Flat, 0)
    }
}

impl TerrainConfig {
    /// A scenario with its default parameters.
    pub fn named(scenario: Scenario, seed: u64) -> Self {
        Self {
            scenario,
            seed,
            friction: None,
            kink_width: None,
            roughness: None,
        }
    }

    /// Parses a scenario name (e.g. from a command line) into a default config.
    pub fn from_name(name: &str, seed: u64) -> Result<Self, ConfigError> {
        Ok(Self::named(name.parse()?, seed))
    }

    /// The friction coefficient in effect.
    pub fn friction(&self) -> f64 {
        self.friction
            .unwrap_or_else(|| self.scenario.default_friction())
    }

    /// The kink width in effect, m.
    pub fn kink_width(&self) -> f64 {
        self.kink_width.unwrap_or(0.05)
    }

    /// The roughness bound in effect, m.
    pub fn roughness(&self) -> f64 {
        self.roughness.unwrap_or(match self.scenario {
            Scenario::RandomRugged => 0.05,
            Scenario::PaperBRugged => 0.02,
            _ => 0.0,
        })
    }

    /// Checks ranges and rejects parameters the scenario would ignore.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let s = self.scenario;
        if let Some(mu) = self.friction {
            positive("terrain.friction", mu)?;
        }
        if let Some(w) = self.kink_width {
            if !s.uses_kink_width() {
                return Err(unused("terrain.kink_width", s));
            }
            positive("terrain.kink_width", w)?;
            if w > MAX_KINK_WIDTH {
                return Err(ConfigError::Invalid {
                    field: "terrain.kink_width".to_owned(),
                    reason: format!("must be <= {MAX_KINK_WIDTH} m (got {w})"),
                });
            }
        }
        if let Some(r) = self.roughness {
            if !s.uses_roughness() {
                return Err(unused("terrain.roughness", s));
            }
            non_negative("terrain.roughness", r)?;
        }
        Ok(())
    }
}

fn unused(field: &str, scenario: Scenario) -> ConfigError {
    ConfigError::UnusedParameter {
        field: field.to_owned(),
        scenario: scenario.name(),
    }
}
