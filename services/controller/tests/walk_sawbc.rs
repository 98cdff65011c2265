//! Paper B's `sawbc` and its fixed-stiffness baselines `hp` and `sp` really trot on paper B's
//! robot: >= 10 m at 0.3-0.5 m/s on flat, paper-a-regions and paper-b-slope without falling
//! (trunk above 60 % of standing height, |roll|, |pitch| < 0.6 rad), QP failures 0, every foot
//! lifting off about once per gait cycle; and they recover from paper B's lateral push.
//! Run in release: `cargo test --release -p controller --test walk_sawbc -- --nocapture`.

mod common;

use common::{WalkOptions, WalkResult};
use controller::sawbc::{Sawbc, SawbcParams, StiffnessMode};
use controller::{ControlInput, ControlOutput, ControllerError, WholeBody};
use shared_types::TerrainAssessment;
use sim_plant::{Push, Scenario};

const MODES: [StiffnessMode; 3] = [
    StiffnessMode::Adaptive,
    StiffnessMode::FixedHigh,
    StiffnessMode::FixedSoft,
];

/// One tick's record of the closed loop.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    roll: f64,
    pitch: f64,
    yaw: f64,
    kv: [f64; 6],
    ext: [f64; 6],
    /// TAAC roll and pitch targets: the errors Table 2 measures are roll - roll_d and
    /// pitch - pitch_d (the heading is held, so yaw's deviation is its own).
    roll_d: f64,
    pitch_d: f64,
    /// D_com² / (K_0 + K_v) per axis: the damping ratio's square, up to the inertia.
    damping_ratio_sq: [f64; 6],
}

/// Records the trunk attitude and the stiffness of every tick of the wrapped controller.
struct Recorder {
    inner: Sawbc,
    log: Vec<Sample>,
}

impl WholeBody for Recorder {
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        let out = self.inner.tick(t, input, terrain, instance);
        let (roll, pitch, yaw) = input.orientation.euler_angles();
        // What the recording shows is the impedance the tick used.
        let (k, d) = (
            out.diagnostics.impedance_stiffness,
            out.diagnostics.impedance_damping,
        );
        assert_eq!(k, self.inner.stiffness(), "t = {t}");
        assert_eq!(d, self.inner.damping(), "t = {t}");
        self.log.push(Sample {
            t,
            roll,
            pitch,
            yaw,
            kv: self.inner.stiffness_variation(),
            ext: self.inner.external_wrench(),
            roll_d: self.inner.probe().roll_pitch_des[0],
            pitch_d: self.inner.probe().roll_pitch_des[1],
            damping_ratio_sq: std::array::from_fn(|a| d[a] * d[a] / k[a]),
        });
        out
    }

    fn uses_terrain(&self) -> bool {
        self.inner.uses_terrain()
    }

    fn qp_failures(&self) -> u64 {
        self.inner.qp_failures()
    }

    fn set_command(&mut self, velocity: [f64; 2], yaw_rate: f64) {
        self.inner.set_command(velocity, yaw_rate);
    }

    fn walk_command(&self) -> ([f64; 2], f64) {
        self.inner.walk_command()
    }

    fn set_gait_timing(&mut self, period: f64, duty: f64) -> Result<(), ControllerError> {
        self.inner.set_gait_timing(period, duty)
    }

    fn gait_timing(&self) -> (f64, f64) {
        self.inner.gait_timing()
    }
}

fn params() -> SawbcParams {
    SawbcParams {
        velocity: [0.45, 0.0],
        ..SawbcParams::default()
    }
}

fn run(
    mode: StiffnessMode,
    scenario: Scenario,
    seconds: f64,
    pushes: Vec<Push>,
) -> (WalkResult, Recorder) {
    run_with(params(), mode, scenario, seconds, pushes)
}

fn run_with(
    params: SawbcParams,
    mode: StiffnessMode,
    scenario: Scenario,
    seconds: f64,
    pushes: Vec<Push>,
) -> (WalkResult, Recorder) {
    let inner = Sawbc::new(common::paper_b(), params, mode).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder {
        inner,
        log: Vec::with_capacity((seconds * 500.0) as usize + 10),
    };
    let options = WalkOptions {
        encoders: false,
        pushes,
    };
    let r = common::walk_controller(common::paper_b(), scenario, &mut rec, seconds, &options);
    (r, rec)
}

