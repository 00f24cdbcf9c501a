//! Behaviour without excitation: plain RLS's covariance explodes, U-D RLS with the
//! chapter-6 bounds (or the constant-trace guard) stays finite and positive and still
//! converges once excitation returns.

use hydrac_estim::{Estimator, Rls, RlsConfig, UdRls, UdRlsConfig, WindupGuard};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const N: usize = 7;
const THETA_TRUE: [f64; N] = [
    -2.965052, 2.938502, -0.973449, 0.0029540, 0.0117321, 0.0029146, 0.01,
];

/// The regressor of a rig at rest: y = 1 rad, u = 0.5 (constant), forcing term 1.
const PHI_REST: [f64; N] = [-1.0, -1.0, -1.0, 0.5, 0.5, 0.5, 1.0];

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Runs `steps` exciting samples (standard-normal regressors, noise-free y = phi^T theta)
/// and returns the largest absolute parameter error at the end.
fn excite(est: &mut dyn Estimator, theta: &[f64], steps: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut phi = [0.0; N];
    for _ in 0..steps {
        phi.iter_mut().for_each(|v| *v = rng.sample(StandardNormal));
        est.update(&phi, dot(&phi, theta));
    }
    est.theta()
        .iter()
        .zip(theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn ten_million_unexcited_steps() {
    let lambda = 0.98;
    let y_rest = dot(&PHI_REST, &THETA_TRUE);
    let steps = 10_000_000;

    // Plain RLS: the directions orthogonal to PHI_REST grow as lambda^-t and overflow.
    let mut rls = Rls::new(RlsConfig {
        lambda,
        p0_diag: 10.0,
        theta0: THETA_TRUE.to_vec(),
    })
    .unwrap();
    // Round-off also destroys positive definiteness: the trace turns negative within a
    // few thousand steps (observed: ≈ -3e39 at step 4000), then |trace| passes 1e100 and
    // finally P overflows to NaN (≈ step 31 000).
    let mut first_huge = None;
    let mut negative_trace_seen = false;
    for t in 0..steps {
        rls.update(&PHI_REST, y_rest);
        if t % 1000 == 0 && first_huge.is_none() {
            let tr = rls.covariance_trace();
            negative_trace_seen |= tr < 0.0;
            if !tr.is_finite() || tr.abs() > 1e100 {
                first_huge = Some(t);
            }
        }
    }
    let tr = rls.covariance_trace();
    assert!(
        !tr.is_finite() || tr.abs() > 1e100,
        "plain RLS trace stayed at {tr:e}"
    );
    let t_huge = first_huge.expect("plain RLS |trace| never exceeded 1e100");
    // The unexcited directions grow as 0.98^-t: 1e100 is reached after about 11 400 steps.
    assert!(t_huge < 20_000, "exploded only after {t_huge} steps");
    assert!(
        negative_trace_seen,
        "expected plain RLS to lose positive definiteness"
    );
    assert!(
        rls.theta().iter().all(|v| v.is_finite()),
        "theta must stay finite"
    );

    // U-D RLS with the thesis' position-GPC bounds (section 6.1.3).
    let cfg = UdRlsConfig::new(lambda, 10.0, vec![0.0; N]).with_thesis_gpc_bounds();
    let mut ud = UdRls::new(cfg).unwrap();
    for t in 0..steps {
        ud.update(&PHI_REST, y_rest);
        if t % 10_000 == 0 {
            let s = ud.d_sum();
            assert!(
                (10.0 * (1.0 - 1e-12)..=100.0 * (1.0 + 1e-12)).contains(&s),
                "step {t}: D sum {s}"
            );
            assert!(
                ud.d().iter().all(|&d| d > 0.0 && d.is_finite()),
                "step {t}: D = {:?}",
                ud.d()
            );
        }
    }
    let tr = ud.covariance_trace();
    assert!(tr.is_finite() && tr > 0.0, "U-D trace {tr}");
    assert!(ud.d().iter().all(|&d| d > 0.0 && d.is_finite()));
    assert!(ud.theta().iter().all(|v| v.is_finite()));
    let us = ud.u_sum();
    assert!((-1e-12..=1.2 + 1e-12).contains(&us), "U sum {us}");

    // Excitation returns: the estimate converges to the true parameters.
    let err = excite(&mut ud, &THETA_TRUE, 3000, 5);
    assert!(err < 1e-8, "parameter error after re-excitation: {err:e}");
}

#[test]
fn constant_trace_guard_limits_growth_and_tracks() {
    let lambda = 0.98;
    let max_trace = 1e3;
    let y_rest = dot(&PHI_REST, &THETA_TRUE);
    let mut guarded = UdRls::new(UdRlsConfig {
        windup: WindupGuard::ConstantTrace { max_trace },
        ..UdRlsConfig::new(lambda, 10.0, vec![0.0; N])
    })
    .unwrap();
    let mut free = UdRls::new(UdRlsConfig::new(lambda, 10.0, vec![0.0; N])).unwrap();
    let mut max_seen = 0.0f64;
    for _ in 0..100_000 {
        guarded.update(&PHI_REST, y_rest);
        free.update(&PHI_REST, y_rest);
        max_seen = max_seen.max(guarded.covariance_trace());
    }
    assert!(
        max_seen <= max_trace * (1.0 + 1e-9),
        "guarded trace reached {max_seen:e}"
    );
    // Without the guard the U-D factors saturate at the health ceiling D_CEIL.
    assert!(
        free.covariance_trace() > 1e90,
        "unguarded trace {:e}",
        free.covariance_trace()
    );

    // Tracking: converge to THETA_TRUE, then follow a change of the plant.
    let e1 = excite(&mut guarded, &THETA_TRUE, 2000, 1);
    assert!(e1 < 1e-8, "first phase error {e1:e}");
    let mut changed = THETA_TRUE;
    changed[3] *= 1.5;
    changed[6] = -0.02;
    let e2 = excite(&mut guarded, &changed, 2000, 2);
    assert!(e2 < 1e-8, "tracking error after the change {e2:e}");
}

#[test]
fn variable_forgetting_stops_windup_and_tracks() {
    let y_rest = dot(&PHI_REST, &THETA_TRUE);
    let mut est = UdRls::new(UdRlsConfig {
        windup: WindupGuard::VariableForgetting {
            sigma0: 1e-4,
            lambda_min: 0.95,
        },
        ..UdRlsConfig::new(0.98, 10.0, vec![0.0; N])
    })
    .unwrap();
    // At rest: the error along PHI_REST vanishes, lambda -> 1, and P stops growing.
    let mut max_trace = 0.0f64;
    for _ in 0..100_000 {
        est.update(&PHI_REST, y_rest);
        max_trace = max_trace.max(est.covariance_trace());
    }
    assert!(
        max_trace.is_finite() && max_trace < 1e3,
        "trace reached {max_trace:e}"
    );
    assert!(
        est.last_forgetting() > 1.0 - 1e-9,
        "lambda at rest {}",
        est.last_forgetting()
    );
    // Once the errors are small, lambda is close to 1 and the estimator converges like
    // RLS without forgetting (error ~ 1/t, observed 8.5e-6 after 2000 samples), slower
    // than the fixed lambda = 0.98 of the other tests: the tolerance is 3e-5, against a
    // plant change of 0.03 in h below.
    let e1 = excite(&mut est, &THETA_TRUE, 2000, 1);
    assert!(e1 < 3e-5, "first phase error {e1:e}");
    // A plant change: the errors lower lambda, and the estimate follows.
    let mut changed = THETA_TRUE;
    changed[3] *= 1.5;
    changed[6] = -0.02;
    let mut rng_phi = ChaCha8Rng::seed_from_u64(9);
    let mut phi = [0.0; N];
    let mut min_lambda = 1.0f64;
    for _ in 0..50 {
        phi.iter_mut()
            .for_each(|v| *v = rng_phi.sample(StandardNormal));
        est.update(&phi, dot(&phi, &changed));
        min_lambda = min_lambda.min(est.last_forgetting());
    }
    assert!(min_lambda < 0.99, "lambda never dropped: {min_lambda}");
    let e2 = excite(&mut est, &changed, 2000, 2);
    assert!(e2 < 3e-5, "tracking error after the change {e2:e}");
}
