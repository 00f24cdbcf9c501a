//! Regularization and gating of U-D RLS: the cap (3-22) and the chapter-6 sum bounds hold
//! after every update with P positive definite, and a gated estimator does not move.

use hydrac_estim::{Estimator, UdRls, UdRlsConfig};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const N: usize = 7;

fn noisy_stream(seed: u64) -> impl FnMut() -> ([f64; N], f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    move || {
        let mut phi = [0.0; N];
        phi.iter_mut()
            .for_each(|v| *v = rng.sample::<f64, _>(StandardNormal));
        // Every other sample nearly unexcited, so both bounds get exercised.
        if rng.gen_bool(0.5) {
            phi.iter_mut().skip(1).for_each(|v| *v *= 1e-3);
        }
        let y = phi
            .iter()
            .enumerate()
            .map(|(i, v)| v * (i as f64 - 3.0))
            .sum::<f64>()
            + 0.1 * rng.sample::<f64, _>(StandardNormal);
        (phi, y)
    }
}

fn assert_pd(est: &UdRls) {
    let mut p = vec![0.0; N * N];
    est.covariance_into(&mut p);
    let m = DMatrix::from_row_slice(N, N, &p);
    assert!(
        m.clone().cholesky().is_some(),
        "P not positive definite: {m}"
    );
    assert!((0..N).all(|i| (0..N).all(|j| m[(i, j)] == m[(j, i)])));
}

fn check_sum_bounds(cfg: UdRlsConfig, d_b: (f64, f64), u_b: (f64, f64)) {
    let mut est = UdRls::new(cfg).unwrap();
    let mut next = noisy_stream(3);
    let tol = 1e-12;
    for t in 0..5000 {
        let (phi, y) = next();
        est.update(&phi, y);
        let ds = est.d_sum();
        let us = est.u_sum();
        assert!(
            ds >= d_b.0 * (1.0 - tol) && ds <= d_b.1 * (1.0 + tol),
            "step {t}: D sum {ds} outside {d_b:?}"
        );
        // The U sum adds 21 elements of mixed sign; allow its round-off (≈ 1e-11 seen).
        let utol = 1e-10;
        assert!(
            us >= u_b.0 - utol * u_b.0.abs().max(1.0) && us <= u_b.1 + utol * u_b.1.abs().max(1.0),
            "step {t}: U sum {us} outside {u_b:?}"
        );
        assert!(est.d().iter().all(|&d| d > 0.0));
        if t % 500 == 0 {
            assert_pd(&est);
        }
    }
}

#[test]
fn thesis_gpc_bounds_hold_after_every_update() {
    let cfg = UdRlsConfig::new(0.99, 5.0, vec![0.0; N]).with_thesis_gpc_bounds();
    check_sum_bounds(cfg, (10.0, 100.0), (0.0, 1.2));
}

#[test]
fn thesis_mvc_bounds_hold_after_every_update() {
    // U sum in [9, 100] starts at 0 (U = I), exercising the additive branch.
    let cfg = UdRlsConfig::new(0.99, 2.0, vec![0.0; N]).with_thesis_mvc_bounds();
    check_sum_bounds(cfg, (10.0, 18.0), (9.0, 100.0));
}

#[test]
fn thesis_force_bounds_hold_after_every_update() {
    let cfg = UdRlsConfig::new(0.95, 0.1, vec![0.0; N]).with_thesis_force_bounds();
    check_sum_bounds(cfg, (0.04, 1.0), (-1.0, 2.0));
}

#[test]
fn per_element_cap_holds() {
    let caps: Vec<f64> = (0..N).map(|i| 0.5 + i as f64).collect();
    let mut est = UdRls::new(UdRlsConfig {
        d_cap: Some(caps.clone()),
        ..UdRlsConfig::new(0.9, 1.0, vec![0.0; N])
    })
    .unwrap();
    let mut next = noisy_stream(4);
    let mut hit = false;
    for _ in 0..3000 {
        let (phi, y) = next();
        est.update(&phi, y);
        for (d, c) in est.d().iter().zip(&caps) {
            assert!(*d <= *c, "d = {d} above cap {c}");
            hit |= *d == *c;
        }
    }
    assert!(hit, "the cap was never active, the test exercised nothing");
    assert_pd(&est);
}

#[test]
fn gating_leaves_state_unchanged() {
    let mut est =
        UdRls::new(UdRlsConfig::new(0.98, 10.0, vec![0.0; N]).with_thesis_gpc_bounds()).unwrap();
    let mut next = noisy_stream(5);
    for _ in 0..200 {
        let (phi, y) = next();
        est.update(&phi, y);
    }
    let theta = est.theta().to_vec();
    let d = est.d().to_vec();
    let mut u0 = vec![0.0; N * N];
    est.u_upper(&mut u0);
    est.set_enabled(false);
    assert!(!est.enabled());
    for _ in 0..1000 {
        let (phi, y) = next();
        let e = est.update(&phi, y);
        let expected = y - phi.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>();
        // Same sum in a different order: round-off only.
        let scale = y.abs()
            + phi
                .iter()
                .zip(&theta)
                .map(|(a, b)| (a * b).abs())
                .sum::<f64>();
        assert!(
            (e - expected).abs() <= 1e-14 * scale,
            "gated update must still return the prediction error"
        );
    }
    let mut u1 = vec![0.0; N * N];
    est.u_upper(&mut u1);
    assert_eq!(est.theta(), &theta[..]);
    assert_eq!(est.d(), &d[..]);
    assert_eq!(u0, u1);
    est.set_enabled(true);
    let (phi, y) = next();
    est.update(&phi, y);
    assert_ne!(
        est.theta(),
        &theta[..],
        "re-enabled estimator must move again"
    );
}

#[test]
fn rls_gating_and_reset() {
    use hydrac_estim::{Rls, RlsConfig};
    let mut est = Rls::new(RlsConfig {
        lambda: 0.99,
        p0_diag: 10.0,
        theta0: vec![1.0; 3],
    })
    .unwrap();
    est.set_enabled(false);
    let e = est.update(&[1.0, 2.0, 3.0], 10.0);
    assert_eq!(e, 4.0);
    assert_eq!(est.theta(), &[1.0, 1.0, 1.0]);
    assert_eq!(est.covariance_trace(), 30.0);
    est.set_enabled(true);
    est.update(&[1.0, 2.0, 3.0], 10.0);
    // Hand-evaluated (3-19): P phi = 10 [1 2 3], phi^T P phi = 140, e = 4.
    let tr = (30.0 - 1400.0 / 140.99) / 0.99;
    assert!((est.covariance_trace() - tr).abs() < 1e-12 * tr);
    for (i, t) in est.theta().iter().enumerate() {
        let want = 1.0 + 10.0 * (i + 1) as f64 * 4.0 / 140.99;
        assert!((t - want).abs() < 1e-14, "theta[{i}] = {t}, want {want}");
    }
    est.reset(&[0.0, 0.0, 0.0], 2.0).unwrap();
    assert_eq!(est.theta(), &[0.0; 3]);
    assert_eq!(est.covariance_trace(), 6.0);
}
