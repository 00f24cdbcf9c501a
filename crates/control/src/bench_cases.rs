//! The controller set-ups that the benchmarks time, shared by `cargo bench -p
//! hydrac-control` and `hydrac bench` so both measure the same thing: one full adaptive
//! step (estimator update, design, control law) on a realistic, exciting signal.

pub use hydrac_estim::bench_data::{RegressorStream, STREAM_ROWS};
use hydrac_estim::{UdRls, UdRlsConfig};

use crate::{
    Controller, GpcConfig, GpcConstraints, GpcMimo, GpcSiso, MimoChannelConfig, MimoGpcConfig,
    ModelConfig, Mvc, MvcConfig, StepStatus,
};

/// SISO adaptive GPC with na = nb = 3 (9 parameters with h), N2 = 60, Nu = 1.
pub fn gpc_siso_n2_60() -> GpcSiso {
    let cfg = GpcConfig {
        n2: 60,
        lambda_c: 1.0,
        model: ModelConfig {
            na: 3,
            nb: 3,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    };
    GpcSiso::new(cfg).expect("valid bench configuration")
}

/// MIMO adaptive GPC with two channels of 6th order on both inputs (na = 6, nb = 5,
/// 19 parameters per channel, as (5-11)), horizon `n2` for both, Nu = 1.
pub fn gpc_mimo(n2: usize) -> GpcMimo {
    let ch = |name: &str| MimoChannelConfig {
        name: name.into(),
        n2,
        lambda_r: 0.35,
        model: ModelConfig {
            na: 6,
            nb: 5,
            ..ModelConfig::default()
        },
        ..MimoChannelConfig::default()
    };
    GpcMimo::new(MimoGpcConfig {
        channels: vec![ch("fx"), ch("fy")],
        ..MimoGpcConfig::default()
    })
    .expect("valid bench configuration")
}

/// [`gpc_mimo`] with best-fig5-25's no-overshoot bound on both outputs (constraint horizon
/// 8): the exact two-input Nu = 1 path (`solve_planar`) on every step the bound binds.
pub fn gpc_mimo_no_overshoot(n2: usize) -> GpcMimo {
    let mut cfg = gpc_mimo(n2).config().clone();
    for ch in &mut cfg.channels {
        ch.constraints = Some(GpcConstraints {
            y_no_overshoot: true,
            y_no_overshoot_n2: Some(8),
            ..GpcConstraints::default()
        });
    }
    GpcMimo::new(cfg).expect("valid bench configuration")
}

/// MVC position control with the thesis' tuning (4-14).
pub fn mvc() -> Mvc {
    Mvc::new(MvcConfig::default()).expect("valid bench configuration")
}

/// A deterministic, exciting measurement for sample `t` of channel `i` (two sines and a
/// pseudo-random term), so the estimators keep working in the timed loop.
pub fn signal(t: u64, i: usize) -> f64 {
    let x = t as f64 * 1e-3;
    let mut h = t
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(i as u64 * 0x5851_F42D);
    h ^= h >> 29;
    let r = (h % 10_000) as f64 / 10_000.0 - 0.5;
    0.3 * (7.0 * x + i as f64).sin() + 0.1 * (31.0 * x).sin() + 0.01 * r
}

/// Samples in a [`SignalTable`]; the timed loops wrap around it (4.1 s at 1 kHz, long
/// enough that the estimators never see a periodic regressor).
pub const TABLE_LEN: usize = 4096;

/// [`signal`] precomputed for `p` channels and [`TABLE_LEN`] samples, so the timed loop
/// measures the controller and not the `sin` calls of the input generator.
#[derive(Debug, Clone)]
pub struct SignalTable {
    p: usize,
    y: Vec<f64>,
}

impl SignalTable {
    /// The table of [`signal`]`(t, i)` for t = 0..TABLE_LEN and i = 0..p.
    pub fn new(p: usize) -> Self {
        let y = (0..TABLE_LEN as u64)
            .flat_map(|t| (0..p).map(move |i| signal(t, i)))
            .collect();
        Self { p, y }
    }

    /// The measurements y_0..y_{p−1} of sample `t` (wrapping at [`TABLE_LEN`]).
    #[inline]
    pub fn sample(&self, t: u64) -> &[f64] {
        let k = (t as usize % TABLE_LEN) * self.p;
        &self.y[k..k + self.p]
    }
}

/// Where a [`BenchLoop`] takes its measurements from.
#[derive(Debug, Clone, Copy)]
enum Feedback {
    /// Open loop: y(t) is the [`SignalTable`] sample (the GPC cases: their design and law
    /// run in full whatever the data).
    Table,
    /// Closed loop around an integrator θ(t) = θ(t−1) + T·(k·u(t−1) + d(t)) with a small
    /// disturbance velocity d(t) = 0.01·table and a ±0.2 square-wave set-point (the MVC
    /// case: the loop keeps the data dependent on u, so the estimate stays a model of this
    /// plant). Two multiply-adds and a branch per step, inside the timed region.
    Integrator {
        /// T·k.
        dt_gain: f64,
        /// T·0.01.
        dt_dist: f64,
    },
}

/// One benchmark loop: a controller, its measurements, set-points w = 0.2 over the
/// horizon (a square wave in the closed-loop case), and the sample counter. [`BenchLoop::step`] is what the benches time.
pub struct BenchLoop {
    c: Box<dyn Controller>,
    table: SignalTable,
    feedback: Feedback,
    y: Vec<f64>,
    w: Vec<f64>,
    u: Vec<f64>,
    t: u64,
}

impl BenchLoop {
    /// The open-loop bench of `c` on the [`SignalTable`] (started at rest at 0).
    pub fn open(c: Box<dyn Controller>) -> Self {
        Self::with(c, Feedback::Table)
    }

    /// The closed-loop bench of `c` around an integrating plant with gain `gain` per
    /// second and sampling period `dt_s` (see the MVC case).
    pub fn integrator(c: Box<dyn Controller>, gain: f64, dt_s: f64) -> Self {
        Self::with(
            c,
            Feedback::Integrator {
                dt_gain: dt_s * gain,
                dt_dist: dt_s * 0.01,
            },
        )
    }

    fn with(mut c: Box<dyn Controller>, feedback: Feedback) -> Self {
        let p = c.n_outputs();
        let y = vec![0.0; p];
        let u = vec![0.0; c.n_inputs()];
        c.start(&y, &u);
        Self {
            w: vec![0.2; p * c.horizon()],
            table: SignalTable::new(p),
            feedback,
            y,
            u,
            c,
            t: 0,
        }
    }

    /// One controller step at the next sample; returns its status.
    #[inline]
    pub fn step(&mut self) -> StepStatus {
        self.t += 1;
        let m = self.table.sample(self.t);
        let y: &[f64] = match self.feedback {
            Feedback::Table => m,
            Feedback::Integrator { dt_gain, dt_dist } => {
                // One integrator per channel, channel i driven by input i.
                let p = self.y.len();
                for i in 0..p {
                    self.y[i] += dt_gain * self.u[i] + dt_dist * m[i];
                }
                // A ±0.2 square-wave set-point (period 1000 samples) keeps the loop
                // exciting, so the b0 estimate stays identified; row j of the time-major
                // window is the wave at sample t + j.
                for (j, row) in self.w.chunks_mut(p).enumerate() {
                    let v = if ((self.t + j as u64) / 500) % 2 == 0 {
                        0.2
                    } else {
                        -0.2
                    };
                    row.fill(v);
                }
                &self.y
            }
        };
        self.c.step(y, &self.w, &mut self.u)
    }

    /// The commands of the last step.
    pub fn u(&self) -> &[f64] {
        &self.u
    }

    /// The controller.
    pub fn controller_mut(&mut self) -> &mut dyn Controller {
        self.c.as_mut()
    }

    /// Runs `steps` steps outside any timed region and fails if one of them holds: a
    /// held step skips the design, so a benchmark whose controller holds times only the
    /// estimator. (Session 1 once measured the SISO GPC at 321 ns that way: its b0-sign
    /// hold fired on ~90 % of the bench's steps.) The error names the sample and reason.
    pub fn warm_up(&mut self, steps: u64) -> Result<(), String> {
        for _ in 0..steps {
            if let StepStatus::Held(why) | StepStatus::Failed(why) = self.step() {
                return Err(format!(
                    "bench case held at sample {} ({why}): it would not time a full step",
                    self.t
                ));
            }
            if !self.u.iter().all(|v| v.is_finite()) {
                return Err(format!("bench case diverged at sample {}", self.t));
            }
        }
        Ok(())
    }
}

/// The benchmark loop of each controller case, by its `hydrac bench` name:
/// `gpc_siso_n2_60`, `gpc_mimo_n2_27`, `gpc_mimo_n2_17`, `mvc`.
pub fn bench_loop(name: &str) -> Option<BenchLoop> {
    Some(match name {
        "gpc_siso_n2_60" => BenchLoop::open(Box::new(gpc_siso_n2_60())),
        "gpc_mimo_n2_27" => BenchLoop::open(Box::new(gpc_mimo(27))),
        "gpc_mimo_n2_17" => BenchLoop::open(Box::new(gpc_mimo(17))),
        "gpc_mimo_n2_17_no_overshoot" => {
            BenchLoop::integrator(Box::new(gpc_mimo_no_overshoot(17)), 1.0, 1e-3)
        }
        "mvc" => BenchLoop::integrator(Box::new(mvc()), 1.0, 1e-3),
        _ => return None,
    })
}

/// The U-D RLS of the estimator benchmarks: n parameters, λ = 0.99, P(0) = 10·I, θ(0) = 0,
/// and the thesis' position-GPC bounds on the sums of D and U (section 6.1.3).
pub fn ud_rls(n: usize) -> UdRls {
    UdRls::new(UdRlsConfig::new(0.99, 10.0, vec![0.0; n]).with_thesis_gpc_bounds())
        .expect("valid bench configuration")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_holds_the_signal() {
        let tab = SignalTable::new(2);
        for t in [0u64, 1, 17, 4095] {
            assert_eq!(tab.sample(t), &[signal(t, 0), signal(t, 1)]);
        }
        assert_eq!(tab.sample(TABLE_LEN as u64 + 3), tab.sample(3));
    }

    /// Every controller bench case runs full steps for as long as a benchmark times it
    /// (2000 warm-up steps and 60 000 timed ones, more than divan's 300 × 200).
    #[test]
    fn bench_cases_never_hold() {
        for name in [
            "gpc_siso_n2_60",
            "gpc_mimo_n2_27",
            "gpc_mimo_n2_17",
            "gpc_mimo_n2_17_no_overshoot",
            "mvc",
        ] {
            let mut lp = bench_loop(name).unwrap();
            lp.warm_up(62_000).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    /// The constrained case times the constrained path: in the same closed loop (one
    /// integrator per channel, the square-wave set-points) the no-overshoot bound binds on
    /// a share of the steps, where the planar problem is solved.
    #[test]
    fn the_no_overshoot_bench_case_binds() {
        let mut g = gpc_mimo_no_overshoot(17);
        let tab = SignalTable::new(2);
        let (mut y, mut u, mut w) = (vec![0.0; 2], vec![0.0; 2], vec![0.2; 2 * 17]);
        g.start(&y, &u);
        let steps = 20_000u64;
        for t in 1..=steps {
            let m = tab.sample(t);
            for i in 0..2 {
                y[i] += 1e-3 * u[i] + 1e-5 * m[i];
            }
            for (j, row) in w.chunks_mut(2).enumerate() {
                row.fill(if ((t + j as u64) / 500) % 2 == 0 {
                    0.2
                } else {
                    -0.2
                });
            }
            assert_eq!(g.step(&y, &w, &mut u), StepStatus::Ok, "sample {t}");
        }
        let share = g.qp_solves() as f64 / steps as f64;
        assert!(share > 0.01, "the bound bound on only {share} of the steps");
        eprintln!("gpc_mimo_n2_17_no_overshoot: the bound binds on {share} of the steps");
    }
}
