use crate::RuntimeError;
use serde::{Deserialize, Serialize};

/// Environment variable through which the orchestrator hands a node its config file.
pub const CONFIG_ENV: &str = "KENNEL_NODE_CONFIG";

/// How simulated time relates to wall time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// Simulated time; a node steps when its inputs for the tick have arrived.
    Lockstep,
    /// Wall-clock paced; a node uses the newest input it has.
    Realtime,
}

/// How a node waits for an input in lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "mode", try_from = "WaitSpec")]
pub enum WaitMode {
    /// Block on the input's iceoryx2 event at once.
    Event,
    /// Poll the subscriber for up to `spin_us` (default [`DEFAULT_SPIN_US`]), then block on
    /// the event.
    Spin { spin_us: u64 },
    /// Poll without ever blocking (needs a free core per node).
    Busy,
}

/// How long a spinning wait polls before it blocks, us: the default wait's.
pub const DEFAULT_SPIN_US: u64 = 20;

/// A `wait` table as written: serde's tagged enum drops a key its mode has none of, so the
/// table is read flat and then checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaitSpec {
    mode: WaitModeName,
    spin_us: Option<u64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum WaitModeName {
    Event,
    Spin,
    Busy,
}

impl TryFrom<WaitSpec> for WaitMode {
    type Error = String;

    fn try_from(spec: WaitSpec) -> Result<Self, String> {
        match (spec.mode, spec.spin_us) {
            (WaitModeName::Spin, spin_us) => Ok(Self::Spin {
                spin_us: spin_us.unwrap_or(DEFAULT_SPIN_US),
            }),
            (_, Some(_)) => Err("spin_us applies only to mode = \"spin\"".into()),
            (WaitModeName::Event, None) => Ok(Self::Event),
            (WaitModeName::Busy, None) => Ok(Self::Busy),
        }
    }
}

impl Default for WaitMode {
    fn default() -> Self {
        Self::Spin {
            spin_us: DEFAULT_SPIN_US,
        }
    }
}

/// Everything the orchestrator tells a node, written as TOML to the file named by
/// [`CONFIG_ENV`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeConfig {
    /// Unique id of the run; every service name and iceoryx2 file carries it.
    pub run_id: String,
    /// Node name in the graph.
    pub node_name: String,
    /// Index of the node in the graph (used in status and control samples).
    pub node_index: u32,
    /// Clock mode of the whole run.
    pub clock: ClockMode,
    /// The node's own rate, Hz.
    pub rate_hz: f64,
    /// The plant's rate (the run's tick rate), Hz; a multiple of `rate_hz`.
    pub plant_rate_hz: f64,
    /// Plant ticks in the run (0: until stopped).
    pub ticks: u64,
    /// Seed of the run.
    pub seed: u64,
    /// Lockstep waiting strategy.
    pub wait: WaitMode,
    /// Heartbeat period, s.
    pub heartbeat_s: f64,
    /// Lockstep: how long an input may be missing before the node fails, s.
    pub stall_timeout_s: f64,
    /// Realtime: where in its period the node steps, s. Every realtime node's steps fall on
    /// `k * period + phase_s` of CLOCK_MONOTONIC, so a consumer's phase after its producer's
    /// reads the producer's sample of the same tick (docs/architecture.md, Realtime).
    #[serde(default)]
    pub phase_s: f64,
    /// Node-specific parameters from the graph.
    #[serde(default)]
    pub params: toml::Table,
}

impl NodeConfig {
    /// Reads the config named by [`CONFIG_ENV`].
    pub fn from_env() -> Result<Self, RuntimeError> {
        let path = std::env::var(CONFIG_ENV)
            .map_err(|_| RuntimeError::MissingConfig { var: CONFIG_ENV })?;
        Self::from_file(&path)
    }

    /// Reads a config file.
    pub fn from_file(path: &str) -> Result<Self, RuntimeError> {
        let text = std::fs::read_to_string(path).map_err(|source| RuntimeError::ReadConfig {
            path: path.into(),
            source,
        })?;
        let config: Self = toml::from_str(&text).map_err(|e| RuntimeError::InvalidConfig {
            path: path.into(),
            message: e.to_string(),
        })?;
        config
            .validate()
            .map_err(|message| RuntimeError::InvalidConfig {
                path: path.into(),
                message,
            })?;
        Ok(config)
    }

