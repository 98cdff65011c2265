//! A swap's hand-over in-process: a fresh controller takes over a trotting robot from another's
//! newest diagnostics, runs in shadow (its commands computed, not applied) for a gait half
//! cycle, then becomes the active one; ten times between two variants (`vmc` and
//! `terrain-vmc`, `vmc` and `zmp`), and the robot keeps trotting. The torque step at a switch is
//! compared with the largest step between normal ticks.

mod common;

use controller::zmp::Zmp;
use controller::zmp_params::ZmpParams;
use controller::{ControlOutput, Vmc, VmcParams, WholeBody};
use sim_plant::{Actuation, Scenario};

#[derive(Debug, Clone, Copy)]
enum Kind {
    Vmc,
    TerrainVmc,
    Zmp,
}

fn fresh(kind: Kind) -> Box<dyn WholeBody> {
    let params = VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    };
    match kind {
        Kind::Vmc => Box::new(Vmc::new(common::a1(), params).expect("builds")),
        Kind::TerrainVmc => Box::new(Vmc::terrain_aware(common::a1(), params).expect("builds")),
        Kind::Zmp => {
            let params = ZmpParams {
                velocity: [0.5, 0.0],
                ..ZmpParams::default()
            };
            Box::new(Zmp::new(common::a1(), params).expect("builds"))
        }
    }
}

fn actuation(out: &ControlOutput) -> Actuation {
    sim_plant::wire::actuation(&out.command)
}

/// Torque a command gives at the current joint state.
fn torque(a: &Actuation, q: &[f64; 12], qd: &[f64; 12]) -> [f64; 12] {
    std::array::from_fn(|j| {
        a.tau_ff[j] + a.kp[j] * (a.q_des[j] - q[j]) + a.kd[j] * (a.qd_des[j] - qd[j])
    })
}

#[test]
fn ten_hand_overs_between_vmc_and_terrain_vmc_keep_the_robot_trotting() {
    ten_hand_overs(Kind::Vmc, Kind::TerrainVmc);
}

#[test]
fn ten_hand_overs_between_vmc_and_zmp_keep_the_robot_trotting() {
    ten_hand_overs(Kind::Vmc, Kind::Zmp);
}

/// Starts with `first`, then swaps to `second` and back every 2 s.
fn ten_hand_overs(first: Kind, second: Kind) {
    let mut plant = common::plant(Scenario::Flat);
    let mut controller = fresh(first);
    let mut on_second = false;
    let mut last: Option<ControlOutput> = None;
    let mut max_normal_step: f64 = 0.0;
    let mut max_swap_step: f64 = 0.0;
    let mut swaps = 0;
    // Shadow ticks: a swing that was under way at the hand-over ends within half a gait cycle
    // (0.225 s), after which the new controller's own lift-off points are exact.
    const SHADOW: u64 = 150;
    let mut shadow: Option<(Box<dyn WholeBody>, u64)> = None;
    let start_x = plant.state().base_pos.x;
    // Mean trunk height over the second before the first swap and over the run's last second.
    let (mut before_swaps, mut at_end) = (0.0, 0.0);
    for tick in 0..22_000u64 {
        if tick % 2 == 0 {
            let state = *plant.state();
            let input = common::input_of(&plant, &state);
            if tick >= 2_000
                && tick % 2_000 == 0
                && swaps < 10
                && let Some(prev) = last
            {
                on_second = !on_second;
                let kind = if on_second { second } else { first };
                let mut next = fresh(kind);
                assert!(
                    next.take_over(&prev.diagnostics),
                    "a fresh {kind:?} takes over"
                );
                shadow = Some((next, 0));
            }
            let mut swap_now = false;
            if let Some((next, ticks)) = shadow.as_mut() {
                *ticks += 1;
                if *ticks > SHADOW {
                    if let Some((next, _)) = shadow.take() {
                        controller = next;
                    }
                    swaps += 1;
                    swap_now = true;
                } else {
                    next.tick(plant.time(), &input, None, 2);
                }
            }
            let out = controller.tick(plant.time(), &input, None, 1);
            let (q, qd): ([f64; 12], [f64; 12]) = (state.q.into(), state.qd.into());
            if let Some(prev) = last {
                let before = torque(&actuation(&prev), &q, &qd);
                let after = torque(&actuation(&out), &q, &qd);
                let step = before
                    .iter()
                    .zip(after)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if swap_now {
                    max_swap_step = max_swap_step.max(step);
                } else if tick > 2_000 {
                    max_normal_step = max_normal_step.max(step);
                }
            }
            last = Some(out);
        }
        let a = last.as_ref().map(actuation);
        plant.advance(a.as_ref());
        let s = plant.state();
        match tick {
            1_000..2_000 => before_swaps += s.base_pos.z / 1000.0,
            21_000.. => at_end += s.base_pos.z / 1000.0,
            _ => {}
        }
        let (roll, pitch, _) = s.base_quat.euler_angles();
        assert!(
            roll.abs() < 0.6 && pitch.abs() < 0.6 && s.base_pos.z > 0.6 * 0.28,
            "{first:?} / {second:?}: fell at {:.2} s",
            plant.time()
        );
    }
    let distance = plant.state().base_pos.x - start_x;
    println!(
        "10 hand-overs {first:?} / {second:?}: distance {distance:.2} m, largest torque step at a hand-over \
         {max_swap_step:.2} N m, between normal ticks {max_normal_step:.2} N m; trunk height \
         {before_swaps:.4} m before the swaps, {at_end:.4} m after them"
    );
    assert_eq!(swaps, 10);
    // Every controller holds the standing pose's height: the swaps do not add up offsets.
    assert!(
        (at_end - before_swaps).abs() < 0.003,
        "trunk height {before_swaps:.4} m before the swaps, {at_end:.4} m after them"
    );
    assert!(distance > 8.0, "kept trotting: {distance:.2} m in 22 s");
    // The hand-over is no harsher than the gait's own touch-down / lift-off switches.
    assert!(
        max_swap_step <= max_normal_step,
        "hand-over step {max_swap_step:.2} N m > normal {max_normal_step:.2} N m"
    );
}
