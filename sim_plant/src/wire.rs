//! Plant quantities to and from the wire samples (conventions in shared_types): the node's
//! mapping, also used by tests and benches that drive the plant in-process.

use crate::{Actuation, Plant, TickOutput};
use shared_types::{GroundTruth, JointCommand, SensorSample};

/// Which command the plant applied over the last tick, for latency tracing.
#[derive(Debug, Clone, Copy)]
pub struct AppliedCommand {
    pub seq: u64,
    pub received_wall_ns: u64,
}

impl AppliedCommand {
    pub const NONE: Self = Self {
        seq: u64::MAX,
        received_wall_ns: 0,
    };
}

pub fn actuation(c: &JointCommand) -> Actuation {
    Actuation {
        tau_ff: c.tau_ff,
        q_des: c.q_des,
        qd_des: c.qd_des,
        kp: c.kp,
        kd: c.kd,
    }
}

pub fn sensor_sample(out: &TickOutput) -> SensorSample {
    let mut s = SensorSample {
        imu_specific_force: out.imu.accel.into(),
        imu_angular_rate: out.imu.gyro.into(),
        joint_position: out.encoders.position,
        joint_velocity: out.encoders.velocity,
        joint_torque: out.measured_torque,
        foot_normal_force: out.foot_contact.force,
        gps_position: out.gps.position.into(),
        gps_valid: out.gps.valid as u8,
        ..SensorSample::default()
    };
    for (flag, contact) in s.foot_contact.iter_mut().zip(out.foot_contact.contact) {
        *flag = contact as u8;
    }
    s
}

pub fn ground_truth(plant: &Plant, applied: AppliedCommand) -> GroundTruth {
    let state = plant.state();
    let q = state.base_quat.quaternion();
    let mut g = GroundTruth {
        base_position: state.base_pos.into(),
        base_orientation: [q.w, q.i, q.j, q.k],
        base_linear_velocity: state.base_lin_vel.into(),
        base_angular_velocity: state.base_ang_vel.into(),
        base_linear_acceleration: (*plant.base_acceleration()).into(),
        joint_position: state.q.into(),
        joint_velocity: state.qd.into(),
        joint_torque: (*plant.applied_torque()).into(),
        push_force: (*plant.push_force()).into(),
        terrain_height: plant
            .world()
            .terrain
            .height(state.base_pos.x, state.base_pos.y),
        applied_command_seq: applied.seq,
        applied_command_received_wall_ns: applied.received_wall_ns,
        rejected_commands: plant.rejected_commands(),
        safe_mode_events: plant.safe_mode_events(),
        terrain_region: plant
            .world()
            .terrain
            .region(state.base_pos.x, state.base_pos.y),
        safe_mode: plant.safe_mode() as u8,
        ..GroundTruth::default()
    };
    for (leg, contact) in plant.contacts().iter().enumerate() {
        let p = plant
            .model()
            .foot_position_world(state, robot_model::Leg::ALL[leg]);
        g.foot_position[3 * leg..3 * leg + 3].copy_from_slice(p.as_slice());
        g.foot_force[3 * leg..3 * leg + 3].copy_from_slice(contact.force.as_slice());
        g.foot_contact[leg] = contact.in_contact as u8;
    }
    g
}
