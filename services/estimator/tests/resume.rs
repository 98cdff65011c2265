//! Resuming (`init.resume`): a filter restarted while the robot moves takes its
//! predecessor's last estimate and carries on from it; a cold start there aligns from scratch
//! at the configured start point and jumps at the first GPS fix.

mod common;

use common::*;
use estimator::{EstimatorConfig, Filter, ResumeState, StepOutcome};
use nalgebra::Vector3;

/// The plant stands at x = 2 m and sways (the estimator's usual start point is the origin).
const X0: f64 = 2.0;
/// The predecessor's last estimate is from here; its successor sees samples from RESUME_AT.
const HANDOVER_AT: f64 = 4.0;
const RESUME_AT: f64 = 4.08;
const END: f64 = 6.0;

/// The successor has settled this long after it joined, s.
const SETTLED_AFTER: f64 = 0.3;

/// Largest errors of a filter over the successor's run (m, rad), and from SETTLED_AFTER on.
#[derive(Debug, Default)]
struct Errors {
    position: f64,
    tilt: f64,
    settled_position: f64,
    settled_tilt: f64,
    /// Largest change of the estimated position between two steps, m.
    step: f64,
}

impl Errors {
    fn add(
        &mut self,
        f: &Filter,
        plant: &sim_plant::Plant,
        previous: &mut Option<Vector3<f64>>,
        settled: bool,
    ) {
        let e = error_state(f, plant);
        let (position, tilt) = (norm3(&e.as_slice()[0..3]), e[6].hypot(e[7]));
        self.position = self.position.max(position);
        self.tilt = self.tilt.max(tilt);
        if settled {
            self.settled_position = self.settled_position.max(position);
            self.settled_tilt = self.settled_tilt.max(tilt);
        }
        let x = f.state().position;
        if let Some(p) = previous {
            self.step = self.step.max((x - *p).norm());
        }
        *previous = Some(x);
    }
}

fn filter_with(position: [f64; 3], resume: Option<ResumeState>) -> Filter {
    let mut cfg = EstimatorConfig::default();
    cfg.init.position = position;
    cfg.init.resume = resume;
    Filter::new(cfg, robot_model::load_robot("a1").expect("a1")).expect("filter")
}

/// One swaying plant; the predecessor runs throughout (the reference, as if never stopped),
/// and a successor built by `make` from its estimate at HANDOVER_AT joins at RESUME_AT.
/// Returns the successor's first outcome and both filters' errors from RESUME_AT on.
fn handover(make: impl Fn(ResumeState) -> Filter) -> (StepOutcome, Errors, Errors) {
    let mut plant = plant("flat", X0, "");
    let mut predecessor = filter_with([X0, 0.0, 0.0], None);
    let mut handed_over = None;
    let mut successor: Option<Filter> = None;
    let mut first_outcome = None;
    let (mut theirs, mut ours) = (Errors::default(), Errors::default());
    let (mut prev_theirs, mut prev_ours) = (None, None);
    let steps = (END / DT).round() as usize;
    for k in 0..=steps {
        if k > 0 {
            let t = plant.time();
            plant.advance(Some(&sway(t)));
        }
        let t = plant.time();
        let mut s = sensor_sample(&plant.sense());
        s.header.sim_time_ns = (t * 1e9).round() as u64;
        if t < 0.05 {
            continue;
        }
        predecessor.step(&s, DT);
        if t <= HANDOVER_AT {
            handed_over = ResumeState::from_estimate(&predecessor.estimate(), s.header.sim_time_ns);
        }
        if t + 1e-9 < RESUME_AT {
            continue;
        }
        let f = match successor.as_mut() {
            Some(f) => f,
            None => successor.insert(make(
                handed_over.expect("the predecessor is aligned by the handover"),
            )),
        };
        let o = f.step(&s, DT);
        first_outcome.get_or_insert(o);
        let settled = t >= RESUME_AT + SETTLED_AFTER;
        ours.add(f, &plant, &mut prev_ours, settled);
        theirs.add(&predecessor, &plant, &mut prev_theirs, settled);
    }
    (first_outcome.expect("the successor ran"), ours, theirs)
}

#[test]
fn a_resumed_filter_carries_on_where_its_predecessor_stopped() {
    let (outcome, resumed, uninterrupted) = handover(|r| filter_with([0.0; 3], Some(r)));
    let (_, cold, _) = handover(|_| filter_with([0.0; 3], None));
    println!("uninterrupted {uninterrupted:?}\nresumed {resumed:?}\ncold {cold:?}");
    assert!(matches!(outcome, StepOutcome::Resumed));
    // At once within what the 80 ms gap can add (the state is carried over it at constant
    // velocity and rate; the sway turns the trunk at up to 0.4 rad/s), and within 0.3 s as
    // good as the filter that never stopped.
    assert!(
        resumed.position < uninterrupted.position + 0.01,
        "{resumed:?}"
    );
    assert!(resumed.tilt < uninterrupted.tilt + 0.01, "{resumed:?}");
    assert!(
        resumed.settled_position < uninterrupted.settled_position + 0.002,
        "{resumed:?}"
    );
    assert!(
        resumed.settled_tilt < uninterrupted.settled_tilt + 0.001,
        "{resumed:?}"
    );
    assert!(resumed.step < 0.01, "{resumed:?}");
    // The cold start took the configured origin, 2 m off, and jumped at the first fix.
    assert!(cold.position > 1.5, "{cold:?}");
    assert!(cold.step > 1.0, "{cold:?}");
}

#[test]
fn the_gap_is_measured_from_the_resume_state_to_the_first_sample() {
    let mut p = plant("flat", 0.0, "");
    let mut first = filter_with([0.0; 3], None);
    let mut last = None;
    run_from(
        &mut p,
        &mut first,
        0.05,
        1.0,
        |t, s| s.header.sim_time_ns = (t * 1e9).round() as u64,
        |t, _, f, _| last = ResumeState::from_estimate(&f.estimate(), (t * 1e9).round() as u64),
    );
    let r = last.expect("aligned");
    let mut cfg = EstimatorConfig::default();
    cfg.init.resume = Some(r);
    cfg.init.level_ground = true;
    let mut second = Filter::new(cfg, robot_model::load_robot("a1").expect("a1")).expect("filter");
    let mut s = sensor_sample(&p.sense());
    s.header.sim_time_ns = r.sim_time_ns + 75_000_000;
    assert!(matches!(second.step(&s, 0.001), StepOutcome::Resumed));
    assert_eq!(second.stats().resumed_after_ns, Some(75_000_000));
    // The level-ground window belongs to a start at rest, not to a resume.
    for _ in 0..500 {
        second.step(&s, 0.001);
    }
    assert_eq!(second.stats().level_ground_updates, 0);
    assert_eq!(second.stats().level_ground_refused, 0);
}
