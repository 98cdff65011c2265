//! `kennel swap`: asks the kennel that runs a graph to swap a controller ([`crate::request`]).

use crate::graph::Swap;
use crate::request;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Duration;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    node: String,
    to: String,
    shadow_s: f64,
}

/// The longest shadow a swap may have. A shadow only needs to outlast the new controller's
/// settling (tenths of a second); beyond this a value is a typo, and one past what `Duration`
/// holds would end the run on a panic.
pub const MAX_SHADOW_S: f64 = 600.0;

/// Why `shadow_s` is not a shadow a swap can have, if it is not.
pub fn check_shadow(shadow_s: f64) -> Result<()> {
    if !(0.0..=MAX_SHADOW_S).contains(&shadow_s) {
        bail!("--shadow-s {shadow_s:?}: must be >= 0 and at most {MAX_SHADOW_S} s (10 minutes)");
    }
    Ok(())
}

/// Reads a request (and removes it) as a swap due now. A request is checked as the command
/// checks it: the file may have been written by something else.
pub fn take(path: &Path) -> Result<Swap> {
    let request: Request = request::take(path, request::SWAP)?;
    check_shadow(request.shadow_s)?;
    Ok(Swap {
        node: request.node,
        to: request.to,
        at_s: 0.0,
        shadow_s: request.shadow_s,
    })
}

/// The `kennel swap` command: files the request and waits for the outcome, which comes
/// after the shadow: `timeout` beyond it.
pub fn request(run_id: &str, node: &str, to: &str, shadow_s: f64, timeout: Duration) -> Result<()> {
    check_shadow(shadow_s)?;
    let timeout = timeout.saturating_add(Duration::from_secs_f64(shadow_s));
    let body = Request {
        node: node.into(),
        to: to.into(),
        shadow_s,
    };
    request::file_and_wait(run_id, request::SWAP, &body, timeout)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A huge shadow is refused before anything is filed (it panicked the waiting command and
    /// then the run); the bound is in the message.
    #[test]
    fn an_unreasonable_shadow_is_refused_before_filing() {
        for shadow_s in [1e300, 601.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = request("no-such-run", "controller", "zmp", shadow_s, Duration::ZERO)
                .expect_err("refused");
            let e = format!("{e:#}");
            assert!(
                e.contains("--shadow-s") && e.contains("at most 600 s"),
                "{e}"
            );
        }
        assert!(check_shadow(600.0).is_ok() && check_shadow(0.0).is_ok());
    }

    /// A request file with a shadow the command would refuse is refused when it is read.
    #[test]
    fn a_filed_request_with_an_unreasonable_shadow_is_refused_when_read() {
        let dir = std::env::temp_dir().join(format!("kennel-swap-take-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("swap-request-1.toml");
        std::fs::write(
            &path,
            "node = \"controller\"\nto = \"zmp\"\nshadow_s = 1e300\n",
        )
        .unwrap();
        let e = format!("{:#}", take(&path).expect_err("refused"));
        assert!(e.contains("at most 600 s"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
