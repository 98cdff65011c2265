//! `kennel latency`: one-way transport latency between two OS processes, iceoryx2 in two wait
//! modes beside a Unix-domain-socket baseline, at several payload sizes, in one run.
//!
//! Each case is a ping-pong: the measuring process writes a whole payload (its first bytes:
//! sequence and send time) and the peer process stamps the receive time on the shared
//! `CLOCK_MONOTONIC` and answers with a 24-byte pong. The latency is peer receive time minus
//! send time, so it is one-way and includes writing the payload (iceoryx2: into the loaned
//! shared-memory sample; UDS: the kernel copies).

mod closed_loop;
mod iox;
mod uds;

use crate::run_dir::{self, RunDir};
use anyhow::{Context, Result, bail};
use hdrhistogram::Histogram;
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A pong that does not come within this is counted as lost, and the next ping is sent; one
/// that comes later still is counted as late instead, its latency recorded.
pub(crate) const PONG_TIMEOUT: Duration = Duration::from_millis(200);
/// Round trips before measuring, to fault in pages and settle caches.
pub(crate) const WARMUP: u64 = 200;
/// Sequence number that tells the peer to exit.
pub(crate) const STOP_SEQ: u64 = u64::MAX;
/// Pong size: sequence, send time, peer receive time.
pub(crate) const PONG_BYTES: usize = 24;

#[derive(clap::Args, Debug)]
pub struct LatencyArgs {
    /// Transport test: measuring time per case, s (default 0.3). With --graph: the run's
    /// length (default: the graph's duration).
    #[arg(long)]
    duration: Option<f64>,
    /// Measure the closed loop of this graph in realtime instead of the transport.
    #[arg(long)]
    graph: Option<std::path::PathBuf>,
    /// Payload sizes in bytes (default: 64, the sensor sample, 4 KiB, 64 KiB, 1 MiB). Not
    /// with --graph, whose samples have their own sizes.
    #[arg(long, value_delimiter = ',', conflicts_with = "graph")]
    sizes: Option<Vec<usize>>,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    json: bool,
    /// With --graph: change one field of the graph, e.g. `controller.rate_hz=250`: the path
    /// as in the file, a node named by its name; repeatable, applied in order.
    #[arg(long = "set", value_name = "PATH=VALUE", requires = "graph")]
    set: Vec<crate::graph::Override>,
}

#[derive(clap::Args, Debug)]
pub struct PeerArgs {
    #[arg(long)]
    transport: String,
    #[arg(long, default_value = "event")]
    wait: String,
    #[arg(long)]
    size: usize,
    /// iceoryx2 run id, or the Unix socket path.
    #[arg(long)]
    endpoint: String,
    /// iceoryx2: the case's index, which names its services within the run.
    #[arg(long, default_value_t = 0)]
    case: usize,
}

/// Wait strategy on both sides of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Wait {
    Busy,
    Event,
}

