//! A signal that comes before a run's supervisor is set up. The supervisor registers its own
//! flag once its resources exist; until then SIGINT's default action killed kennel with the
//! summary file, the run's directory and its first iceoryx2 files left behind. `kennel run`
//! catches signals from its first step, and the supervisor takes one caught early as its own.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static EARLY: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The signals that end a run (and `reproduce`, `latency`) in order: SIGINT, SIGTERM, and
/// SIGHUP (its terminal closed).
pub const SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// From now on a signal is caught (once: a second call registers nothing).
pub fn catch_early() -> std::io::Result<()> {
    if EARLY.get().is_some() {
        return Ok(());
    }
    let flag = Arc::new(AtomicBool::new(false));
    for signal in SIGNALS {
        signal_hook::flag::register(signal, Arc::clone(&flag))?;
    }
    let _ = EARLY.set(flag);
    Ok(())
}

/// Whether a signal was caught since [`catch_early`].
pub fn caught_early() -> bool {
    EARLY.get().is_some_and(|flag| flag.load(Ordering::Relaxed))
}
