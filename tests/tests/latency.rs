//! `kennel latency --json` runs and reports every case with the documented fields.

use kennel_tests::{kennel, text};

#[test]
fn transport_latency_json_has_every_case() {
    let out = kennel(&[
        "latency",
        "--json",
        "--duration",
        "0.05",
        "--sizes",
        "64,1048576",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is one JSON document");
    let results = report["results"].as_array().expect("results array");
    assert_eq!(
        results.len(),
        6,
        "2 sizes x (iceoryx2 busy, iceoryx2 event, uds)"
    );
    for (transport, wait) in [
        ("iceoryx2", "busy"),
        ("iceoryx2", "event"),
        ("uds", "event"),
    ] {
        for size in [64, 1 << 20] {
            let case = results
                .iter()
                .find(|r| {
                    r["transport"] == transport && r["wait"] == wait && r["payload_bytes"] == size
                })
                .unwrap_or_else(|| panic!("missing case {transport}/{wait}/{size}"));
            let samples = case["samples"].as_u64().expect("samples");
            assert!(samples > 0, "{case}");
            let p = |k: &str| {
                case[k]
                    .as_u64()
                    .unwrap_or_else(|| panic!("{k} missing in {case}"))
            };
            assert!(p("p50_ns") > 0 && p("p50_ns") <= p("p90_ns") && p("p90_ns") <= p("p99_ns"));
            assert!(p("p99_ns") <= p("p999_ns") && p("p999_ns") <= p("max_ns"));
            assert!(case["lost"].as_u64().is_some());
        }
    }
}

/// A plant and a standing controller, written to the scratch folder as `g.toml`.
fn stand_graph(
    scratch: &kennel_tests::Scratch,
    clock: &str,
    duration_s: f64,
) -> std::path::PathBuf {
    scratch.write(
        "g.toml",
        &format!(
            "clock = \"{clock}\"\nduration_s = {duration_s:?}\n\
             [[node]]\nname = \"plant\"\nkind = \"sim_plant\"\nrate_hz = 1000.0\n\
             [[node]]\nname = \"controller\"\nkind = \"controller\"\nrate_hz = 500.0\n\
             [node.params]\nvariant = \"stand\"\n"
        ),
    )
}

#[test]
fn closed_loop_latency_json_has_every_hop() {
    let scratch = kennel_tests::Scratch::new("closed-loop");
    let graph = stand_graph(&scratch, "lockstep", 5.0);
    // The graph says lockstep: the test runs it in realtime regardless.
    let out = kennel(&[
        "latency",
        "--graph",
        graph.to_str().expect("utf-8"),
        "--duration",
        "0.5",
        "--json",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    let results = report["results"].as_array().expect("results");
    for hop in ["plant->controller", "controller->plant", "end-to-end"] {
        let r = results
            .iter()
            .find(|r| r["hop"] == hop)
            .unwrap_or_else(|| panic!("no {hop} in {report}"));
        assert!(r["samples"].as_u64().expect("samples") > 100, "{r}");
        let p = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k} in {r}"));
        assert!(
            p("p50_ns") > 0 && p("p50_ns") <= p("p90_ns") && p("p99_ns") <= p("max_ns"),
            "{r}"
        );
        assert_eq!(r["transport"], "iceoryx2");
        // Realtime nodes sleep to their schedule; the graph's lockstep wait mode is not theirs.
        assert_eq!(r["wait"], "paced", "{r}");
    }
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        log.contains("is a lockstep graph; the latency test runs it in realtime"),
        "{log}"
    );
    // 0.5 s at 500 Hz: too few commands for a p99.9, and the run says so.
    assert!(
        log.contains("end-to-end (paced wait")
            && log.contains("so its p99.9 is its largest sample"),
        "{log}"
    );
    let sizes = kennel(&[
        "latency",
        "--graph",
        graph.to_str().expect("utf-8"),
        "--sizes",
        "64",
    ]);
    assert!(
        !sizes.status.success(),
        "--sizes with --graph ran: {}",
        text(&sizes)
    );
    assert!(text(&sizes).contains("--sizes"), "{}", text(&sizes));
    // The end of the loop cannot come before its parts.
    let p50 = |hop: &str| {
        results
            .iter()
            .find(|r| r["hop"] == hop)
            .and_then(|r| r["p50_ns"].as_u64())
            .expect("p50")
    };
    assert!(p50("end-to-end") >= p50("controller->plant"));
    let nodes = report["nodes"].as_array().expect("nodes");
    assert_eq!(nodes.len(), 2);
    assert!(
        nodes
            .iter()
            .all(|n| n["deadline_misses"].as_u64().is_some())
    );
}

/// Ctrl-C during a graph's latency run stops the graph in order: the report of the run until
/// the stop is still printed, says it was interrupted, and the command exits non-zero with no
/// node process and no shared memory left.
#[test]
fn ctrl_c_stops_a_graph_latency_run_and_reports_it_interrupted() {
    let scratch = kennel_tests::Scratch::new("closed-loop-ctrl-c");
    let graph = stand_graph(&scratch, "realtime", 30.0);
    let child = std::process::Command::new(kennel_tests::binary("kennel"))
        .args([
            "latency",
            "--graph",
            graph.to_str().expect("utf-8"),
            "--json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("kennel latency starts");
    let pid = child.id();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let run_id = loop {
        if let Some(run) = kennel_tests::run_of(pid)
            && kennel_tests::node_pid(&run, "controller").is_some()
        {
            break run;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the graph did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    // Time for the nodes to report ready and step; not a measurement.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    kennel_tests::send_signal(pid, libc::SIGINT).expect("kennel is running");
    let out = child.wait_with_output().expect("kennel latency ends");
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("interrupted by a signal"),
        "{}",
        text(&out)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(report["interrupted"], true, "{report}");
    let results = report["results"].as_array().expect("results");
    let end_to_end = results
        .iter()
        .find(|r| r["hop"] == "end-to-end")
        .unwrap_or_else(|| panic!("no end-to-end in {report}"));
    assert!(
        end_to_end["samples"].as_u64().expect("samples") > 0,
        "{end_to_end}"
    );
    for node in ["plant", "controller"] {
        assert_eq!(
            kennel_tests::node_pid(&run_id, node),
            None,
            "{node} is left"
        );
    }
    assert_eq!(
        kennel_tests::leftover_ipc_files(&run_id),
        Vec::<std::path::PathBuf>::new()
    );
}

/// A plant sample's origin wall time is when the plant published its sensor sample (the
/// measurement exists then), not its step's start: the plant's physics is not charged to
/// plant->estimator. Its ground truth of the tick names the same instant.
#[test]
fn the_plants_origin_wall_time_is_its_sensor_samples_publish_time() {
    use kennel_recorder::playback::Playback;
    use shared_types::topics;
    let scratch = kennel_tests::Scratch::new("origin-wall");
    let graph = stand_graph(&scratch, "realtime", 0.3);
    let recording = scratch.0.join("run.mcap");
    kennel_tests::run_recorded(&graph, &recording);
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    let sensors = playback.decode(topics::SENSOR).expect("sensor samples");
    let truth = playback.decode(topics::GROUND_TRUTH).expect("ground truth");
    assert!(sensors.len() > 100, "{} sensor samples", sensors.len());
    let published: std::collections::HashMap<u64, u64> = sensors
        .iter()
        .map(|s| (s.header.origin_seq, s.header.publish_wall_ns))
        .collect();
    for s in &sensors {
        assert_eq!(
            s.header.origin_wall_ns, s.header.publish_wall_ns,
            "sensor sample {}",
            s.header.seq
        );
    }
    for t in &truth {
        assert_eq!(
            Some(&t.header.origin_wall_ns),
            published.get(&t.header.origin_seq),
            "ground truth {}",
            t.header.seq
        );
    }
}

/// Ctrl-C during the transport test stops it: the peer is killed and reaped, the run's
/// iceoryx2 files and its socket directory are removed, and the interruption is reported with
/// a non-zero exit.
#[test]
fn ctrl_c_stops_the_transport_test_and_leaves_no_peer_and_no_files() {
    let mut child = kennel_tests::spawn_kennel(&["latency", "--duration", "20", "--sizes", "64"]);
    let pid = child.id();
    let marker = format!("lat-{pid:x}-");
    let runs = std::env::temp_dir().join("kennel-runs");
    // The measurement is under way once its peer runs; its run directory names the run.
    let mut run_id = None;
    for _ in 0..1000 {
        if !kennel_tests::processes_with(&marker).is_empty() {
            run_id = std::fs::read_dir(&runs).ok().and_then(|entries| {
                entries
                    .flatten()
                    .filter_map(|e| e.file_name().into_string().ok())
                    .find(|name| name.starts_with(&marker))
            });
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let run_id = run_id.expect("the latency peer and its run directory appear");
    kennel_tests::send_signal(pid, libc::SIGINT).expect("kennel is running");
    // A hang guard, not a timing assertion: the case would have gone on for 20 s.
    let mut status = None;
    for _ in 0..1500 {
        status = child.try_wait().expect("wait");
        if status.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    if status.is_none() {
        let _ = child.kill();
    }
    let out = child.wait_with_output().expect("output");
    assert!(
        status.is_some(),
        "kennel latency ignored SIGINT: {}",
        text(&out)
    );
    assert!(!out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("interrupted"), "{}", text(&out));
    assert_eq!(kennel_tests::processes_with(&marker), Vec::<u32>::new());
    assert_eq!(
        kennel_tests::leftover_ipc_files(&run_id),
        Vec::<std::path::PathBuf>::new()
    );
    assert!(!runs.join(&run_id).exists(), "{run_id}'s directory is left");
}
