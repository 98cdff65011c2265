//! Course following in the whole stack, on the estimate: a controller with `params.course`
//! walks a path from its start to its end and stops there (judged from the recorded ground
//! truth); without waypoints it walks the plant's terrain scenario.

use kennel_recorder::playback::Playback;
use kennel_tests::{Scratch, kennel, run_recorded, stack_graph, text};
use shared_types::{GroundTruth, topics};

/// Records a lockstep run of `variant` with `course` (TOML lines of `[node.params.course]`)
/// and returns its ground truth.
fn walk(tag: &str, scenario: &str, variant: &str, course: &str, seconds: f64) -> Vec<GroundTruth> {
    let scratch = Scratch::new(tag);
    let graph = scratch.write(
        "g.toml",
        &stack_graph(
            seconds,
            2,
            "a1",
            &format!("[node.params.terrain]\nscenario = \"{scenario}\""),
            variant,
            &format!("[node.params.course]\n{course}\n"),
        ),
    );
    let recording = scratch.0.join("run.mcap");
    run_recorded(&graph, &recording);
    let playback = Playback::read(recording.to_str().expect("utf-8")).expect("recording");
    playback.decode(topics::GROUND_TRUTH).expect("ground truth")
}

/// Roll, pitch, yaw (Z-Y-X) of a `[w, x, y, z]` quaternion.
fn euler([w, x, y, z]: [f64; 4]) -> (f64, f64, f64) {
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

/// Horizontal speed averaged over the last `seconds` of the run, m/s.
fn final_speed(truth: &[GroundTruth], seconds: f64) -> f64 {
    let n = (seconds * 1000.0) as usize;
    let (a, b) = (&truth[truth.len() - n], &truth[truth.len() - 1]);
    let dx = b.base_position[0] - a.base_position[0];
    let dy = b.base_position[1] - a.base_position[1];
    dx.hypot(dy) / seconds
}

fn assert_upright(truth: &[GroundTruth]) {
    for t in truth {
        let (roll, pitch, _) = euler(t.base_orientation);
        assert!(
            roll.abs() < 0.6 && pitch.abs() < 0.6,
            "fell at {} s: roll {roll}, pitch {pitch}",
            t.header.sim_time_ns as f64 * 1e-9
        );
    }
}

#[test]
fn a_course_without_waypoints_walks_the_paper_b_slope_to_its_top_and_stops() {
    // The course ends 1 m onto the top (x = 13 m); 0.4 m/s gets there in about 35 s.
    let truth = walk("course-slope", "paper-b-slope", "zmp", "speed = 0.4", 45.0);
    assert_upright(&truth);
    let end = truth.last().expect("samples").base_position;
    eprintln!("end {end:?}, final speed {}", final_speed(&truth, 3.0));
    assert!((12.7..13.3).contains(&end[0]), "stopped at x = {}", end[0]);
    let worst_y = truth
        .iter()
        .map(|t| t.base_position[1].abs())
        .fold(0.0, f64::max);
    assert!(worst_y < 0.25, "strayed {worst_y} m off the course");
    // Trotting in place at the end.
    assert!(
        final_speed(&truth, 3.0) < 0.03,
        "{}",
        final_speed(&truth, 3.0)
    );
}

#[test]
fn a_course_with_a_corner_is_walked_to_its_last_waypoint_facing_along_it() {
    let truth = walk(
        "course-corner",
        "flat",
        "vmc",
        "waypoints = [[0.0, 0.0], [3.0, 0.0], [3.0, 2.0]]\nspeed = 0.3",
        35.0,
    );
    assert_upright(&truth);
    let last = truth.last().expect("samples");
    let end = last.base_position;
    let (_, _, yaw) = euler(last.base_orientation);
    eprintln!(
        "end {end:?}, yaw {yaw}, final speed {}",
        final_speed(&truth, 3.0)
    );
    assert!(
        (end[0] - 3.0).hypot(end[1] - 2.0) < 0.2,
        "ended at ({}, {})",
        end[0],
        end[1]
    );
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 0.2, "yaw {yaw}");
    assert!(
        final_speed(&truth, 3.0) < 0.03,
        "{}",
        final_speed(&truth, 3.0)
    );
}

#[test]
fn a_course_the_terrain_cannot_end_is_refused_with_its_field() {
    let scratch = Scratch::new("course-bad");
    let graph = |course: &str| {
        stack_graph(
            5.0,
            1,
            "a1",
            "",
            "vmc",
            &format!("[node.params.course]\n{course}\n"),
        )
    };
    let open = scratch.write("open.toml", &graph("speed = 0.3"));
    let out = kennel(&["check", open.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    let log = text(&out);
    assert!(
        log.contains("params.course") && log.contains("`flat`"),
        "{log}"
    );
    let one = scratch.write("one.toml", &graph("waypoints = [[0.0, 0.0]]"));
    let out = kennel(&["check", one.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    assert!(text(&out).contains("course.waypoints"), "{}", text(&out));
    let typo = scratch.write("typo.toml", &graph("sped = 0.3"));
    let out = kennel(&["check", typo.to_str().expect("utf-8")]);
    assert!(!out.status.success());
    assert!(text(&out).contains("sped"), "{}", text(&out));
}
