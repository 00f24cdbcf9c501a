//! Recovery of the thesis' (4-7) plant from a noisy, PRBS-excited simulation.
//!
//! The plant (recomputed coefficients, input spool in m, output joint angle in rad):
//! `A = 1 - 2.965052 q^-1 + 2.938502 q^-2 - 0.973449 q^-3`,
//! `B = 0.0029540 + 0.0117321 q^-1 + 0.0029146 q^-2`, delay 1, h = 0.
//! A(1) ≈ 1e-6: the plant integrates, so an open-loop PRBS would drift. The simulation
//! therefore closes a proportional loop `u(t) = r(t) - kp y(t)` with kp = 0.003 m/rad around
//! it and injects the PRBS as r(t): amplitude 1 mm, 12-bit register, clock divider 3,
//! 20 000 samples. The equation error e(t) of the ARX model is white Gaussian with
//! σ = 1e-6 rad (ARX noise keeps least squares unbiased even in closed loop, since
//! e(t) is uncorrelated with phi(t)). The external PRBS makes the loop identifiable.
//! The plant has a lightly damped pole pair (|z| ≈ 0.987) next to the integrator, so only a
//! small gain is stable: kp = 0.003 decays fastest (kp ≥ 0.02 is unstable); the
//! closed-loop DC gain is then 1/kp ≈ 333 rad/m, so |y| stays around 0.3 rad.

use hydrac_estim::{identify_series, ArxSpec, IdentifyMethod, Prbs, PrbsConfig, UdRlsConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const A: [f64; 3] = [-2.965052, 2.938502, -0.973449];
const B: [f64; 3] = [0.0029540, 0.0117321, 0.0029146];

fn simulate(samples: usize, kp: f64, sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut prbs = Prbs::new(PrbsConfig {
        register_len: 12,
        clock_divider: 3,
        amplitude: 1e-3,
        offset: 0.0,
        seed,
    })
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut y = vec![0.0; samples];
    let mut u = vec![0.0; samples];
    for t in 0..samples {
        let mut yt = sigma * rng.sample::<f64, _>(StandardNormal);
        for i in 0..3 {
            if t > i {
                yt -= A[i] * y[t - 1 - i];
                yt += B[i] * u[t - 1 - i];
            }
        }
        y[t] = yt;
        u[t] = prbs.next_value() - kp * yt;
    }
    (y, u)
}

fn check(theta: &[f64], tol_rel: f64, what: &str) {
    for i in 0..3 {
        let ra = (theta[i] - A[i]).abs() / A[i].abs();
        let rb = (theta[3 + i] - B[i]).abs() / B[i].abs();
        assert!(
            ra < tol_rel,
            "{what}: a{} = {} vs {} (rel {ra:e})",
            i + 1,
            theta[i],
            A[i]
        );
        assert!(
            rb < tol_rel,
            "{what}: b{i} = {} vs {} (rel {rb:e})",
            theta[3 + i],
            B[i]
        );
    }
    // h is 0 in the plant; it must come out small relative to the output scale.
    assert!(theta[6].abs() < 1e-6, "{what}: h = {}", theta[6]);
}

#[test]
fn thesis_plant_recovered_to_one_percent() {
    let (y, u) = simulate(20_000, 0.003, 1e-6, 42);
    let ymax = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        ymax.is_finite() && ymax < 10.0,
        "closed loop must stay bounded, |y| max = {ymax}"
    );
    let spec = ArxSpec::siso(3, 2);

    let batch = identify_series(&spec, &y, &[&u], &IdentifyMethod::Batch { lambda: 1.0 }).unwrap();
    // The regression is moderately conditioned (≈ 2e4 for seed 42).
    assert!(batch.condition.unwrap() < 1e6);
    check(&batch.theta, 0.01, "batch");
    assert!(batch.nrmse < 0.05, "batch nrmse {}", batch.nrmse);

    // Recursive methods from theta = 0: the prior weight 1/p0 must be negligible against the
    // smallest eigenvalue of Phi^T Phi (the b-directions see u ≈ 1e-3 m), hence p0 = 1e10.
    let rls = identify_series(
        &spec,
        &y,
        &[&u],
        &IdentifyMethod::Rls {
            lambda: 1.0,
            p0: 1e10,
        },
    )
    .unwrap();
    check(&rls.theta, 0.01, "rls");

    let cfg = UdRlsConfig::new(1.0, 1e10, Vec::new());
    let ud = identify_series(&spec, &y, &[&u], &IdentifyMethod::UdRls { cfg }).unwrap();
    check(&ud.theta, 0.01, "ud-rls");
    assert_eq!(ud.labels, ["a1", "a2", "a3", "b0", "b1", "b2", "h"]);
    assert_eq!(ud.poly.a.len(), 3);
    assert_eq!(ud.poly.b[0].len(), 3);
}