    fn validate(&self) -> Result<(), String> {
        // The orchestrator checks these too; a config written by hand reaches only this. An
        // infinite rate made the step divisor 0 (a panic), a NaN stall timeout no stall.
        let finite_positive = |v: f64| v.is_finite() && v > 0.0;
        if !(finite_positive(self.rate_hz) && finite_positive(self.plant_rate_hz)) {
            return Err(format!(
                "rate_hz {} and plant_rate_hz {} must be finite and positive",
                self.rate_hz, self.plant_rate_hz
            ));
        }
        for (field, value) in [
            ("heartbeat_s", self.heartbeat_s),
            ("stall_timeout_s", self.stall_timeout_s),
        ] {
            if !finite_positive(value) {
                return Err(format!("{field} {value} must be finite and positive"));
            }
        }
        let divisor = self.plant_rate_hz / self.rate_hz;
        if (divisor - divisor.round()).abs() > 1e-9 || divisor.round() < 1.0 {
            return Err(format!(
                "rate_hz {} does not divide plant_rate_hz {}",
                self.rate_hz, self.plant_rate_hz
            ));
        }
        let period_s = self.divisor() as f64 / self.plant_rate_hz;
        if !(self.phase_s >= 0.0 && self.phase_s < period_s) {
            return Err(format!(
                "phase_s {} is outside [0, {period_s}) s, the node's period",
                self.phase_s
            ));
        }
        Ok(())
    }

    /// Realtime: the node's phase within its period, ns.
    pub fn phase_ns(&self) -> u64 {
        (self.phase_s * 1e9).round() as u64
    }

    /// Plant ticks per step of this node.
    pub fn divisor(&self) -> u64 {
        (self.plant_rate_hz / self.rate_hz).round() as u64
    }

    /// Duration of one plant tick, ns.
    pub fn tick_ns(&self) -> u64 {
        (1e9 / self.plant_rate_hz).round() as u64
    }

    /// Steps this node takes in the run (0: unbounded).
    pub fn steps(&self) -> u64 {
        self.ticks.div_ceil(self.divisor())
    }

    /// Deserializes the node-specific parameters; unknown keys are errors if `P` says so.
    pub fn params<P: serde::de::DeserializeOwned>(&self) -> Result<P, RuntimeError> {
        P::deserialize(self.params.clone()).map_err(|e| RuntimeError::InvalidParams {
            node: self.node_name.clone(),
            message: e.to_string(),
        })
    }
}

#[cfg(test)]
mod wait_mode_tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct Holder {
        wait: WaitMode,
    }

    fn parse(text: &str) -> Result<WaitMode, String> {
        toml::from_str::<Holder>(text)
            .map(|h| h.wait)
            .map_err(|e| e.to_string())
    }

    /// `wait = { mode = "spin" }` was refused for a missing `spin_us`, and a key no mode has
    /// was dropped without a word.
    #[test]
    fn a_spin_wait_defaults_its_spin_and_an_unknown_key_is_refused() {
        assert_eq!(
            parse("wait = { mode = \"spin\" }"),
            Ok(WaitMode::Spin { spin_us: 20 })
        );
        assert_eq!(
            parse("wait = { mode = \"spin\", spin_us = 5 }"),
            Ok(WaitMode::Spin { spin_us: 5 })
        );
        let unknown = parse("wait = { mode = \"event\", spin_us = 20 }").expect_err("refused");
        assert!(
            unknown.contains("spin_us applies only to mode = \"spin\""),
            "{unknown}"
        );
        let unknown = parse("wait = { mode = \"spin\", foo = 1 }").expect_err("refused");
        assert!(unknown.contains("unknown field `foo`"), "{unknown}");
    }
}

#[cfg(test)]
mod validate_tests {
    use super::*;

    fn config(rate_hz: f64, stall_timeout_s: f64) -> NodeConfig {
        NodeConfig {
            run_id: "r".into(),
            node_name: "n".into(),
            node_index: 0,
            clock: ClockMode::Lockstep,
            rate_hz,
            plant_rate_hz: 1000.0,
            ticks: 10,
            seed: 0,
            wait: WaitMode::default(),
            heartbeat_s: 0.1,
            stall_timeout_s,
            phase_s: 0.0,
            params: toml::Table::new(),
        }
    }

    /// A hand-written config with an infinite rate made the step divisor 0 (a panic), and a
    /// NaN stall timeout switched the stall error off.
    #[test]
    fn rates_and_timeouts_that_are_not_finite_are_refused_by_name() {
        assert_eq!(config(500.0, 10.0).validate(), Ok(()));
        let rate = config(f64::INFINITY, 10.0).validate().expect_err("refused");
        assert!(rate.contains("rate_hz inf"), "{rate}");
        let stall = config(500.0, f64::NAN).validate().expect_err("refused");
        assert!(stall.starts_with("stall_timeout_s NaN"), "{stall}");
    }
}
