//! Benchmarks of the estimator hot paths: one U-D RLS update for the 7-parameter SISO
//! model (4-4) and the 19-parameter MIMO channel (na = 6, nb = 5, 2 inputs, h), one plain
//! RLS update with 7 parameters, and batch least squares over 10^5 samples.

use divan::{black_box, Bencher};
use hydrac_estim::bench_data::{RegressorStream, STREAM_ROWS};
use hydrac_estim::{batch_least_squares, Estimator, Rls, RlsConfig, UdRls, UdRlsConfig};

fn main() {
    divan::main();
}

const ROWS: usize = STREAM_ROWS;

/// The shared benchmark rows (`hydrac_estim::bench_data`), as flat (φ, y) vectors.
fn stream(n: usize) -> (Vec<f64>, Vec<f64>) {
    let s = RegressorStream::new(n);
    let mut phis = Vec::with_capacity(ROWS * n);
    let mut ys = Vec::with_capacity(ROWS);
    for t in 0..ROWS {
        let (phi, y) = s.row(t);
        phis.extend_from_slice(phi);
        ys.push(y);
    }
    (phis, ys)
}

fn run_updates(bencher: Bencher, mut est: impl Estimator, n: usize) {
    let (phis, ys) = stream(n);
    let mut t = 0;
    bencher.bench_local(move || {
        let e = est.update(black_box(&phis[t * n..(t + 1) * n]), black_box(ys[t]));
        t = (t + 1) % ROWS;
        e
    });
}

/// U-D RLS, 7 parameters, with the thesis' position-GPC bounds and λ = 0.99.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn ud_rls_7(bencher: Bencher) {
    let est =
        UdRls::new(UdRlsConfig::new(0.99, 10.0, vec![0.0; 7]).with_thesis_gpc_bounds()).unwrap();
    run_updates(bencher, est, 7);
}

/// U-D RLS, 7 parameters, no regularization (the bare Bierman update).
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn ud_rls_7_unbounded(bencher: Bencher) {
    let est = UdRls::new(UdRlsConfig::new(0.99, 10.0, vec![0.0; 7])).unwrap();
    run_updates(bencher, est, 7);
}

/// U-D RLS, 19 parameters (6th-order MIMO channel, 2 inputs, h), with sum bounds.
#[divan::bench(sample_count = 200, sample_size = 1000)]
fn ud_rls_19(bencher: Bencher) {
    let est =
        UdRls::new(UdRlsConfig::new(0.99, 10.0, vec![0.0; 19]).with_thesis_gpc_bounds()).unwrap();
    run_updates(bencher, est, 19);
}

/// Plain RLS (3-19), 7 parameters.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn rls_7(bencher: Bencher) {
    let est = Rls::new(RlsConfig {
        lambda: 0.99,
        p0_diag: 10.0,
        theta0: vec![0.0; 7],
    })
    .unwrap();
    run_updates(bencher, est, 7);
}

/// Batch least squares, 10^5 samples × 7 parameters (QR + condition number).
#[divan::bench(sample_count = 10)]
fn batch_ls_1e5x7(bencher: Bencher) {
    let n = 7;
    let (p, y) = stream(n);
    let reps = 100_000 / ROWS + 1;
    let phis: Vec<f64> = p
        .iter()
        .copied()
        .cycle()
        .take(reps * ROWS * n)
        .collect::<Vec<_>>()[..100_000 * n]
        .to_vec();
    // Perturb the repeated rows so the data are not exactly periodic.
    let phis: Vec<f64> = phis
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * ((i % 97) as f64))
        .collect();
    let ys: Vec<f64> = y.iter().copied().cycle().take(100_000).collect();
    bencher
        .bench_local(|| batch_least_squares(black_box(&phis), black_box(&ys), n, 0.9999).unwrap());
}

/// U-D RLS, 7 parameters, only the D-sum bound of the thesis.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn ud_rls_7_d_bound_only(bencher: Bencher) {
    let cfg = UdRlsConfig {
        d_sum_bounds: Some((10.0, 100.0)),
        ..UdRlsConfig::new(0.99, 10.0, vec![0.0; 7])
    };
    run_updates(bencher, UdRls::new(cfg).unwrap(), 7);
}

/// U-D RLS, 7 parameters, only the U-sum bound of the thesis.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn ud_rls_7_u_bound_only(bencher: Bencher) {
    let cfg = UdRlsConfig {
        u_sum_bounds: Some((0.0, 1.2)),
        ..UdRlsConfig::new(0.99, 10.0, vec![0.0; 7])
    };
    run_updates(bencher, UdRls::new(cfg).unwrap(), 7);
}
