//! The Unix-domain-socket baseline: blocking stream reads on both sides.

use super::{
    Measured, PONG_BYTES, PONG_TIMEOUT, Peer, STOP_SEQ, WARMUP, Wait, pong_for, read_pong,
    spawn_peer, stamp_ping,
};
use anyhow::{Context, Result, bail};
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One case in `dir`, the run's directory: only its owner may enter it (0700), so only this
/// user can connect to the socket (a filesystem socket, not an abstract one, which any local
/// user could reach), and a kennel killed hard leaves it for the next one's stale-run cleanup.
pub(super) fn measure(
    dir: &Path,
    size: usize,
    duration: Duration,
    stop: &AtomicBool,
) -> Result<Measured> {
    let path = dir.join("uds.sock");
    let _ = std::fs::remove_file(&path);
    let listener =
        UnixListener::bind(&path).with_context(|| format!("binding {}", path.display()))?;
    let _socket = RemoveOnDrop(&path);
    let mut peer = spawn_peer("uds", Wait::Event, size, &path.to_string_lossy(), 0)?;
    let Some(mut stream) = accept(&listener, &mut peer, stop)? else {
        let mut measured = Measured::new();
        measured.interrupted = true;
        return Ok(measured);
    };
    stream.set_read_timeout(Some(PONG_TIMEOUT))?;
    let mut ping = vec![0xa5_u8; size];
    let mut pongs = PongReader::default();
    let mut measured = Measured::new();
    let mut seq = 0_u64;
    let mut until = None;
    loop {
        if stop.load(Ordering::Relaxed) {
            measured.interrupted = true;
            break;
        }
        if seq == WARMUP {
            until = Some(Instant::now() + duration);
        }
        if until.is_some_and(|u| Instant::now() >= u) {
            break;
        }
        stamp_ping(&mut ping, seq);
        stream.write_all(&ping).context("writing a ping")?;
        match pongs
            .await_pong(&mut stream, seq)
            .context("reading a pong")?
        {
            Some(latency) if seq >= WARMUP => {
                measured.histogram.saturating_record(latency.max(1));
            }
            None if seq >= WARMUP => measured.lost += 1,
            Some(_) => {}
            None => bail!("the peer did not answer warm-up ping {seq} within {PONG_TIMEOUT:?}"),
        }
        seq += 1;
    }
    ping[..8].copy_from_slice(&STOP_SEQ.to_le_bytes());
    let _ = stream.write_all(&ping);
    Ok(measured)
}

/// The peer's connection; `None` when a signal came first. Polled, so a peer that died
/// before connecting is an error, not a hang.
fn accept(
    listener: &UnixListener,
    peer: &mut Peer,
    stop: &AtomicBool,
) -> Result<Option<UnixStream>> {
    listener
        .set_nonblocking(true)
        .context("making the socket's accept non-blocking")?;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match listener.accept() {
            Ok((stream, _)) => {
                stream
                    .set_nonblocking(false)
                    .context("making the stream blocking")?;
                return Ok(Some(stream));
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e).context("accepting the latency peer"),
        }
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        peer.check_alive()?;
        if Instant::now() > deadline {
            bail!("the latency peer did not connect within 10 s");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

struct RemoveOnDrop<'a>(&'a Path);

impl Drop for RemoveOnDrop<'_> {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.0);
    }
}

/// Reads the stream's fixed-size pongs. A pong cut off by the read timeout keeps its bytes
/// here, so the next read goes on where it stopped and the stream stays framed; reading
/// whole pongs afresh after a timeout would take the late one's tail as the next pong's head.
#[derive(Default)]
struct PongReader {
    frame: [u8; PONG_BYTES],
    filled: usize,
}

impl PongReader {
    /// The one-way latency of ping `seq`, or `None` if no byte came for the stream's read
    /// timeout. Pongs of earlier pings (answers that came after their timeout) are skipped.
    fn await_pong(&mut self, stream: &mut impl Read, seq: u64) -> std::io::Result<Option<u64>> {
        loop {
            match stream.read(&mut self.frame[self.filled..]) {
                Ok(0) => return Err(ErrorKind::UnexpectedEof.into()),
                Ok(n) => self.filled += n,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Ok(None);
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
            if self.filled == PONG_BYTES {
                self.filled = 0;
                let (pong_seq, latency) = read_pong(&self.frame);
                if pong_seq == seq {
                    return Ok(Some(latency));
                }
            }
        }
    }
}

pub(super) fn peer(path: &str, size: usize) -> Result<()> {
    let mut stream = UnixStream::connect(path).with_context(|| format!("connecting to {path}"))?;
    stream.set_read_timeout(Some(Duration::from_secs(5)))?;
    let mut ping = vec![0_u8; size];
    loop {
        stream.read_exact(&mut ping)?;
        let received = kennel_runtime::monotonic_ns();
        if ping[..8] == STOP_SEQ.to_le_bytes() {
            return Ok(());
        }
        stream.write_all(&pong_for(&ping, received))?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pong(seq: u64, sent_ns: u64, received_ns: u64) -> [u8; PONG_BYTES] {
        let mut ping = [0_u8; 16];
        ping[..8].copy_from_slice(&seq.to_le_bytes());
        ping[8..].copy_from_slice(&sent_ns.to_le_bytes());
        pong_for(&ping, received_ns)
    }

    #[test]
    fn a_pong_cut_by_the_timeout_is_skipped_and_the_next_one_is_read_whole() {
        let (mut peer, mut measurer) = UnixStream::pair().expect("socket pair");
        measurer
            .set_read_timeout(Some(Duration::from_millis(20)))
            .expect("read timeout");
        let mut pongs = PongReader::default();

        let late = pong(3, 1_000, 1_500);
        peer.write_all(&late[..10]).expect("write");
        assert_eq!(pongs.await_pong(&mut measurer, 3).expect("read"), None);

        peer.write_all(&late[10..]).expect("write");
        peer.write_all(&pong(4, 2_000, 2_700)).expect("write");
        assert_eq!(pongs.await_pong(&mut measurer, 4).expect("read"), Some(700));
        assert_eq!(pongs.await_pong(&mut measurer, 5).expect("read"), None);
    }

    #[test]
    fn a_closed_peer_is_an_error_not_a_lost_pong() {
        let (peer, mut measurer) = UnixStream::pair().expect("socket pair");
        drop(peer);
        let err = PongReader::default().await_pong(&mut measurer, 0);
        assert_eq!(err.map_err(|e| e.kind()), Err(ErrorKind::UnexpectedEof));
    }
}
