//! One MCAP file being written: zstd-compressed chunks of bounded size, flushed whole as they
//! fill (and on request), so a recorder killed mid-run leaves every complete chunk readable.

use crate::derived::DerivedChannels;
use crate::raw::RawChannels;
use crate::run_info::RunInfo;
use crate::terrain_mesh::TerrainMesh;
use crate::{RecorderError, Sample};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions, Writer};
use robot_model::RobotModel;
use shared_types::topics;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;

#[derive(Debug, Clone)]
pub struct RecordingOptions {
    /// Uncompressed bytes per chunk: what a killed recorder can lose at most.
    pub chunk_size: u64,
    /// zstd level (1 = fastest; the recorder must keep up with the plant).
    pub compression_level: u32,
}

impl Default for RecordingOptions {
    fn default() -> Self {
        // ~256 KiB is ~70 ms of a 1 kHz plant's samples plus their derived messages.
        Self {
            chunk_size: 256 * 1024,
            compression_level: 1,
        }
    }
}

/// Topics that drop samples by design, in lockstep too (heartbeats and control).
pub const LOSSY_TOPICS: [&str; 2] = [topics::NODE_STATUS.name, topics::CONTROL.name];

/// Samples received per topic (`shared_types::topics::ALL` order).
pub type TopicCounts = [u64; topics::ALL.len()];

pub struct Recording {
    path: String,
    writer: Writer<File>,
    raw: RawChannels,
    derived: DerivedChannels,
    received: TopicCounts,
    messages: u64,
    /// Plant ticks the run was to have (0: until stopped), to tell at the end whether it
    /// stopped short of them.
    planned_ticks: u64,
}

/// How the run ended, as the recorder saw it.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunEnd {
    /// How far the plant got: the newest sensor sample's tick + 1 (0 without one), recorded
    /// or not.
    pub plant_ticks: u64,
    /// The orchestrator's Stop said the run reached its planned end
    /// (`shared_types::STOP_AT_RUN_END`).
    pub reached_planned_end: bool,
}

