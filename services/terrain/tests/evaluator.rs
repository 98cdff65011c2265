//! The evaluator on a synthetic trot: flat ground scores below rough ground on every axis,
//! cycles come from the phase wrap, a slope tilts the desired orientation, bad input is refused.
// Per-axis arrays compared side by side read clearer indexed.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{CYCLE, FLAT, Noise, ROUGH, Trot};
use terrain::{EvalError, Evaluator, TerrainConfig};

/// Mean C_m, D_sigma, d_sigma per axis over the last half of `cycles` cycles.
fn run(noise: Noise, cycles: u64) -> ([f64; 3], Evaluator) {
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(noise, 7);
    let mut sum = [0.0; 3];
    let mut last_cycle = 0;
    for k in 0..cycles * CYCLE {
        trot.tick(k);
        let a = *ev
            .step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite input");
        if a.gait_cycle != last_cycle {
            last_cycle = a.gait_cycle;
            if a.gait_cycle > cycles / 2 {
                for i in 0..3 {
                    assert!((0.0..=1.0).contains(&a.complexity[i]));
                    sum[i] += a.complexity[i];
                }
            }
        }
    }
    (sum, ev)
}

#[test]
fn flat_ground_is_less_complex_than_rough_ground_in_every_axis() {
    let (flat, ev) = run(FLAT, 40);
    // Leg 0's phase wraps once per cycle; the first wrap is at tick CYCLE.
    assert_eq!(ev.stats().cycles, 39);
    assert_eq!(ev.assessment().gait_cycle, 39);
    let (rough, _) = run(ROUGH, 40);
    // Sums over the last 20 cycles, shown with --nocapture.
    eprintln!("flat {flat:?} rough {rough:?}");
    for axis in 0..3 {
        assert!(
            flat[axis] < rough[axis],
            "axis {axis}: {flat:?} vs {rough:?}"
        );
    }
    // The gap is large, not a tie broken by noise.
    for axis in 0..3 {
        assert!(
            rough[axis] > 3.0 * flat[axis],
            "axis {axis}: {flat:?} vs {rough:?}"
        );
    }
}

/// The controllers overwrite the desired foothold with the foot once the leg is scheduled in
/// stance, which is when the measured contact rises: the swing's target must be held, or
/// every touch-down would compare the foot with itself and D_sigma would be 0.
#[test]
fn touchdowns_are_compared_with_the_swing_target_not_the_stance_foot() {
    let mut held = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut ideal = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 11);
    let mut positive = 0;
    for k in 0..20 * CYCLE {
        trot.tick(k);
        let a = *ideal
            .step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite");
        // What the controllers publish: in scheduled stance the "desired" foothold is the foot.
        let mut reported = trot.diagnostics;
        for leg in 0..4 {
            if reported.stance[leg] != 0 {
                let i = 3 * leg;
                reported.desired_foothold[i..i + 3]
                    .copy_from_slice(&trot.estimate.foot_position[i..i + 3]);
            }
        }
        let b = *held
            .step(&trot.estimate, &trot.contact, &reported)
            .expect("finite");
        assert_eq!(a.foothold_sigma, b.foothold_sigma, "tick {k}");
        assert_eq!(a.complexity, b.complexity, "tick {k}");
        if b.foothold_sigma[0] > 0.0 && b.foothold_sigma[1] > 0.0 {
            positive += 1;
        }
    }
    assert!(positive > 0, "rough footholds never gave a foothold spread");
}

/// A foot (leg 0) that scuffs the ground 3 ms into its swing raises the contact flag while the
/// controller's target is already the next foothold, 0.2 m ahead. That is no touch-down: with
/// the air-time rule C_m is what it is without the scuffs; without it (0 s) it is not.
#[test]
fn a_lift_off_scuff_is_not_a_touchdown() {
    let run = |min_air_time: f64, scuff: bool| {
        let mut cfg = TerrainConfig::default();
        cfg.complexity.min_air_time = min_air_time;
        let mut ev = Evaluator::new(cfg).expect("config");
        let mut trot = Trot::new(FLAT, 5);
        let mut lifted = [None; 4];
        let mut sum = [0.0; 3];
        for k in 0..20 * CYCLE {
            let stance_before = trot.diagnostics.stance;
            trot.tick(k);
            let mut contact = trot.contact;
            let mut diagnostics = trot.diagnostics;
            for leg in 0..4 {
                if stance_before[leg] == 1 && trot.diagnostics.stance[leg] == 0 {
                    lifted[leg] = Some(k);
                }
                if lifted[leg].is_some_and(|t| k >= t + 3) {
                    diagnostics.desired_foothold[3 * leg] += 0.2;
                    if scuff && leg == 0 && lifted[leg] == Some(k - 3) {
                        contact[leg] = 1;
                    }
                }
            }
            let a = *ev
                .step(&trot.estimate, &contact, &diagnostics)
                .expect("finite");
            for i in 0..3 {
                sum[i] += a.complexity[i];
            }
        }
        (sum, ev.stats().ignored_touchdowns)
    };
    let (clean, ignored_clean) = run(0.05, false);
    let (scuffed, ignored) = run(0.05, true);
    let (counted, _) = run(0.0, true);
    // The synthetic trot starts with legs 1 and 2 in the air: their first landing ends no
    // air phase the evaluator saw begin.
    assert_eq!(ignored_clean, 2);
    assert!(
        ignored >= ignored_clean + 18,
        "one scuff per swing of leg 0: {ignored}"
    );
    assert_eq!(clean, scuffed, "the scuffs changed C_m");
    // Counted, the scuffs move C_m (how far on which axis depends on the range
    // normalization, which adapts to a scuff in every cycle).
    assert!(
        (0..3).any(|i| (counted[i] - clean[i]).abs() > 0.1 * clean[i]),
        "{counted:?} vs {clean:?}"
    );
}

