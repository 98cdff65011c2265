//! iceoryx2 ping-pong: a `[u8]` slice service each way, plus an event service each way for the
//! event wait mode. Busy mode polls the subscriber; event mode blocks on the listener.

use super::{
    Measured, PONG_BYTES, PONG_TIMEOUT, Peer, STOP_SEQ, WARMUP, Wait, pong_for, read_pong,
    spawn_peer, stamp_ping,
};
use anyhow::{Result, anyhow, bail};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

type Node = iceoryx2::node::Node<ipc::Service>;

struct Ends {
    publisher: Publisher<ipc::Service, [u8], ()>,
    subscriber: Subscriber<ipc::Service, [u8], ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
}

fn ipc_err(what: &str) -> impl Fn(&dyn std::fmt::Debug) -> anyhow::Error + '_ {
    move |e| anyhow!("iceoryx2: {what}: {e:?}")
}

/// Opens the sending side on `tx`, the receiving side on `rx`.
fn open_ends(node: &Node, tx: &str, rx: &str, tx_len: usize) -> Result<Ends> {
    let service = |name: &str| -> Result<_> {
        let name: ServiceName = name.try_into().map_err(|e| ipc_err("service name")(&e))?;
        node.service_builder(&name)
            .publish_subscribe::<[u8]>()
            .subscriber_max_buffer_size(2)
            .open_or_create()
            .map_err(|e| ipc_err("opening the ping-pong service")(&e))
    };
    let event = |name: &str| -> Result<_> {
        let name: ServiceName = format!("{name}/event")
            .as_str()
            .try_into()
            .map_err(|e| ipc_err("service name")(&e))?;
        node.service_builder(&name)
            .event()
            .open_or_create()
            .map_err(|e| ipc_err("opening the event service")(&e))
    };
    let tx_service = service(tx)?;
    let rx_service = service(rx)?;
    let publisher = tx_service
        .publisher_builder()
        .initial_max_slice_len(tx_len)
        .create()
        .map_err(|e| ipc_err("publisher")(&e))?;
    let subscriber = rx_service
        .subscriber_builder()
        .create()
        .map_err(|e| ipc_err("subscriber")(&e))?;
    let notifier = event(tx)?
        .notifier_builder()
        .create()
        .map_err(|e| ipc_err("notifier")(&e))?;
    let listener = event(rx)?
        .listener_builder()
        .create()
        .map_err(|e| ipc_err("listener")(&e))?;
    Ok(Ends {
        publisher,
        subscriber,
        notifier,
        listener,
    })
}

impl Ends {
    fn send(&self, bytes: &[u8], wait: Wait) -> Result<()> {
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| ipc_err("loan")(&e))?;
        sample
            .write_from_slice(bytes)
            .send()
            .map_err(|e| ipc_err("send")(&e))?;
        if wait == Wait::Event {
            self.notifier.notify().map_err(|e| ipc_err("notify")(&e))?;
        }
        Ok(())
    }

    /// Calls `on_sample` with the next sample's bytes; `false` on timeout.
    fn receive(
        &self,
        wait: Wait,
        timeout: Duration,
        mut on_sample: impl FnMut(&[u8]),
    ) -> Result<bool> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(sample) = self
                .subscriber
                .receive()
                .map_err(|e| ipc_err("receive")(&e))?
            {
                on_sample(sample.payload());
                return Ok(true);
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(false);
            }
            match wait {
                Wait::Busy => std::hint::spin_loop(),
                Wait::Event => {
                    self.listener
                        .timed_wait(|_| {}, deadline - now)
                        .map_err(|e| ipc_err("wait")(&e))?;
                }
            }
        }
    }
}

