//! `kennel command`: asks the kennel that runs a graph to send a walking controller a new
//! velocity or gait timing ([`crate::request`]). The supervisor checks it with the
//! controller's own rule before it publishes it on `motion_command`.

use crate::request;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};
use shared_types::{
    MOTION_DUTY_FACTOR, MOTION_GAIT_PERIOD, MOTION_VELOCITY, MOTION_YAW_RATE, MotionCommand,
};
use std::time::Duration;

/// What the operator asked for; parts left out keep the controller's current values.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    pub node: String,
    pub velocity: Option<[f64; 2]>,
    pub yaw_rate: Option<f64>,
    pub gait_period: Option<f64>,
    pub duty_factor: Option<f64>,
}

impl Request {
    /// The wire command (without its target), or why there is none.
    pub fn command(&self) -> Result<MotionCommand> {
        let mut command = MotionCommand::default();
        if let Some(velocity) = self.velocity {
            command.velocity = velocity;
            command.fields |= MOTION_VELOCITY;
        }
        if let Some(yaw_rate) = self.yaw_rate {
            command.yaw_rate = yaw_rate;
            command.fields |= MOTION_YAW_RATE;
        }
        if let Some(period) = self.gait_period {
            command.gait_period = period;
            command.fields |= MOTION_GAIT_PERIOD;
        }
        if let Some(duty) = self.duty_factor {
            command.duty_factor = duty;
            command.fields |= MOTION_DUTY_FACTOR;
        }
        if command.fields == 0 {
            bail!(
                "nothing to command: give --velocity, --yaw-rate, --gait-period or --duty-factor"
            );
        }
        controller::motion::check(&command)?;
        Ok(command)
    }
}

/// The `kennel command` command: checks and files the request, waits for the outcome.
pub fn request(run_id: &str, request: &Request, timeout: Duration) -> Result<()> {
    request.command()?;
    request::file_and_wait(run_id, request::COMMAND, request, timeout)
}

/// `earlier` with the parts `command` sets replaced.
pub fn merge(earlier: Option<&MotionCommand>, command: &MotionCommand) -> MotionCommand {
    let mut merged = earlier.copied().unwrap_or_default();
    if command.fields & MOTION_VELOCITY != 0 {
        merged.velocity = command.velocity;
    }
    if command.fields & MOTION_YAW_RATE != 0 {
        merged.yaw_rate = command.yaw_rate;
    }
    if command.fields & MOTION_GAIT_PERIOD != 0 {
        merged.gait_period = command.gait_period;
    }
    if command.fields & MOTION_DUTY_FACTOR != 0 {
        merged.duty_factor = command.duty_factor;
    }
    merged.fields |= command.fields;
    merged
}

/// The parts a command sets, for its confirmation.
pub fn describe(c: &MotionCommand) -> String {
    let mut parts = Vec::new();
    if c.fields & MOTION_VELOCITY != 0 {
        parts.push(format!(
            "velocity [{}, {}] m/s",
            c.velocity[0], c.velocity[1]
        ));
    }
    if c.fields & MOTION_YAW_RATE != 0 {
        parts.push(format!("yaw rate {} rad/s", c.yaw_rate));
    }
    if c.fields & MOTION_GAIT_PERIOD != 0 {
        parts.push(format!("gait period {} s", c.gait_period));
    }
    if c.fields & MOTION_DUTY_FACTOR != 0 {
        parts.push(format!("duty factor {}", c.duty_factor));
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req() -> Request {
        Request {
            node: "controller".into(),
            velocity: None,
            yaw_rate: None,
            gait_period: None,
            duty_factor: None,
        }
    }

    #[test]
    fn parts_left_out_are_not_sent() {
        let c = Request {
            gait_period: Some(0.35),
            ..req()
        }
        .command()
        .expect("valid");
        assert_eq!(c.fields, MOTION_GAIT_PERIOD);
        let c = Request {
            yaw_rate: Some(0.3),
            ..req()
        }
        .command()
        .expect("valid");
        // A yaw rate alone keeps the velocity: it used to be sent with a velocity of 0.
        assert_eq!((c.fields, c.yaw_rate), (MOTION_YAW_RATE, 0.3));
        let merged = merge(
            Some(
                &Request {
                    velocity: Some([0.4, 0.0]),
                    ..req()
                }
                .command()
                .expect("valid"),
            ),
            &c,
        );
        assert_eq!((merged.velocity, merged.yaw_rate), ([0.4, 0.0], 0.3));
    }

    #[test]
    fn an_empty_or_impossible_command_is_refused() {
        assert!(req().command().is_err());
        let e = Request {
            duty_factor: Some(1.2),
            ..req()
        }
        .command()
        .expect_err("refused");
        assert!(format!("{e:#}").contains("duty_factor"), "{e:#}");
    }
}
