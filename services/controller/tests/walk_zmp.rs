//! The `zmp` variant (paper A's second baseline) really trots: >= 10 m at 0.3-0.5 m/s without
//! falling on flat ground, paper A's regions and paper B's slope, and on every tick of those
//! walks its ZMP (the forces' centre of pressure) lies in the support polygon of the stance
//! feet. Also prints the Table 2 style comparison with `vmc` on paper-a-regions.
//! Run in release: `cargo test --release -p controller --test walk_zmp -- --nocapture`.

mod common;

use controller::input::ControlInput;
use controller::zmp::{SupportPolygon, Zmp};
use controller::zmp_params::ZmpParams;
use controller::{ControlOutput, ControllerError, Vmc, VmcParams, WholeBody};
use nalgebra::Vector2;
use shared_types::TerrainAssessment;
use sim_plant::Scenario;

use common::{WalkOptions, WalkResult};

/// Running mean / variance (Welford).
#[derive(Debug, Clone, Copy, Default)]
struct Stat {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Stat {
    fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    fn std(&self) -> f64 {
        if self.n < 2 {
            f64::NAN
        } else {
            (self.m2 / (self.n - 1) as f64).sqrt()
        }
    }
}

/// Paper A's region boundaries along x on paper-a-regions (sim_plant's scenario).
const REGION_BOUNDS: [f64; 3] = [4.0, 10.0, 16.0];

fn region(x: f64) -> usize {
    REGION_BOUNDS.iter().filter(|b| x >= **b).count()
}

/// Wraps a controller, recording paper A's stability measures per region: the roll angle
/// (its error against level) and the lateral momentum error, desired - actual, from the
/// diagnostics the terrain evaluator reads. For `Zmp` it also checks the ZMP every tick.
struct Recorder<W: WholeBody> {
    inner: W,
    roll: [Stat; 4],
    lateral: [Stat; 4],
    check: fn(&W, &mut ZmpCheck),
    zmp: ZmpCheck,
    /// Print a line every 40 ms (the tuning probe).
    trace: bool,
}

#[derive(Debug, Default, Clone, Copy)]
struct ZmpCheck {
    ticks: u64,
    /// Ticks where the desired ZMP was outside the polygon and got clamped.
    clamped: u64,
    /// Largest distance of the realised ZMP outside the shrunk support polygon, m.
    max_outside: f64,
    /// Largest distance between the forces' centre of pressure and the realised ZMP, m.
    max_cop_error: f64,
}

impl<W: WholeBody> Recorder<W> {
    fn new(inner: W, check: fn(&W, &mut ZmpCheck)) -> Self {
        Self {
            inner,
            roll: [Stat::default(); 4],
            lateral: [Stat::default(); 4],
            check,
            zmp: ZmpCheck::default(),
            trace: false,
        }
    }
}

impl<W: WholeBody> WholeBody for Recorder<W> {
    fn tick(
        &mut self,
        t: f64,
        input: &ControlInput,
        terrain: Option<&TerrainAssessment>,
        instance: u64,
    ) -> ControlOutput {
        let out = self.inner.tick(t, input, terrain, instance);
        (self.check)(&self.inner, &mut self.zmp);
        if self.trace && ((t * 500.0).round() as u64).is_multiple_of(20) {
            let (roll, pitch, _) = input.orientation.euler_angles();
            let d = &out.diagnostics;
            println!(
                "t {t:.2} x {:.2} z {:.3} vx {:.2} roll {roll:.3} pitch {pitch:.3} stance {:?} fz {:.0?}",
                input.position.x,
                input.position.z,
                input.velocity.x,
                d.stance,
                [
                    d.foot_force[2],
                    d.foot_force[5],
                    d.foot_force[8],
                    d.foot_force[11]
                ]
            );
        }
        // Only while walking (the command ramp has started).
        if out.diagnostics.desired_momentum[0] > 0.0 {
            let r = region(input.position.x);
            let (roll, _, _) = input.orientation.euler_angles();
            self.roll[r].add(roll);
            let d = &out.diagnostics;
            self.lateral[r].add(d.desired_momentum[1] - d.actual_momentum[1]);
        }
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

fn check_zmp(zmp: &Zmp, c: &mut ZmpCheck) {
    let Some(d) = zmp.last_distribution() else {
        return;
    };
    c.ticks += 1;
    let margin = zmp.params().zmp_margin;
    let polygon = SupportPolygon::new(&d.feet, &d.stance, margin).expect("a stance foot");
    c.max_outside = c.max_outside.max((polygon.clamp(&d.zmp) - d.zmp).norm());
    if (d.zmp - d.zmp_desired).norm() > 1e-9 {
        c.clamped += 1;
    }
    let total: f64 = d.forces.iter().map(|f| f.z).sum();
    if total > 1.0 {
        let cop: Vector2<f64> = d
            .feet
            .iter()
            .zip(&d.forces)
            .map(|(p, f)| p * f.z)
            .sum::<Vector2<f64>>()
            / total;
        c.max_cop_error = c.max_cop_error.max((cop - d.zmp).norm());
    }
    // The same friction pyramid the controller enforces, in the plane frame.
    let mu = zmp.params().mu;
    for f in &d.forces {
        assert!(
            f.x.abs() <= mu * f.z + 1e-9 && f.y.abs() <= mu * f.z + 1e-9,
            "outside the friction pyramid: {f:?}"
        );
    }
}

fn no_check<W>(_: &W, _: &mut ZmpCheck) {}

fn zmp_params(speed: f64) -> ZmpParams {
    ZmpParams {
        velocity: [speed, 0.0],
        ..ZmpParams::default()
    }
}

fn walk_zmp(scenario: Scenario, speed: f64, seconds: f64) -> (WalkResult, Recorder<Zmp>) {
    let zmp = Zmp::new(common::a1(), zmp_params(speed)).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::new(zmp, check_zmp);
    let r = common::walk_controller(
        common::a1(),
        scenario,
        &mut rec,
        seconds,
        &WalkOptions::default(),
    );
    (r, rec)
}

fn check(scenario: Scenario, speed: f64, seconds: f64) {
    let (r, rec) = walk_zmp(scenario, speed, seconds);
    println!("zmp {scenario} @ {speed} m/s: {r:?}");
    println!("zmp check: {:?}", rec.zmp);
    assert!(r.fell_at.is_none(), "fell: {r:?}");
    assert!(r.distance >= 10.0, "walked only {:.2} m", r.distance);
    assert!(r.min_height_ratio > 0.6 && r.max_roll < 0.6 && r.max_pitch < 0.6);
    assert!(
        (0.3..=0.55).contains(&r.cruise_speed),
        "cruise {:.3} m/s",
        r.cruise_speed
    );
    // Really stepping, not sliding: every foot lifted off about once per gait cycle.
    let cycles = (seconds / 0.45) as u32;
    assert!(
        r.liftoffs
            .iter()
            .all(|&n| n + 5 >= cycles && n <= cycles + 5),
        "{:?}",
        r.liftoffs
    );
    assert!(r.max_clearance > 0.04, "feet barely left the ground");
    // The ZMP criterion held on every tick: the centre of pressure is the clamped ZMP and
    // lies in the (shrunk) support polygon.
    let z = rec.zmp;
    assert!(z.ticks as f64 > 0.9 * seconds * 500.0, "{z:?}");
    assert!(z.max_outside < 1e-9, "ZMP left the support polygon: {z:?}");
    assert!(z.max_cop_error < 1e-6, "centre of pressure != ZMP: {z:?}");
}

#[test]
fn zmp_trots_ten_metres_on_flat() {
    check(Scenario::Flat, 0.5, 25.0);
}

#[test]
fn zmp_trots_ten_metres_on_paper_a_regions() {
    check(Scenario::PaperARegions, 0.5, 30.0);
}

#[test]
fn zmp_trots_ten_metres_up_paper_b_slope() {
    check(Scenario::PaperBSlope, 0.5, 30.0);
}

/// `zmp` and `vmc`, same command (0.5 m/s), same harness, 50 s, both walk paper A's four
/// regions without falling, each measured over more than 1000 ticks of every region; paper A's
/// Table 2 measures (std of the roll error and of the lateral momentum error, per region) are
/// printed side by side. No ordering of the two is asserted: docs/results.md finds none that
/// holds on every seed (vmc's roll is above zmp's on the mean only). The `vmc` run is
/// `common::walk_with`'s (same params and plant), wrapped to record.
#[test]
fn zmp_and_vmc_both_walk_and_are_measured_in_all_four_paper_a_regions() {
    let seconds = 50.0;
    let (rz, zmp) = walk_zmp(Scenario::PaperARegions, 0.5, seconds);
    let vmc_params = VmcParams {
        velocity: [0.5, 0.0],
        ..VmcParams::default()
    };
    let vmc = Vmc::new(common::a1(), vmc_params).unwrap_or_else(|e| panic!("{e}"));
    let mut vmc = Recorder::new(vmc, no_check);
    let rv = common::walk_controller(
        common::a1(),
        Scenario::PaperARegions,
        &mut vmc,
        seconds,
        &WalkOptions::default(),
    );
    println!("zmp: {rz:?}\nvmc: {rv:?}");
    println!("| algorithm | region | roll std (rad) | lateral momentum error std (kg m/s) |");
    println!("|---|---|---|---|");
    for (name, roll, lat) in [
        ("vmc", &vmc.roll, &vmc.lateral),
        ("zmp", &zmp.roll, &zmp.lateral),
    ] {
        for k in 0..4 {
            println!(
                "| {name} | {} | {:.4} | {:.4} |",
                k + 1,
                roll[k].std(),
                lat[k].std()
            );
        }
    }
    println!(
        "cruise speed (last 10 s): zmp {:.3} m/s, vmc {:.3} m/s; distance zmp {:.2} m, vmc {:.2} m",
        rz.cruise_speed, rv.cruise_speed, rz.distance, rv.distance
    );
    println!("zmp check: {:?}", zmp.zmp);
    assert!(rz.fell_at.is_none(), "zmp fell: {rz:?}");
    assert!(rv.fell_at.is_none(), "vmc fell: {rv:?}");
    // Every region was reached and measured, by both.
    for (name, rec_roll, rec_lateral) in [
        ("zmp", &zmp.roll, &zmp.lateral),
        ("vmc", &vmc.roll, &vmc.lateral),
    ] {
        for k in 0..4 {
            let (roll, lateral) = (rec_roll[k], rec_lateral[k]);
            assert!(
                roll.n > 1000 && lateral.n == roll.n,
                "{name}: region {} measured over {} ticks",
                k + 1,
                roll.n
            );
            assert!(
                roll.std().is_finite() && lateral.std().is_finite(),
                "{name}: region {}",
                k + 1
            );
        }
    }
}

/// A non-finite input gives a damping-only command (no torque, no position gain).
#[test]
fn non_finite_input_gives_damping_only() {
    let plant = common::plant(Scenario::Flat);
    let mut zmp = Zmp::new(common::a1(), ZmpParams::default()).expect("builds");
    let mut input = common::input_of(&plant, plant.state());
    let ok = zmp.tick(0.0, &input, 1);
    assert!(
        ok.command.tau_ff.iter().any(|t| t.abs() > 0.1),
        "stands on torques"
    );
    input.velocity.x = f64::NAN;
    let out = zmp.tick(0.002, &input, 1);
    assert!(out.command.tau_ff.iter().all(|t| *t == 0.0));
    assert!(out.command.kp.iter().all(|k| *k == 0.0));
    assert!(out.command.kd.iter().all(|k| *k > 0.0));
}

#[test]
fn bad_params_are_rejected() {
    for params in [
        ZmpParams {
            mu: 0.0,
            ..ZmpParams::default()
        },
        ZmpParams {
            dcm_gain: f64::NAN,
            ..ZmpParams::default()
        },
        ZmpParams {
            attitude_follows_plane: [0.0, 1.5],
            ..ZmpParams::default()
        },
        ZmpParams {
            com_height: Some(-0.2),
            ..ZmpParams::default()
        },
    ] {
        assert!(Zmp::new(common::a1(), params).is_err(), "{params:?}");
    }
    let from_toml: ZmpParams = toml::from_str("mu = 0.7\nvelocity = [0.3, 0.0]").expect("parses");
    assert_eq!(from_toml.mu, 0.7);
    assert!(toml::from_str::<ZmpParams>("not_a_field = 1").is_err());
}
