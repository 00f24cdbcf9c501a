//! The controller set-ups that the benchmarks time, shared by `cargo bench -p
//! hydrac-control` and `hydrac bench` so both measure the same thing: one full adaptive
//! step (estimator update, design, control law) on a realistic, exciting signal.

use crate::{
    Controller, GpcConfig, GpcMimo, GpcSiso, MimoChannelConfig, MimoGpcConfig, ModelConfig, Mvc,
    MvcConfig,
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

/// Runs one step of `c` at sample `t` with set-points `w` (length p × horizon) and
/// measurements from [`signal`]; returns the first command.
#[inline]
pub fn step_once(c: &mut dyn Controller, t: u64, y: &mut [f64], w: &[f64], u: &mut [f64]) -> f64 {
    for (i, yi) in y.iter_mut().enumerate() {
        *yi = signal(t, i);
    }
    c.step(y, w, u);
    u[0]
}
