//! Recording of a kennel run into one MCAP file that Foxglove and the ROS 2 tools decode
//! natively: every wire sample on a `kennel_msgs/msg/<Type>` channel (ros2msg schema, CDR body
//! byte-identical to the `#[repr(C)]` sample), plus standard ROS 2 messages derived from the
//! samples (IMU, joint states, odometry, the robot's link transforms, foot wrenches) and the
//! terrain as a mesh, the pushes as arrows and the feet's contact forces as lines.
//!
//! The library has no iceoryx2 in it: the `recorder` node binary receives the samples and hands
//! them to a [`Recording`]; `kennel inspect` reads files back with [`inspect`].

mod cdr;
pub mod derived;
mod error;
mod foot_forces;
pub mod inspect;
mod loss;
mod marker;
pub mod node_params;
pub mod playback;
mod push_arrow;
mod raw;
mod recording;
mod records;
pub mod run_info;
mod sample;
pub mod schemas;
pub mod terrain_mesh;
mod tf_tree;

pub use error::RecorderError;
pub use loss::LossCounter;
/// The bytes an MCAP file starts with (and ends with once finished).
pub use mcap::MAGIC as MCAP_MAGIC;
pub use raw::channel_topic;
pub use recording::{LOSSY_TOPICS, Recording, RecordingOptions, RunEnd, TopicCounts};
pub use sample::Sample;
