//! Reading a recording back for `kennel inspect`: channels, message counts, rates, duration
//! and metadata. Works on a file a killed recorder left (no summary, cut mid-chunk): it reads
//! records in order and stops at the first incomplete one. Every chunk's CRC is checked, so a
//! file damaged after it was written is told from one cut short.

use crate::RecorderError;
use mcap::records::Record;
use std::collections::BTreeMap;

/// One channel of a recording.
#[derive(Debug, Clone, Default)]
pub struct ChannelStats {
    pub topic: String,
    pub schema: String,
    pub messages: u64,
    pub first_log_time: Option<u64>,
    pub last_log_time: Option<u64>,
}

impl ChannelStats {
    /// Messages per second of log time over the whole recording's span.
    pub fn rate_hz(&self, duration_s: f64) -> f64 {
        if duration_s > 0.0 {
            self.messages as f64 / duration_s
        } else {
            0.0
        }
    }
}

/// What a recording holds.
#[derive(Debug, Clone, Default)]
pub struct Inspection {
    pub channels: BTreeMap<u16, ChannelStats>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachment names and sizes.
    pub attachments: Vec<(String, usize)>,
    pub first_log_time: Option<u64>,
    pub last_log_time: Option<u64>,
    /// Why reading stopped before the end, for a file whose writer did not finish it.
    pub truncated: Option<String>,
    /// Why reading stopped in a file that is not as written: a chunk whose CRC does not
    /// match, or a bad record in a file the recorder finished. Counts cover what came before.
    pub damaged: Option<String>,
    pub chunks: u64,
}

impl Inspection {
    /// Reads the file at `path`.
    pub fn read(path: &str) -> Result<Self, RecorderError> {
        let bytes = std::fs::read(path).map_err(|source| RecorderError::Io {
            path: path.to_string(),
            source,
        })?;
        Self::from_bytes(path, &bytes)
    }

    /// Reads a recording held in memory; `path` names it in errors.
    pub fn from_bytes(path: &str, bytes: &[u8]) -> Result<Self, RecorderError> {
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(RecorderError::NotMcap {
                path: path.to_string(),
            });
        }
        let finished = bytes.len() > 2 * mcap::MAGIC.len() && bytes.ends_with(mcap::MAGIC);
        let options = if finished {
            enumset::EnumSet::empty()
        } else {
            enumset::EnumSet::only(mcap::read::Options::IgnoreEndMagic)
        };
        let mut out = Self::default();
        // Chunks are counted on the raw records (the flattener below hides them); a cut
        // chunk at the end of a killed recording errors and is not counted.
        let in_file = RecorderError::in_file(path);
        for record in
            mcap::read::LinearReader::new_with_options(bytes, options).map_err(&in_file)?
        {
            match record {
                Ok(Record::Chunk { .. }) => out.chunks += 1,
                Ok(_) => {}
                Err(_) => break,
            }
        }
        let mut schemas = BTreeMap::new();
        for record in crate::records::records(bytes, finished) {
            let record = match record {
                Ok(r) => r,
                Err(e) => {
                    // A killed recorder's file just stops: it ends, mid-record, in an EOF.
                    // Anything else (a CRC, a length, a record that does not parse) is damage.
                    let cut = matches!(e, mcap::McapError::UnexpectedEof);
                    let read: u64 = out.channels.values().map(|c| c.messages).sum();
                    if cut && !finished {
                        out.truncated = Some(e.to_string());
                    } else {
                        out.damaged = Some(format!("{e}, after {read} messages"));
                    }
                    break;
                }
            };
            out.add(record, &mut schemas);
        }
        if !finished && out.truncated.is_none() {
            out.truncated = Some("the file has no footer (the recorder did not finish it)".into());
        }
        Ok(out)
    }

    fn add(&mut self, record: Record<'_>, schemas: &mut BTreeMap<u16, String>) {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                self.channels.entry(c.id).or_insert(ChannelStats {
                    topic: c.topic,
                    schema,
                    ..ChannelStats::default()
                });
            }
            Record::Message { header, .. } => {
                let t = header.log_time;
                let channel = self.channels.entry(header.channel_id).or_default();
                channel.messages += 1;
                channel.first_log_time = Some(channel.first_log_time.map_or(t, |f| f.min(t)));
                channel.last_log_time = Some(channel.last_log_time.map_or(t, |l| l.max(t)));
                self.first_log_time = Some(self.first_log_time.map_or(t, |f| f.min(t)));
                self.last_log_time = Some(self.last_log_time.map_or(t, |l| l.max(t)));
            }
            Record::Metadata(m) => self.metadata.push((m.name, m.metadata)),
            Record::Attachment { header, data, .. } => {
                self.attachments.push((header.name, data.len()));
            }
            _ => {}
        }
    }

    /// Seconds of log time between the first and the last message.
    pub fn duration_s(&self) -> f64 {
        match (self.first_log_time, self.last_log_time) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => 0.0,
        }
    }

    /// The plant tick rate recorded in the metadata, if any.
    fn tick_rate_hz(&self) -> Option<f64> {
        self.metadata
            .iter()
            .find(|(name, _)| name == "kennel.run")
            .and_then(|(_, m)| m.get("tick_rate_hz"))
            .and_then(|r| r.parse().ok())
    }

    /// The span the messages cover: one tick longer than first-to-last, since the last
    /// sample stands for a whole tick (so 1000 samples at 1 kHz cover 1 s).
    pub fn covered_s(&self) -> f64 {
        let tick = self.tick_rate_hz().map_or(0.0, |r| 1.0 / r);
        if self.first_log_time.is_some() {
            self.duration_s() + tick
        } else {
            0.0
        }
    }
}
