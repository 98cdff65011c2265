//! Replay of the estimator and the controller from a recorded lockstep run is bit-identical.

use kennel_tests::{
    Scratch, kennel, kennel_in, read_summary, send_signal, spawn_kennel, stack_graph, text,
    workspace_root,
};
use std::time::Duration;

#[test]
fn replaying_the_estimator_and_the_controller_reproduces_their_outputs() {
    let scratch = Scratch::new("replay");
    let recording = scratch.0.join("run.mcap");
    let rec = recording.to_str().expect("utf-8");
    // The default graph: plant, estimator, vmc controller.
    let out = kennel(&["run", "--duration", "3", "--record", rec]);
    assert!(out.status.success(), "{}", text(&out));
    for (node, topics) in [
        ("estimator", vec!["estimate: 3000 samples"]),
        (
            "controller",
            vec![
                "joint_command: 1500 samples",
                "controller_diagnostics: 1500 samples",
            ],
        ),
    ] {
        let out = kennel(&["replay", rec, "--node", node]);
        let log = text(&out);
        assert!(out.status.success(), "{node}: {log}");
        assert!(!log.contains("stopped at"), "a whole run: {log}");
        for t in topics {
            assert!(
                log.contains(&format!("{t}, bit-identical")),
                "{node}: {log}"
            );
        }
    }
    let out = kennel(&["replay", rec, "--node", "plant"]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("replay supports kinds estimator and controller"),
        "{}",
        text(&out)
    );
    let out = kennel(&["replay", rec, "--node", "ghost"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("no node 'ghost'"), "{}", text(&out));

    // A recording cut short (a copy that stopped half-way) is refused naming the file, and
    // the reason is said once.
    let bytes = std::fs::read(&recording).expect("the recording");
    let cut = scratch.0.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("writing the cut copy");
    let cut = cut.to_str().expect("utf-8");
    let out = kennel(&["replay", cut, "--node", "estimator"]);
    let log = text(&out);
    assert!(!out.status.success(), "{log}");
    let error = log
        .lines()
        .find(|l| l.starts_with("kennel: error:"))
        .unwrap_or_else(|| panic!("no error line in {log}"));
    assert!(error.contains("cut.mcap"), "{error}");
    let reason = error.rsplit(": ").next().expect("a reason");
    assert_eq!(error.matches(reason).count(), 1, "{error}");
}

/// A lockstep run stopped early (Ctrl-C; here a run of "until stopped") is replayed through
/// the ticks it recorded. Before, the replay asked for the graph's ticks (none, or all of its
/// duration), and the node waited for samples that were never recorded: "lockstep stall".
#[test]
fn a_run_stopped_early_is_replayed_through_its_last_recorded_tick() {
    let scratch = Scratch::new("replay-stopped");
    let recording = scratch.0.join("run.mcap");
    let rec = recording.to_str().expect("utf-8");
    let summary = scratch.0.join("summary.json");
    let run = spawn_kennel(&[
        "run",
        "--duration",
        "0",
        "--record",
        rec,
        "--summary-json",
        summary.to_str().expect("utf-8"),
    ]);
    std::thread::sleep(Duration::from_secs(3));
    send_signal(run.id(), libc::SIGINT).expect("SIGINT to the kennel this test started");
    let out = run.wait_with_output().expect("kennel ends");
    assert!(out.status.success(), "{}", text(&out));
    // The summary says how the run ended and how far it got.
    assert!(
        text(&out).contains("ticks, until interrupted"),
        "{}",
        text(&out)
    );
    let summary = read_summary(&summary);
    assert_eq!(summary["interrupted"], true, "{summary}");
    assert_eq!(summary["ticks"], 0, "{summary}");
    assert!(
        summary["ticks_run"].as_u64().expect("ticks run") > 0,
        "{summary}"
    );
    let out = kennel(&["replay", rec, "--node", "controller"]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("the run was stopped at tick"), "{log}");
    assert!(log.contains("bit-identical to the recording"), "{log}");
}

/// The stand controller is replayed on its commands and its diagnostics (which it publishes
/// since a walking controller swapped in after it takes over from them; before that, a stand
/// with no diagnostics was refused for want of them, then replayed on its commands alone).
#[test]
fn the_stand_controller_is_replayed_on_its_commands() {
    let scratch = Scratch::new("replay-stand");
    let recording = scratch.0.join("stand.mcap");
    let rec = recording.to_str().expect("utf-8");
    let graph = kennel_tests::workspace_root().join("graphs/stand.toml");
    let graph = graph.to_str().expect("utf-8");
    let out = kennel(&["run", graph, "--duration", "1", "--record", rec]);
    assert!(out.status.success(), "{}", text(&out));
    let out = kennel(&["replay", rec, "--node", "controller"]);
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("joint_command: 500 samples, bit-identical"),
        "{log}"
    );
    assert!(
        log.contains("controller_diagnostics: 500 samples, bit-identical"),
        "{log}"
    );
}