#[test]
fn a_slope_tilts_the_support_normal_and_the_desired_pitch() {
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(
        Noise {
            foothold: 0.0,
            height: 0.0,
            momentum: 0.0,
        },
        1,
    );
    trot.slope = 0.2;
    for k in 0..3 * CYCLE {
        trot.tick(k);
        // Standing on all four feet: a diagonal pair alone only fixes a line, not the plane.
        for leg in 0..4 {
            let x = trot.estimate.foot_position[3 * leg];
            trot.estimate.foot_position[3 * leg + 2] = trot.slope * x;
        }
        ev.step(&trot.estimate, &[1; 4], &trot.diagnostics)
            .expect("finite");
    }
    let a = ev.assessment();
    // Plane z = 0.2 x: normal (-0.2, 0, 1) / |.|, pitch atan(-0.2) in the level frame.
    let n = [-0.2 / 1.04f64.sqrt(), 0.0, 1.0 / 1.04f64.sqrt()];
    for i in 0..3 {
        assert!(
            (a.support_normal[i] - n[i]).abs() < 1e-9,
            "{:?}",
            a.support_normal
        );
    }
    // Steady plane: S = gain = 1, so the desired pitch is halfway to the slope's.
    assert!((a.terrain_complexity_index[1] - 1.0).abs() < 1e-9);
    let expected = 0.5 * (-0.2f64).atan();
    assert!(
        (a.desired_orientation[1] - expected).abs() < 1e-9,
        "{:?}",
        a.desired_orientation
    );
    assert!(a.desired_orientation[0].abs() < 1e-9);
    assert_eq!(a.desired_orientation[2], 0.0);
}

#[test]
fn non_finite_input_is_refused_and_keeps_the_assessment() {
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 3);
    for k in 0..2 * CYCLE + 1 {
        trot.tick(k);
        ev.step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite");
    }
    let before = ev.assessment();
    let mut bad = trot.diagnostics;
    bad.actual_momentum[1] = f64::NAN;
    assert_eq!(
        ev.step(&trot.estimate, &trot.contact, &bad),
        Err(EvalError::NonFinite("diagnostics.actual_momentum"))
    );
    let mut zero = trot.estimate;
    zero.orientation = [0.0; 4];
    assert_eq!(
        ev.step(&zero, &trot.contact, &trot.diagnostics),
        Err(EvalError::ZeroQuaternion)
    );
    assert_eq!(ev.stats().rejected_inputs, 2);
    assert_eq!(ev.assessment(), before);
}

/// A swap in the middle of a cycle starts paper A's normalization again: the two start-up
/// cycles (the first is the one the swap fell in, whose landings are evidence) and the first
/// walking cycle (a window of one, which scores 0 by itself) give the last score from before
/// the swap, since the ground has not changed; then the new walk's window of two scores rough
/// ground again.
#[test]
fn another_controller_instance_starts_the_normalization_again() {
    let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 5);
    let swap_at = 30 * CYCLE + CYCLE / 2;
    let mut after_swap = Vec::new();
    let mut before_swap = None;
    let mut last_cycle = 0;
    for k in 0..swap_at + 6 * CYCLE {
        trot.tick(k);
        trot.diagnostics.controller_instance = if k < swap_at { 1 } else { 2 };
        let a = *ev
            .step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite input");
        if a.gait_cycle != last_cycle {
            last_cycle = a.gait_cycle;
            if k >= swap_at {
                after_swap.push(a);
            } else {
                before_swap = Some(a);
            }
        }
    }
    assert_eq!(ev.stats().walk_restarts, 1);
    let held = before_swap.expect("cycles before the swap");
    assert!(held.complexity.iter().any(|c| *c > 0.0), "{held:?}");
    assert!(after_swap.len() >= 6, "{after_swap:?}");
    for a in &after_swap[..3] {
        assert_eq!(
            (a.complexity, a.foothold_sigma, a.momentum_sigma),
            (held.complexity, held.foothold_sigma, held.momentum_sigma),
            "{after_swap:?}"
        );
    }
    // Then the new walk's own scores: not the held one, and rough ground again.
    assert_ne!(after_swap[3].complexity, held.complexity, "{after_swap:?}");
    assert!(
        after_swap[3..]
            .iter()
            .any(|a| a.complexity.iter().any(|v| *v > 0.0)),
        "{after_swap:?}"
    );
}

