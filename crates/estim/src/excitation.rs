//! Seeded excitation signals for off-line identification: a maximum-length PRBS and a
//! multi-sine. Both are deterministic for a given seed (ChaCha8 from `rand_chacha`).

use crate::{EstimError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Feedback taps (1-based register positions) of maximum-length Fibonacci LFSRs, for
/// register lengths 2..=24 (from the standard table of primitive trinomials/pentanomials,
/// e.g. Xilinx XAPP052). Every entry is checked by a test to have period 2^n - 1.
const TAPS: [&[u32]; 23] = [
    &[2, 1],
    &[3, 2],
    &[4, 3],
    &[5, 3],
    &[6, 5],
    &[7, 6],
    &[8, 6, 5, 4],
    &[9, 5],
    &[10, 7],
    &[11, 9],
    &[12, 6, 4, 1],
    &[13, 4, 3, 1],
    &[14, 5, 3, 1],
    &[15, 14],
    &[16, 15, 13, 4],
    &[17, 14],
    &[18, 11],
    &[19, 6, 2, 1],
    &[20, 17],
    &[21, 19],
    &[22, 21],
    &[23, 18],
    &[24, 23, 22, 17],
];

/// Settings of [`Prbs`].
#[derive(Debug, Clone, PartialEq)]
pub struct PrbsConfig {
    /// LFSR register length n in 2..=24; the bit sequence has period 2^n - 1 clocks.
    pub register_len: u32,
    /// Samples per LFSR clock (≥ 1): each bit is held this many samples, which moves the
    /// signal's power to lower frequencies (bandwidth ≈ fs / divider).
    pub clock_divider: u32,
    /// Output is `offset ± amplitude`.
    pub amplitude: f64,
    /// Mean level of the output.
    pub offset: f64,
    /// Seed of the initial (non-zero) register state.
    pub seed: u64,
}

/// Maximum-length pseudo-random binary sequence from a Fibonacci LFSR.
#[derive(Debug, Clone)]
pub struct Prbs {
    n: u32,
    mask: u32,
    shifts: [u32; 4],
    n_taps: usize,
    state: u32,
    divider: u32,
    count: u32,
    amplitude: f64,
    offset: f64,
    bit: bool,
}

impl Prbs {
    /// Validates the settings and seeds the register.
    pub fn new(cfg: PrbsConfig) -> Result<Self> {
        if !(2..=24).contains(&cfg.register_len) {
            return Err(EstimError::InvalidConfig {
                field: "register_len".into(),
                value: cfg.register_len as f64,
                expected: "a register length in 2..=24",
            });
        }
        if cfg.clock_divider == 0 {
            return Err(EstimError::InvalidConfig {
                field: "clock_divider".into(),
                value: 0.0,
                expected: "at least 1 sample per clock",
            });
        }
        for (name, v) in [("amplitude", cfg.amplitude), ("offset", cfg.offset)] {
            if !v.is_finite() {
                return Err(EstimError::InvalidConfig {
                    field: name.into(),
                    value: v,
                    expected: "a finite number",
                });
            }
        }
        let n = cfg.register_len;
        let taps = TAPS[(n - 2) as usize];
        let mut shifts = [0; 4];
        for (s, &t) in shifts.iter_mut().zip(taps) {
            *s = n - t;
        }
        let mask = (1u32 << n) - 1;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let state = rng.gen_range(1..=mask);
        let mut p = Self {
            n,
            mask,
            shifts,
            n_taps: taps.len(),
            state,
            divider: cfg.clock_divider,
            count: 0,
            amplitude: cfg.amplitude,
            offset: cfg.offset,
            bit: false,
        };
        p.bit = p.state & 1 == 1;
        Ok(p)
    }

    /// Period of the output in samples: `(2^n - 1) * clock_divider`.
    pub fn period(&self) -> u64 {
        u64::from(self.mask) * u64::from(self.divider)
    }

    /// Advances the register by one clock and returns the output bit.
    fn clock(&mut self) -> bool {
        let s = self.state;
        let mut fb = 0;
        for &sh in &self.shifts[..self.n_taps] {
            fb ^= s >> sh;
        }
        self.state = ((s >> 1) | ((fb & 1) << (self.n - 1))) & self.mask;
        self.state & 1 == 1
    }

    /// The next output sample, `offset + amplitude` or `offset - amplitude`.
    pub fn next_value(&mut self) -> f64 {
        if self.count == self.divider {
            self.bit = self.clock();
            self.count = 0;
        }
        self.count += 1;
        if self.bit {
            self.offset + self.amplitude
        } else {
            self.offset - self.amplitude
        }
    }

    /// The next `len` samples.
    pub fn generate(&mut self, len: usize) -> Vec<f64> {
        (0..len).map(|_| self.next_value()).collect()
    }
}

impl Iterator for Prbs {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        Some(self.next_value())
    }
}

