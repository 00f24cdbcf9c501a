//! Outlier rejection of the U-D estimator (`UdRlsConfig::error_reject`): against an
//! independent dense RLS (3-19) that skips the same samples, bit for bit against gating
//! the same samples by hand (fixed-size kernel and generic update), bit-identical when
//! off, and the settings it refuses.

use hydrac_estim::{EstimError, Estimator, UdRls, UdRlsConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const N: usize = 7;
const THETA_TRUE: [f64; N] = [-1.9, 1.2, -0.25, 0.8, 0.3, -0.1, 0.05];
const LAMBDA: f64 = 0.99;
const P0: f64 = 100.0;
/// Rejection threshold: the clean data's errors (noise 0.01, plus the transient of the
/// first samples) stay well below it after the start, the outliers (±50) far above.
const REJECT: f64 = 5.0;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Regressors and outputs: standard-normal regressors, y = phi^T theta + 0.01 noise, and
/// every 37th sample an outlier of ±50 added to y.
fn data(steps: usize, seed: u64) -> Vec<([f64; N], f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..steps)
        .map(|t| {
            let mut phi = [0.0; N];
            phi.iter_mut().for_each(|v| *v = rng.sample(StandardNormal));
            let noise: f64 = rng.sample(StandardNormal);
            let mut y = dot(&phi, &THETA_TRUE) + 0.01 * noise;
            if t % 37 == 36 {
                y += if t % 2 == 0 { 50.0 } else { -50.0 };
            }
            (phi, y)
        })
        .collect()
}

fn cfg(reject: Option<f64>) -> UdRlsConfig {
    UdRlsConfig {
        error_reject: reject,
        ..UdRlsConfig::new(LAMBDA, P0, vec![0.0; N])
    }
}

/// Independent reference: dense RLS with forgetting, (3-19) written out on the full P,
/// skipping every sample whose a-priori error exceeds `reject`. Returns theta and the
/// number of skipped samples.
fn dense_rls_with_rejection(d: &[([f64; N], f64)], reject: f64) -> ([f64; N], usize) {
    let mut p = [[0.0; N]; N];
    for (i, row) in p.iter_mut().enumerate() {
        row[i] = P0;
    }
    let mut theta = [0.0; N];
    let mut skipped = 0;
    for (phi, y) in d {
        let e = y - dot(phi, &theta);
        if e.abs() > reject {
            skipped += 1;
            continue;
        }
        let mut pphi = [0.0; N];
        for i in 0..N {
            pphi[i] = dot(&p[i], phi);
        }
        let denom = LAMBDA + dot(phi, &pphi);
        for i in 0..N {
            theta[i] += pphi[i] / denom * e;
        }
        for i in 0..N {
            for j in 0..N {
                p[i][j] = (p[i][j] - pphi[i] * pphi[j] / denom) / LAMBDA;
            }
        }
    }
    (theta, skipped)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rejection_matches_a_dense_rls_that_skips_the_same_samples() {
    let d = data(2000, 7);
    let (reference, skipped) = dense_rls_with_rejection(&d, REJECT);
    let mut est = UdRls::new(cfg(Some(REJECT))).unwrap();
    let mut rejected = 0;
    for (phi, y) in &d {
        let e = est.update(phi, *y);
        rejected += usize::from(e.abs() > REJECT);
    }
    // The outliers (one in 37) and nothing else are skipped once the estimate has
    // converged; the two estimators agree on which ones.
    assert_eq!(rejected, skipped);
    assert!((2000 / 37..=2000 / 37 + 5).contains(&skipped), "{skipped}");
    let diff = max_abs_diff(est.theta(), &reference);
    assert!(diff < 1e-9, "U-D vs dense RLS: {diff}");
    // Both found the true parameters despite the outliers ...
    let err = max_abs_diff(est.theta(), &THETA_TRUE);
    assert!(err < 2e-3, "error with rejection: {err}");
    // ... which corrupt the plain estimator by far more.
    let mut plain = UdRls::new(cfg(None)).unwrap();
    for (phi, y) in &d {
        plain.update(phi, *y);
    }
    let err_plain = max_abs_diff(plain.theta(), &THETA_TRUE);
    assert!(
        err_plain > 50.0 * err,
        "plain {err_plain} vs rejecting {err}"
    );
}

#[test]
fn rejection_is_gating_the_rejected_samples_bit_for_bit() {
    let d = data(1000, 11);
    for generic in [false, true] {
        let mut est = UdRls::new(cfg(Some(REJECT))).unwrap();
        let mut by_hand = UdRls::new(cfg(None)).unwrap();
        est.set_generic_update(generic);
        by_hand.set_generic_update(generic);
        let mut n_rejected = 0;
        for (phi, y) in &d {
            let e_hand = y - dot(phi, by_hand.theta());
            let skip = e_hand.abs() > REJECT;
            n_rejected += usize::from(skip);
            by_hand.set_enabled(!skip);
            let e1 = by_hand.update(phi, *y);
            let e2 = est.update(phi, *y);
            assert_eq!(e1.to_bits(), e2.to_bits(), "returned error (raw)");
            assert_eq!(est.theta(), by_hand.theta());
            assert_eq!(est.d(), by_hand.d());
        }
        assert!(n_rejected >= 1000 / 37, "{n_rejected}");
    }
}

#[test]
fn off_and_an_unreachable_threshold_give_the_plain_update_bit_for_bit() {
    let d = data(500, 3);
    let mut off = UdRls::new(cfg(None)).unwrap();
    let mut huge = UdRls::new(cfg(Some(1e300))).unwrap();
    for (phi, y) in &d {
        assert_eq!(
            off.update(phi, *y).to_bits(),
            huge.update(phi, *y).to_bits()
        );
    }
    assert_eq!(off.theta(), huge.theta());
    assert_eq!(off.d(), huge.d());
}

#[test]
fn invalid_thresholds_are_refused_with_the_field_named() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match UdRls::new(cfg(Some(bad))) {
            Err(EstimError::InvalidConfig { field, .. }) => assert_eq!(field, "error_reject"),
            other => panic!("error_reject = {bad}: {other:?}"),
        }
    }
}