/// Legs 0 and 3 start their stance with the cycle, and on the robot their contact rises a few
/// ticks after it. On rising ground it comes just before the cycle ends, in the cycle that
/// already holds their last landing: the same landings, some a little early, must score as
/// they do on time (dropped, they would lose the evidence that early ground is).
#[test]
fn a_landing_just_before_the_cycle_ends_scores_as_one_just_after() {
    const LATE: u64 = 20;
    const EARLY: u64 = 10;
    let cycles = 40;
    let mut trot = Trot::new(ROUGH, 9);
    let ticks: Vec<_> = (0..cycles * CYCLE)
        .map(|k| {
            trot.tick(k);
            (trot.estimate, trot.contact, trot.diagnostics)
        })
        .collect();
    let run = |early_every: u64| {
        let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
        let mut scores = Vec::new();
        let mut last_cycle = 0;
        for (k, (estimate, contact, diagnostics)) in ticks.iter().enumerate() {
            let k = k as u64;
            let (mut estimate, mut contact) = (*estimate, *contact);
            let into_cycle = k % CYCLE;
            let wrap = k - into_cycle;
            let next_wrap = wrap + CYCLE;
            let early = |wrap: u64| wrap > 0 && (wrap / CYCLE).is_multiple_of(early_every);
            for leg in [0, 3] {
                let i = 3 * leg..3 * leg + 3;
                if into_cycle < LATE && !early(wrap) {
                    contact[leg] = 0;
                }
                if early(next_wrap) && next_wrap < cycles * CYCLE && k + EARLY >= next_wrap {
                    // The landing of the next wrap, where and as it will be, EARLY ticks sooner.
                    contact[leg] = 1;
                    let landed = ticks[next_wrap as usize].0.foot_position;
                    estimate.foot_position[i.clone()].copy_from_slice(&landed[i]);
                }
            }
            let a = *ev.step(&estimate, &contact, diagnostics).expect("finite");
            if a.gait_cycle != last_cycle {
                last_cycle = a.gait_cycle;
                scores.push((a.complexity, a.foothold_sigma));
            }
        }
        (scores, ev.stats())
    };
    let (on_time, on_time_stats) = run(u64::MAX);
    let (some_early, stats) = run(3);
    assert_eq!(on_time.len(), some_early.len());
    assert_eq!(stats.ignored_touchdowns, on_time_stats.ignored_touchdowns);
    assert_eq!(on_time, some_early);
    assert!(
        on_time.iter().any(|(c, _)| c[0] > 0.0),
        "rough footholds scored nothing: {on_time:?}"
    );
}

/// A stance foot that hops (in the air long enough to count, then down again) ends no swing:
/// the cycles score as without the hop, and the next landing is still that leg's own.
#[test]
fn a_hop_in_stance_is_not_a_landing() {
    let run = |hop: bool| {
        let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
        let mut trot = Trot::new(ROUGH, 4);
        let mut scores = Vec::new();
        let mut last_cycle = 0;
        for k in 0..30 * CYCLE {
            trot.tick(k);
            let mut contact = trot.contact;
            // Leg 1 stands from 0.5 to 1 of each cycle; it leaves the ground for 60 ms in it.
            if hop && (330..390).contains(&(k % CYCLE)) && k / CYCLE == 12 {
                contact[1] = 0;
            }
            let a = *ev
                .step(&trot.estimate, &contact, &trot.diagnostics)
                .expect("finite");
            if a.gait_cycle != last_cycle {
                last_cycle = a.gait_cycle;
                scores.push(a.foothold_sigma);
            }
        }
        (scores, ev.stats().ignored_touchdowns)
    };
    let (clean, ignored_clean) = run(false);
    let (hopped, ignored) = run(true);
    assert_eq!(ignored, ignored_clean + 1);
    assert_eq!(clean, hopped);
}