/// A run of a robot given by a relative URDF path is replayed on the recording's copy of that
/// URDF: from another directory, after the file has gone, and after a changed file has taken
/// its place. Before, the replay loaded the path again: "cannot read URDF file" elsewhere,
/// and thousands of differing samples on the changed robot.
#[test]
fn a_replay_models_the_recorded_urdf_not_the_file_its_path_names_now() {
    let scratch = Scratch::new("replay-urdf");
    let urdf = std::fs::read_to_string(workspace_root().join("robots/a1.urdf")).expect("the A1");
    scratch.write("myrobot.urdf", &urdf);
    scratch.write(
        "g.toml",
        &stack_graph(2.0, 1, "myrobot.urdf", "", "vmc", ""),
    );
    let out = kennel_in(&scratch.0, &["run", "g.toml", "--record", "run.mcap"]);
    assert!(out.status.success(), "{}", text(&out));
    let recording = scratch.0.join("run.mcap");
    let rec = recording.to_str().expect("utf-8");
    let replayed = |dir: &std::path::Path| {
        let out = kennel_in(dir, &["replay", rec, "--node", "controller"]);
        let log = text(&out);
        assert!(out.status.success(), "{log}");
        assert!(log.contains("bit-identical to the recording"), "{log}");
    };
    // From another directory, the file gone.
    let moved = scratch.0.join("moved.urdf");
    std::fs::rename(scratch.0.join("myrobot.urdf"), &moved).expect("moving the URDF");
    replayed(&workspace_root());
    // A heavier trunk in its place.
    let mass = "<mass value=\"4.713\"/>";
    assert!(urdf.contains(mass), "the A1's trunk mass");
    scratch.write(
        "myrobot.urdf",
        &urdf.replacen(mass, "<mass value=\"5.6556\"/>", 1),
    );
    replayed(&scratch.0);
    // The estimator models it too.
    let out = kennel_in(&scratch.0, &["replay", rec, "--node", "estimator"]);
    assert!(out.status.success(), "{}", text(&out));
}

/// A recording whose estimates were altered after the run (five samples' base height, 5 cm
/// up) is reported as differing: the estimator's replay names the samples and the field, and
/// the controller fed the altered estimates commands otherwise. Before, no test expected a
/// difference, and a replay comparing the recording with itself passed them all.
#[test]
fn a_recording_whose_estimates_were_altered_is_reported_as_differing() {
    use shared_types::{Estimate, WireSample};
    let scratch = Scratch::new("replay-altered");
    let recording = scratch.0.join("run.mcap");
    let out = kennel(&[
        "run",
        "--duration",
        "2",
        "--record",
        recording.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let (_, at, len) = *Estimate::FIELDS
        .iter()
        .find(|(name, _, _)| *name == "position")
        .expect("an estimate's position");
    assert_eq!(len, 24, "three f64");
    let altered = scratch.0.join("altered.mcap");
    let mut changed = Vec::new();
    rewrite_recording(&recording, &altered, "/kennel/estimate", |i, data| {
        // The CDR encapsulation (4 bytes), then the sample as laid out in memory.
        if (1000..1005).contains(&i) {
            let z = 4 + at + 16;
            let height = f64::from_le_bytes(data[z..z + 8].try_into().expect("8 bytes"));
            data[z..z + 8].copy_from_slice(&(height + 0.05).to_le_bytes());
            changed.push(i);
        }
    });
    assert_eq!(changed, [1000, 1001, 1002, 1003, 1004]);
    let rec = altered.to_str().expect("utf-8");

    let out = kennel(&["replay", rec, "--node", "estimator"]);
    let log = text(&out);
    assert_eq!(out.status.code(), Some(1), "{log}");
    assert!(
        log.contains("replay of node 'estimator' differs from the recording in 5 sample(s)"),
        "{log}"
    );
    for i in 1000..1005 {
        assert!(
            log.contains(&format!(
                "estimate: sample {i} (seq {i}, tick {i}) differs in position\n"
            )),
            "sample {i}: {log}"
        );
    }
    assert_eq!(log.matches(" differs in ").count(), 5, "{log}");
    assert!(!log.contains("bit-identical"), "{log}");

    // The controller, fed the altered heights, commands otherwise than it did.
    let out = kennel(&["replay", rec, "--node", "controller"]);
    let log = text(&out);
    assert_eq!(out.status.code(), Some(1), "{log}");
    assert!(
        log.contains("replay of node 'controller' differs from the recording in"),
        "{log}"
    );
    assert!(
        log.lines()
            .any(|l| l.starts_with("joint_command: sample ") && l.contains(" differs in ")),
        "{log}"
    );
}

/// Copies a recording record by record (schemas, channels, messages, attachments, metadata;
/// the indexes and the summary are written anew), `alter` given the index and the data of
/// each message of `topic`.
fn rewrite_recording(
    from: &std::path::Path,
    to: &std::path::Path,
    topic: &str,
    mut alter: impl FnMut(usize, &mut Vec<u8>),
) {
    use mcap::records::Record;
    let bytes = std::fs::read(from).expect("the recording");
    let file = std::fs::File::create(to).expect("the altered copy");
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(Some(mcap::Compression::Zstd))
        .create(std::io::BufWriter::new(file))
        .expect("an MCAP writer");
    let mut altered_channel = None;
    let mut seen = 0;
    for record in mcap::read::ChunkFlattener::new(&bytes).expect("an MCAP file") {
        match record.expect("a record") {
            Record::Schema { header, data } => {
                writer
                    .add_schema_with_id(header.id, &header.name, &header.encoding, &data)
                    .expect("schema");
            }
            Record::Channel(c) => {
                if c.topic == topic {
                    altered_channel = Some(c.id);
                }
                writer
                    .add_channel_with_id(
                        c.id,
                        c.schema_id,
                        &c.topic,
                        &c.message_encoding,
                        &c.metadata,
                    )
                    .expect("channel");
            }
            Record::Message { header, data } => {
                let mut data = data.into_owned();
                if Some(header.channel_id) == altered_channel {
                    alter(seen, &mut data);
                    seen += 1;
                }
                writer
                    .write_to_known_channel(&header, &data)
                    .expect("message");
            }
            Record::Attachment { header, data, .. } => writer
                .attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .expect("attachment"),
            Record::Metadata(m) => writer.write_metadata(&m).expect("metadata"),
            _ => {}
        }
    }
    writer.finish().expect("the altered copy finished");
    assert!(seen > 0, "no '{topic}' messages");
}
