//! Equivalence of the estimators: RLS with λ = 1 and a diffuse prior equals batch least
//! squares (property test); U-D RLS equals plain RLS over 10^4 steps; weighted batch least
//! squares equals RLS with forgetting.

use hydrac_estim::{batch_least_squares, Estimator, Rls, RlsConfig, UdRls, UdRlsConfig};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Random regression data: N×n standard-normal regressors, y = phi^T theta_true + 0.1 e.
fn data(seed: u64, rows: usize, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let theta: Vec<f64> = (0..n)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect();
    let mut phis = Vec::with_capacity(rows * n);
    let mut ys = Vec::with_capacity(rows);
    for _ in 0..rows {
        let row: Vec<f64> = (0..n)
            .map(|_| rng.sample::<f64, _>(StandardNormal))
            .collect();
        let y = row.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>()
            + 0.1 * rng.sample::<f64, _>(StandardNormal);
        phis.extend_from_slice(&row);
        ys.push(y);
    }
    (phis, ys, theta)
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// RLS (3-19) with λ = 1, theta0 = 0 and P0 = 1e6 I minimises the batch criterion plus
    /// the prior term |theta|^2 / 1e6 exactly. So it must equal batch least squares on the
    /// data with the prior written as n extra rows (1e-3 e_i, target 0) to round-off: 1e-9
    /// relative. (With P0 = 1e8 the covariance form's round-off alone reaches 2.5e-9.)
    /// Against batch least squares on the data alone the prior's bias, about
    /// 1/(P0 λmin(ΦᵀΦ)) ≲ 1e-7 for these sizes, is the difference: 1e-5 relative bounds it.
    #[test]
    fn rls_lambda_one_equals_batch(seed in any::<u64>(), n in 1usize..10, extra in 0usize..200) {
        let rows = 20 * n + extra;
        let (phis, ys, _) = data(seed, rows, n);
        let fit = batch_least_squares(&phis, &ys, n, 1.0).unwrap();
        let p0: f64 = 1e6;
        let mut rls = Rls::new(RlsConfig { lambda: 1.0, p0_diag: p0, theta0: vec![0.0; n] }).unwrap();
        for t in 0..rows {
            rls.update(&phis[t * n..(t + 1) * n], ys[t]);
        }
        let mut phis_aug = vec![0.0; n * n];
        for i in 0..n {
            phis_aug[i * n + i] = 1.0 / p0.sqrt();
        }
        phis_aug.extend_from_slice(&phis);
        let mut ys_aug = vec![0.0; n];
        ys_aug.extend_from_slice(&ys);
        let fit_prior = batch_least_squares(&phis_aug, &ys_aug, n, 1.0).unwrap();
        let rel = max_rel(rls.theta(), &fit_prior.theta);
        prop_assert!(rel < 1e-9, "vs batch with prior rows: {rel:e} (n = {n}, rows = {rows})");
        let rel_plain = max_rel(rls.theta(), &fit.theta);
        prop_assert!(rel_plain < 1e-5, "vs plain batch: {rel_plain:e} (n = {n}, rows = {rows})");
    }
}

/// U-D RLS (3-21) with R = 1 and no regularization is algebraically the same recursion
/// as (3-19); over 10^4 steps of well-conditioned data both agree to 1e-9 in theta and in P.
#[test]
fn ud_equals_plain_rls_over_1e4_steps() {
    for &lambda in &[1.0, 0.99, 0.95] {
        let n = 7;
        let rows = 10_000;
        let (phis, ys, _) = data(7, rows, n);
        let mut rls = Rls::new(RlsConfig {
            lambda,
            p0_diag: 100.0,
            theta0: vec![0.5; n],
        })
        .unwrap();
        let mut ud = UdRls::new(UdRlsConfig::new(lambda, 100.0, vec![0.5; n])).unwrap();
        let mut worst_err = 0.0f64;
        for t in 0..rows {
            let phi = &phis[t * n..(t + 1) * n];
            let e1 = rls.update(phi, ys[t]);
            let e2 = ud.update(phi, ys[t]);
            worst_err = worst_err.max((e1 - e2).abs());
        }
        let rel = max_rel(ud.theta(), rls.theta());
        assert!(
            rel < 1e-9,
            "lambda {lambda}: theta relative difference {rel:e}"
        );
        assert!(
            worst_err < 1e-9,
            "lambda {lambda}: prediction errors differ by {worst_err:e}"
        );
        let mut p1 = vec![0.0; n * n];
        let mut p2 = vec![0.0; n * n];
        rls.covariance_into(&mut p1);
        // Plain RLS keeps P bitwise symmetric.
        assert!(
            (0..n).all(|i| (0..n).all(|j| p1[i * n + j] == p1[j * n + i])),
            "P not symmetric"
        );
        ud.covariance_into(&mut p2);
        let relp = max_rel(&p2, &p1);
        assert!(
            relp < 1e-9,
            "lambda {lambda}: P relative difference {relp:e}"
        );
        assert!(
            (ud.covariance_trace() - rls.covariance_trace()).abs() < 1e-9 * rls.covariance_trace()
        );
    }
}

/// Batch least squares with forgetting weights lambda^(N-t) equals RLS with the same λ
/// (diffuse prior 1e8, whose weight λ^N / 1e8 is negligible) to 1e-9 relative.
#[test]
fn weighted_batch_equals_rls_with_forgetting() {
    let n = 5;
    let rows = 400;
    let lambda = 0.99;
    let (phis, ys, _) = data(11, rows, n);
    let fit = batch_least_squares(&phis, &ys, n, lambda).unwrap();
    let mut rls = Rls::new(RlsConfig {
        lambda,
        p0_diag: 1e8,
        theta0: vec![0.0; n],
    })
    .unwrap();
    for t in 0..rows {
        rls.update(&phis[t * n..(t + 1) * n], ys[t]);
    }
    let rel = max_rel(rls.theta(), &fit.theta);
    assert!(rel < 1e-9, "relative difference {rel:e}");
    // And the forgetting weights matter: the unweighted fit differs visibly.
    let plain = batch_least_squares(&phis, &ys, n, 1.0).unwrap();
    assert!(max_rel(&plain.theta, &fit.theta) > 1e-4);
}
