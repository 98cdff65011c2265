//! An operator's [`MotionCommand`] (`kennel command`) applied to a walking variant: one rule
//! for what is accepted, shared by the controller node and the orchestrator that sends it.

use shared_types::{
    MOTION_DUTY_FACTOR, MOTION_GAIT_PERIOD, MOTION_VELOCITY, MOTION_YAW_RATE, MotionCommand,
};

use crate::error::ControllerError;
use crate::whole_body::WholeBody;

/// Largest commanded body speed, m/s, and yaw rate, rad/s: beyond a trot of these robots.
pub const MAX_SPEED: f64 = 1.5;
pub const MAX_YAW_RATE: f64 = 2.0;

const KNOWN: u32 = MOTION_VELOCITY | MOTION_YAW_RATE | MOTION_GAIT_PERIOD | MOTION_DUTY_FACTOR;

/// Whether a command can be applied as it is; the error names the field.
pub fn check(command: &MotionCommand) -> Result<(), ControllerError> {
    if command.fields & !KNOWN != 0 || command.fields == 0 {
        return Err(ControllerError::Param {
            field: "fields",
            reason: format!(
                "{:#x}: expected a non-empty set of {KNOWN:#x}",
                command.fields
            ),
        });
    }
    if command.fields & MOTION_VELOCITY != 0 {
        crate::param_check::walk_velocity(command.velocity)?;
    }
    if command.fields & MOTION_YAW_RATE != 0 {
        crate::param_check::walk_yaw_rate(command.yaw_rate)?;
    }
    if command.fields & MOTION_GAIT_PERIOD != 0 {
        crate::param_check::walk_period(command.gait_period)?;
    }
    if command.fields & MOTION_DUTY_FACTOR != 0 {
        crate::param_check::walk_duty(command.duty_factor)?;
    }
    Ok(())
}

/// [`check`]'s rule without its message: what a controller's tick asks of a command it
/// receives, without the heap a message takes (a sample from outside the process must not
/// make the tick allocate).
pub fn acceptable(command: &MotionCommand) -> bool {
    let has = |bit: u32| command.fields & bit != 0;
    command.fields & !KNOWN == 0
        && command.fields != 0
        && (!has(MOTION_VELOCITY) || crate::param_check::velocity_ok(command.velocity))
        && (!has(MOTION_YAW_RATE) || crate::param_check::yaw_rate_ok(command.yaw_rate))
        && (!has(MOTION_GAIT_PERIOD) || crate::param_check::walk_period_ok(command.gait_period))
        && (!has(MOTION_DUTY_FACTOR) || crate::param_check::walk_duty_ok(command.duty_factor))
}

