//! The records of a recording as kennel's readers take them: chunks unpacked, each chunk's CRC
//! checked before any of its records is used, and no record or chunk larger than a fixed
//! bound. mcap's own `ChunkFlattener` checks a CRC only after it has parsed the
//! chunk's records, and bounds nothing: a damaged chunk read as other samples, or its garbage
//! length made the reader allocate exabytes and abort.

use mcap::McapResult;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// The largest record or chunk (compressed or not) a recording is read with: above the
/// largest chunk the recorder writes ([`MAX_CHUNK_BYTES`], plus the one record that closes
/// it) and any attachment it writes (a URDF, the graph), fixed rather than scaled by the
/// file: the reader reserves a chunk's claimed size at once, and 64 times a large file was
/// gigabytes for a garbage size.
const LENGTH_LIMIT: usize = 2 * MAX_CHUNK_BYTES as usize;

/// The largest chunk the recorder is configured to write (`params.chunk_kib`), bytes.
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// Every record of `bytes` in file order, chunks unpacked. `finished`: the file must end in
/// its magic (a killed recorder's file does not).
pub fn records(bytes: &[u8], finished: bool) -> Records<'_> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(!finished)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(LENGTH_LIMIT);
    Records {
        unread: bytes,
        reader: LinearReader::new_with_options(options),
    }
}

/// The iterator [`records`] returns.
pub struct Records<'a> {
    unread: &'a [u8],
    reader: LinearReader,
}

impl<'a> Iterator for Records<'a> {
    type Item = McapResult<Record<'a>>;

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let n = need.min(self.unread.len());
                    self.reader.insert(n).copy_from_slice(&self.unread[..n]);
                    self.reader.notify_read(n);
                    self.unread = &self.unread[n..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    return Some(mcap::parse_record(opcode, data).map(Record::into_owned));
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}
