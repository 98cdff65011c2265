//! A real graph of three processes in lockstep: each node steps exactly as often as its rate
//! says, a slower node can take every sample its producer published, shutdown leaves no child
//! process and no shared memory of the run, and two runs with the same seed publish
//! bit-identical samples. In realtime, what such a node could not take is counted.

use kennel_tests::{Scratch, example, leftover_ipc_files, pid_alive, run_summarized};

fn graph(duration_s: f64, seed: u64) -> String {
    graph_with_imu_at("lockstep", duration_s, seed, 100.0)
}

fn graph_with_imu_at(clock: &str, duration_s: f64, seed: u64, imu_hz: f64) -> String {
    format!(
        r#"name = "three-nodes"
clock = "{clock}"
duration_s = {duration_s}
seed = {seed}

[[node]]
name = "plant"
kind = "sim_plant"
rate_hz = 1000.0

[[node]]
name = "controller"
kind = "controller"
rate_hz = 500.0
[node.params]
variant = "stand"

[[node]]
name = "imu"
command = ["{imu}"]
rate_hz = {imu_hz:.1}

[[node]]
name = "digest"
command = ["{digest}"]
rate_hz = 1000.0
"#,
        imu = example("imu_average").display(),
        digest = example("topic_digest").display(),
    )
}

fn run(scratch: &Scratch, tag: &str, duration_s: f64, seed: u64) -> (serde_json::Value, String) {
    let path = scratch.write(&format!("{tag}.toml"), &graph(duration_s, seed));
    run_summarized(&path)
}

#[test]
fn every_node_steps_as_its_rate_says_and_nothing_is_left_behind() {
    let scratch = Scratch::new("lockstep");
    let (summary, out) = run(&scratch, "a", 2.0, 7);
    // The 100 Hz node takes every reading of the 1 kHz plant, also those between its steps:
    // ticks 0 to 1990, its last step's.
    assert!(
        out.contains("[imu] mean specific force over 1991 samples"),
        "{out}"
    );
    let nodes = summary["nodes"].as_array().expect("nodes");
    let expected = [
        ("plant", 2000),
        ("controller", 1000),
        ("imu", 200),
        ("digest", 2000),
    ];
    assert_eq!(nodes.len(), expected.len());
    for (node, (name, steps)) in nodes.iter().zip(expected) {
        assert_eq!(node["name"], name);
        assert_eq!(node["steps"], steps, "{node}");
        assert_eq!(node["final_state"], "stopped", "{node}");
        assert_eq!(node["exit_code"], 0, "{node}");
        assert_eq!(node["lost_inputs"], 0, "{node}");
        let pid = node["pid"].as_u64().expect("pid") as u32;
        assert!(!pid_alive(pid), "{name} (pid {pid}) is still running");
    }
    let run_id = summary["run_id"].as_str().expect("run id");
    assert!(
        leftover_ipc_files(run_id).is_empty(),
        "left: {:?}",
        leftover_ipc_files(run_id)
    );
}

#[test]
fn same_graph_and_seed_give_bit_identical_samples() {
    let scratch = Scratch::new("determinism");
    let digests = |out: &str| -> Vec<String> {
        out.lines()
            .filter(|l| l.contains("digest ") && l.contains("hash="))
            .map(|l| l.to_string())
            .collect()
    };
    let (_, a) = run(&scratch, "a", 1.0, 3);
    let (_, b) = run(&scratch, "b", 1.0, 3);
    let (_, c) = run(&scratch, "c", 1.0, 4);
    let (a, b, c) = (digests(&a), digests(&b), digests(&c));
    assert_eq!(a.len(), 3, "{a:?}");
    assert!(a.iter().any(|l| l.contains("sensor samples=1000")), "{a:?}");
    assert!(
        a.iter().any(|l| l.contains("joint_command samples=500")),
        "{a:?}"
    );
    assert_eq!(a, b, "same seed must give identical samples");
    // A different seed changes the sensor noise (and so the controller's commands).
    assert_ne!(a[0], c[0], "the seed must reach the sensor noise");
}

/// A node 20 plant ticks slower than its producer: it takes every sample of each 20-tick step,
/// and after its last step the plant's last 19 ticks wait in its input buffer. With a 16-sample
/// buffer the plant blocked at tick 997 waiting for room and the run stalled, and each step
/// had lost 3 of its 20 readings (834 of 981 counted).
#[test]
fn a_node_twenty_ticks_slower_than_the_plant_takes_every_sample() {
    let scratch = Scratch::new("lockstep-slow");
    let path = scratch.write("slow.toml", &graph_with_imu_at("lockstep", 1.0, 7, 50.0));
    let (summary, log) = run_summarized(&path);
    // Ticks 0 to 980, its last step's.
    assert!(
        log.contains("[imu] mean specific force over 981 samples"),
        "{log}"
    );
    assert_eq!(node(&summary, "imu")["lost_inputs"], 0, "{summary}");
}

