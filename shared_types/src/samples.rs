//! Every sample that crosses a process. All fields are numbers or fixed arrays of numbers,
//! laid out so that no implicit padding exists (checked at compile time): flags and small
//! integers come last, padded by explicit `reserved` bytes to a multiple of 8.

use crate::{JOINTS, LEGS};
// The derive in `wire_struct!` names the trait unqualified.
use iceoryx2::prelude::ZeroCopySend;

crate::wire_struct! {
    /// Common header of every sample. `origin_seq` and `origin_wall_ns` name the plant sample
    /// this one was computed from, so latency can be traced along the whole chain.
    pub struct Header {
        /// Publisher's own sequence number, counting from 0.
        pub seq: u64,
        /// The plant tick this sample belongs to (the plant's `seq` it descends from).
        pub origin_seq: u64,
        /// Wall time (`CLOCK_MONOTONIC`, ns) at which the plant published `origin_seq` (its
        /// sensor sample: the instant the measurement exists, after the tick's physics). A
        /// node with no same-tick input stamps its own first publish of the step likewise.
        pub origin_wall_ns: u64,
        /// How many plant ticks this sample stands for: the publisher's rate divisor. A
        /// consumer in lockstep knows this sample covers ticks `origin_seq .. origin_seq + tick_period`.
        pub tick_period: u64,
        /// Simulated time of `origin_seq`, ns.
        pub sim_time_ns: u64,
        /// Wall time (`CLOCK_MONOTONIC`, ns) at which this sample was published.
        pub publish_wall_ns: u64,
    }
}

crate::wire_sample! {
    /// What the robot's sensors report at one plant tick (noisy; never ground truth).
    pub struct SensorSample {
        /// Accelerometer: specific force in the base frame, m/s^2.
        pub imu_specific_force: [f64; 3],
        /// Gyroscope: angular rate in the base frame, rad/s.
        pub imu_angular_rate: [f64; 3],
        /// Encoder joint positions, rad.
        pub joint_position: [f64; JOINTS],
        /// Joint velocities, rad/s.
        pub joint_velocity: [f64; JOINTS],
        /// Measured joint torques, N m.
        pub joint_torque: [f64; JOINTS],
        /// Foot normal force readings, N.
        pub foot_normal_force: [f64; LEGS],
        /// GPS position in the world frame, m (meaningful only when `gps_valid` is 1).
        pub gps_position: [f64; 3],
        /// Foot contact flags, 1 = in contact.
        pub foot_contact: [u8; LEGS],
        /// 1 when `gps_position` is a fresh fix taken at this tick.
        pub gps_valid: u8,
        /// Explicit padding, always 0.
        pub reserved: [u8; 3],
    }
}

crate::wire_sample! {
    /// The simulator's true state: for the recorder and evaluation only. No estimator or
    /// controller may read it.
    pub struct GroundTruth {
        /// Base position in the world frame, m.
        pub base_position: [f64; 3],
        /// Base orientation quaternion `[w, x, y, z]`, base to world.
        pub base_orientation: [f64; 4],
        /// Base linear velocity in the world frame, m/s.
        pub base_linear_velocity: [f64; 3],
        /// Base angular velocity in the base frame, rad/s.
        pub base_angular_velocity: [f64; 3],
        /// Base linear acceleration in the world frame, m/s^2.
        pub base_linear_acceleration: [f64; 3],
        /// Joint positions, rad.
        pub joint_position: [f64; JOINTS],
        /// Joint velocities, rad/s.
        pub joint_velocity: [f64; JOINTS],
        /// Joint torques applied after clamping, N m.
        pub joint_torque: [f64; JOINTS],
        /// Foot positions in the world frame, m (`3 * leg + axis`).
        pub foot_position: [f64; 3 * LEGS],
        /// Contact forces on each foot in the world frame, N (`3 * leg + axis`).
        pub foot_force: [f64; 3 * LEGS],
        /// External push force on the trunk in the world frame, N.
        pub push_force: [f64; 3],
        /// Terrain height under the base, m.
        pub terrain_height: f64,
        /// Controller's `seq` of the joint command applied over the last tick (`u64::MAX`: none).
        pub applied_command_seq: u64,
        /// Wall time (`CLOCK_MONOTONIC`, ns) at which the plant took that command from shared
        /// memory: the end of the closed loop, for latency tracing.
        pub applied_command_received_wall_ns: u64,
        /// Count of commands rejected (non-finite fields) so far.
        pub rejected_commands: u64,
        /// Count of entries into the safe damping mode so far.
        pub safe_mode_events: u64,
        /// Foot contact flags, 1 = in contact.
        pub foot_contact: [u8; LEGS],
        /// Terrain region under the base: paper A's 1..=4, 0 past its last region or when the
        /// scenario has none.
        pub terrain_region: u8,
        /// 1 while the plant is in its safe damping mode.
        pub safe_mode: u8,
        /// Explicit padding, always 0.
        pub reserved: [u8; 2],
    }
}

