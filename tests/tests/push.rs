//! Paper B's 100 N lateral push (0.2 s) on flat ground, in the whole stack on the estimate:
//! sawbc, hp and sp each catch it and keep walking (judged from the recorded ground truth).

use kennel_recorder::playback::Playback;
use kennel_tests::{Scratch, TERRAIN_NODE, run_recorded, stack_graph};
use shared_types::{GroundTruth, topics};

const PUSH_AT: f64 = 10.0;
const END: f64 = 18.0;

fn roll_pitch([w, x, y, z]: [f64; 4]) -> (f64, f64) {
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

fn pushed(variant: &str) -> Vec<GroundTruth> {
    let scratch = Scratch::new(&format!("push-{variant}"));
    let plant = format!(
        "[[node.params.pushes]]\nstart = {PUSH_AT}\nduration = 0.2\nforce = [0.0, 100.0, 0.0]\n"
    );
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            END,
            2,
            "paper-b",
            &plant,
            variant,
            &format!("[node.params.sawbc]\nvelocity = [0.45, 0.0]\n{TERRAIN_NODE}"),
        ),
    );
    let recording = scratch.0.join("run.mcap");
    run_recorded(&graph, &recording);
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    playback.decode(topics::GROUND_TRUTH).expect("ground truth")
}

#[test]
fn sawbc_hp_sp_catch_paper_b_push_on_flat_ground_and_walk_on() {
    for variant in ["sawbc", "hp", "sp"] {
        let truth = pushed(variant);
        let at = |t: &GroundTruth| t.header.sim_time_ns as f64 * 1e-9;
        let pushed_hard = truth
            .iter()
            .any(|t| (t.push_force[1] - 100.0).abs() < 1e-9 && at(t) >= PUSH_AT);
        assert!(pushed_hard, "{variant}: the push never acted");
        let standing = truth[0].base_position[2];
        let mut worst_roll: f64 = 0.0;
        for t in &truth {
            let (roll, pitch) = roll_pitch(t.base_orientation);
            worst_roll = worst_roll.max(roll.abs());
            assert!(
                roll.abs() < 0.6 && pitch.abs() < 0.6 && t.base_position[2] > 0.6 * standing,
                "{variant} fell at {:.2} s: roll {roll:.3}, pitch {pitch:.3}",
                at(t)
            );
        }
        // Walking on: the last 4 s at cruising speed, upright again.
        let x_at = |s: f64| {
            truth
                .iter()
                .find(|t| at(t) >= s)
                .map(|t| t.base_position[0])
                .expect("sample")
        };
        let speed = (x_at(END - 0.01) - x_at(END - 4.0)) / 3.99;
        let (final_roll, _) = roll_pitch(truth[truth.len() - 1].base_orientation);
        eprintln!("{variant}: max |roll| {worst_roll:.3} rad, speed after {speed:.3} m/s");
        assert!(speed > 0.35, "{variant}: {speed} m/s after the push");
        assert!(
            final_roll.abs() < 0.1,
            "{variant}: roll {final_roll} at the end"
        );
    }
}