/// The walking checks shared with tests/walk.rs: no fall, `min_distance` covered at a cruise
/// speed of 0.3-0.5 m/s, no QP fallback, and every foot lifting off at least once per gait
/// cycle (slack max(5, cycles / 10)) and at most 1.5 times per cycle. A foot that lands in
/// the last tenth of its swing supports the body at once (`early_contact_after`); without
/// that, hp's rear feet bounced at touch-down on paper-b-slope, 225 and 216 lift-offs in 122
/// cycles (docs/papers.md). With it, and with the plant's joint end stops, the most is 138.
fn check_walk(name: &str, r: &WalkResult, p: &SawbcParams, seconds: f64, min_distance: f64) {
    assert!(r.fell_at.is_none(), "{name} fell: {r:?}");
    assert!(
        r.distance >= min_distance,
        "{name} walked only {:.2} m",
        r.distance
    );
    assert!(
        (0.3..=0.5).contains(&r.cruise_speed),
        "{name} cruise speed {:.3}",
        r.cruise_speed
    );
    assert!(r.min_height_ratio > 0.6 && r.max_roll < 0.6 && r.max_pitch < 0.6);
    assert_eq!(r.qp_failures, 0, "{name}: QP fell back");
    let cycles = (seconds / p.gait_period) as u32;
    let slack = (cycles / 10).max(5);
    assert!(
        r.liftoffs
            .iter()
            .all(|&n| n + slack >= cycles && 2 * n <= 3 * cycles),
        "{name}: lift-offs {:?} for {cycles} cycles",
        r.liftoffs
    );
    assert!(
        r.max_clearance > 0.04,
        "{name}: feet barely left the ground"
    );
}

fn walks_with(
    mode: StiffnessMode,
    scenario: Scenario,
    p: SawbcParams,
    seconds: f64,
    min_distance: f64,
) {
    let (r, _) = run_with(p, mode, scenario, seconds, Vec::new());
    let name = format!("{} on {scenario}", mode.variant_name());
    println!(
        "{name} ({:.2} m/s, {seconds} s): distance {:.2} m, mean {:.3} m/s, cruise {:.3} m/s, \
         max |roll| {:.3}, max |pitch| {:.3}, min height {:.3}, lift-offs {:?} ({} cycles), \
         clearance {:.3}, qp failures {}",
        p.velocity[0],
        r.distance,
        r.mean_speed,
        r.cruise_speed,
        r.max_roll,
        r.max_pitch,
        r.min_height_ratio,
        r.liftoffs,
        (seconds / p.gait_period) as u32,
        r.max_clearance,
        r.qp_failures
    );
    check_walk(&name, &r, &p, seconds, min_distance);
}

/// >= 10 m at 0.45 m/s.
fn walks(mode: StiffnessMode, scenario: Scenario) {
    walks_with(mode, scenario, params(), 28.0, 10.0);
}

/// Paper B's slope course (0.4 rad for 2-7 m, 0.2 rad for 7-12 m, flat after) as a whole: at
/// 0.32 m/s for 55 s the trunk must pass 12.5 m (all four feet beyond the slopes); 0.32, not
/// 0.3, because the legs' passive damping keeps the flat cruise ~2 % below the command. The QP's
/// friction coefficient is 0.6 for that course's ground (0.8; tan 0.4 = 0.42), as vmc's
/// `climbs_the_whole_paper_b_slope`.
fn climbs_the_slope(mode: StiffnessMode) {
    let mut p = SawbcParams {
        velocity: [0.32, 0.0],
        ..SawbcParams::default()
    };
    p.qp.mu = 0.6;
    walks_with(mode, Scenario::PaperBSlope, p, 55.0, 12.5);
}

#[test]
fn sawbc_trots_on_flat() {
    walks(StiffnessMode::Adaptive, Scenario::Flat);
}
#[test]
fn hp_trots_on_flat() {
    walks(StiffnessMode::FixedHigh, Scenario::Flat);
}
#[test]
fn sp_trots_on_flat() {
    walks(StiffnessMode::FixedSoft, Scenario::Flat);
}
#[test]
fn sawbc_trots_on_paper_a_regions() {
    walks(StiffnessMode::Adaptive, Scenario::PaperARegions);
}
#[test]
fn hp_trots_on_paper_a_regions() {
    walks(StiffnessMode::FixedHigh, Scenario::PaperARegions);
}
#[test]
fn sp_trots_on_paper_a_regions() {
    walks(StiffnessMode::FixedSoft, Scenario::PaperARegions);
}
#[test]
fn sawbc_climbs_the_whole_paper_b_slope() {
    climbs_the_slope(StiffnessMode::Adaptive);
}
#[test]
fn hp_climbs_the_whole_paper_b_slope() {
    climbs_the_slope(StiffnessMode::FixedHigh);
}
#[test]
fn sp_climbs_the_whole_paper_b_slope() {
    climbs_the_slope(StiffnessMode::FixedSoft);
}

