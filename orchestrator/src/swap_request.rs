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

/// Reads a request (and removes it) as a swap due now.
pub fn take(path: &Path) -> Result<Swap> {
    let request: Request = request::take(path, request::SWAP)?;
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
    if !(shadow_s >= 0.0 && shadow_s.is_finite()) {
        bail!("--shadow-s {shadow_s}: must be >= 0");
    }
    let timeout =
        timeout.saturating_add(Duration::try_from_secs_f64(shadow_s).unwrap_or(Duration::MAX));
    let body = Request {
        node: node.into(),
        to: to.into(),
        shadow_s,
    };
    request::file_and_wait(run_id, request::SWAP, &body, timeout)
}
