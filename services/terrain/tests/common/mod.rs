//! A synthetic trot for the evaluator tests: leg pairs (0, 3) and (1, 2) alternate, touch-downs
//! land off the desired foothold by uniform noise, the momentum error is uniform noise.

// Each test binary uses a different part of this module.
#![allow(dead_code)]
// Parallel per-leg arrays read clearer indexed.
#![allow(clippy::needless_range_loop)]

use shared_types::{ControllerDiagnostics, Estimate};

/// Ticks per gait cycle (0.5 s at 1 kHz).
pub const CYCLE: u64 = 500;

/// Noise amplitudes (uniform in [-a, a]).
#[derive(Clone, Copy)]
pub struct Noise {
    pub foothold: f64,
    pub height: f64,
    pub momentum: f64,
}

pub const FLAT: Noise = Noise {
    foothold: 0.002,
    height: 0.001,
    momentum: 0.05,
};
pub const ROUGH: Noise = Noise {
    foothold: 0.03,
    height: 0.03,
    momentum: 2.0,
};

/// Deterministic uniform noise in [-1, 1] (64-bit LCG, no dependency).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

pub struct Trot {
    pub noise: Noise,
    pub rng: Lcg,
    pub estimate: Estimate,
    pub diagnostics: ControllerDiagnostics,
    pub contact: [u8; 4],
    /// Ground slope dz/dx: stance feet sit on z = slope * x.
    pub slope: f64,
}

const NOMINAL: [[f64; 2]; 4] = [[0.2, 0.15], [0.2, -0.15], [-0.2, 0.15], [-0.2, -0.15]];

impl Trot {
    pub fn new(noise: Noise, seed: u64) -> Self {
        let mut t = Self {
            noise,
            rng: Lcg(seed),
            estimate: Estimate::default(),
            diagnostics: ControllerDiagnostics::default(),
            contact: [0; 4],
            slope: 0.0,
        };
        t.estimate.orientation = [1.0, 0.0, 0.0, 0.0];
        t.estimate.aligned = 1;
        for leg in 0..4 {
            for a in 0..2 {
                t.diagnostics.desired_foothold[3 * leg + a] = NOMINAL[leg][a];
                t.estimate.foot_position[3 * leg + a] = NOMINAL[leg][a];
            }
        }
        t
    }

    /// Advances to tick `k` (fills estimate, contact, diagnostics).
    pub fn tick(&mut self, k: u64) {
        // 1 kHz, as the cycle length says.
        self.estimate.header.sim_time_ns = k * 1_000_000;
        let phase = (k % CYCLE) as f64 / CYCLE as f64;
        for leg in 0..4 {
            let offset = if leg == 0 || leg == 3 { 0.0 } else { 0.5 };
            let p = (phase + offset) % 1.0;
            self.diagnostics.gait_phase[leg] = p;
            let stance = p < 0.5;
            let i = 3 * leg;
            if stance && self.contact[leg] == 0 {
                // Touch-down: land off the desired foothold.
                let x = NOMINAL[leg][0] + self.noise.foothold * self.rng.next();
                let y = NOMINAL[leg][1] + self.noise.foothold * self.rng.next();
                self.estimate.foot_position[i] = x;
                self.estimate.foot_position[i + 1] = y;
                self.estimate.foot_position[i + 2] =
                    self.slope * x + self.noise.height * self.rng.next();
            } else if !stance {
                self.estimate.foot_position[i + 2] = 0.06;
            }
            self.contact[leg] = stance as u8;
            self.diagnostics.stance[leg] = stance as u8;
        }
        self.diagnostics.desired_momentum = [6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for a in 0..3 {
            self.diagnostics.actual_momentum[a] =
                self.diagnostics.desired_momentum[a] + self.noise.momentum * self.rng.next();
        }
    }
}