crate::wire_sample! {
    /// The estimator's belief about the robot's state.
    pub struct Estimate {
        /// Base position in the world frame, m.
        pub position: [f64; 3],
        /// Base linear velocity in the world frame, m/s.
        pub velocity: [f64; 3],
        /// Base orientation quaternion `[w, x, y, z]`, base to world.
        pub orientation: [f64; 4],
        /// Bias-corrected angular rate in the base frame, rad/s.
        pub angular_velocity: [f64; 3],
        /// Accelerometer bias estimate, m/s^2.
        pub accel_bias: [f64; 3],
        /// Gyro bias estimate, rad/s.
        pub gyro_bias: [f64; 3],
        /// Diagonal of the error-state covariance: position, velocity, attitude, accel bias,
        /// gyro bias (3 each).
        pub covariance_diagonal: [f64; 15],
        /// Foot positions in the world frame, m (`3 * leg + axis`).
        pub foot_position: [f64; 3 * LEGS],
        /// Per-foot stance confidence in [0, 1].
        pub stance_confidence: [f64; LEGS],
        /// Sensor samples rejected (non-finite) so far.
        pub rejected_samples: u64,
        /// Measurement updates rejected by the outlier gate so far.
        pub gated_updates: u64,
        /// 1 once the filter has levelled itself from a sample taken at rest and tracks the
        /// robot; 0 before (every other field is a placeholder): consumers must not act on it.
        pub aligned: u8,
        /// Explicit padding, always 0.
        pub reserved: [u8; 7],
    }
}

crate::wire_sample! {
    /// The terrain evaluator's assessment, from proprioception only.
    pub struct TerrainAssessment {
        /// Paper A's terrain complexity C_m per axis of the heading frame, in [0, 1].
        pub complexity: [f64; 3],
        /// Paper A's normalized foothold-error spread D_sigma per heading-frame axis.
        pub foothold_sigma: [f64; 3],
        /// Paper A's normalized momentum-error spread d_sigma per heading-frame axis.
        pub momentum_sigma: [f64; 3],
        /// Support-plane normal from the stance feet, world frame (unit).
        pub support_normal: [f64; 3],
        /// Paper B's terrain complexity coefficient S_TCI per angle (roll, pitch, yaw).
        pub terrain_complexity_index: [f64; 3],
        /// Paper B's desired body orientation (roll, pitch, yaw), rad.
        pub desired_orientation: [f64; 3],
        /// Index of the gait cycle the assessment was completed in.
        pub gait_cycle: u64,
    }
}

crate::wire_sample! {
    /// Joint command: `tau = tau_ff + kp (q_des - q) + kd (qd_des - qd)` per joint.
    pub struct JointCommand {
        /// Feed-forward torque, N m.
        pub tau_ff: [f64; JOINTS],
        /// Desired joint position, rad.
        pub q_des: [f64; JOINTS],
        /// Desired joint velocity, rad/s.
        pub qd_des: [f64; JOINTS],
        /// Position gain, N m / rad.
        pub kp: [f64; JOINTS],
        /// Velocity gain, N m s / rad.
        pub kd: [f64; JOINTS],
        /// Id of the controller instance that sent this command.
        pub controller_instance: u64,
    }
}