pub(super) fn measure(
    run_id: &str,
    case: usize,
    size: usize,
    wait: Wait,
    duration: Duration,
    stop: &AtomicBool,
) -> Result<Measured> {
    let node = open_node(run_id)?;
    let (ping, pong) = service_names(case);
    let ends = open_ends(&node, &ping, &pong, size)?;
    // Dropped before the ends and the node: the peer is reaped on every path.
    let mut peer = spawn_peer("iceoryx2", wait, size, run_id, case)?;
    let result = drive(&ends, &mut peer, size, wait, duration, stop);
    let _ = ends.send(&stop_ping(size), wait);
    drop(peer);
    // The peer's iceoryx2 node, if a signal or the kill ended it, is dead: remove its files.
    kennel_runtime::remove_run_resources(run_id);
    result
}

/// The case's ping and pong service names: each case has its own within the run.
fn service_names(case: usize) -> (String, String) {
    (
        format!("latency/{case}/ping"),
        format!("latency/{case}/pong"),
    )
}

fn drive(
    ends: &Ends,
    peer: &mut Peer,
    size: usize,
    wait: Wait,
    duration: Duration,
    stop: &AtomicBool,
) -> Result<Measured> {
    // The peer is connected once its pong publisher and ping subscriber exist.
    let connect_deadline = Instant::now() + Duration::from_secs(10);
    let mut ping = vec![0xa5_u8; size];
    let mut measured = Measured::new();
    let mut seq = 0_u64;
    while seq == 0 {
        if stop.load(Ordering::Relaxed) {
            measured.interrupted = true;
            return Ok(measured);
        }
        stamp_ping(&mut ping, 0);
        ends.send(&ping, wait)?;
        if ends.receive(wait, Duration::from_millis(20), |_| {})? {
            seq = 1;
        } else if Instant::now() > connect_deadline {
            bail!("the latency peer did not answer within 10 s");
        } else {
            peer.check_alive()?;
        }
    }
    let mut until = None;
    loop {
        if stop.load(Ordering::Relaxed) {
            measured.interrupted = true;
            return Ok(measured);
        }
        if seq == WARMUP {
            until = Some(Instant::now() + duration);
        }
        if until.is_some_and(|u| Instant::now() >= u) {
            return Ok(measured);
        }
        stamp_ping(&mut ping, seq);
        ends.send(&ping, wait)?;
        await_pong(ends, wait, seq, &mut measured)?;
        seq += 1;
    }
}

/// Waits for ping `seq`'s pong until `PONG_TIMEOUT` after it was sent (a deadline, as for
/// the socket), recording it or its timeout in `measured`. Pongs of earlier pings that come
/// meanwhile are recorded as late ([`Measured::pong`]); the connect pings are not measured.
fn await_pong(ends: &Ends, wait: Wait, seq: u64, measured: &mut Measured) -> Result<()> {
    let deadline = Instant::now() + PONG_TIMEOUT;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let mut answered = false;
        let got = ends.receive(wait, left, |pong| {
            let (pong_seq, one_way) = read_pong(pong);
            answered = measured.pong(seq, pong_seq, one_way);
        })?;
        if answered {
            return Ok(());
        }
        if !got {
            measured.timed_out(seq);
            return Ok(());
        }
    }
}

fn stop_ping(size: usize) -> Vec<u8> {
    let mut ping = vec![0_u8; size];
    ping[..8].copy_from_slice(&STOP_SEQ.to_le_bytes());
    ping
}

fn open_node(run_id: &str) -> Result<Node> {
    kennel_runtime::open_iceoryx_node(run_id, "latency").map_err(Into::into)
}

pub(super) fn peer(run_id: &str, case: usize, wait: Wait) -> Result<()> {
    let node = open_node(run_id)?;
    let (ping, pong) = service_names(case);
    let ends = open_ends(&node, &pong, &ping, PONG_BYTES)?;
    let idle_limit = Duration::from_secs(5);
    loop {
        let mut stop = false;
        let mut pong = [0_u8; PONG_BYTES];
        let got = ends.receive(wait, idle_limit, |ping| {
            let received = kennel_runtime::monotonic_ns();
            stop = ping[..8] == STOP_SEQ.to_le_bytes();
            pong = pong_for(ping, received);
        })?;
        if !got || stop {
            return Ok(());
        }
        ends.send(&pong, wait)?;
    }
}
