//! ros2msg schema texts. The `kennel_msgs` definitions list every field of the wire samples in
//! declaration order with matching types, so the raw `#[repr(C)]` bytes are the CDR body (a test
//! recomputes each sample's layout hash from its schema text). The standard ROS 2 types are the
//! Humble definitions without comments or defaults, each with its dependencies appended.

/// Separates a schema's dependencies, as `ros2 bag` and the MCAP ros2msg profile expect.
const DELIMITER: &str =
    "================================================================================";

/// The common header of every sample (`shared_types::Header`).
pub const KENNEL_HEADER: &str = "\
uint64 seq
uint64 origin_seq
uint64 origin_wall_ns
uint64 tick_period
uint64 sim_time_ns
uint64 publish_wall_ns
";

const SENSOR_SAMPLE: &str = "\
kennel_msgs/Header header
float64[3] imu_specific_force
float64[3] imu_angular_rate
float64[12] joint_position
float64[12] joint_velocity
float64[12] joint_torque
float64[4] foot_normal_force
float64[3] gps_position
uint8[4] foot_contact
uint8 gps_valid
uint8[3] reserved
";

const GROUND_TRUTH: &str = "\
kennel_msgs/Header header
float64[3] base_position
float64[4] base_orientation
float64[3] base_linear_velocity
float64[3] base_angular_velocity
float64[3] base_linear_acceleration
float64[12] joint_position
float64[12] joint_velocity
float64[12] joint_torque
float64[12] foot_position
float64[12] foot_force
float64[3] push_force
float64 terrain_height
uint64 applied_command_seq
uint64 applied_command_received_wall_ns
uint64 rejected_commands
uint64 safe_mode_events
uint8[4] foot_contact
uint8 terrain_region
uint8 safe_mode
uint8[2] reserved
";

const ESTIMATE: &str = "\
kennel_msgs/Header header
float64[3] position
float64[3] velocity
float64[4] orientation
float64[3] angular_velocity
float64[3] accel_bias
float64[3] gyro_bias
float64[15] covariance_diagonal
float64[12] foot_position
float64[4] stance_confidence
uint64 rejected_samples
uint64 gated_updates
uint8 aligned
uint8[7] reserved
";

const TERRAIN_ASSESSMENT: &str = "\
kennel_msgs/Header header
float64[3] complexity
float64[3] foothold_sigma
float64[3] momentum_sigma
float64[3] support_normal
float64[3] terrain_complexity_index
float64[3] desired_orientation
uint64 gait_cycle
";

const JOINT_COMMAND: &str = "\
kennel_msgs/Header header
float64[12] tau_ff
float64[12] q_des
float64[12] qd_des
float64[12] kp
float64[12] kd
uint64 controller_instance
";

const CONTROLLER_DIAGNOSTICS: &str = "\
kennel_msgs/Header header
uint64 controller_instance
float64[12] desired_foothold
float64[12] foot_position
float64[6] desired_momentum
float64[6] actual_momentum
float64[3] desired_orientation
float64[3] disturbance_force
float64[12] foot_force
float64[4] gait_phase
float64 step_period
float64[6] impedance_stiffness
float64[6] impedance_damping
uint64 qp_solve_wall_ns
uint32 qp_iterations
uint32 qp_status
uint64 qp_failures
uint8[4] stance
uint8[4] reserved
";

const NODE_STATUS: &str = "\
kennel_msgs/Header header
uint64 steps
uint64 loop_p50_ns
uint64 loop_p99_ns
uint64 loop_max_ns
uint64 deadline_misses
float64 achieved_rate_hz
uint64 step_allocations
uint64 ipc_allocations
uint64 rejected_inputs
uint64 lost_inputs
uint64 fault_events
uint32 node_index
uint32 state
uint32 pid
uint32 reserved
";

const CONTROL: &str = "\
kennel_msgs/Header header
uint64 argument
uint32 command
uint32 target
";

const MOTION_COMMAND: &str = "\
kennel_msgs/Header header
float64[2] velocity
float64 yaw_rate
float64 gait_period
float64 duty_factor
uint32 fields
uint32 target
";

/// `(struct name, field list)` of every wire sample, in `shared_types::topics::ALL` order.
pub const KENNEL_SAMPLES: [(&str, &str); shared_types::topics::ALL.len()] = [
    ("SensorSample", SENSOR_SAMPLE),
    ("GroundTruth", GROUND_TRUTH),
    ("Estimate", ESTIMATE),
    ("TerrainAssessment", TERRAIN_ASSESSMENT),
    ("JointCommand", JOINT_COMMAND),
    ("ControllerDiagnostics", CONTROLLER_DIAGNOSTICS),
    ("NodeStatus", NODE_STATUS),
    ("Control", CONTROL),
    ("MotionCommand", MOTION_COMMAND),
];

