//! Torque the joints' drives add that no command asked for: gear friction that varies with
//! load and position, cogging and torque ripple, a torque constant that is not the datasheet's.
//! A real robot (or another simulator's motor model) never delivers exactly the commanded
//! torque; without this the plant does, and a controller that adapts to disturbances has
//! none to adapt to on flat ground.
//!
//! Each joint gets an independent first-order Gauss-Markov torque: stationary, zero-mean, with
//! standard deviation `sigma` and autocorrelation `exp(-|t| / correlation_s)`. Slow enough
//! not to average out within a stride, unlike white noise at the substep. The current-based
//! torque reading (`sensors.joint_torque`) does not see it, as it does not see the URDF's
//! passive friction.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::N_JOINTS;
use crate::error::{ConfigError, non_negative, positive};
use crate::noise::{STREAM_ACTUATOR, gauss, stream};

/// Section `[physics.actuator_disturbance]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorDisturbanceConfig {
    /// Standard deviation of each joint's disturbance, N m (0, the default: none).
    pub sigma: f64,
    /// Correlation time, s.
    pub correlation_s: f64,
}

impl Default for ActuatorDisturbanceConfig {
    fn default() -> Self {
        Self {
            sigma: 0.0,
            correlation_s: 0.02,
        }
    }
}

impl ActuatorDisturbanceConfig {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("physics.actuator_disturbance.sigma", self.sigma)?;
        positive(
            "physics.actuator_disturbance.correlation_s",
            self.correlation_s,
        )
    }
}

/// The disturbance's state, stepped once per physics substep.
#[derive(Debug, Clone)]
pub struct ActuatorDisturbance {
    /// exp(-dt / correlation_s).
    decay: f64,
    /// sigma sqrt(1 - decay^2): keeps the variance at sigma^2 from step to step.
    drive: f64,
    rng: ChaCha8Rng,
    torque: [f64; N_JOINTS],
}

impl ActuatorDisturbance {
    /// `None` when `sigma` is 0, so a plant without a disturbance draws nothing and adds
    /// nothing (its runs stay the same to the bit). The first value is drawn from the
    /// stationary distribution, so the disturbance needs no warm-up.
    pub fn new(
        config: &ActuatorDisturbanceConfig,
        seed: u64,
        dt: f64,
    ) -> Result<Option<Self>, ConfigError> {
        config.validate()?;
        if config.sigma == 0.0 {
            return Ok(None);
        }
        let decay = (-dt / config.correlation_s).exp();
        let mut rng = stream(seed, STREAM_ACTUATOR);
        let torque = std::array::from_fn(|_| gauss(&mut rng, config.sigma));
        Ok(Some(Self {
            decay,
            drive: config.sigma * (1.0 - decay * decay).sqrt(),
            rng,
            torque,
        }))
    }

    /// The torque of this substep, N m per joint; then advances one substep.
    pub fn step(&mut self) -> [f64; N_JOINTS] {
        let now = self.torque;
        for t in &mut self.torque {
            *t = self.decay * *t + gauss(&mut self.rng, self.drive);
        }
        now
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(config: &ActuatorDisturbanceConfig, seed: u64, n: usize) -> Vec<[f64; N_JOINTS]> {
        let mut d = ActuatorDisturbance::new(config, seed, 0.0005)
            .expect("valid")
            .expect("sigma > 0");
        (0..n).map(|_| d.step()).collect()
    }

    #[test]
    fn its_spread_and_correlation_time_are_the_configured_ones() {
        let config = ActuatorDisturbanceConfig {
            sigma: 0.5,
            correlation_s: 0.02,
        };
        // 400 s: 20000 correlation times, so the sample spread is within about 1 %.
        let s = series(&config, 3, 800_000);
        for j in [0, 5, 11] {
            let x: Vec<f64> = s.iter().map(|t| t[j]).collect();
            let n = x.len() as f64;
            let mean = x.iter().sum::<f64>() / n;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            assert!(mean.abs() < 0.02, "joint {j}: mean {mean}");
            assert!(
                (var.sqrt() - 0.5).abs() < 0.02,
                "joint {j}: std {}",
                var.sqrt()
            );
            // One correlation time (40 substeps) later the correlation is 1/e.
            let lag = 40;
            let cov = x
                .iter()
                .zip(&x[lag..])
                .map(|(a, b)| (a - mean) * (b - mean))
                .sum::<f64>()
                / (n - lag as f64);
            let rho = cov / var;
            assert!((rho - (-1.0f64).exp()).abs() < 0.03, "joint {j}: rho {rho}");
        }
        // The joints are independent.
        let cross = s.iter().map(|t| t[0] * t[1]).sum::<f64>() / s.len() as f64;
        assert!(cross.abs() < 0.25 * 0.05, "cross-covariance {cross}");
    }

    #[test]
    fn the_same_seed_gives_the_same_torques_and_another_seed_others() {
        let config = ActuatorDisturbanceConfig {
            sigma: 0.3,
            ..Default::default()
        };
        assert_eq!(series(&config, 7, 100), series(&config, 7, 100));
        assert_ne!(series(&config, 7, 100), series(&config, 8, 100));
    }

    #[test]
    fn no_sigma_is_no_disturbance_and_bad_values_are_named() {
        let none = ActuatorDisturbance::new(&ActuatorDisturbanceConfig::default(), 1, 0.0005);
        assert!(matches!(none, Ok(None)));
        let e = ActuatorDisturbanceConfig {
            sigma: -0.1,
            ..Default::default()
        }
        .validate()
        .expect_err("negative");
        assert!(
            e.to_string()
                .starts_with("physics.actuator_disturbance.sigma"),
            "{e}"
        );
        let e = ActuatorDisturbanceConfig {
            sigma: 0.1,
            correlation_s: 0.0,
        }
        .validate()
        .expect_err("zero");
        assert!(
            e.to_string()
                .starts_with("physics.actuator_disturbance.correlation_s"),
            "{e}"
        );
    }
}
