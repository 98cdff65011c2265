use super::*;
use crate::terrain::{Scenario, TerrainConfig};

const DT: f64 = 5.0e-4;
const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// A point mass carrying one foot sphere, integrated with semi-implicit Euler at the plant's
/// 0.5 ms substep. Returns the final state and the largest penetration seen.
struct Sim {
    mass: f64,
    p: Vector3<f64>,
    v: Vector3<f64>,
    foot: FootContact,
    max_penetration: f64,
    last: Option<ContactOutput>,
}

impl Sim {
    fn new(mass: f64, p: Vector3<f64>, v: Vector3<f64>) -> Self {
        Self {
            mass,
            p,
            v,
            foot: FootContact::new(),
            max_penetration: f64::NEG_INFINITY,
            last: None,
        }
    }

    fn run(&mut self, terrain: &Terrain, extra: Vector3<f64>, seconds: f64) {
        let params = ContactParams::default();
        for _ in 0..(seconds / DT).round() as usize {
            let c = self.foot.step(&params, terrain, &self.p, &self.v);
            self.max_penetration = self.max_penetration.max(c.penetration);
            let a = (c.force + extra) / self.mass + G;
            self.v += a * DT;
            self.p += self.v * DT;
            assert!(self.p.iter().all(|x| x.is_finite()), "diverged");
            self.last = Some(c);
        }
    }
}

fn slope_terrain(friction: Option<f64>) -> Terrain {
    let cfg = TerrainConfig {
        friction,
        ..TerrainConfig::named(Scenario::PaperBSlope, 0)
    };
    Terrain::new(&cfg).expect("valid")
}

/// Centre of a sphere resting untouched on the paper-B slope at x (0.4 rad plane).
fn on_slope(x: f64) -> Vector3<f64> {
    let t = slope_terrain(None);
    let s = t.surface(x, 0.0);
    let q = Vector3::new(x, 0.0, s.height);
    q + s.normal * ContactParams::default().foot_radius
}

#[test]
fn no_force_above_ground() {
    let t = Terrain::flat();
    let mut foot = FootContact::new();
    let p = Vector3::new(0.3, -0.1, 0.0201);
    let c = foot.step(
        &ContactParams::default(),
        &t,
        &p,
        &Vector3::new(0.0, 0.0, -1.0),
    );
    assert!(!c.in_contact);
    assert_eq!(c.force, Vector3::zeros());
    assert_eq!(c.normal_force, 0.0);
    assert!((c.penetration + 1e-4).abs() < 1e-12);
    assert_eq!(foot.anchor(), None);
}

#[test]
fn force_is_continuous_at_touchdown() {
    // Falling at 0.5 m/s and sliding at 0.3 m/s: the force still starts from zero.
    let t = Terrain::flat();
    let params = ContactParams::default();
    let v = Vector3::new(0.3, 0.0, -0.5);
    let mut foot = FootContact::new();
    let mut previous = 0.0;
    for i in 0..2000 {
        let depth = -1e-4 + 1e-7 * f64::from(i);
        let p = Vector3::new(0.0, 0.0, params.foot_radius - depth);
        let f = foot.step(&params, &t, &p, &v).force.norm();
        assert!(
            (f - previous).abs() < 0.05,
            "jump of {} N at depth {depth}",
            f - previous
        );
        previous = f;
    }
    assert!(previous > 0.0);
}

#[test]
fn ground_never_pulls() {
    let t = Terrain::flat();
    let mut foot = FootContact::new();
    let p = Vector3::new(0.0, 0.0, 0.0195);
    let c = foot.step(
        &ContactParams::default(),
        &t,
        &p,
        &Vector3::new(0.0, 0.0, 5.0),
    );
    assert!(c.in_contact);
    assert_eq!(c.normal_force, 0.0);
    assert_eq!(c.force, Vector3::zeros());
}

#[test]
fn normal_force_on_a_slope_is_along_the_terrain_normal() {
    let t = slope_terrain(None);
    let mut p = on_slope(4.5);
    let n = t.normal(4.5, 0.0);
    p -= n * 1e-3;
    let mut foot = FootContact::new();
    let c = foot.step(&ContactParams::default(), &t, &p, &Vector3::zeros());
    assert!((c.penetration - 1e-3).abs() < 1e-9);
    assert!((c.force.normalize() - n).norm() < 1e-9);
    assert!((c.normal_force - 50.0).abs() < 1e-6);
    assert!((c.normal.angle(&Vector3::z()) - 0.4).abs() < 1e-9);
}