/// The full schema text of the kennel sample `index` of [`KENNEL_SAMPLES`]: a comment with its
/// layout version, its fields, then the header they depend on. The fields alone do not say
/// what a coded field means (a renumbered `NodeState`), the version does; a reader comparing
/// the whole text so refuses a recording of either change.
pub fn kennel_schema(index: usize) -> String {
    let fields = KENNEL_SAMPLES[index].1;
    let layout = shared_types::topics::LAYOUTS[index];
    format!(
        "# kennel layout {layout:016x}\n{fields}{DELIMITER}\nMSG: kennel_msgs/Header\n{KENNEL_HEADER}"
    )
}

/// Standard definitions the derived channels need, by short name.
const STANDARD: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/ColorRGBA",
        "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    ),
    (
        "sensor_msgs/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
    ),
    ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
    (
        "visualization_msgs/MeshFile",
        "string filename\nuint8[] data\n",
    ),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    (
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/Transform",
        "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
    ),
    (
        "geometry_msgs/Wrench",
        "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
    ),
];

/// A standard message type of a derived channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StandardType {
    Imu,
    JointState,
    Odometry,
    TfMessage,
    WrenchStamped,
    Vector3Stamped,
    Marker,
    String,
}

impl StandardType {
    pub const ALL: [StandardType; 8] = [
        Self::Imu,
        Self::JointState,
        Self::Odometry,
        Self::TfMessage,
        Self::WrenchStamped,
        Self::Vector3Stamped,
        Self::Marker,
        Self::String,
    ];