/// In realtime nothing holds the plant back: a 5 Hz node's input buffer (32 samples) holds a
/// sixth of the 200 readings of each of its periods, and the rest are overwritten before it
/// takes them. The node's status says how many it never saw.
#[test]
fn a_realtime_node_too_slow_for_every_sample_counts_what_it_lost() {
    let scratch = Scratch::new("realtime-slow");
    let path = scratch.write("slow.toml", &graph_with_imu_at("realtime", 3.0, 7, 5.0));
    let (summary, log) = run_summarized(&path);
    let taken: u64 = log
        .split("[imu] mean specific force over ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count of readings in {log}"));
    let lost = node(&summary, "imu")["lost_inputs"].as_u64().expect("lost");
    let published = node(&summary, "plant")["steps"].as_u64().expect("steps");
    assert!(lost > taken, "{taken} taken, {lost} lost: {summary}");
    // Taken and lost span the readings from the first it saw to its last step's: at most
    // all, and at least all but what came before its first readings and after its last step
    // (two of its periods, 400 readings, and a margin for a loaded machine's late steps).
    assert!(taken + lost <= published, "{taken} + {lost} of {published}");
    assert!(
        taken + lost + 500 >= published,
        "{taken} + {lost} of {published}"
    );
}

fn node<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["nodes"]
        .as_array()
        .and_then(|nodes| nodes.iter().find(|n| n["name"] == name))
        .unwrap_or_else(|| panic!("no node {name} in {summary}"))
}

/// The whole walking stack (plant, estimator, terrain evaluator, terrain-vmc controller over
/// paper A's regions) run twice with one seed publishes bit-identical samples on every topic
/// between its nodes: sensor, ground truth, estimate, terrain assessment, controller
/// diagnostics and joint commands, each compared sample by sample from the two recordings with
/// only the wall-clock fields (the header's, `qp_solve_wall_ns`, `*_received_wall_ns`)
/// cleared. The test above digests a stand's three topics only.
#[test]
fn the_walking_stack_gives_bit_identical_samples_on_every_topic() {
    use kennel_recorder::playback::Playback;
    use shared_types::topics::{self, Topic};
    use shared_types::{WireSample, fnv1a};

    let scratch = Scratch::new("determinism-walk");
    let graph = kennel_tests::workspace_root().join("graphs/terrain-vmc-regions.toml");
    let record = |name: &str| {
        let recording = scratch.0.join(name);
        let out = kennel_tests::kennel(&[
            "run",
            graph.to_str().expect("utf-8"),
            "--duration",
            "3",
            "--record",
            recording.to_str().expect("utf-8"),
        ]);
        assert!(out.status.success(), "{}", kennel_tests::text(&out));
        Playback::read(recording.to_str().expect("utf-8")).expect("the recording")
    };
    let (a, b) = (record("a.mcap"), record("b.mcap"));

    /// The count of samples of `topic`, once every one is found equal in both recordings.
    fn same<T: WireSample>(a: &Playback, b: &Playback, topic: Topic<T>) -> usize {
        let cleared = |p: &Playback| -> Vec<T> {
            let mut samples = p.decode(topic).expect("decoded");
            for s in &mut samples {
                s.clear_wall_times();
            }
            samples
        };
        let (a, b) = (cleared(a), cleared(b));
        let bytes = |s: &T| {
            // SAFETY: wire samples are padding-free plain numbers.
            unsafe { std::slice::from_raw_parts((s as *const T).cast::<u8>(), size_of::<T>()) }
                .to_vec()
        };
        assert_eq!(a.len(), b.len(), "{}: sample counts", topic.name);
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            let (x, y) = (bytes(x), bytes(y));
            let fields: Vec<&str> = T::FIELDS
                .iter()
                .filter(|(_, at, len)| x[*at..at + len] != y[*at..at + len])
                .map(|(name, _, _)| *name)
                .collect();
            assert!(
                fields.is_empty(),
                "{}: sample {i} differs between the runs in {fields:?} (hashes {:016x}, {:016x})",
                topic.name,
                fnv1a(&x),
                fnv1a(&y)
            );
        }
        a.len()
    }
    let counts = [
        ("sensor", same(&a, &b, topics::SENSOR)),
        ("ground_truth", same(&a, &b, topics::GROUND_TRUTH)),
        ("estimate", same(&a, &b, topics::ESTIMATE)),
        ("terrain", same(&a, &b, topics::TERRAIN)),
        (
            "controller_diagnostics",
            same(&a, &b, topics::CONTROLLER_DIAGNOSTICS),
        ),
        ("joint_command", same(&a, &b, topics::JOINT_COMMAND)),
    ];
    // Every tick of every node's 3 s (plant and estimator at 1 kHz, the rest at 500 Hz).
    assert_eq!(
        counts,
        [
            ("sensor", 3000),
            ("ground_truth", 3000),
            ("estimate", 3000),
            ("terrain", 1500),
            ("controller_diagnostics", 1500),
            ("joint_command", 1500),
        ]
    );
    // The robot walked in those 3 s: the samples compared are of a walk, not of a stand.
    let truth = a.decode(topics::GROUND_TRUTH).expect("truth");
    let x = truth.last().expect("truth").base_position[0] - truth[0].base_position[0];
    assert!(x > 0.5, "the trunk moved {x} m");
}
