//! The Unix-domain-socket baseline: blocking stream reads on both sides.

use super::{
    Measured, PONG_BYTES, PONG_TIMEOUT, STOP_SEQ, WARMUP, Wait, pong_for, read_pong, spawn_peer,
    stamp_ping,
};
use anyhow::{Context, Result, bail};
use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

pub(super) fn measure(size: usize, duration: Duration) -> Result<Measured> {
    let dir = PrivateDir::create(
        std::env::temp_dir().join(format!("kennel-latency-{}", std::process::id())),
    )?;
    let path = dir.0.join("uds.sock");
    let _ = std::fs::remove_file(&path);
    let listener =
        UnixListener::bind(&path).with_context(|| format!("binding {}", path.display()))?;
    let mut child = spawn_peer("uds", Wait::Event, size, &path.to_string_lossy())?;
    let result = (|| -> Result<Measured> {
        let (mut stream, _) = listener.accept()?;
        stream.set_read_timeout(Some(PONG_TIMEOUT))?;
        let mut ping = vec![0xa5_u8; size];
        let mut pongs = PongReader::default();
        let mut measured = Measured::new();
        let mut seq = 0_u64;
        let mut until = None;
        loop {
            if seq == WARMUP {
                until = Some(Instant::now() + duration);
            }
            if until.is_some_and(|u| Instant::now() >= u) {
                break;
            }
            stamp_ping(&mut ping, seq);
            stream.write_all(&ping)?;
            match pongs.await_pong(&mut stream, seq)? {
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
    })();
    let _ = child.wait();
    result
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

/// The socket's directory: only its owner may enter it, so only this user can connect to the
/// socket (a filesystem socket, not an abstract one, which any local user could reach).
/// Removed with the socket when dropped.
struct PrivateDir(PathBuf);

impl PrivateDir {
    fn create(path: PathBuf) -> Result<Self> {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        match std::fs::DirBuilder::new().mode(0o700).create(&path) {
            Ok(()) => {}
            // Left by an earlier process with our pid: reused only if it is this user's own.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let meta = std::fs::symlink_metadata(&path)
                    .with_context(|| format!("inspecting {}", path.display()))?;
                // SAFETY: geteuid(2) cannot fail.
                if !meta.is_dir() || meta.uid() != unsafe { libc::geteuid() } {
                    bail!(
                        "{} exists and is not a directory of this user's",
                        path.display()
                    );
                }
                std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o700))
                    .with_context(|| format!("restricting {}", path.display()))?;
            }
            Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
        }
        Ok(Self(path))
    }
}

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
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
