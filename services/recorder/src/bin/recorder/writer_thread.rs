//! The MCAP writer on a thread of its own, so compressing a chunk never stalls the receiving
//! loop (and through it, in lockstep, the plant). Samples cross a bounded channel of `Copy`
//! values: no allocation per sample.

use kennel_recorder::{RecorderError, Recording, Sample};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Samples in flight between the loops: ~6 MB, several seconds of a 1 kHz plant.
const CHANNEL_SAMPLES: usize = 8192;
/// A chunk is closed at least this often, so a killed recorder loses at most this much of a
/// quiet run (a busy run fills chunks sooner).
const FLUSH_EVERY: Duration = Duration::from_millis(500);

pub struct WriterThread {
    pub sender: SyncSender<Sample>,
    handle: JoinHandle<Result<Recording, RecorderError>>,
}

impl WriterThread {
    pub fn spawn(recording: Recording) -> std::io::Result<Self> {
        let (sender, receiver) = sync_channel(CHANNEL_SAMPLES);
        let handle = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || write_loop(recording, receiver))?;
        Ok(Self { sender, handle })
    }

    /// Closes the channel, lets the writer write what is queued, and returns the recording.
    pub fn join(self) -> anyhow::Result<Recording> {
        drop(self.sender);
        match self.handle.join() {
            Ok(result) => Ok(result?),
            Err(_) => anyhow::bail!("the MCAP writer thread panicked"),
        }
    }
}

fn write_loop(
    mut recording: Recording,
    receiver: Receiver<Sample>,
) -> Result<Recording, RecorderError> {
    let mut last_flush = Instant::now();
    loop {
        match receiver.recv_timeout(FLUSH_EVERY) {
            Ok(sample) => recording.write(&sample)?,
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => return Ok(recording),
        }
        if last_flush.elapsed() >= FLUSH_EVERY {
            recording.flush()?;
            last_flush = Instant::now();
        }
    }
}
