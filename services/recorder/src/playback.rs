//! Reading a recording back for replay: every raw `/kennel/<topic>` sample in file order, the
//! graph file attached to it, and the run's metadata.

use crate::RecorderError;
use crate::cdr::ENCAPSULATION_LE;
use mcap::read::ChunkFlattener;
use mcap::records::Record;
use std::collections::BTreeMap;

/// What a recording holds for replay.
#[derive(Debug, Default)]
pub struct Playback {
    /// Raw sample bytes (without the CDR header) per kennel topic, in recorded order.
    pub samples: BTreeMap<String, Vec<Vec<u8>>>,
    /// The graph file of the run (attachment `application/toml`).
    pub graph_text: Option<String>,
    /// Metadata record `kennel.run` (run id, clock, seed, tick rate, ticks, ...).
    pub run: BTreeMap<String, String>,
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
        let mut out = Self::default();
        let mut channels: BTreeMap<u16, String> = BTreeMap::new();
        for record in ChunkFlattener::new(&bytes)? {
            match record? {
                Record::Channel(c) => {
                    if let Some(topic) = c.topic.strip_prefix("/kennel/") {
                        channels.insert(c.id, topic.to_string());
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
                Record::Metadata(m) if m.name == "kennel.run" => out.run = m.metadata,
                _ => {}
            }
        }
        Ok(out)
    }
}
