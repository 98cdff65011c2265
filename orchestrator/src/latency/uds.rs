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
        pongs
            .await_pong(&mut stream, seq, &mut measured)
            .context("reading a pong")?;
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

/// Reads the stream's fixed-size pongs. A pong cut off by the timeout keeps its bytes here,
/// so the next read goes on where it stopped and the stream stays framed; reading whole
/// pongs afresh after a timeout would take the late one's tail as the next pong's head.
#[derive(Default)]
struct PongReader {
    frame: [u8; PONG_BYTES],
    filled: usize,
}

impl PongReader {
    /// Waits for ping `seq`'s pong until `PONG_TIMEOUT` after it was sent, recording it or its
    /// timeout in `measured`; earlier pings' pongs that come meanwhile are late
    /// ([`Measured::pong`]). A deadline, as for iceoryx2: a timeout per read() let a trickle
    /// of bytes or late pongs stretch the wait.
    fn await_pong(
        &mut self,
        stream: &mut UnixStream,
        seq: u64,
        measured: &mut Measured,
    ) -> std::io::Result<()> {
        let deadline = Instant::now() + PONG_TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                measured.timed_out(seq);
                return Ok(());
            }
            stream.set_read_timeout(Some(left))?;
            match stream.read(&mut self.frame[self.filled..]) {
                Ok(0) => return Err(ErrorKind::UnexpectedEof.into()),
                Ok(n) => self.filled += n,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    measured.timed_out(seq);
                    return Ok(());
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
            if self.filled == PONG_BYTES {
                self.filled = 0;
                let (pong_seq, latency) = read_pong(&self.frame);
                if measured.pong(seq, pong_seq, latency) {
                    return Ok(());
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

    /// A pong cut off by the timeout keeps the stream framed; when it comes whole it is
    /// late, its latency recorded, and the next ping's pong is read whole after it.
    #[test]
    fn a_pong_cut_by_the_timeout_is_late_and_the_next_one_is_read_whole() {
        let (mut peer, mut measurer) = UnixStream::pair().expect("socket pair");
        let mut pongs = PongReader::default();
        let mut m = Measured::new();
        let (a, b) = (WARMUP + 3, WARMUP + 4);

        let late = pong(a, 1_000, 1_500);
        peer.write_all(&late[..10]).expect("write");
        pongs.await_pong(&mut measurer, a, &mut m).expect("read");
        assert_eq!((m.lost, m.late, m.histogram.len()), (1, 0, 0));

        peer.write_all(&late[10..]).expect("write");
        peer.write_all(&pong(b, 2_000, 2_700)).expect("write");
        pongs.await_pong(&mut measurer, b, &mut m).expect("read");
        assert_eq!((m.lost, m.late, m.histogram.len()), (0, 1, 2));
        assert_eq!((m.histogram.min(), m.histogram.max()), (500, 700));
        pongs
            .await_pong(&mut measurer, b + 1, &mut m)
            .expect("read");
        assert_eq!((m.lost, m.late), (1, 1));
    }

    #[test]
    fn a_closed_peer_is_an_error_not_a_lost_pong() {
        let (peer, mut measurer) = UnixStream::pair().expect("socket pair");
        drop(peer);
        let err = PongReader::default().await_pong(&mut measurer, 0, &mut Measured::new());
        assert_eq!(
            err.map_err(|e| e.kind()).err(),
            Some(ErrorKind::UnexpectedEof)
        );
    }
}
