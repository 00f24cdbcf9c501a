//! The fixed-size U-D kernels (`UdRls::update` for n = 3..=9 and 19) against the generic update
//! they replace: over long varied streams, with every optional feature, theta, D, U, the
//! prediction error and the forgetting factor must agree bit for bit.

use hydrac_estim::bench_data::RegressorStream;
use hydrac_estim::{Estimator, UdRls, UdRlsConfig, WindupGuard};

/// The settings exercised: bare, each bound of the thesis, caps, both windup guards, and
/// everything at once.
fn configs(n: usize) -> Vec<(&'static str, UdRlsConfig)> {
    let base = || UdRlsConfig::new(0.98, 10.0, vec![0.0; n]);
    vec![
        ("bare", base()),
        ("gpc bounds", base().with_thesis_gpc_bounds()),
        ("mvc bounds", base().with_thesis_mvc_bounds()),
        ("force bounds", base().with_thesis_force_bounds()),
        (
            "d cap, R = 0.3",
            UdRlsConfig {
                d_cap: Some((0..n).map(|i| 0.5 + 0.25 * i as f64).collect()),
                noise_variance: 0.3,
                ..base()
            },
        ),
        (
            "constant trace",
            UdRlsConfig {
                windup: WindupGuard::ConstantTrace { max_trace: 4.0 },
                ..base()
            },
        ),
        (
            "variable forgetting",
            UdRlsConfig {
                windup: WindupGuard::VariableForgetting {
                    sigma0: 0.05,
                    lambda_min: 0.9,
                },
                ..base()
            },
        ),
        (
            "all",
            UdRlsConfig {
                d_cap: Some(vec![3.0; n]),
                windup: WindupGuard::ConstantTrace { max_trace: 20.0 },
                ..base().with_thesis_gpc_bounds()
            },
        ),
    ]
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(fast: &UdRls, slow: &UdRls, what: &str) {
    let n = fast.n_params();
    assert_eq!(bits(fast.theta()), bits(slow.theta()), "{what}: theta");
    assert_eq!(bits(fast.d()), bits(slow.d()), "{what}: D");
    let (mut uf, mut us) = (vec![0.0; n * n], vec![0.0; n * n]);
    fast.u_upper(&mut uf);
    slow.u_upper(&mut us);
    assert_eq!(bits(&uf), bits(&us), "{what}: U");
    assert_eq!(
        fast.last_forgetting().to_bits(),
        slow.last_forgetting().to_bits(),
        "{what}: lambda"
    );
}

/// 6000 updates per case (the stream of 1024 rows wraps), with the rows scaled by
/// 1e-3..1e3 in stretches (so the D and U bounds and the caps switch on and off), a
/// gated stretch, a change of the forgetting factor, non-finite samples, a constant φ
/// (no excitation) and a reset; for every n from 1 to 20 (kernels exist for 3..=9 and 19; at
/// the other sizes both sides run the generic update).
#[test]
fn fixed_kernels_match_the_generic_update() {
    for n in 1..=20 {
        let stream = RegressorStream::new(n);
        for (name, cfg) in configs(n) {
            let mut fast = UdRls::new(cfg.clone()).unwrap();
            let mut slow = UdRls::new(cfg).unwrap();
            slow.set_generic_update(true);
            let mut phi = vec![0.0; n];
            for t in 0..6000usize {
                let (row, y) = stream.row(t);
                let scale = match (t / 400) % 5 {
                    0 => 1.0,
                    1 => 1e-3,
                    2 => 30.0,
                    3 => 1e3,
                    _ => 0.2,
                };
                if (2000..2100).contains(&t) {
                    phi.fill(0.7);
                } else {
                    for (p, r) in phi.iter_mut().zip(row) {
                        *p = r * scale;
                    }
                }
                let y = match t % 997 {
                    13 => f64::NAN,
                    14 => f64::INFINITY,
                    _ => y * scale,
                };
                if t % 1499 == 7 {
                    phi[n / 2] = f64::NAN;
                }
                if t == 3000 {
                    fast.set_enabled(false);
                    slow.set_enabled(false);
                }
                if t == 3050 {
                    fast.set_enabled(true);
                    slow.set_enabled(true);
                }
                if t == 3500 {
                    fast.set_forgetting(0.95).unwrap();
                    slow.set_forgetting(0.95).unwrap();
                }
                if t == 4500 {
                    let th0: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
                    fast.reset(&th0, 5.0).unwrap();
                    slow.reset(&th0, 5.0).unwrap();
                }
                let ef = fast.update(&phi, y);
                let es = slow.update(&phi, y);
                let what = format!("n = {n}, {name}, t = {t}");
                assert_eq!(ef.to_bits(), es.to_bits(), "{what}: error");
                assert_same(&fast, &slow, &what);
            }
            assert!(
                fast.theta().iter().all(|v| v.is_finite()),
                "n = {n}, {name}: the stream must keep the estimate finite"
            );
        }
    }
}