    /// The MCAP schema name (`pkg/msg/Type`).
    pub fn schema_name(self) -> &'static str {
        match self {
            Self::Imu => "sensor_msgs/msg/Imu",
            Self::JointState => "sensor_msgs/msg/JointState",
            Self::Odometry => "nav_msgs/msg/Odometry",
            Self::TfMessage => "tf2_msgs/msg/TFMessage",
            Self::WrenchStamped => "geometry_msgs/msg/WrenchStamped",
            Self::Vector3Stamped => "geometry_msgs/msg/Vector3Stamped",
            Self::Marker => "visualization_msgs/msg/Marker",
            Self::String => "std_msgs/msg/String",
        }
    }

    /// The main definition and the dependencies it needs (transitively).
    fn definition(self) -> (&'static str, &'static [&'static str]) {
        const HEADER: [&str; 2] = ["std_msgs/Header", "builtin_interfaces/Time"];
        match self {
            Self::Imu => (
                "std_msgs/Header header\n\
                 geometry_msgs/Quaternion orientation\n\
                 float64[9] orientation_covariance\n\
                 geometry_msgs/Vector3 angular_velocity\n\
                 float64[9] angular_velocity_covariance\n\
                 geometry_msgs/Vector3 linear_acceleration\n\
                 float64[9] linear_acceleration_covariance\n",
                &[
                    HEADER[0],
                    HEADER[1],
                    "geometry_msgs/Quaternion",
                    "geometry_msgs/Vector3",
                ],
            ),
            Self::JointState => (
                "std_msgs/Header header\n\
                 string[] name\n\
                 float64[] position\n\
                 float64[] velocity\n\
                 float64[] effort\n",
                &HEADER,
            ),
            Self::Odometry => (
                "std_msgs/Header header\n\
                 string child_frame_id\n\
                 geometry_msgs/PoseWithCovariance pose\n\
                 geometry_msgs/TwistWithCovariance twist\n",
                &[
                    HEADER[0],
                    HEADER[1],
                    "geometry_msgs/PoseWithCovariance",
                    "geometry_msgs/Pose",
                    "geometry_msgs/Point",
                    "geometry_msgs/Quaternion",
                    "geometry_msgs/TwistWithCovariance",
                    "geometry_msgs/Twist",
                    "geometry_msgs/Vector3",
                ],
            ),
            Self::TfMessage => (
                "geometry_msgs/TransformStamped[] transforms\n",
                &[
                    "geometry_msgs/TransformStamped",
                    HEADER[0],
                    HEADER[1],
                    "geometry_msgs/Transform",
                    "geometry_msgs/Vector3",
                    "geometry_msgs/Quaternion",
                ],
            ),
            Self::WrenchStamped => (
                "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
                &[
                    HEADER[0],
                    HEADER[1],
                    "geometry_msgs/Wrench",
                    "geometry_msgs/Vector3",
                ],
            ),
            Self::Vector3Stamped => (
                "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n",
                &[HEADER[0], HEADER[1], "geometry_msgs/Vector3"],
            ),
            Self::String => ("string data\n", &[]),
            // Humble's fields, the package-local types spelled out in full.
            Self::Marker => (
                "std_msgs/Header header\n\
                 string ns\n\
                 int32 id\n\
                 int32 type\n\
                 int32 action\n\
                 geometry_msgs/Pose pose\n\
                 geometry_msgs/Vector3 scale\n\
                 std_msgs/ColorRGBA color\n\
                 builtin_interfaces/Duration lifetime\n\
                 bool frame_locked\n\
                 geometry_msgs/Point[] points\n\
                 std_msgs/ColorRGBA[] colors\n\
                 string texture_resource\n\
                 sensor_msgs/CompressedImage texture\n\
                 visualization_msgs/UVCoordinate[] uv_coordinates\n\
                 string text\n\
                 string mesh_resource\n\
                 visualization_msgs/MeshFile mesh_file\n\
                 bool mesh_use_embedded_materials\n",
                &[
                    HEADER[0],
                    HEADER[1],
                    "geometry_msgs/Pose",
                    "geometry_msgs/Point",
                    "geometry_msgs/Quaternion",
                    "geometry_msgs/Vector3",
                    "std_msgs/ColorRGBA",
                    "builtin_interfaces/Duration",
                    "sensor_msgs/CompressedImage",
                    "visualization_msgs/UVCoordinate",
                    "visualization_msgs/MeshFile",
                ],
            ),
        }
    }

    /// The full schema text with its dependencies.
    pub fn schema(self) -> String {
        let (main, deps) = self.definition();
        let mut text = main.to_string();
        for dep in deps {
            // Every name listed above is in STANDARD (a test checks it).
            let body = STANDARD
                .iter()
                .find(|(name, _)| name == dep)
                .map_or("", |(_, body)| body);
            text.push_str(&format!("{DELIMITER}\nMSG: {dep}\n{body}"));
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::fnv1a;
    use shared_types::layout::mix;

    /// Recomputes `shared_types`' layout hash from a schema's field list: the hash covers field
    /// names, types, array lengths, offsets and size, so a schema that disagrees with the
    /// struct in any of them fails here.
    fn layout_hash(struct_name: &str, fields: &str) -> u64 {
        let mut hash = fnv1a(struct_name.as_bytes());
        let mut offset = 0_u64;
        for line in fields.lines() {
            let (ty, name) = line.split_once(' ').expect("type and name");
            let (type_hash, size) = type_layout(ty);
            hash = mix(hash, fnv1a(name.as_bytes()));
            hash = mix(hash, type_hash);
            hash = mix(hash, offset);
            offset += size;
        }
        mix(hash, offset)
    }

    fn type_layout(ty: &str) -> (u64, u64) {
        if ty == "kennel_msgs/Header" {
            let hash = layout_hash("Header", KENNEL_HEADER);
            return (hash, 48);
        }
        if let Some((element, rest)) = ty.split_once('[') {
            let n: u64 = rest.trim_end_matches(']').parse().expect("fixed array");
            let (element_hash, size) = type_layout(element);
            return (mix(mix(fnv1a(b"array"), element_hash), n), size * n);
        }
        let (rust, size) = match ty {
            "uint8" => ("u8", 1),
            "uint32" => ("u32", 4),
            "uint64" => ("u64", 8),
            "float64" => ("f64", 8),
            other => panic!("type {other} not used by kennel samples"),
        };
        (fnv1a(rust.as_bytes()), size)
    }

    #[test]
    fn kennel_schemas_match_the_wire_layouts() {
        use shared_types::*;
        // The schemas describe the fields; what coded fields mean is not in them.
        let expected = [
            SensorSample::FIELDS_HASH,
            GroundTruth::FIELDS_HASH,
            Estimate::FIELDS_HASH,
            TerrainAssessment::FIELDS_HASH,
            JointCommand::FIELDS_HASH,
            ControllerDiagnostics::FIELDS_HASH,
            NodeStatus::FIELDS_HASH,
            Control::FIELDS_HASH,
            MotionCommand::FIELDS_HASH,
        ];
        assert_eq!(layout_hash("Header", KENNEL_HEADER), Header::LAYOUT_HASH);
        for ((name, fields), hash) in KENNEL_SAMPLES.iter().zip(expected) {
            assert_eq!(layout_hash(name, fields), hash, "schema of {name}");
        }
    }

    #[test]
    fn every_standard_dependency_is_defined() {
        for ty in StandardType::ALL {
            for dep in ty.definition().1 {
                assert!(STANDARD.iter().any(|(n, _)| n == dep), "{dep}");
            }
        }
    }
}
