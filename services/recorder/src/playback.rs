//! Reading a recording back for replay: every raw `/kennel/<topic>` sample in file order, the
//! graph file and the robot's URDF attached to it, and the run's metadata.

use crate::RecorderError;
use crate::cdr::ENCAPSULATION_LE;
use crate::run_info::{RobotFile, URDF_MEDIA_TYPE};
use crate::schemas::kennel_schema;
use mcap::records::Record;
use shared_types::{WireSample, topics::Topic};
use std::collections::BTreeMap;

/// What a recording holds for replay.
#[derive(Debug, Default)]
pub struct Playback {
    /// Raw sample bytes (without the CDR header) per kennel topic, in recorded order.
    pub samples: BTreeMap<String, Vec<Vec<u8>>>,
    /// The graph file of the run (attachment `application/toml`).
    pub graph_text: Option<String>,
    /// The robot's URDF as the run loaded it (attachment `application/xml`), when the recorder
    /// could read it: a replay models this robot, whatever became of the file since.
    pub robot: Option<RobotFile>,
    /// Metadata record `kennel.run` (run id, clock, seed, tick rate, ticks, ...).
    pub run: BTreeMap<String, String>,
    /// Metadata record `kennel.recording` (counts, `ended_early`, `complete`), written when
    /// the recorder finished the file; empty when it did not.
    pub recording: BTreeMap<String, String>,
    /// Where the run's graph came from (`kennel.graph`'s `source`: a file, or a changed one,
    /// `<file> with --set ...`).
    pub graph_source: Option<String>,
    /// The recording's schema text per kennel topic: its layout as recorded.
    pub schemas: BTreeMap<String, String>,
    /// The file read, for errors.
    pub path: String,
}

impl Playback {
    /// Reads a finished recording.
    pub fn read(path: &str) -> Result<Self, RecorderError> {
        let bytes = std::fs::read(path).map_err(|source| RecorderError::Io {
            path: path.to_string(),
            source,
        })?;
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(RecorderError::NotMcap {
                path: path.to_string(),
            });
        }
        let mut out = Self {
            path: path.to_string(),
            ..Self::default()
        };
        let mut channels: BTreeMap<u16, String> = BTreeMap::new();
        let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
        let in_file = RecorderError::in_file(path);
        // A chunk damaged after it was written fails here instead of decoding as samples.
        for record in crate::records::records(&bytes, true) {
            match record.map_err(&in_file)? {
                Record::Schema { header, data } => {
                    schemas.insert(header.id, String::from_utf8_lossy(&data).into_owned());
                }
                Record::Channel(c) => {
                    if let Some(topic) = c.topic.strip_prefix("/kennel/") {
                        channels.insert(c.id, topic.to_string());
                        if let Some(schema) = schemas.get(&c.schema_id) {
                            out.schemas.insert(topic.to_string(), schema.clone());
                        }
                    }
                }
                Record::Message { header, data } => {
                    let Some(topic) = channels.get(&header.channel_id) else {
                        continue;
                    };
                    let body = data.strip_prefix(&ENCAPSULATION_LE[..]).ok_or_else(|| {
                        RecorderError::Params(format!(
                            "{path}: a /kennel/{topic} message lacks its CDR header"
                        ))
                    })?;
                    out.samples
                        .entry(topic.clone())
                        .or_default()
                        .push(body.to_vec());
                }
                Record::Attachment { header, data, .. }
                    if header.media_type == "application/toml" =>
                {
                    out.graph_text = Some(String::from_utf8_lossy(&data).into_owned());
                }
                Record::Attachment { header, data, .. } if header.media_type == URDF_MEDIA_TYPE => {
                    out.robot = Some(RobotFile {
                        name: header.name,
                        text: String::from_utf8_lossy(&data).into_owned(),
                    });
                }
                Record::Metadata(m) if m.name == "kennel.run" => out.run = m.metadata,
                Record::Metadata(m) if m.name == "kennel.recording" => {
                    out.recording = m.metadata;
                }
                Record::Metadata(m) if m.name == "kennel.graph" => {
                    out.graph_source = m.metadata.get("source").cloned();
                }
                _ => {}
            }
        }
        Ok(out)
    }
}

