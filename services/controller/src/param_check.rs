//! The range checks every variant's parameters share, each naming its field: a graph the
//! check accepts must be one the controller runs with (a negative limit used as
//! `clamp(-x, x)` panicked on the first walking tick).

use crate::error::ControllerError;
use crate::motion::{MAX_SPEED, MAX_YAW_RATE};
use std::ops::RangeInclusive;

/// Gait periods a trot of these controllers walks, s. Measured on 2026-12-25 (vmc and zmp on
/// the A1 on flat ground, sawbc on paper-b-rugged, from the start and commanded mid-walk;
/// docs/papers.md, Gait): every corner of this range and [`WALK_DUTY`] walked, while a
/// 0.8 s period, a 0.9 duty factor or a 15 ms swing (0.1 s at 0.85) fell, and `kennel
/// command` accepted all of them. terrain-vmc's own shortening of the period is not held to
/// it: that is the controller's, not an input.
pub const WALK_PERIOD_S: RangeInclusive<f64> = 0.25..=0.7;
/// Duty factors (stance fraction of the cycle) a trot of these controllers walks; see
/// [`WALK_PERIOD_S`].
pub const WALK_DUTY: RangeInclusive<f64> = 0.4..=0.7;

fn param(field: &'static str, reason: String) -> ControllerError {
    ControllerError::Param { field, reason }
}

