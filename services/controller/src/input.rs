//! What a whole-body controller reads each tick: an estimate-like state, so the same code
//! runs on the simulator's true state (tests) and on the estimator's output (the node).

use nalgebra::{SVector, UnitQuaternion, Vector3};
use shared_types::{Estimate, JOINTS, LEGS, SensorSample};

pub type Vec12 = SVector<f64, JOINTS>;

/// Base pose and twist, joint state and contacts.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput {
    /// Base position, world frame, m.
    pub position: Vector3<f64>,
    /// Base orientation, base to world.
    pub orientation: UnitQuaternion<f64>,
    /// Base linear velocity, world frame, m/s.
    pub velocity: Vector3<f64>,
    /// Base angular velocity, base frame, rad/s.
    pub angular_velocity: Vector3<f64>,
    pub q: Vec12,
    pub qd: Vec12,
    /// Foot contact flags (measured).
    pub contact: [bool; LEGS],
}

impl ControlInput {
    /// From the estimator's sample and the joint encoders / contact switches of the sensor
    /// sample. `None` if any value is not finite or the quaternion is degenerate.
    pub fn from_estimate(estimate: &Estimate, sensor: &SensorSample) -> Option<Self> {
        let orientation = robot_model::attitude::from_wire(&estimate.orientation, 0.5)?;
        let input = Self {
            position: Vector3::from(estimate.position),
            orientation,
            velocity: Vector3::from(estimate.velocity),
            angular_velocity: Vector3::from(estimate.angular_velocity),
            q: Vec12::from(sensor.joint_position),
            qd: Vec12::from(sensor.joint_velocity),
            contact: sensor.foot_contact.map(|c| c != 0),
        };
        input.is_finite().then_some(input)
    }

    pub fn is_finite(&self) -> bool {
        let vecs = [&self.position, &self.velocity, &self.angular_velocity];
        vecs.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && self.orientation.coords.iter().all(|x| x.is_finite())
            && self.q.iter().chain(self.qd.iter()).all(|x| x.is_finite())
    }
}
