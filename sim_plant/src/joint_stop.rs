//! The joints' mechanical end stops. The URDF gives each joint a position range; a real leg
//! hits a hard stop there. Modelled as a stiff one-sided spring with a damper that resists
//! only motion further out, so the stop neither pulls a joint back once it is inside the range
//! nor makes it sticky when it leaves the stop.

/// Stiffness and damping of every joint's end stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointStop {
    /// N m / rad past the limit.
    pub stiffness: f64,
    /// N m s / rad, only while past the limit and moving further out.
    pub damping: f64,
}

impl JointStop {
    /// Torque of the stops on a joint at `q` moving at `qd` with range [`lower`, `upper`];
    /// `None` inside the range, where nothing is to be added (so a run that never reaches a
    /// stop is the same to the last bit as one without stops).
    pub fn torque(&self, q: f64, qd: f64, lower: f64, upper: f64) -> Option<f64> {
        if q > upper {
            Some(-self.stiffness * (q - upper) - self.damping * qd.max(0.0))
        } else if q < lower {
            Some(-self.stiffness * (q - lower) - self.damping * qd.min(0.0))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STOP: JointStop = JointStop {
        stiffness: 1000.0,
        damping: 5.0,
    };

    #[test]
    fn acts_only_past_the_range_and_pushes_back_into_it() {
        assert_eq!(STOP.torque(-1.5, 3.0, -2.7, -0.9), None);
        assert_eq!(STOP.torque(-0.9, 3.0, -2.7, -0.9), None);
        let torque = |q, qd| STOP.torque(q, qd, -2.7, -0.9).expect("past a limit");
        // 0.1 rad past the upper limit, moving out at 2 rad/s: spring and damper push back.
        assert!((torque(-0.8, 2.0) - (-100.0 - 10.0)).abs() < 1e-9);
        // Past the lower limit the push is upwards.
        assert!((torque(-2.8, -2.0) - (100.0 + 10.0)).abs() < 1e-9);
    }

    #[test]
    fn the_damper_does_not_hold_a_joint_leaving_the_stop() {
        // Moving back into the range: the spring alone.
        let torque = |q, qd| STOP.torque(q, qd, -2.7, -0.9).expect("past a limit");
        assert!((torque(-0.8, -2.0) + 100.0).abs() < 1e-9);
        assert!((torque(-2.8, 2.0) - 100.0).abs() < 1e-9);
    }
}