crate::wire_enum! {
    /// How a controller's tick obtained its stance forces ([`ControllerDiagnostics::qp_status`]).
    pub enum QpStatus {
        /// The QP solved.
        Solved = 0,
        /// The solver failed: the previous solution was reused.
        Previous = 1,
        /// The solver failed and there was no usable previous solution: the weight shared over
        /// the stance feet.
        Safe = 2,
    }
}

crate::wire_sample! {
    /// What the controller did and why, for the terrain evaluator, swaps and the recording.
    pub struct ControllerDiagnostics {
        /// Id of the controller instance.
        pub controller_instance: u64,
        /// Desired footholds in the world frame, m (`3 * leg + axis`).
        pub desired_foothold: [f64; 3 * LEGS],
        /// Actual foot positions in the world frame (from the estimate), m.
        pub foot_position: [f64; 3 * LEGS],
        /// Desired centroidal momentum: linear (kg m/s) then angular (kg m^2/s).
        pub desired_momentum: [f64; 6],
        /// Actual centroidal momentum from the estimate, same layout.
        pub actual_momentum: [f64; 6],
        /// Commanded trunk orientation as roll, pitch, yaw (Z-Y-X Euler angles), rad.
        pub desired_orientation: [f64; 3],
        /// The controller's estimate of the external force on the trunk (terrain-vmc: paper A's
        /// compensation F_c; sawbc, hp, sp: paper B's wrench observer), world frame, N; 0 for a
        /// variant without one.
        pub disturbance_force: [f64; 3],
        /// Commanded ground reaction forces on the feet in the world frame, N.
        pub foot_force: [f64; 3 * LEGS],
        /// Gait phase per leg in [0, 1).
        pub gait_phase: [f64; LEGS],
        /// Current step (gait) period, s; 0 while the controller stands (its gait has not
        /// started), so a successor does not take a stand for a walk.
        pub step_period: f64,
        /// Stiffness of the trunk's Cartesian impedance this tick (sawbc: K_com,0 + K_com,v;
        /// hp, sp: fixed), heading frame: x, y, z in N/m, then roll, pitch, yaw in N m/rad; 0
        /// for a variant without one.
        pub impedance_stiffness: [f64; 6],
        /// Its damping, same frame: N s/m, then N m s/rad; 0 for a variant without one.
        pub impedance_damping: [f64; 6],
        /// QP solve time on the wall clock, ns (a `*_wall_ns` field: not part of lockstep
        /// determinism).
        pub qp_solve_wall_ns: u64,
        /// QP iterations of this tick.
        pub qp_iterations: u32,
        /// [`QpStatus`] as `u32`: how this tick's forces were obtained.
        pub qp_status: u32,
        /// QP failures so far.
        pub qp_failures: u64,
        /// Stance flags per leg as scheduled, 1 = stance.
        pub stance: [u8; LEGS],
        /// Explicit padding, always 0.
        pub reserved: [u8; 4],
    }
    meanings = [QpStatus::MEANINGS];
}

crate::wire_enum! {
    /// Lifecycle state of a node, as reported in [`NodeStatus::state`].
    pub enum NodeState {
        /// Ports open, waiting for the orchestrator's start.
        Ready = 1,
        /// Stepping.
        Running = 2,
        /// Completed every tick of the run; waiting to be stopped.
        Finished = 3,
        /// Stopped cleanly; the last status a node publishes.
        Stopped = 4,
        /// Stopped because of an error.
        Failed = 5,
        /// Every port connected to its peers; waiting for the start.
        Connected = 6,
    }
}

