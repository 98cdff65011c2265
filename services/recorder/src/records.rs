//! The records of a recording as kennel's readers take them: chunks unpacked, each chunk's CRC
//! checked before any of its records is used, and no record or chunk larger than a bound set
//! by the file's size. mcap's own `ChunkFlattener` checks a CRC only after it has parsed the
//! chunk's records, and bounds nothing: a damaged chunk read as other samples, or its garbage
//! length made the reader allocate exabytes and abort.

use mcap::McapResult;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// The largest record or chunk (compressed or not) a file of `file_len` bytes is read with: a
/// chunk's records compress well, but not by more than this (kennel's compress about 4:1).
fn length_limit(file_len: usize) -> usize {
    const RATIO: usize = 64;
    const FLOOR: usize = 64 << 20;
    file_len.saturating_mul(RATIO).max(FLOOR)
}

/// Every record of `bytes` in file order, chunks unpacked. `finished`: the file must end in
/// its magic (a killed recorder's file does not).
pub fn records(bytes: &[u8], finished: bool) -> Records<'_> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(!finished)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(length_limit(bytes.len()));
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
