//! The `/kennel/<topic>` channels: every sample exactly as it crossed shared memory, behind
//! the 4-byte CDR encapsulation header.

use crate::cdr::ENCAPSULATION_LE;
use crate::schemas::{KENNEL_SAMPLES, kennel_schema};
use crate::{RecorderError, Sample};
use shared_types::topics;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// MCAP topic of a kennel topic.
pub fn channel_topic(topic: &str) -> String {
    format!("/kennel/{topic}")
}

pub(crate) struct RawChannels {
    ids: [u16; topics::ALL.len()],
    buf: Vec<u8>,
}

impl RawChannels {
    pub(crate) fn register<W: Write + Seek>(
        writer: &mut mcap::Writer<W>,
    ) -> Result<Self, RecorderError> {
        let mut ids = [0; topics::ALL.len()];
        for (i, ((type_name, _), topic)) in KENNEL_SAMPLES.iter().zip(topics::ALL).enumerate() {
            let schema = writer.add_schema(
                &format!("kennel_msgs/msg/{type_name}"),
                "ros2msg",
                kennel_schema(i).as_bytes(),
            )?;
            ids[i] = writer.add_channel(schema, &channel_topic(topic), "cdr", &BTreeMap::new())?;
        }
        Ok(Self {
            ids,
            buf: Vec::with_capacity(1024),
        })
    }

    /// Channel id and CDR message of a sample (the buffer is reused).
    pub(crate) fn encode(&mut self, sample: &Sample) -> (u16, &[u8]) {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION_LE);
        self.buf.extend_from_slice(sample.raw_bytes());
        (self.ids[sample.topic_index()], &self.buf)
    }
}
