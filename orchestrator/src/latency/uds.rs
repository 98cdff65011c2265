//! The Unix-domain-socket baseline: blocking stream reads on both sides.

use super::{
    Measured, PONG_BYTES, PONG_TIMEOUT, STOP_SEQ, WARMUP, Wait, pong_for, read_pong, spawn_peer,
    stamp_ping,
};
use anyhow::{Context, Result, bail};
use std::io::{Read, Write};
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
        let mut pong = [0_u8; PONG_BYTES];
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
            match stream.read_exact(&mut pong) {
                Ok(()) => {
                    let (_, latency) = read_pong(&pong);
                    if seq >= WARMUP {
                        measured.histogram.saturating_record(latency.max(1));
                    }
                }
                Err(_) if seq >= WARMUP => measured.lost += 1,
                Err(e) => return Err(e.into()),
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
