//! `identify_series` on a noise-free two-input ARX model (exact recovery, NRMSE 0), its
//! NRMSE definition on a hand-computed case, and agreement of the three methods.

use hydrac_estim::{identify_series, ArxSpec, IdentifyMethod, Prbs, PrbsConfig, UdRlsConfig};

/// Simulates y(t) = -a1 y(t-1) - a2 y(t-2) + sum_k (b0_k u_k(t-2) + b1_k u_k(t-3)) + h
/// (delay 2, two inputs) driven by two independent PRBS.
fn simulate(len: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let theta = vec![-1.2, 0.5, 0.3, 0.1, -0.2, 0.4, 0.05];
    let mut p1 = Prbs::new(PrbsConfig {
        register_len: 9,
        clock_divider: 1,
        amplitude: 1.0,
        offset: 0.0,
        seed: 1,
    })
    .unwrap();
    let mut p2 = Prbs::new(PrbsConfig {
        register_len: 10,
        clock_divider: 2,
        amplitude: 0.5,
        offset: 0.2,
        seed: 2,
    })
    .unwrap();
    let u1: Vec<f64> = p1.generate(len);
    let u2: Vec<f64> = p2.generate(len);
    let mut y = vec![0.0; len];
    for t in 3..len {
        y[t] = -theta[0] * y[t - 1] - theta[1] * y[t - 2]
            + theta[2] * u1[t - 2]
            + theta[3] * u1[t - 3]
            + theta[4] * u2[t - 2]
            + theta[5] * u2[t - 3]
            + theta[6];
    }
    (y, u1, u2, theta)
}

#[test]
fn two_input_model_is_recovered_exactly() {
    let (y, u1, u2, theta) = simulate(2000);
    // Start the record at t = 3 so that every regression row obeys the model.
    let (y, u1, u2) = (&y[3..], &u1[3..], &u2[3..]);
    let spec = ArxSpec {
        na: 2,
        nb: 1,
        delay: 2,
        n_inputs: 2,
        offset: true,
    };
    assert_eq!(
        spec.labels(),
        ["a1", "a2", "b0", "b1", "b0_u2", "b1_u2", "h"]
    );
    let methods = [
        IdentifyMethod::Batch { lambda: 1.0 },
        IdentifyMethod::Rls {
            lambda: 1.0,
            p0: 1e8,
        },
        IdentifyMethod::UdRls {
            cfg: UdRlsConfig::new(0.999, 1e8, Vec::new()),
        },
    ];
    for m in &methods {
        let id = identify_series(&spec, y, &[u1, u2], m).unwrap();
        let err = id
            .theta
            .iter()
            .zip(&theta)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "{m:?}: parameter error {err:e}");
        assert!(id.nrmse < 1e-6, "{m:?}: nrmse {}", id.nrmse);
        assert_eq!(id.samples, y.len() - 3);
        let want_b = [[theta[2], theta[3]], [theta[4], theta[5]]];
        for (got, want) in id.poly.b.iter().zip(&want_b) {
            assert!(
                got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-7),
                "{m:?}: b = {got:?}"
            );
        }
        assert_eq!(id.poly.b.len(), 2);
        assert!((id.poly.a[0] - theta[0]).abs() < 1e-7 && (id.poly.a[1] - theta[1]).abs() < 1e-7);
        assert!((id.poly.h - theta[6]).abs() < 1e-7);
    }
}

#[test]
fn nrmse_matches_its_definition() {
    // Model y(t) = b0 u(t-1) with na = 0, nb = 0, no h: the batch fit of y on u.
    // u = [1, 0, 1, 0, 1], y = [0, 1, 0, 2, 0]: rows t = 1..4 have phi = u(t-1) = [1, 0, 1, 0]
    // and targets [1, 0, 2, 0]; LS gives b0 = (1 + 2)/2 = 1.5, residuals [-0.5, 0, 0.5, 0],
    // rms(res) = sqrt(0.5/4); mean(y) = 0.75, sum (y - mean)^2 = 2.75, so
    // nrmse = sqrt(0.5 / 2.75).
    let spec = ArxSpec {
        na: 0,
        nb: 0,
        delay: 1,
        n_inputs: 1,
        offset: false,
    };
    let u = [1.0, 0.0, 1.0, 0.0, 1.0];
    let y = [0.0, 1.0, 0.0, 2.0, 0.0];
    let id = identify_series(&spec, &y, &[&u], &IdentifyMethod::Batch { lambda: 1.0 }).unwrap();
    assert!((id.theta[0] - 1.5).abs() < 1e-14);
    let want = (0.5f64 / 2.75).sqrt();
    assert!(
        (id.nrmse - want).abs() < 1e-14,
        "nrmse {} vs {want}",
        id.nrmse
    );
    assert_eq!(id.samples, 4);
}