impl Wait {
    fn name(self) -> &'static str {
        match self {
            Wait::Busy => "busy",
            Wait::Event => "event",
        }
    }
    fn parse(s: &str) -> Result<Self> {
        match s {
            "busy" => Ok(Wait::Busy),
            "event" => Ok(Wait::Event),
            other => bail!("unknown wait mode '{other}' (busy, event)"),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct CaseResult {
    /// Closed-loop test only: which hop of the loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hop: Option<&'static str>,
    pub transport: &'static str,
    pub wait: &'static str,
    pub payload_bytes: usize,
    pub samples: u64,
    pub lost: u64,
    /// Transport test only: pongs that came after `PONG_TIMEOUT` (in `samples` and the
    /// percentiles, not in `lost`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub late: Option<u64>,
    /// Closed-loop test only: pairs whose partner was not seen or came out of order (a
    /// sample whose origin names no sample the observer saw), left out of the percentiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unmatched: Option<u64>,
    pub p50_ns: u64,
    pub p90_ns: u64,
    pub p99_ns: u64,
    pub p999_ns: u64,
    pub max_ns: u64,
}

#[derive(Debug, Serialize)]
struct Report {
    results: Vec<CaseResult>,
    /// A signal stopped the measurement: `results` holds the cases finished before it.
    interrupted: bool,
}

/// Latencies of one case.
pub(crate) struct Measured {
    pub(crate) histogram: Histogram<u64>,
    pub(crate) lost: u64,
    pub(crate) late: u64,
    pub(crate) unmatched: u64,
    /// A signal ended the case before its duration.
    pub(crate) interrupted: bool,
}

impl Measured {
    pub(crate) fn new() -> Self {
        let histogram = Histogram::new_with_bounds(1, 10_000_000_000, 3)
            .unwrap_or_else(|_| unreachable!("static bounds are valid"));
        Self {
            histogram,
            lost: 0,
            late: 0,
            unmatched: 0,
            interrupted: false,
        }
    }

    /// A pong for ping `pong_seq` came while ping `awaited` is awaited; `true` when it is
    /// the answer. A pong of an earlier ping came after its timeout: it was counted as lost
    /// then, but carries both stamps, so its latency is recorded and it is counted as late.
    /// Before, such pongs were skipped and max / p99.9 silently stopped at the timeout.
    pub(crate) fn pong(&mut self, awaited: u64, pong_seq: u64, latency_ns: u64) -> bool {
        let measured = pong_seq >= WARMUP;
        if pong_seq == awaited {
            if measured {
                self.histogram.saturating_record(latency_ns.max(1));
            }
            return true;
        }
        if pong_seq < awaited && measured {
            self.histogram.saturating_record(latency_ns.max(1));
            self.late += 1;
            self.lost = self.lost.saturating_sub(1);
        }
        false
    }

    /// Ping `seq` was not answered within `PONG_TIMEOUT` (a warm-up ping is not measured).
    pub(crate) fn timed_out(&mut self, seq: u64) {
        if seq >= WARMUP {
            self.lost += 1;
        }
    }

    fn into_result(self, transport: &'static str, wait: Wait, payload_bytes: usize) -> CaseResult {
        let h = &self.histogram;
        CaseResult {
            hop: None,
            transport,
            wait: wait.name(),
            payload_bytes,
            samples: h.len(),
            lost: self.lost,
            late: Some(self.late),
            unmatched: None,
            p50_ns: h.value_at_quantile(0.5),
            p90_ns: h.value_at_quantile(0.9),
            p99_ns: h.value_at_quantile(0.99),
            p999_ns: h.value_at_quantile(0.999),
            max_ns: h.max(),
        }
    }
}

/// Writes `seq` and the send time into the first 16 bytes of a payload.
pub(crate) fn stamp_ping(payload: &mut [u8], seq: u64) {
    payload[..8].copy_from_slice(&seq.to_le_bytes());
    payload[8..16].copy_from_slice(&kennel_runtime::monotonic_ns().to_le_bytes());
}

/// The pong for a received ping: its sequence and send time, and the receive time now.
pub(crate) fn pong_for(ping: &[u8], received_ns: u64) -> [u8; PONG_BYTES] {
    let mut pong = [0_u8; PONG_BYTES];
    pong[..16].copy_from_slice(&ping[..16]);
    pong[16..24].copy_from_slice(&received_ns.to_le_bytes());
    pong
}

/// Decodes a pong: (sequence, one-way latency in ns).
pub(crate) fn read_pong(pong: &[u8]) -> (u64, u64) {
    let word = |i: usize| u64::from_le_bytes(pong[i..i + 8].try_into().unwrap_or([0; 8]));
    (word(0), word(16).saturating_sub(word(8)))
}

pub fn run(args: LatencyArgs) -> Result<()> {
    if let Some(graph) = &args.graph {
        return closed_loop::run(graph, &args.set, args.duration, args.json);
    }
    let per_case = args.duration.unwrap_or(0.3);
    if !(per_case > 0.0 && per_case <= 60.0) {
        bail!("--duration {per_case}: must be in (0, 60] seconds");
    }
    let sizes = checked_sizes(args.sizes.clone())?;
    let duration = Duration::from_secs_f64(per_case);
    // Ctrl-C / SIGTERM end the case under way; its peer and files are removed below.
    let interrupted = Arc::new(AtomicBool::new(false));
    for signal in crate::interrupt::SIGNALS {
        signal_hook::flag::register(signal, Arc::clone(&interrupted))
            .context("installing the signal handlers")?;
    }
    // The measurement is a run of its own: a kennel killed hard leaves its iceoryx2 files and
    // its socket in its run directory, which the next kennel's clean_stale_runs removes.
    for id in run_dir::clean_stale_runs() {
        errln!("kennel: cleaned resources left by crashed run {id}");
    }
    let run = RunDir::create(Some(&format!(
        "lat-{:x}-{:04x}",
        std::process::id(),
        (kennel_runtime::monotonic_ns() >> 10) & 0xffff
    )))?;
    let _files = RunFiles(run.id.clone());
    let mut cases = Vec::new();
    for &size in &sizes {
        for wait in [Wait::Busy, Wait::Event] {
            cases.push(("iceoryx2", wait, size));
        }
        cases.push(("uds", Wait::Event, size));
    }
    let mut results = Vec::new();
    let mut stopped_in = None;
    for (index, &(transport, wait, size)) in cases.iter().enumerate() {
        let name = format!("{transport} ({} wait, {size} B)", wait.name());
        let measured = match transport {
            "iceoryx2" => iox::measure(&run.id, index, size, wait, duration, &interrupted),
            _ => uds::measure(&run.path, size, duration, &interrupted),
        }
        .with_context(|| format!("latency case {name}"))?;
        if measured.interrupted || interrupted.load(Ordering::Relaxed) {
            stopped_in = Some(name);
            break;
        }
        results.push(answered(measured, &name, per_case)?.into_result(transport, wait, size));
    }
    let done = results.len();
    warn_thin_tails(&results);
    if args.json {
        let report = Report {
            results,
            interrupted: stopped_in.is_some(),
        };
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&results);
    }
    if let Some(case) = stopped_in {
        bail!(
            "interrupted by a signal during {case}: {done} of {} cases measured{}",
            cases.len(),
            if done > 0 { " (shown)" } else { "" }
        );
    }
    Ok(())
}

/// The payload sizes to measure: `--sizes` (each once, 16 B .. 64 MiB), or the default ones.
fn checked_sizes(given: Option<Vec<usize>>) -> Result<Vec<usize>> {
    let Some(sizes) = given else {
        return Ok(vec![
            64,
            size_of::<shared_types::SensorSample>(),
            4096,
            65536,
            1 << 20,
        ]);
    };
    for (i, size) in sizes.iter().enumerate() {
        if !(16..=64 << 20).contains(size) {
            bail!("--sizes: {size} bytes is outside 16 B .. 64 MiB");
        }
        if sizes[..i].contains(size) {
            bail!("--sizes: {size} is given twice");
        }
    }
    Ok(sizes)
}

/// Removes a run's iceoryx2 files when dropped: every case's peer is reaped by then.
struct RunFiles(String);

impl Drop for RunFiles {
    fn drop(&mut self) {
        kennel_runtime::remove_run_resources(&self.0);
        kennel_runtime::remove_persistent_segment(&self.0);
    }
}

/// A case in which no ping was answered has no latency to report: an error, not a row of zeros.
/// Every measured ping is answered (in the histogram) or lost, so a case with neither sent
/// none: pings are not paced but each sent on the previous one's pong, so no `--duration` is
/// sure to fit one, and a too short one is said after the fact.
fn answered(measured: Measured, case: &str, duration_s: f64) -> Result<Measured> {
    if measured.histogram.is_empty() && measured.lost == 0 {
        bail!(
            "{case}: no ping was sent in --duration {duration_s} s (it ended before the first \
             measured ping); give a longer --duration"
        );
    }
    if measured.histogram.is_empty() {
        bail!(
            "{case}: none of the measured pings was answered within {} ms ({} lost)",
            PONG_TIMEOUT.as_millis(),
            measured.lost
        );
    }
    Ok(measured)
}

/// Below this many samples a case's p99.9 has no sample beyond it: it is the largest one.
const SAMPLES_FOR_P999: u64 = 1000;

/// Says on stderr which cases' tails rest on too few samples to be measured values.
pub(crate) fn warn_thin_tails(results: &[CaseResult]) {
    for r in results.iter().filter(|r| r.samples < SAMPLES_FOR_P999) {
        errln!(
            "kennel: {} ({} wait, {} B): {} samples, so its p99.9 is its largest sample, not a \
             percentile (a longer --duration gives {SAMPLES_FOR_P999} or more)",
            r.hop.unwrap_or(r.transport),
            r.wait,
            r.payload_bytes,
            r.samples
        );
    }
}

fn print_table(results: &[CaseResult]) {
    outln!(
        "{:<22} {:<9} {:<6} {:>9} {:>8} {:>5} {:>5} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "hop",
        "transport",
        "wait",
        "bytes",
        "samples",
        "lost",
        "late",
        "unmatched",
        "p50 us",
        "p90 us",
        "p99 us",
        "p99.9 us",
        "max us"
    );
    for r in results {
        let us = |ns: u64| ns as f64 / 1e3;
        let count = |n: Option<u64>| n.map_or_else(|| "-".to_string(), |n| n.to_string());
        outln!(
            "{:<22} {:<9} {:<6} {:>9} {:>8} {:>5} {:>5} {:>9} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.1}",
            r.hop.unwrap_or("-"),
            r.transport,
            r.wait,
            r.payload_bytes,
            r.samples,
            r.lost,
            count(r.late),
            count(r.unmatched),
            us(r.p50_ns),
            us(r.p90_ns),
            us(r.p99_ns),
            us(r.p999_ns),
            us(r.max_ns)
        );
    }
}

pub fn peer(args: PeerArgs) -> Result<()> {
    match args.transport.as_str() {
        "iceoryx2" => iox::peer(&args.endpoint, args.case, Wait::parse(&args.wait)?),
        "uds" => uds::peer(&args.endpoint, args.size),
        other => bail!("unknown transport '{other}'"),
    }
}

/// The peer process of a case: reaped when dropped, on every path. It is given a moment to
/// exit on the stop ping, then killed (an error or a signal may have left it waiting).
pub(crate) struct Peer(std::process::Child);

impl Peer {
    /// `Err` when the peer has exited: it will answer nothing.
    pub(crate) fn check_alive(&mut self) -> Result<()> {
        match self.0.try_wait().context("checking on the latency peer")? {
            Some(status) => bail!("the latency peer exited ({status}) before it connected"),
            None => Ok(()),
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        for _ in 0..50 {
            if matches!(self.0.try_wait(), Ok(Some(_)) | Err(_)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `kennel latency-peer` for one case.
pub(crate) fn spawn_peer(
    transport: &str,
    wait: Wait,
    size: usize,
    endpoint: &str,
    case: usize,
) -> Result<Peer> {
    let exe = std::env::current_exe().context("finding this kennel's executable")?;
    let child = std::process::Command::new(&exe)
        .args([
            "latency-peer",
            "--transport",
            transport,
            "--wait",
            wait.name(),
        ])
        .args(["--size", &size.to_string(), "--endpoint", endpoint])
        .args(["--case", &case.to_string()])
        .stdin(std::process::Stdio::null())
        .spawn()
        .with_context(|| format!("starting the latency peer {} latency-peer", exe.display()))?;
    Ok(Peer(child))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pong after its timeout was counted lost; when it comes it is late, with its latency.
    #[test]
    fn a_late_pong_is_recorded_and_counted_late_not_lost() {
        let mut m = Measured::new();
        let (a, b) = (WARMUP, WARMUP + 1);
        m.timed_out(a);
        assert_eq!((m.lost, m.late), (1, 0));
        assert!(!m.pong(b, a, 300_000_000), "not the awaited pong");
        assert!(m.pong(b, b, 1_000));
        assert_eq!((m.lost, m.late, m.histogram.len()), (0, 1, 2));
        assert!(m.histogram.max() >= 299_000_000, "{}", m.histogram.max());
        // Warm-up pings are not measured, answered late or not at all.
        m.timed_out(WARMUP - 1);
        assert!(!m.pong(b + 1, WARMUP - 2, 5));
        assert_eq!((m.lost, m.late, m.histogram.len()), (0, 1, 2));
    }

    /// A case whose --duration ended before its first measured ping says so; one whose pings
    /// were all lost says that. Before, both said none was answered ("0 lost").
    #[test]
    fn a_case_without_a_ping_sent_is_told_from_one_without_an_answer() {
        let e = answered(Measured::new(), "uds (event wait, 64 B)", 1e-9)
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains("uds (event wait, 64 B): no ping was sent in --duration 0.000000001 s"),
            "{e}"
        );
        let mut lost = Measured::new();
        lost.timed_out(WARMUP);
        let e = answered(lost, "uds", 1.0)
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("none of the measured pings was answered"), "{e}");
        let mut one = Measured::new();
        assert!(one.pong(WARMUP, WARMUP, 1_000));
        assert!(answered(one, "uds", 1.0).is_ok());
    }

    #[test]
    fn a_size_is_measured_once() {
        assert_eq!(
            checked_sizes(Some(vec![64, 4096])).expect("valid"),
            [64, 4096]
        );
        let twice = checked_sizes(Some(vec![64, 4096, 64])).expect_err("refused");
        assert_eq!(twice.to_string(), "--sizes: 64 is given twice");
        let small = checked_sizes(Some(vec![8])).expect_err("refused");
        assert!(small.to_string().contains("outside 16 B"), "{small}");
        assert_eq!(checked_sizes(None).expect("the defaults").len(), 5);
    }
}