impl Playback {
    /// Refuses a recorded kennel topic (by name) whose samples the recording describes with
    /// another layout than this build's (a recording of an older kennel), or that this build
    /// does not know: its raw bytes would be misread. A topic without samples passes.
    pub fn check_layout(&self, topic: &str) -> Result<(), RecorderError> {
        if !self.samples.contains_key(topic) {
            return Ok(());
        }
        let current = shared_types::topics::ALL
            .iter()
            .position(|t| *t == topic)
            .map(kennel_schema);
        if current.is_none() || self.schemas.get(topic) != current.as_ref() {
            return Err(RecorderError::LayoutMismatch {
                path: self.path.clone(),
                topic: topic.to_string(),
            });
        }
        Ok(())
    }

    /// Every recorded sample of `topic`, decoded, in recorded order. Refused when the recording
    /// describes the topic's sample with another layout than this build's (a recording of an
    /// older kennel), so bytes are never misread.
    pub fn decode<T: WireSample>(&self, topic: Topic<T>) -> Result<Vec<T>, RecorderError> {
        self.check_layout(topic.name)?;
        let Some(raw) = self.samples.get(topic.name) else {
            return Ok(Vec::new());
        };
        let want = size_of::<T>();
        raw.iter()
            .enumerate()
            .map(|(index, bytes)| {
                if bytes.len() != want {
                    return Err(RecorderError::SampleSize {
                        path: self.path.clone(),
                        topic: topic.name.to_string(),
                        index,
                        got: bytes.len(),
                        want,
                    });
                }
                // SAFETY: the length matches and wire samples are padding-free plain numbers,
                // for which every bit pattern is a valid value.
                Ok(unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run_info::RunInfo;
    use crate::{Recording, RecordingOptions, Sample};
    use shared_types::{ControllerDiagnostics, Estimate, topics};

    fn recorded(dir: &std::path::Path) -> String {
        let path = dir.join("round-trip.mcap").display().to_string();
        let (mut recording, _) =
            Recording::create(&path, &RecordingOptions::default(), &RunInfo::default())
                .expect("create");
        for seq in 0..3u64 {
            let mut d = ControllerDiagnostics::default();
            d.header.origin_seq = seq;
            d.desired_orientation = [0.1 * seq as f64, 0.2, 0.3];
            recording.write(&Sample::Diagnostics(d)).expect("write");
        }
        recording
            .finish(&[0; 9], &[0; 9], crate::RunEnd::default())
            .expect("finish");
        path
    }

    /// A run stopped at its planned end did not end early, whatever its tick count (a realtime
    /// plant drops owed steps after a stall); one stopped before it did.
    #[test]
    fn ended_early_is_the_orchestrator_s_word_not_the_tick_count() {
        let dir = std::env::temp_dir().join(format!("kennel-ended-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let info = RunInfo {
            ticks: 4000,
            ..RunInfo::default()
        };
        let ended = |name: &str, end: crate::RunEnd| {
            let path = dir.join(name).display().to_string();
            let (recording, _) =
                Recording::create(&path, &RecordingOptions::default(), &info).expect("create");
            recording.finish(&[0; 9], &[0; 9], end).expect("finish");
            let playback = Playback::read(&path).expect("read");
            let get = |k: &str| playback.recording.get(k).cloned().unwrap_or_default();
            (get("ended_early"), get("complete"))
        };
        let at_end = crate::RunEnd {
            plant_ticks: 3971,
            reached_planned_end: true,
        };
        assert_eq!(
            ended("at-end.mcap", at_end),
            ("false".into(), "true".into())
        );
        let stopped = crate::RunEnd {
            reached_planned_end: false,
            ..at_end
        };
        assert_eq!(
            ended("stopped.mcap", stopped),
            ("true".into(), "false".into())
        );
        // Every planned tick and no word (a recorder whose orchestrator died at the end).
        let all = crate::RunEnd {
            plant_ticks: 4000,
            reached_planned_end: false,
        };
        assert_eq!(ended("all.mcap", all), ("false".into(), "true".into()));
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A recording damaged after it was written is refused, and `kennel inspect` calls it
    /// damaged, not cut short. Before, no chunk's CRC was checked: a changed chunk read as
    /// other samples, and inspect found nothing wrong.
    #[test]
    fn a_chunk_that_is_not_as_written_is_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-damaged-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = recorded(&dir);
        let written = std::fs::read(&path).expect("read");
        let summary = mcap::Summary::read(&written)
            .expect("summary")
            .expect("indexed");
        let chunk = summary.chunk_indexes.first().expect("a chunk").clone();
        let damaged = dir.join("damaged.mcap").display().to_string();
        let damage = |at: usize| {
            let mut bytes = written.clone();
            bytes[at] ^= 0x01;
            std::fs::write(&damaged, &bytes).expect("write");
        };
        // The chunk's CRC of its records (after opcode, length and three u64 fields): the
        // records decompress as written, and only the CRC says they are not what it vouches for.
        damage(chunk.chunk_start_offset as usize + 1 + 8 + 24);
        match Playback::read(&damaged) {
            Ok(_) => panic!("a chunk failing its CRC was read as samples"),
            Err(e) => assert!(e.to_string().contains("CRC"), "{e}"),
        }
        let inspection = crate::inspect::Inspection::read(&damaged).expect("inspect reads on");
        assert!(inspection.damaged.is_some(), "{inspection:?}");
        assert!(inspection.truncated.is_none(), "{inspection:?}");
        // A chunk claiming a size no chunk of the recorder's has (a garbage length) is refused
        // before the reader reserves it: 64 times the file's size was gigabytes, an abort.
        let mut claims = written.clone();
        let size_at = chunk.chunk_start_offset as usize + 1 + 8 + 16;
        claims[size_at..size_at + 8].copy_from_slice(&(200_u64 << 30).to_le_bytes());
        std::fs::write(&damaged, &claims).expect("write");
        assert!(
            Playback::read(&damaged).is_err(),
            "a 200 GiB chunk was read"
        );
        let inspection = crate::inspect::Inspection::read(&damaged).expect("inspect reads on");
        assert!(inspection.damaged.is_some(), "{inspection:?}");
        // Any flipped bit of the compressed records is refused, or decompresses to what was
        // written; none makes the reader allocate what a garbage length asks (an abort).
        let samples = |p: &Playback| p.samples.clone();
        let intact = Playback::read(&path).expect("the recording reads");
        let end = (chunk.chunk_start_offset + chunk.chunk_length) as usize;
        for at in (end - chunk.compressed_size as usize..end).step_by(7) {
            damage(at);
            if let Ok(read) = Playback::read(&damaged) {
                assert_eq!(samples(&read), samples(&intact), "byte {at}");
            }
            let _ = crate::inspect::Inspection::read(&damaged).expect("inspect reads on");
        }
        let inspection = crate::inspect::Inspection::read(&path).expect("inspect");
        assert!(inspection.damaged.is_none() && inspection.truncated.is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn samples_decode_as_written_and_another_layout_is_refused() {
        let dir = std::env::temp_dir().join(format!("kennel-playback-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let mut playback = Playback::read(&recorded(&dir)).expect("read");
        let diagnostics = playback
            .decode(topics::CONTROLLER_DIAGNOSTICS)
            .expect("decode");
        assert_eq!(diagnostics.len(), 3);
        assert_eq!(diagnostics[2].header.origin_seq, 2);
        assert_eq!(diagnostics[2].desired_orientation, [0.2, 0.2, 0.3]);
        // A topic without samples decodes to nothing.
        assert!(
            playback
                .decode::<Estimate>(topics::ESTIMATE)
                .expect("empty")
                .is_empty()
        );
        // A recording whose schema says another layout (an older kennel's) is refused.
        let name = topics::CONTROLLER_DIAGNOSTICS.name.to_string();
        if let Some(schema) = playback.schemas.get_mut(&name) {
            *schema = schema.replace("float64[3] disturbance_force\n", "");
        }
        let err = playback
            .decode(topics::CONTROLLER_DIAGNOSTICS)
            .expect_err("layout mismatch");
        assert!(matches!(err, RecorderError::LayoutMismatch { .. }), "{err}");
        // So is one with the same fields whose coded values meant other things (a renumbered
        // QpStatus): its layout version differs, which the fields alone did not show.
        let mut renumbered = Playback::read(&recorded(&dir)).expect("read");
        let current = format!(
            "# kennel layout {:016x}\n",
            <ControllerDiagnostics as shared_types::WireLayout>::LAYOUT_HASH
        );
        if let Some(schema) = renumbered.schemas.get_mut(&name) {
            assert!(schema.starts_with(&current), "{schema}");
            *schema = schema.replace(&current, "# kennel layout 0123456789abcdef\n");
        }
        let err = renumbered
            .decode(topics::CONTROLLER_DIAGNOSTICS)
            .expect_err("layout mismatch");
        assert!(matches!(err, RecorderError::LayoutMismatch { .. }), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