/// Every value of every field is finite.
pub fn finite(fields: &[(&'static str, &[f64])]) -> Result<(), ControllerError> {
    for (field, values) in fields {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(param(field, format!("{v} must be finite")));
        }
    }
    Ok(())
}

/// Every value of every field is >= 0 (limits and gains used as magnitudes).
pub fn non_negative(fields: &[(&'static str, &[f64])]) -> Result<(), ControllerError> {
    for (field, values) in fields {
        if let Some(v) = values.iter().find(|v| v.is_nan() || **v < 0.0) {
            return Err(param(field, format!("{v} must be >= 0")));
        }
    }
    Ok(())
}

/// Every value of every field is finite and >= 0: springs, dampers and heights, which must be
/// both (one list, where the two checks each listed them).
pub fn finite_non_negative(fields: &[(&'static str, &[f64])]) -> Result<(), ControllerError> {
    finite(fields)?;
    non_negative(fields)
}

/// Every value of every field is > 0.
pub fn positive(fields: &[(&'static str, &[f64])]) -> Result<(), ControllerError> {
    for (field, values) in fields {
        if let Some(v) = values.iter().find(|v| v.is_nan() || **v <= 0.0) {
            return Err(param(field, format!("{v} must be > 0")));
        }
    }
    Ok(())
}

/// Every value of every field that is given (an `Option` the robot's model fills in when not)
/// is > 0 and finite: a mass, an inertia, a height.
pub fn positive_if_given(fields: &[(&'static str, Option<&[f64]>)]) -> Result<(), ControllerError> {
    for (field, values) in fields {
        if let Some(v) = values
            .iter()
            .flat_map(|v| v.iter())
            .find(|v| !(**v > 0.0 && v.is_finite()))
        {
            return Err(param(field, format!("{v} must be > 0")));
        }
    }
    Ok(())
}

/// A walk's velocity (heading frame, m/s) and yaw rate (rad/s) within what `kennel command`
/// accepts, so a graph cannot start a walk no command could ask for.
pub fn walk(velocity: [f64; 2], yaw_rate: f64) -> Result<(), ControllerError> {
    walk_velocity(velocity)?;
    walk_yaw_rate(yaw_rate)
}

/// A speed of at most [`MAX_SPEED`] (the rule [`walk_velocity`] explains).
pub fn velocity_ok(velocity: [f64; 2]) -> bool {
    let speed = velocity[0].hypot(velocity[1]);
    speed.is_finite() && speed <= MAX_SPEED
}

/// A yaw rate within ±[`MAX_YAW_RATE`] (the rule [`walk_yaw_rate`] explains).
pub fn yaw_rate_ok(yaw_rate: f64) -> bool {
    yaw_rate.is_finite() && yaw_rate.abs() <= MAX_YAW_RATE
}

/// A walk's velocity: a speed of at most [`MAX_SPEED`].
pub fn walk_velocity(velocity: [f64; 2]) -> Result<(), ControllerError> {
    let [vx, vy] = velocity;
    // NaN has no speed to compare: saying it is too fast would send the user looking there.
    if !(vx.is_finite() && vy.is_finite()) {
        return Err(param(
            "velocity",
            format!("[{vx}, {vy}] m/s: each part must be a finite number"),
        ));
    }
    if !velocity_ok(velocity) {
        return Err(param(
            "velocity",
            format!("[{vx}, {vy}] m/s: the speed must be at most {MAX_SPEED} m/s"),
        ));
    }
    Ok(())
}

/// A walk's yaw rate: within ±[`MAX_YAW_RATE`].
pub fn walk_yaw_rate(yaw_rate: f64) -> Result<(), ControllerError> {
    if !yaw_rate.is_finite() {
        return Err(param(
            "yaw_rate",
            format!("{yaw_rate} rad/s must be a finite number"),
        ));
    }
    if !yaw_rate_ok(yaw_rate) {
        return Err(param(
            "yaw_rate",
            format!("{yaw_rate} rad/s must be within ±{MAX_YAW_RATE} rad/s"),
        ));
    }
    Ok(())
}

/// A gait period a walk may be given (graph or command): within [`WALK_PERIOD_S`].
pub fn walk_period_ok(period: f64) -> bool {
    WALK_PERIOD_S.contains(&period)
}

/// A duty factor a walk may be given: within [`WALK_DUTY`].
pub fn walk_duty_ok(duty: f64) -> bool {
    WALK_DUTY.contains(&duty)
}

/// The rule [`walk_period_ok`] checks, naming the field.
pub fn walk_period(period: f64) -> Result<(), ControllerError> {
    if walk_period_ok(period) {
        return Ok(());
    }
    Err(param(
        "gait_period",
        format!(
            "{period} s is outside {} .. {} s, the periods a trot here walks",
            WALK_PERIOD_S.start(),
            WALK_PERIOD_S.end()
        ),
    ))
}

/// The rule [`walk_duty_ok`] checks, naming the field.
pub fn walk_duty(duty: f64) -> Result<(), ControllerError> {
    if walk_duty_ok(duty) {
        return Ok(());
    }
    Err(param(
        "duty_factor",
        format!(
            "{duty} is outside {} .. {}, the duty factors a trot here walks",
            WALK_DUTY.start(),
            WALK_DUTY.end()
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(r: Result<(), ControllerError>) -> &'static str {
        match r {
            Err(ControllerError::Param { field, .. }) => field,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn each_check_names_the_field_that_fails() {
        let ok: &[f64] = &[0.0, 1.0];
        assert!(finite(&[("a", ok)]).is_ok());
        assert_eq!(field_of(finite(&[("a", ok), ("b", &[f64::NAN])])), "b");
        assert_eq!(field_of(non_negative(&[("a", ok), ("c", &[-0.1])])), "c");
        assert_eq!(field_of(non_negative(&[("n", &[f64::NAN])])), "n");
        assert_eq!(field_of(positive(&[("a", &[0.0])])), "a");
        assert!(walk([1.0, 0.5], -1.9).is_ok());
        assert_eq!(field_of(walk([1e6, 0.0], 0.0)), "velocity");
        assert_eq!(field_of(walk([0.4, 0.0], 50.0)), "yaw_rate");
    }

    /// A value that is no number is called that, not too fast. Before, `--velocity nan,0`
    /// said the speed must be at most 1.5 m/s.
    #[test]
    fn a_value_that_is_no_finite_number_is_named_so() {
        let reason = |r: Result<(), ControllerError>| match r {
            Err(ControllerError::Param { reason, .. }) => reason,
            other => panic!("{other:?}"),
        };
        for v in [[f64::NAN, 0.0], [0.0, f64::INFINITY]] {
            let r = reason(walk_velocity(v));
            assert!(r.ends_with("each part must be a finite number"), "{r}");
        }
        assert!(reason(walk_velocity([2.0, 0.0])).contains("at most"));
        let r = reason(walk_yaw_rate(f64::NAN));
        assert_eq!(r, "NaN rad/s must be a finite number");
        assert!(reason(walk_yaw_rate(5.0)).contains("within"));
    }
}