crate::wire_sample! {
    /// Heartbeat and loop statistics of a node.
    pub struct NodeStatus {
        /// Steps completed so far.
        pub steps: u64,
        /// Loop time (step work, from inputs ready to outputs published) p50, ns.
        pub loop_p50_ns: u64,
        /// Loop time p99, ns.
        pub loop_p99_ns: u64,
        /// Loop time maximum, ns.
        pub loop_max_ns: u64,
        /// Steps whose work took longer than the node's period (realtime: also late starts).
        pub deadline_misses: u64,
        /// Steps per wall-clock second since the start.
        pub achieved_rate_hz: f64,
        /// Heap allocations in the step loop after the first step, outside iceoryx2 calls.
        pub step_allocations: u64,
        /// Heap allocations inside iceoryx2 publish calls over the same steps.
        pub ipc_allocations: u64,
        /// Inputs the node rejected (non-finite, wrong source) so far.
        pub rejected_inputs: u64,
        /// Samples of inputs that take every sample (`Node::input_every_sample`) that no step
        /// saw: overwritten before a late step took them (realtime), so far.
        pub lost_inputs: u64,
        /// Node-specific fault events (plant: safe-mode entries; controller: QP failures).
        pub fault_events: u64,
        /// Index of the node in the graph.
        pub node_index: u32,
        /// [`NodeState`] as `u32`.
        pub state: u32,
        /// OS process id.
        pub pid: u32,
        /// Explicit padding, always 0.
        pub reserved: u32,
    }
    meanings = [NodeState::MEANINGS];
}

crate::wire_enum! {
    /// Commands the orchestrator sends in [`Control::command`].
    pub enum ControlCommand {
        /// Begin stepping (every node).
        Start = 1,
        /// Stop the target node and exit. `argument`: [`STOP_AT_RUN_END`] when the run reached
        /// its planned end (its duration, or every tick in lockstep), 0 when it is stopped early (a
        /// signal, a failure) or the node alone is (a swap's old controller).
        Stop = 2,
        /// Connect every port to its peers (all ports of the run exist by now), then report
        /// [`NodeState::Connected`]. iceoryx2 delivers a sample only over a connection both sides
        /// have set up; without this a fast producer could publish into a slow starter's queue
        /// before it is connected and those samples would be lost.
        Connect = 3,
        /// From the next tick on, inputs selected by controller instance (the plant's commands,
        /// the terrain evaluator's diagnostics) take only those of instance `argument`: the
        /// controller swap's switch-over.
        Activate = 4,
    }
}

/// [`Control::target`] value that addresses every node.
pub const ALL_NODES: u32 = u32::MAX;

crate::wire_sample! {
    /// Orchestrator to nodes.
    pub struct Control {
        /// Command argument (meaning per command).
        pub argument: u64,
        /// [`ControlCommand`] as `u32`.
        pub command: u32,
        /// Node index addressed, or [`ALL_NODES`].
        pub target: u32,
    }
    meanings = [ControlCommand::MEANINGS, crate::meanings_hash!(STOP_AT_RUN_END, ALL_NODES)];
}

/// [`ControlCommand::Stop`]'s argument for a run that reached its planned end. A realtime
/// plant that dropped owed steps after a stall reaches it with fewer ticks than planned.
pub const STOP_AT_RUN_END: u64 = 1;

/// [`MotionCommand::fields`] bit: `velocity` applies.
pub const MOTION_VELOCITY: u32 = 1;
/// [`MotionCommand::fields`] bit: `gait_period` applies.
pub const MOTION_GAIT_PERIOD: u32 = 2;
/// [`MotionCommand::fields`] bit: `duty_factor` applies.
pub const MOTION_DUTY_FACTOR: u32 = 4;
/// [`MotionCommand::fields`] bit: `yaw_rate` applies.
pub const MOTION_YAW_RATE: u32 = 8;