/// Standard deviation of `f` over the samples in [t0, t1).
fn std_of(log: &[Sample], t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let v: Vec<f64> = log
        .iter()
        .filter(|s| s.t >= t0 && s.t < t1)
        .map(f)
        .collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// Time after `t0` from which the roll error |roll - roll_d| (roll_d: the TAAC target)
/// stays within `band` (rad) until `t1`.
fn settling(log: &[Sample], t0: f64, t1: f64, band: f64) -> f64 {
    log.iter()
        .filter(|s| s.t >= t0 && s.t < t1 && (s.roll - s.roll_d).abs() > band)
        .map(|s| s.t - t0)
        .fold(0.0, f64::max)
}

/// Paper B's anti-disturbance test: 100 N lateral for 0.2 s mid-walk on flat.
#[test]
fn recovers_from_the_lateral_push_and_stiffness_adapts() {
    let seconds = 28.0;
    let t_push = 14.0;
    let window = (t_push, t_push + 3.0);
    let mut stats = [[0.0; 4]; 3];
    for (m, mode) in MODES.into_iter().enumerate() {
        let push = Push::paper_b_lateral(t_push);
        let (r, rec) = run(mode, Scenario::Flat, seconds, vec![push]);
        let name = mode.variant_name();
        let log = &rec.log;
        let deg = 180.0 / std::f64::consts::PI;
        let (sr, sp, sy) = (
            std_of(log, window.0, window.1, |s| s.roll - s.roll_d) * deg,
            std_of(log, window.0, window.1, |s| s.pitch - s.pitch_d) * deg,
            std_of(log, window.0, window.1, |s| s.yaw) * deg,
        );
        let before = std_of(log, t_push - 3.0, t_push, |s| s.roll - s.roll_d) * deg;
        let max_roll = log
            .iter()
            .filter(|s| s.t >= window.0 && s.t < window.1)
            .map(|s| s.roll.abs())
            .fold(0.0, f64::max);
        let settle = settling(log, t_push, window.1, 0.02);
        stats[m] = [sr, sp, sy, settle];
        let ext_peak = log
            .iter()
            .filter(|s| s.t >= t_push && s.t < t_push + 0.4)
            .map(|s| s.ext[1])
            .fold(f64::MIN, f64::max);
        // K_v range over the push window and over steady walking before it.
        let kv_range = |t0: f64, t1: f64, axis: usize| {
            let v = log
                .iter()
                .filter(|s| s.t >= t0 && s.t < t1)
                .map(|s| s.kv[axis]);
            let (lo, hi) = v.fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            (lo, hi)
        };
        let kv_push: Vec<(f64, f64)> = (0..6).map(|a| kv_range(window.0, window.1, a)).collect();
        let kv_steady: Vec<(f64, f64)> =
            (0..6).map(|a| kv_range(t_push - 3.0, t_push, a)).collect();
        println!(
            "{name} push: distance {:.2} m, cruise {:.3} m/s, fell {:?}, roll std {sr:.3} deg \
             (before push {before:.3}), pitch std {sp:.3}, yaw std {sy:.3}, max |roll| {max_roll:.3} rad, \
             |roll error| > 0.02 rad until +{settle:.3} s, observer peak T_e,y {ext_peak:.1} N",
            r.distance, r.cruise_speed, r.fell_at
        );
        println!("{name} K_v (min, max) in push window: {kv_push:.1?}");
        println!("{name} K_v (min, max) steady before: {kv_steady:.1?}");
        assert!(r.fell_at.is_none(), "{name} fell after the push: {r:?}");
        assert!(r.distance >= 10.0, "{name} walked only {:.2} m", r.distance);
        assert_eq!(r.qp_failures, 0, "{name}");
        // The observer sees the push (100 N, low-passed at 20 1/s over 0.2 s).
        assert!(ext_peak > 50.0, "{name}: observer peak {ext_peak}");
        let p = params();
        for s in log {
            for a in 0..6 {
                assert!(
                    s.kv[a] >= p.kv_min[a] && s.kv[a] <= p.kv_max()[a] && s.kv[a].is_finite(),
                    "{name}: K_v out of bounds {:?}",
                    s.kv
                );
                // Every mode keeps sp's damping ratio, however its stiffness moves.
                let sp_ratio = p.d_com[a] * p.d_com[a] / p.k_soft[a];
                assert!(
                    (s.damping_ratio_sq[a] / sp_ratio - 1.0).abs() < 1e-9,
                    "{name}: damping ratio off sp's on axis {a}: {:?}",
                    s.damping_ratio_sq
                );
            }
        }
        if mode == StiffnessMode::Adaptive {
            // The lateral stiffness moves clearly more under the push than in steady walking.
            let swing = |(lo, hi): (f64, f64)| hi - lo;
            assert!(
                swing(kv_push[1]) > 0.2 * p.kv_max()[1]
                    && swing(kv_push[1]) > 2.0 * swing(kv_steady[1]),
                "{name}: K_v,y did not adapt: {:?} vs {:?}",
                kv_push[1],
                kv_steady[1]
            );
        } else {
            assert!(
                log.iter().all(|s| s.kv == [0.0; 6]),
                "{name}: fixed stiffness changed"
            );
        }
    }
    print_ranking("flat", &stats);
    // Paper B's recovery time: sawbc gets its roll error back within 0.02 rad before sp (the
    // same controller without the adaptation), and its roll standard deviation is below sp's.
    // hp is not compared: this one push at one gait phase puts hp 4 ms ahead, and on the full
    // graph each of the three push phases has a different first (docs/results.md).
    let [si, hp, sp] = stats;
    assert!(
        si[3] < sp[3],
        "recovery time: sawbc {:.3}, hp {:.3}, sp {:.3}",
        si[3],
        hp[3],
        sp[3]
    );
    assert!(
        si[0] < sp[0],
        "roll std: sawbc {:.3}, sp {:.3}",
        si[0],
        sp[0]
    );
    // Sanity of the recovery itself (not the paper's absolute numbers).
    assert!(si[3] > 0.2 && si[3] < 2.5, "sawbc recovery {:.3} s", si[3]);
}

fn print_ranking(terrain: &str, stats: &[[f64; 4]; 3]) {
    for (mode, s) in MODES.iter().zip(stats) {
        println!(
            "{terrain} push, {}: std roll {:.3} pitch {:.3} yaw {:.3} deg, roll error within \
             0.02 rad after {:.3} s",
            mode.variant_name(),
            s[0],
            s[1],
            s[2],
            s[3]
        );
    }
}

/// Paper B's push on its rugged course (at 14 s the trunk is near the end of the 0.2 rad
/// ramp): sawbc has a lower roll standard deviation in the 3 s after it than sp. hp's roll,
/// pitch, yaw and recovery are as low or lower here and are not compared (docs/papers.md).
#[test]
fn lateral_push_on_paper_b_rugged_sawbc_oscillates_least() {
    let t_push = 14.0;
    let mut stats = [[0.0; 4]; 3];
    for (m, mode) in MODES.into_iter().enumerate() {
        let push = Push::paper_b_lateral(t_push);
        let (r, rec) = run(mode, Scenario::PaperBRugged, t_push + 4.0, vec![push]);
        let log = &rec.log;
        let name = mode.variant_name();
        assert!(r.fell_at.is_none(), "{name} fell after the push: {r:?}");
        assert_eq!(r.qp_failures, 0, "{name}");
        let deg = 180.0 / std::f64::consts::PI;
        let w = (t_push, t_push + 3.0);
        stats[m] = [
            std_of(log, w.0, w.1, |s| s.roll - s.roll_d) * deg,
            std_of(log, w.0, w.1, |s| s.pitch - s.pitch_d) * deg,
            std_of(log, w.0, w.1, |s| s.yaw) * deg,
            settling(log, w.0, w.1, 0.02),
        ];
    }
    print_ranking("paper-b-rugged", &stats);
    let [si, hp, sp] = stats;
    assert!(
        si[0] < sp[0],
        "roll std: sawbc {:.3}, hp {:.3}, sp {:.3}",
        si[0],
        hp[0],
        sp[0]
    );
}