impl Recording {
    /// Creates the file and writes the run's metadata and attachments ahead of any message.
    pub fn create(
        path: &str,
        options: &RecordingOptions,
        info: &RunInfo,
    ) -> Result<(Self, Vec<String>), RecorderError> {
        let io = |source| RecorderError::Io {
            path: path.to_string(),
            source,
        };
        if let Some(dir) = std::path::Path::new(path)
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
        {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        // Unbuffered on purpose: chunks are buffered whole in memory (no seeking) and written
        // with one call each, so what reaches the file is complete chunks, never a half one
        // sitting in a user-space buffer when the process dies.
        let file = File::create(path).map_err(io)?;
        let mut writer = WriteOptions::new()
            .profile("ros2")
            .library(concat!("kennel-recorder ", env!("CARGO_PKG_VERSION")))
            .compression(Some(Compression::Zstd))
            .compression_level(options.compression_level)
            .chunk_size(Some(options.chunk_size))
            .disable_seeking(true)
            .create(file)?;
        for (name, metadata) in info.metadata() {
            writer.write_metadata(&Metadata { name, metadata })?;
        }
        let mut warnings = Vec::new();
        let robot = match info.robot_file() {
            Some(Ok(file)) => Some(file),
            Some(Err(why)) => {
                warnings.push(format!("{why}: not attached, and /tf has the base only"));
                None
            }
            None => None,
        };
        let model = robot.as_ref().and_then(|file| {
            RobotModel::from_urdf_str(&file.text)
                .map_err(|e| warnings.push(format!("{}: /tf has the base only: {e}", file.name)))
                .ok()
        });
        for a in info.attachments(robot.as_ref()) {
            writer.attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: a.name,
                media_type: a.media_type,
                data: Cow::Owned(a.data),
            })?;
        }
        let terrain = match info.terrain() {
            Some(Ok((terrain, start))) => {
                TerrainMesh::of(&terrain, start, &info.course_waypoints())
            }
            Some(Err(why)) => {
                warnings.push(format!("{why}: no /terrain"));
                None
            }
            None => None,
        };
        let raw = RawChannels::register(&mut writer)?;
        // The description only of a robot that loads: the one /tf moves.
        let urdf = robot
            .as_ref()
            .filter(|_| model.is_some())
            .map(|f| f.text.clone());
        let derived = DerivedChannels::register(&mut writer, model.as_ref(), terrain, urdf)?;
        Ok((
            Self {
                path: path.to_string(),
                writer,
                raw,
                derived,
                received: [0; topics::ALL.len()],
                messages: 0,
                planned_ticks: info.ticks,
            },
            warnings,
        ))
    }

    pub fn path(&self) -> &str {
        &self.path
    }

    /// Samples written per topic so far.
    pub fn received(&self) -> TopicCounts {
        self.received
    }

    /// MCAP messages written so far (raw and derived).
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Writes a sample on its raw channel and the standard messages derived from it.
    pub fn write(&mut self, sample: &Sample) -> Result<(), RecorderError> {
        let h = *sample.header();
        let header = |channel_id| MessageHeader {
            channel_id,
            // MCAP sequences are 32-bit; they wrap after ~50 days at 1 kHz.
            sequence: h.seq as u32,
            log_time: h.sim_time_ns,
            publish_time: h.publish_wall_ns,
        };
        let (channel, body) = self.raw.encode(sample);
        self.writer.write_to_known_channel(&header(channel), body)?;
        let mut count = 1;
        let writer = &mut self.writer;
        let mut emit = |(channel, body): (u16, &[u8])| {
            count += 1;
            writer
                .write_to_known_channel(&header(channel), body)
                .map_err(RecorderError::from)
        };
        match sample {
            Sample::Sensor(s) => self.derived.sensor(s, &mut emit)?,
            Sample::GroundTruth(g) => self.derived.ground_truth(g, &mut emit)?,
            Sample::Estimate(e) => self.derived.estimate(e, &mut emit)?,
            _ => {}
        }
        self.received[sample.topic_index()] += 1;
        self.messages += count;
        Ok(())
    }

    /// Closes the current chunk now, so a quiet stretch does not leave data unwritten.
    pub fn flush(&mut self) -> Result<(), RecorderError> {
        Ok(self.writer.flush()?)
    }

    /// Writes the closing `kennel.recording` metadata (counts, losses, how much of the run the
    /// file holds, whether it ended early) and the summary.
    pub fn finish(
        mut self,
        missed: &TopicCounts,
        dropped: &TopicCounts,
        end: RunEnd,
    ) -> Result<(), RecorderError> {
        let mut metadata = BTreeMap::new();
        for (i, topic) in topics::ALL.iter().enumerate() {
            metadata.insert(format!("received.{topic}"), self.received[i].to_string());
            metadata.insert(format!("missed.{topic}"), missed[i].to_string());
            metadata.insert(format!("dropped.{topic}"), dropped[i].to_string());
        }
        metadata.insert("messages".into(), self.messages.to_string());
        // Heartbeats and control are lossy by design; completeness is about the data topics.
        let lossless = |i: &usize| !LOSSY_TOPICS.contains(&topics::ALL[*i]);
        let lossless_ok = (0..topics::ALL.len())
            .filter(lossless)
            .all(|i| missed[i] == 0 && dropped[i] == 0);
        // `kennel.run` holds the planned length, written before the run started; what the run
        // came to is only known here. The plant publishes one sensor sample per tick.
        let sensor = topics::ALL.iter().position(|t| *t == topics::SENSOR.name);
        let ticks_recorded = sensor.map_or(0, |i| self.received[i]);
        metadata.insert("ticks_recorded".into(), ticks_recorded.to_string());
        // A run the orchestrator stopped at its planned end did not end early, though a
        // realtime plant that dropped owed steps after a stall has fewer ticks than planned.
        let ended_early = self.planned_ticks > 0
            && !end.reached_planned_end
            && end.plant_ticks < self.planned_ticks;
        metadata.insert("ended_early".into(), ended_early.to_string());
        // Complete: the whole run, nothing lost.
        let complete = lossless_ok && !ended_early;
        metadata.insert("complete".into(), complete.to_string());
        self.writer.write_metadata(&Metadata {
            name: "kennel.recording".into(),
            metadata,
        })?;
        self.writer.finish()?;
        Ok(())
    }
}
