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

/// Two (4-7) links coupled: output i responds to its own input through B47 and to the
/// other one through `cross_i` × B47 (0.3 and −0.4).
pub const CROSS: [f64; 2] = [0.3, -0.4];

/// The coupled plant of [`CROSS`]: one ARX plant per output, on both inputs.
pub fn coupled_47_plants() -> [ArxPlant; 2] {
    let scaled = |c: f64| B47.iter().map(|b| c * b).collect::<Vec<f64>>();
    [
        ArxPlant::new(&A47, &[B47.to_vec(), scaled(CROSS[0])], 0.0, 0.0, 0),
        ArxPlant::new(&A47, &[scaled(CROSS[1]), B47.to_vec()], 0.0, 0.0, 0),
    ]
}

/// MIMO GPC on [`coupled_47_plants`] with its exact model, fixed (Nu = 1, N2 = 40,
/// λc = 10, λr = 0.4): the one-step prediction is then exact. `constraints` for both
/// channels.
pub fn coupled_47_gpc(
    constraints: Option<hydrac_control::GpcConstraints>,
) -> hydrac_control::GpcMimo {
    let ch = |i: usize| {
        let mut theta = A47.to_vec();
        for k in 0..2 {
            let c = if k == i { 1.0 } else { CROSS[i] };
            theta.extend(B47.iter().map(|b| c * b));
        }
        theta.push(0.0);
        hydrac_control::MimoChannelConfig {
            name: format!("y{i}"),
            n2: 40,
            lambda_c: 10.0,
            lambda_r: 0.4,
            model: hydrac_control::ModelConfig {
                theta0: Some(theta),
                adapt: false,
                ..hydrac_control::ModelConfig::default()
            },
            constraints,
            ..hydrac_control::MimoChannelConfig::default()
        }
    };
    hydrac_control::GpcMimo::new(hydrac_control::MimoGpcConfig {
        channels: vec![ch(0), ch(1)],
        ..hydrac_control::MimoGpcConfig::default()
    })
    .expect("valid coupled configuration")
}

/// Set-points of the coupled loop over the window t+1..t+n (time-major, two channels):
/// square waves of amplitude 0.5 and period 600 samples, the second 150 samples later,
/// so that each channel steps while the other holds.
pub fn coupled_window(t: usize, n: usize) -> Vec<f64> {
    let sq = |s: usize| if (s / 300) % 2 == 0 { 0.5 } else { -0.5 };
    (1..=n).flat_map(|j| [sq(t + j), sq(t + j + 150)]).collect()
}