#[test]
fn static_friction_holds_a_foot_below_the_friction_angle() {
    // tan(0.4) = 0.42 < mu = 0.8: the block does not creep. It starts at its normal
    // equilibrium depth (dropped from rest it would bounce on the lightly damped normal
    // spring and slide a few mm while the normal force dips).
    let t = slope_terrain(None);
    let m = 3.125;
    let n = t.normal(4.5, 0.0);
    let depth = m * 9.81 * 0.4_f64.cos() / ContactParams::default().normal_stiffness;
    let start = on_slope(4.5) - n * depth;
    let mut sim = Sim::new(m, start, Vector3::zeros());
    sim.run(&t, Vector3::zeros(), 0.5);
    let settled = sim.p;
    // Only the stick spring's deflection, 12 N / 2e4 N/m = 0.6 mm.
    assert!(
        (settled - start).norm() < 1e-3,
        "{}",
        (settled - start).norm()
    );
    sim.run(&t, Vector3::zeros(), 2.0);
    assert!(
        (sim.p - settled).norm() < 1e-6,
        "crept {} m",
        (sim.p - settled).norm()
    );
    let c = sim.last.expect("ran");
    assert!(c.in_contact && !c.slipping);
}

#[test]
fn foot_slips_above_the_friction_angle() {
    // mu = 0.3 < tan(0.4): slides with a = g (sin 0.4 - mu cos 0.4) down the slope.
    let mu = 0.3;
    let t = slope_terrain(Some(mu));
    let mut sim = Sim::new(3.125, on_slope(5.5), Vector3::zeros());
    sim.run(&t, Vector3::zeros(), 0.05);
    let (p0, v0) = (sim.p, sim.v);
    let dt = 0.8;
    sim.run(&t, Vector3::zeros(), dt);
    let a = 9.81 * (0.4_f64.sin() - mu * 0.4_f64.cos());
    let down = Vector3::new(-0.4_f64.cos(), 0.0, -0.4_f64.sin());
    let travelled = (sim.p - p0).dot(&down);
    let expected = v0.dot(&down) * dt + 0.5 * a * dt * dt;
    assert!(
        (travelled - expected).abs() < 0.02 * expected,
        "{travelled} vs {expected}"
    );
    assert!(sim.last.expect("ran").slipping);
}

#[test]
fn sinkage_meets_the_stated_bounds() {
    let t = Terrain::flat();
    let r = ContactParams::default().foot_radius;
    // Standing: a quarter of 12.5 kg per foot.
    let mut stand = Sim::new(12.5 / 4.0, Vector3::new(0.0, 0.0, r), Vector3::zeros());
    stand.run(&t, Vector3::zeros(), 1.0);
    let standing = r - stand.p.z;
    // Trotting: half the robot on each of two feet, touching down at 0.3 m/s.
    let mut trot = Sim::new(
        12.5 / 2.0,
        Vector3::new(0.0, 0.0, r),
        Vector3::new(0.0, 0.0, -0.3),
    );
    trot.run(&t, Vector3::zeros(), 1.0);
    let trotting = r - trot.p.z;
    println!(
        "sinkage: standing {:.3} mm, trotting static {:.3} mm, trotting touchdown peak {:.3} mm",
        standing * 1e3,
        trotting * 1e3,
        trot.max_penetration * 1e3
    );
    assert!((standing - 12.5 / 4.0 * 9.81 / 5.0e4).abs() < 1e-6);
    assert!(standing < 3e-3 && trotting < 5e-3 && trot.max_penetration < 5e-3);
}

#[test]
fn stable_for_light_feet_at_the_half_millisecond_step() {
    // A swinging calf + foot weighs ~0.1 kg at the foot; 0.06 kg is below that, with a
    // 30 N press and a 10 N sideways push (inside the cone) and a hard 1 m/s landing.
    let t = Terrain::flat();
    let r = ContactParams::default().foot_radius;
    for mass in [0.06, 0.1, 0.2, 1.0] {
        let press = Vector3::new(10.0, 0.0, -30.0);
        let mut sim = Sim::new(
            mass,
            Vector3::new(0.0, 0.0, r + 0.01),
            Vector3::new(0.0, 0.0, -1.0),
        );
        sim.run(&t, press, 1.0);
        let fz = 30.0 + mass * 9.81;
        assert!((r - sim.p.z - fz / 5.0e4).abs() < 1e-7, "mass {mass}");
        assert!(
            sim.v.norm() < 1e-6,
            "mass {mass}: still moving {}",
            sim.v.norm()
        );
        assert!(!sim.last.expect("ran").slipping);
    }
}