/// Applies `command` to `controller` if it is [`acceptable`]; nothing changes otherwise. A
/// field left out keeps the controller's current value. Allocates nothing, refused or not;
/// [`check`] says why a command is refused.
pub fn apply(
    controller: &mut impl WholeBody,
    command: &MotionCommand,
) -> Result<(), ControllerError> {
    if !acceptable(command) {
        return Err(ControllerError::CommandRefused);
    }
    if command.fields & (MOTION_GAIT_PERIOD | MOTION_DUTY_FACTOR) != 0 {
        let (mut period, mut duty) = controller.gait_timing();
        if command.fields & MOTION_GAIT_PERIOD != 0 {
            period = command.gait_period;
        }
        if command.fields & MOTION_DUTY_FACTOR != 0 {
            duty = command.duty_factor;
        }
        controller.set_gait_timing(period, duty)?;
    }
    if command.fields & (MOTION_VELOCITY | MOTION_YAW_RATE) != 0 {
        let (mut velocity, mut yaw_rate) = controller.walk_command();
        if command.fields & MOTION_VELOCITY != 0 {
            velocity = command.velocity;
        }
        if command.fields & MOTION_YAW_RATE != 0 {
            yaw_rate = command.yaw_rate;
        }
        controller.set_command(velocity, yaw_rate);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(fields: u32, velocity: [f64; 2], period: f64, duty: f64) -> MotionCommand {
        MotionCommand {
            velocity,
            gait_period: period,
            duty_factor: duty,
            fields,
            ..MotionCommand::default()
        }
    }

    #[test]
    fn accepts_what_a_trot_can_do() {
        check(&command(MOTION_VELOCITY, [0.3, -0.1], 0.0, 0.0)).expect("velocity");
        check(&command(MOTION_GAIT_PERIOD, [f64::NAN; 2], 0.4, f64::NAN)).expect("period");
        check(&command(MOTION_DUTY_FACTOR, [f64::NAN; 2], 0.0, 0.6)).expect("duty");
        check(&command(KNOWN, [0.0; 2], 0.5, 0.5)).expect("all");
    }

    /// The tick's rule and the message's are one rule.
    #[test]
    fn acceptable_is_check_without_the_message() {
        let mut spin = command(MOTION_YAW_RATE, [0.0; 2], 0.0, 0.0);
        spin.yaw_rate = 5.0;
        let cases = [
            command(MOTION_VELOCITY, [0.3, -0.1], 0.0, 0.0),
            command(MOTION_VELOCITY, [2.0, 0.0], 0.0, 0.0),
            command(MOTION_VELOCITY, [f64::NAN, 0.0], 0.0, 0.0),
            command(MOTION_GAIT_PERIOD, [f64::NAN; 2], 0.4, f64::NAN),
            command(MOTION_GAIT_PERIOD, [0.0; 2], 0.01, 0.5),
            command(MOTION_DUTY_FACTOR, [0.0; 2], 0.4, 1.0),
            command(MOTION_DUTY_FACTOR, [0.0; 2], 0.4, 0.6),
            command(MOTION_DUTY_FACTOR, [0.0; 2], 0.4, 0.85),
            command(MOTION_GAIT_PERIOD, [0.0; 2], 1.0, 0.5),
            command(KNOWN, [0.0; 2], 0.5, 0.5),
            command(0, [0.0; 2], 0.4, 0.5),
            command(16, [0.0; 2], 0.4, 0.5),
            spin,
        ];
        for c in cases {
            assert_eq!(acceptable(&c), check(&c).is_ok(), "{c:?}");
        }
    }

    #[test]
    fn refuses_with_the_field_named() {
        let err = |c: MotionCommand| check(&c).expect_err("refused").to_string();
        assert!(err(command(0, [0.0; 2], 0.4, 0.5)).contains("fields"));
        assert!(err(command(16, [0.0; 2], 0.4, 0.5)).contains("fields"));
        assert!(err(command(MOTION_VELOCITY, [f64::NAN, 0.0], 0.0, 0.0)).contains("velocity"));
        assert!(err(command(MOTION_VELOCITY, [2.0, 0.0], 0.0, 0.0)).contains("velocity"));
        assert!(err(command(MOTION_GAIT_PERIOD, [0.0; 2], 0.01, 0.5)).contains("gait_period"));
        assert!(err(command(MOTION_DUTY_FACTOR, [0.0; 2], 0.4, 1.0)).contains("duty_factor"));
        // Timings the gait can run but the robot cannot walk: the operator's review had each
        // of these accepted, and each knocked the robot over within 1.5 s.
        for period in [0.8, 2.0, 100.0, 0.2] {
            let message = err(command(MOTION_GAIT_PERIOD, [0.0; 2], period, 0.5));
            assert!(
                message.contains(&format!("{period} s is outside 0.25 .. 0.7 s")),
                "{message}"
            );
        }
        for duty in [0.1, 0.3, 0.85, 0.99] {
            let message = err(command(MOTION_DUTY_FACTOR, [0.0; 2], 0.4, duty));
            assert!(
                message.contains(&format!("{duty} is outside 0.4 .. 0.7")),
                "{message}"
            );
        }
        let mut spin = command(MOTION_YAW_RATE, [0.0; 2], 0.0, 0.0);
        spin.yaw_rate = 5.0;
        assert!(err(spin).contains("yaw_rate"));
    }

    /// What a command leaves out keeps its value: a yaw rate alone turns the walk, it does not
    /// stop it, and a velocity alone keeps the turn.
    #[test]
    fn a_yaw_rate_alone_keeps_the_velocity_and_a_velocity_alone_the_yaw_rate() {
        let params = crate::VmcParams {
            velocity: [0.4, 0.0],
            ..crate::VmcParams::default()
        };
        let mut vmc =
            crate::Vmc::new(robot_model::load_robot_param("a1").expect("a1"), params).expect("vmc");
        let mut turn = command(MOTION_YAW_RATE, [f64::NAN; 2], 0.0, 0.0);
        turn.yaw_rate = 0.3;
        apply(&mut vmc, &turn).expect("a yaw rate");
        assert_eq!(vmc.walk_command(), ([0.4, 0.0], 0.3));
        apply(&mut vmc, &command(MOTION_VELOCITY, [0.2, 0.1], 0.0, 0.0)).expect("a velocity");
        assert_eq!(vmc.walk_command(), ([0.2, 0.1], 0.3));
    }
}