/// How the phases of a [`MultiSine`] are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum MultiSinePhases {
    /// Independent uniform phases in [0, 2π) from a seeded ChaCha8 generator.
    Random {
        /// The seed.
        seed: u64,
    },
    /// Schroeder phases `phi_k = -π k (k - 1) / K`, k = 1..K, which give a low crest
    /// factor for harmonically spaced, equal-amplitude components (M. R. Schroeder,
    /// "Synthesis of low-peak-factor signals and binary sequences with low
    /// autocorrelation", IEEE Trans. Inf. Theory 16(1), 1970).
    Schroeder,
}

/// Settings of [`MultiSine`].
#[derive(Debug, Clone, PartialEq)]
pub struct MultiSineConfig {
    /// Component frequencies in Hz (each finite, ≥ 0 and below the Nyquist frequency).
    pub freqs_hz: Vec<f64>,
    /// Component amplitudes, one per frequency.
    pub amplitudes: Vec<f64>,
    /// Sample period in seconds.
    pub dt_s: f64,
    /// Mean level added to the sum.
    pub offset: f64,
    /// Phase choice.
    pub phases: MultiSinePhases,
}

/// Sum of sines `offset + sum_k A_k sin(2π f_k t dt + phi_k)` evaluated at samples t = 0, 1, ...
#[derive(Debug, Clone)]
pub struct MultiSine {
    omega_dt: Vec<f64>,
    amplitudes: Vec<f64>,
    phases: Vec<f64>,
    offset: f64,
    t: u64,
}

impl MultiSine {
    /// Validates the settings and draws the phases.
    pub fn new(cfg: MultiSineConfig) -> Result<Self> {
        let k = cfg.freqs_hz.len();
        if k == 0 {
            return Err(EstimError::LengthMismatch {
                what: "freqs_hz".into(),
                expected: 1,
                got: 0,
            });
        }
        if cfg.amplitudes.len() != k {
            return Err(EstimError::LengthMismatch {
                what: "amplitudes".into(),
                expected: k,
                got: cfg.amplitudes.len(),
            });
        }
        if !(cfg.dt_s.is_finite() && cfg.dt_s > 0.0) {
            return Err(EstimError::InvalidConfig {
                field: "dt_s".into(),
                value: cfg.dt_s,
                expected: "a finite positive sample period",
            });
        }
        let nyquist = 0.5 / cfg.dt_s;
        for (i, &f) in cfg.freqs_hz.iter().enumerate() {
            if !(f.is_finite() && f >= 0.0 && f < nyquist) {
                return Err(EstimError::InvalidConfig {
                    field: format!("freqs_hz[{i}]"),
                    value: f,
                    expected: "a frequency in [0, 0.5/dt_s)",
                });
            }
        }
        crate::check_finite("amplitudes", &cfg.amplitudes)?;
        if !cfg.offset.is_finite() {
            return Err(EstimError::InvalidConfig {
                field: "offset".into(),
                value: cfg.offset,
                expected: "a finite number",
            });
        }
        let phases = match cfg.phases {
            MultiSinePhases::Random { seed } => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                (0..k)
                    .map(|_| rng.gen_range(0.0..std::f64::consts::TAU))
                    .collect()
            }
            MultiSinePhases::Schroeder => (1..=k)
                .map(|i| -std::f64::consts::PI * (i * (i - 1)) as f64 / k as f64)
                .collect(),
        };
        Ok(Self {
            omega_dt: cfg
                .freqs_hz
                .iter()
                .map(|f| std::f64::consts::TAU * f * cfg.dt_s)
                .collect(),
            amplitudes: cfg.amplitudes,
            phases,
            offset: cfg.offset,
            t: 0,
        })
    }

    /// The phases in radians, one per component.
    pub fn phases(&self) -> &[f64] {
        &self.phases
    }

    /// The value at sample index t (independent of the internal counter).
    pub fn value_at(&self, t: u64) -> f64 {
        let tf = t as f64;
        self.offset
            + self
                .omega_dt
                .iter()
                .zip(&self.amplitudes)
                .zip(&self.phases)
                .map(|((w, a), p)| a * (w * tf + p).sin())
                .sum::<f64>()
    }

    /// The next sample (advances the counter).
    pub fn next_value(&mut self) -> f64 {
        let v = self.value_at(self.t);
        self.t += 1;
        v
    }

    /// The next `len` samples.
    pub fn generate(&mut self, len: usize) -> Vec<f64> {
        (0..len).map(|_| self.next_value()).collect()
    }
}

impl Iterator for MultiSine {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        Some(self.next_value())
    }
}
