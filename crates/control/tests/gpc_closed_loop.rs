//! Closed-loop step of SISO GPC with the thesis' known model (the recomputed (4-7)) on the
//! linear ARX plant, with the thesis' tuning (4-8b); and the question of which output unit
//! that tuning assumes.

use hydrac_control::{Controller, GpcConfig, ModelConfig, StepStatus};

const A: [f64; 3] = [-2.965052, 2.938502, -0.973449];
const B: [f64; 3] = [0.0029540, 0.0117321, 0.0029146];

struct Step {
    overshoot_pct: f64,
    settling_s: f64,
    ss_error: f64,
    u_max: f64,
}

/// Runs a `step` (in output units) with the plant output scaled by `scale` (1 = radians,
/// 180/π = degrees) and optional spool saturation.
fn run(
    step: f64,
    scale: f64,
    sat: Option<[f64; 2]>,
    n_samples: usize,
    lambda_c: f64,
    t0: usize,
) -> Step {
    let b: Vec<f64> = B.iter().map(|v| v * scale).collect();
    let cfg = GpcConfig {
        u_limits: sat,
        lambda_c,
        model: ModelConfig {
            theta0: Some(vec![A[0], A[1], A[2], b[0], b[1], b[2], 0.0]),
            adapt: false,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    };
    let mut gpc = hydrac_control::GpcSiso::new(cfg).unwrap();
    gpc.start(&[0.0], &[0.0]);
    let n2 = gpc.horizon();
    let mut w = vec![0.0; n2];
    let mut y = [0.0f64; 4]; // y(t), y(t-1), y(t-2), y(t-3)
    let mut u_hist = [0.0f64; 3]; // u(t-1), u(t-2), u(t-3)
    let mut out = Vec::with_capacity(n_samples);
    let mut u = [0.0];
    let mut u_max: f64 = 0.0;
    for t in 0..n_samples {
        for j in 1..=n2 {
            w[j - 1] = if t + j >= t0 { step } else { 0.0 };
        }
        assert_eq!(gpc.step(&[y[0]], &w, &mut u), StepStatus::Ok);
        u_max = u_max.max(u[0].abs());
        out.push(y[0]);
        // Plant: y(t+1) = −a1 y(t) − a2 y(t−1) − a3 y(t−2) + b0 u(t) + b1 u(t−1) + b2 u(t−2).
        let ynew = -A[0] * y[0] - A[1] * y[1] - A[2] * y[2]
            + b[0] * u[0]
            + b[1] * u_hist[0]
            + b[2] * u_hist[1];
        u_hist = [u[0], u_hist[0], u_hist[1]];
        y = [ynew, y[0], y[1], y[2]];
    }
    let out = &out[t0..];
    let peak = out.iter().cloned().fold(f64::MIN, f64::max);
    let last = *out.last().unwrap();
    let settle_idx = out
        .iter()
        .rposition(|v| (v - step).abs() > 0.02 * step)
        .map_or(0, |i| i + 1);
    Step {
        overshoot_pct: (peak - step) / step * 100.0,
        settling_s: settle_idx as f64 * 1e-3,
        ss_error: (last - step).abs(),
        u_max,
    }
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The claim: with (4-7) fixed, (4-8b) tuning and a 30° step, an independent implementation
/// gives about 1.1% overshoot and a 2% settling time of about 70 ms. The step enters the
/// horizon N2 = 40 samples before it happens (GPC sees w ahead), so the response is
/// measured from the step time t0 = 200 samples. We get 1.119% and 72 ms (radians).
#[test]
fn thesis_tuning_step_response_radians() {
    let step = 30.0 / DEG;
    let r = run(step, 1.0, None, 3000, 1000.0, 200);
    println!(
        "radians: overshoot {:.3}%, settling {:.1} ms, ss error {:.2e} of the step",
        r.overshoot_pct,
        r.settling_s * 1e3,
        r.ss_error / step
    );
    assert!(
        r.overshoot_pct < 2.0 && r.overshoot_pct > 0.5,
        "overshoot {}%",
        r.overshoot_pct
    );
    assert!(
        r.ss_error < 1e-6 * step,
        "steady-state error {}",
        r.ss_error
    );
    assert!(
        (0.060..=0.080).contains(&r.settling_s),
        "settling {} s",
        r.settling_s
    );
    // With the ±5 mm spool limit of the thesis the numbers barely move.
    let rs = run(step, 1.0, Some([-0.005, 0.005]), 3000, 1000.0, 200);
    assert!(rs.overshoot_pct < 2.0 && rs.ss_error < 1e-6 * step);
    assert!(rs.u_max <= 0.005);
    assert!(
        (0.060..=0.080).contains(&rs.settling_s),
        "settling {} s",
        rs.settling_s
    );
}

/// Which output unit does λc = 1000 assume? With the output in radians, Σ g² over the
/// horizon is about 9.4e4 (rad/m)², so λc = 1000 is a ~1% weight and λc = 20000 visibly
/// changes the step (the thesis' Table 4-3 reports such changes). In degrees Σ g² is
/// ~3283 times larger and λc in [100, 20000] has no measurable effect. The thesis' own
/// estimates converged to the (4-7) values, which are in rad/m. Both point to radians.
/// The fixed-model step itself cannot tell the units apart (1.119% vs 1.114%).
#[test]
fn lambda_c_matters_only_in_radians() {
    let rad = |lc| run(30.0 / DEG, 1.0, None, 1500, lc, 200).overshoot_pct;
    let deg = |lc| run(30.0, DEG, None, 1500, lc, 200).overshoot_pct;
    let (r1, r2) = (rad(1000.0), rad(20000.0));
    let (d1, d2) = (deg(1000.0), deg(20000.0));
    println!("overshoot %: radians λc=1000 {r1:.4}, 20000 {r2:.4}; degrees {d1:.4}, {d2:.4}");
    assert!((r2 - r1).abs() > 0.05, "λc should matter in radians");
    assert!((d2 - d1).abs() < 1e-3, "λc should not matter in degrees");
    assert!((r1 - d1).abs() < 0.02);
}
