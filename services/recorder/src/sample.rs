//! One received sample of any topic: what the receiving loop hands the writer. A plain `Copy`
//! enum, so a bounded channel of them needs no allocation per sample.

use shared_types::{
    Control, ControllerDiagnostics, Estimate, GroundTruth, Header, JointCommand, MotionCommand,
    NodeStatus, SensorSample, TerrainAssessment, WireSample,
};

#[derive(Debug, Clone, Copy)]
pub enum Sample {
    Sensor(SensorSample),
    GroundTruth(GroundTruth),
    Estimate(Estimate),
    Terrain(TerrainAssessment),
    JointCommand(JointCommand),
    Diagnostics(ControllerDiagnostics),
    Status(NodeStatus),
    Control(Control),
    Motion(MotionCommand),
}

/// The raw bytes of a wire sample.
fn bytes_of<T: WireSample>(sample: &T) -> &[u8] {
    // SAFETY: wire samples are `#[repr(C)]` and padding-free (asserted where they are defined),
    // so every byte of the value is initialized; the slice borrows `sample`.
    unsafe {
        core::slice::from_raw_parts((sample as *const T).cast::<u8>(), core::mem::size_of::<T>())
    }
}

impl Sample {
    /// Index of the sample's topic in `shared_types::topics::ALL`.
    pub fn topic_index(&self) -> usize {
        match self {
            Self::Sensor(_) => 0,
            Self::GroundTruth(_) => 1,
            Self::Estimate(_) => 2,
            Self::Terrain(_) => 3,
            Self::JointCommand(_) => 4,
            Self::Diagnostics(_) => 5,
            Self::Status(_) => 6,
            Self::Control(_) => 7,
            Self::Motion(_) => 8,
        }
    }

    pub fn header(&self) -> &Header {
        match self {
            Self::Sensor(s) => s.header(),
            Self::GroundTruth(s) => s.header(),
            Self::Estimate(s) => s.header(),
            Self::Terrain(s) => s.header(),
            Self::JointCommand(s) => s.header(),
            Self::Diagnostics(s) => s.header(),
            Self::Status(s) => s.header(),
            Self::Control(s) => s.header(),
            Self::Motion(s) => s.header(),
        }
    }

    /// The sample's bytes as they were in shared memory (little endian on every supported
    /// target), which are its CDR body.
    pub fn raw_bytes(&self) -> &[u8] {
        match self {
            Self::Sensor(s) => bytes_of(s),
            Self::GroundTruth(s) => bytes_of(s),
            Self::Estimate(s) => bytes_of(s),
            Self::Terrain(s) => bytes_of(s),
            Self::JointCommand(s) => bytes_of(s),
            Self::Diagnostics(s) => bytes_of(s),
            Self::Status(s) => bytes_of(s),
            Self::Control(s) => bytes_of(s),
            Self::Motion(s) => bytes_of(s),
        }
    }

    /// Which publisher of the topic sent it, for sequence-gap counting: topics with several
    /// publishers by design tell them apart in the payload.
    pub fn source(&self) -> u64 {
        match self {
            Self::Status(s) => u64::from(s.node_index),
            Self::JointCommand(s) => s.controller_instance,
            Self::Diagnostics(s) => s.controller_instance,
            _ => 0,
        }
    }
}

#[cfg(target_endian = "big")]
compile_error!("the recorder writes samples' memory as little-endian CDR");
