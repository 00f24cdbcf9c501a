//! Shared test helpers: a linear ARX plant with any number of inputs and seeded noise.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// y(t+1) = −Σ a_i y(t+1−i) + Σ_k Σ_i b_{k,i} u_k(t−i) + h + noise.
pub struct ArxPlant {
    pub a: Vec<f64>,
    pub b: Vec<Vec<f64>>,
    pub h: f64,
    pub noise: f64,
    y: Vec<f64>,
    u: Vec<Vec<f64>>,
    rng: ChaCha8Rng,
}

impl ArxPlant {
    pub fn new(a: &[f64], b: &[Vec<f64>], h: f64, noise: f64, seed: u64) -> Self {
        Self {
            a: a.to_vec(),
            b: b.to_vec(),
            h,
            noise,
            y: vec![0.0; a.len() + 1],
            u: b.iter().map(|bk| vec![0.0; bk.len() + 1]).collect(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
    /// The current output y(t).
    pub fn y(&self) -> f64 {
        self.y[0]
    }
    /// Applies u(t) and advances to t+1.
    pub fn advance(&mut self, u: &[f64]) {
        for (k, uk) in u.iter().enumerate() {
            self.u[k].rotate_right(1);
            self.u[k][0] = *uk;
        }
        let mut v = self.h;
        for (i, ai) in self.a.iter().enumerate() {
            v -= ai * self.y[i];
        }
        for (k, bk) in self.b.iter().enumerate() {
            for (i, bi) in bk.iter().enumerate() {
                v += bi * self.u[k][i];
            }
        }
        if self.noise > 0.0 {
            v += self.noise * (self.rng.gen::<f64>() - 0.5);
        }
        self.y.rotate_right(1);
        self.y[0] = v;
    }
}

/// The recomputed (4-7) link-2 model.
pub const A47: [f64; 3] = [-2.965052, 2.938502, -0.973449];
/// The recomputed (4-7) b0, b1, b2.
pub const B47: [f64; 3] = [0.0029540, 0.0117321, 0.0029146];