/// Paper A's axes are the walk's forward and lateral ones (the controller's commanded yaw):
/// the same walk facing world y scores as facing world x. In world axes a heading of 90°
/// swaps x and y, and a turning walk rotates each leg's offset and the trot's sway between
/// them, which the sliding normalization reads as terrain.
#[test]
fn the_axes_turn_with_the_walk_s_heading() {
    let yaw = std::f64::consts::FRAC_PI_2 + 0.3;
    let (sin, cos) = yaw.sin_cos();
    let turn = |v: &mut [f64], at: usize| {
        let (x, y) = (v[at], v[at + 1]);
        v[at] = cos * x - sin * y;
        v[at + 1] = sin * x + cos * y;
    };
    let mut facing_x = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut turned = Evaluator::new(TerrainConfig::default()).expect("config");
    let mut trot = Trot::new(ROUGH, 11);
    let mut compared = 0;
    for k in 0..30 * CYCLE {
        trot.tick(k);
        let a = *facing_x
            .step(&trot.estimate, &trot.contact, &trot.diagnostics)
            .expect("finite input");
        let (mut estimate, mut diagnostics) = (trot.estimate, trot.diagnostics);
        for leg in 0..4 {
            turn(&mut estimate.foot_position, 3 * leg);
            turn(&mut diagnostics.desired_foothold, 3 * leg);
        }
        turn(&mut diagnostics.desired_momentum, 0);
        turn(&mut diagnostics.actual_momentum, 0);
        estimate.orientation = [(0.5 * yaw).cos(), 0.0, 0.0, (0.5 * yaw).sin()];
        diagnostics.desired_orientation[2] = yaw;
        let b = *turned
            .step(&estimate, &trot.contact, &diagnostics)
            .expect("finite input");
        assert_eq!(a.gait_cycle, b.gait_cycle);
        for (x, y) in [
            (a.complexity, b.complexity),
            (a.foothold_sigma, b.foothold_sigma),
            (a.momentum_sigma, b.momentum_sigma),
        ] {
            for axis in 0..3 {
                assert!((x[axis] - y[axis]).abs() < 1e-9, "tick {k}: {x:?} vs {y:?}");
            }
        }
        compared += usize::from(a.complexity.iter().any(|c| *c > 0.0));
    }
    // Rough ground was scored, not only the start-up zeros.
    assert!(compared > 1000, "{compared}");
}

/// A turning walk scores the same wherever it is: the swing target (held from the swing's
/// last tick) and the touch-down are compared in one heading, the touch-down's. Turned at
/// their own ticks' headings, two positions 100 m from the world origin differ by the turn
/// in between times 100 m, which read as foothold scatter.
#[test]
fn a_turning_walk_far_from_the_origin_scores_as_one_at_it() {
    let yaw_rate = 0.3;
    let walk_at = |origin: [f64; 2]| {
        let mut ev = Evaluator::new(TerrainConfig::default()).expect("config");
        let mut trot = Trot::new(FLAT, 3);
        let mut scores = Vec::new();
        for k in 0..30 * CYCLE {
            trot.tick(k);
            // The trot's body turns in place at `origin`, at 1 kHz.
            let yaw = yaw_rate * k as f64 * 1e-3;
            let (sin, cos) = yaw.sin_cos();
            let place = |v: &mut [f64], at: usize| {
                let (x, y) = (v[at], v[at + 1]);
                v[at] = origin[0] + cos * x - sin * y;
                v[at + 1] = origin[1] + sin * x + cos * y;
            };
            let (mut estimate, mut diagnostics) = (trot.estimate, trot.diagnostics);
            for leg in 0..4 {
                place(&mut estimate.foot_position, 3 * leg);
                place(&mut diagnostics.desired_foothold, 3 * leg);
            }
            estimate.orientation = [(0.5 * yaw).cos(), 0.0, 0.0, (0.5 * yaw).sin()];
            diagnostics.desired_orientation[2] = yaw;
            let a = *ev
                .step(&estimate, &trot.contact, &diagnostics)
                .expect("finite input");
            if scores
                .last()
                .is_none_or(|(cycle, _)| *cycle != a.gait_cycle)
            {
                scores.push((a.gait_cycle, a.foothold_sigma));
            }
        }
        scores
    };
    let here = walk_at([0.0, 0.0]);
    let far = walk_at([100.0, -50.0]);
    assert_eq!(here.len(), far.len());
    for ((cycle, a), (_, b)) in here.iter().zip(&far) {
        for axis in 0..3 {
            assert!(
                (a[axis] - b[axis]).abs() < 1e-6,
                "cycle {cycle}: {a:?} vs {b:?}"
            );
        }
    }
}