crate::wire_sample! {
    /// An operator's command to a walking controller (`kennel command`): what to walk and how.
    /// Only the parts flagged in `fields` apply; the others keep their current values.
    pub struct MotionCommand {
        /// Body velocity (forward, left) in the heading frame, m/s.
        pub velocity: [f64; 2],
        /// Yaw rate, rad/s.
        pub yaw_rate: f64,
        /// Gait period, s.
        pub gait_period: f64,
        /// Stance fraction of the gait period.
        pub duty_factor: f64,
        /// Bits [`MOTION_VELOCITY`], [`MOTION_YAW_RATE`], [`MOTION_GAIT_PERIOD`],
        /// [`MOTION_DUTY_FACTOR`]: the fields that apply; the others keep their values.
        pub fields: u32,
        /// Node index addressed (the controller's), or [`ALL_NODES`].
        pub target: u32,
    }
    meanings = [crate::meanings_hash!(
        MOTION_VELOCITY,
        MOTION_GAIT_PERIOD,
        MOTION_DUTY_FACTOR,
        MOTION_YAW_RATE,
        ALL_NODES,
    )];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{WireLayout, WireSample};
    use iceoryx2::prelude::ZeroCopySend;

    #[test]
    fn layouts_differ_between_types() {
        let hashes = crate::topics::LAYOUTS;
        for (i, a) in hashes.iter().enumerate() {
            for b in &hashes[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    crate::wire_enum! {
        pub enum Renumbered { A = 1, B = 3 }
    }
    crate::wire_enum! {
        pub enum Numbered { A = 1, B = 2 }
    }
    crate::wire_struct! {
        pub struct WithMeaning { pub code: u32, pub reserved: u32 }
        meanings = [Numbered::MEANINGS];
    }

    /// A process built with other values for a coded field (an enum renumbered, a bit moved)
    /// has another layout hash, so the two refuse to talk instead of misreading the code.
    #[test]
    fn what_coded_fields_mean_is_part_of_the_layout_hash() {
        assert_ne!(Numbered::MEANINGS, Renumbered::MEANINGS);
        assert_eq!(Numbered::from_wire(2), Some(Numbered::B));
        assert_eq!(Numbered::from_wire(3), None);
        assert_eq!(Renumbered::from_wire(3), Some(Renumbered::B));
        assert_ne!(
            crate::meanings_hash!(MOTION_VELOCITY, MOTION_GAIT_PERIOD),
            crate::meanings_hash!(MOTION_GAIT_PERIOD, MOTION_VELOCITY)
        );
        assert_ne!(WithMeaning::LAYOUT_HASH, WithMeaning::FIELDS_ONLY_HASH);
        // The samples with coded fields carry their meanings; the others are their fields.
        for (layout, fields, coded) in [
            (NodeStatus::LAYOUT_HASH, NodeStatus::FIELDS_HASH, true),
            (Control::LAYOUT_HASH, Control::FIELDS_HASH, true),
            (MotionCommand::LAYOUT_HASH, MotionCommand::FIELDS_HASH, true),
            (
                ControllerDiagnostics::LAYOUT_HASH,
                ControllerDiagnostics::FIELDS_HASH,
                true,
            ),
            (SensorSample::LAYOUT_HASH, SensorSample::FIELDS_HASH, false),
        ] {
            assert_eq!(layout != fields, coded);
        }
    }

    crate::wire_struct! {
        pub struct Reordered { pub b: u64, pub a: u64 }
    }
    crate::wire_struct! {
        pub struct Ordered { pub a: u64, pub b: u64 }
    }

    #[test]
    fn reordering_fields_changes_the_layout_hash() {
        // Same names, but the struct name is part of the hash; compare field order alone by
        // hashing two structs that differ only in order under one name via the primitive mix.
        assert_ne!(Ordered::LAYOUT_HASH, Reordered::LAYOUT_HASH);
        assert_ne!(<[f64; 3]>::LAYOUT_HASH, <[f64; 4]>::LAYOUT_HASH);
        assert_ne!(<[f64; 3]>::LAYOUT_HASH, <[u64; 3]>::LAYOUT_HASH);
    }

    #[test]
    fn samples_are_multiples_of_eight_bytes_and_start_with_the_header() {
        fn check<T: WireSample>() {
            assert_eq!(core::mem::size_of::<T>() % 8, 0, "{}", T::TYPE_NAME);
            let sample = T::default();
            let base = &sample as *const T as usize;
            assert_eq!(
                sample.header() as *const Header as usize,
                base,
                "{}",
                T::TYPE_NAME
            );
        }
        check::<SensorSample>();
        check::<GroundTruth>();
        check::<Estimate>();
        check::<TerrainAssessment>();
        check::<JointCommand>();
        check::<ControllerDiagnostics>();
        check::<NodeStatus>();
        check::<Control>();
    }
}
