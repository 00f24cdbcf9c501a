//! Rejected inputs: forgetting factors outside (0, 1], wrong lengths, NaN samples,
//! too few samples and singular regressions, each with a structured error.

use hydrac_estim::{
    batch_least_squares, identify_series, ArxSpec, EstimError, Estimator, IdentifyMethod, Rls,
    RlsConfig, UdRls, UdRlsConfig,
};

#[test]
fn forgetting_outside_unit_interval_is_rejected() {
    for lambda in [0.0, -0.5, 1.0 + 1e-12, 2.0, f64::NAN, f64::INFINITY] {
        let e = Rls::new(RlsConfig {
            lambda,
            p0_diag: 1.0,
            theta0: vec![0.0; 2],
        })
        .unwrap_err();
        assert!(
            matches!(e, EstimError::InvalidForgetting { lambda: l } if l.to_bits() == lambda.to_bits())
        );
        let e = UdRls::new(UdRlsConfig::new(lambda, 1.0, vec![0.0; 2])).unwrap_err();
        assert!(matches!(e, EstimError::InvalidForgetting { .. }));
        let e = batch_least_squares(&[1.0, 0.0, 0.0, 1.0], &[1.0, 2.0], 2, lambda).unwrap_err();
        assert!(matches!(e, EstimError::InvalidForgetting { .. }));
    }
    let mut ud = UdRls::new(UdRlsConfig::new(1.0, 1.0, vec![0.0; 2])).unwrap();
    assert!(ud.set_forgetting(0.0).is_err());
    assert_eq!(ud.forgetting(), 1.0);
    ud.set_forgetting(0.9).unwrap();
    assert_eq!(ud.forgetting(), 0.9);
}

#[test]
fn wrong_lengths_are_rejected() {
    let e = UdRls::new(UdRlsConfig {
        d_cap: Some(vec![1.0; 3]),
        ..UdRlsConfig::new(1.0, 1.0, vec![0.0; 2])
    })
    .unwrap_err();
    assert_eq!(
        e,
        EstimError::LengthMismatch {
            what: "d_cap".into(),
            expected: 2,
            got: 3
        }
    );
    assert!(matches!(
        Rls::new(RlsConfig {
            lambda: 1.0,
            p0_diag: 1.0,
            theta0: vec![]
        }),
        Err(EstimError::LengthMismatch { .. })
    ));
    let mut rls = Rls::new(RlsConfig {
        lambda: 1.0,
        p0_diag: 1.0,
        theta0: vec![0.0; 2],
    })
    .unwrap();
    assert_eq!(
        rls.reset(&[0.0; 3], 1.0).unwrap_err(),
        EstimError::LengthMismatch {
            what: "theta0".into(),
            expected: 2,
            got: 3
        }
    );
    // A wrong-length phi in the hot path: NaN, state unchanged.
    assert!(rls.update(&[1.0, 2.0, 3.0], 1.0).is_nan());
    assert_eq!(rls.theta(), &[0.0, 0.0]);
    let e = batch_least_squares(&[1.0; 5], &[1.0, 2.0], 2, 1.0).unwrap_err();
    assert_eq!(
        e,
        EstimError::LengthMismatch {
            what: "phis (N*n)".into(),
            expected: 4,
            got: 5
        }
    );
    let spec = ArxSpec::siso(1, 0);
    let e = identify_series(
        &spec,
        &[1.0; 10],
        &[&[1.0; 9]],
        &IdentifyMethod::Batch { lambda: 1.0 },
    )
    .unwrap_err();
    assert_eq!(
        e,
        EstimError::LengthMismatch {
            what: "us[0]".into(),
            expected: 10,
            got: 9
        }
    );
    let e = identify_series(
        &spec,
        &[1.0; 10],
        &[],
        &IdentifyMethod::Batch { lambda: 1.0 },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        EstimError::LengthMismatch {
            expected: 1,
            got: 0,
            ..
        }
    ));
}

#[test]
fn nan_samples_are_rejected() {
    let mut ud = UdRls::new(UdRlsConfig::new(0.99, 1.0, vec![0.5; 3])).unwrap();
    let mut rls = Rls::new(RlsConfig {
        lambda: 0.99,
        p0_diag: 1.0,
        theta0: vec![0.5; 3],
    })
    .unwrap();
    let bad: [(&[f64], f64); 4] = [
        (&[f64::NAN, 1.0, 1.0], 1.0),
        (&[1.0, f64::INFINITY, 1.0], 1.0),
        (&[1.0, 1.0, 1.0], f64::NAN),
        (&[1.0, 1.0, 1.0], f64::NEG_INFINITY),
    ];
    for (phi, y) in bad {
        assert!(ud.update(phi, y).is_nan());
        assert!(rls.update(phi, y).is_nan());
    }
    assert_eq!(ud.theta(), &[0.5; 3]);
    assert_eq!(ud.d(), &[1.0; 3]);
    assert_eq!(rls.theta(), &[0.5; 3]);
    assert_eq!(rls.covariance_trace(), 3.0);

    let mut ys = vec![1.0; 20];
    ys[7] = f64::NAN;
    let us = vec![0.5; 20];
    let e = identify_series(
        &ArxSpec::siso(1, 0),
        &ys,
        &[&us],
        &IdentifyMethod::Batch { lambda: 1.0 },
    )
    .unwrap_err();
    assert!(
        matches!(e, EstimError::NonFinite { ref what, index: 7, .. } if what == "y"),
        "{e:?}"
    );
    let e = batch_least_squares(&[1.0, f64::NAN, 0.0, 1.0], &[1.0, 2.0], 2, 1.0).unwrap_err();
    assert!(matches!(e, EstimError::NonFinite { index: 0, .. }), "{e:?}");
    assert!(UdRls::new(UdRlsConfig::new(0.99, f64::NAN, vec![0.0; 2])).is_err());
    assert!(UdRls::new(UdRlsConfig::new(0.99, 1.0, vec![f64::NAN; 2])).is_err());
}

#[test]
fn too_few_samples_and_singular_regressions() {
    let e = batch_least_squares(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &[1.0, 2.0], 3, 1.0).unwrap_err();
    assert_eq!(
        e,
        EstimError::TooFewSamples {
            samples: 2,
            params: 3
        }
    );
    // Two identical columns: rank 1.
    let phis: Vec<f64> = (0..50).flat_map(|t| [t as f64, t as f64]).collect();
    let ys: Vec<f64> = (0..50).map(|t| t as f64).collect();
    match batch_least_squares(&phis, &ys, 2, 1.0).unwrap_err() {
        EstimError::Singular {
            condition,
            params: 2,
            samples: 50,
            ..
        } => assert!(condition > 1e12),
        other => panic!("expected Singular, got {other:?}"),
    }
    // identify: a constant input gives a b0 column equal to the h column.
    let ys: Vec<f64> = (0..100).map(|t| (t as f64 * 0.3).sin()).collect();
    let us = vec![1.0; 100];
    let e = identify_series(
        &ArxSpec::siso(2, 0),
        &ys,
        &[&us],
        &IdentifyMethod::Batch { lambda: 1.0 },
    )
    .unwrap_err();
    assert!(matches!(e, EstimError::Singular { params: 4, .. }), "{e:?}");
    let e = identify_series(
        &ArxSpec::siso(3, 2),
        &[0.0; 9],
        &[&[0.0; 9]],
        &IdentifyMethod::Batch { lambda: 1.0 },
    )
    .unwrap_err();
    assert_eq!(
        e,
        EstimError::TooFewSamples {
            samples: 6,
            params: 7
        }
    );
    // The message names the counts.
    assert!(e.to_string().contains("6 usable samples for 7 parameters"));
}

#[test]
fn invalid_bounds_and_specs_are_rejected() {
    let base = || UdRlsConfig::new(0.99, 1.0, vec![0.0; 3]);
    assert!(matches!(
        UdRls::new(UdRlsConfig {
            d_sum_bounds: Some((5.0, 1.0)),
            ..base()
        }),
        Err(EstimError::InvalidBounds {
            field: "d_sum_bounds",
            ..
        })
    ));
    assert!(matches!(
        UdRls::new(UdRlsConfig {
            d_sum_bounds: Some((-1.0, 1.0)),
            ..base()
        }),
        Err(EstimError::InvalidBounds { .. })
    ));
    assert!(matches!(
        UdRls::new(UdRlsConfig {
            u_sum_bounds: Some((0.0, f64::NAN)),
            ..base()
        }),
        Err(EstimError::InvalidBounds {
            field: "u_sum_bounds",
            ..
        })
    ));
    assert!(
        matches!(UdRls::new(UdRlsConfig { d_cap: Some(vec![1.0, 0.0, 1.0]), ..base() }), Err(EstimError::InvalidConfig { ref field, .. }) if field == "d_cap[1]")
    );
    assert!(matches!(
        UdRls::new(UdRlsConfig {
            noise_variance: 0.0,
            ..base()
        }),
        Err(EstimError::InvalidConfig { .. })
    ));
    let spec = ArxSpec {
        delay: 0,
        ..ArxSpec::siso(2, 1)
    };
    assert!(matches!(
        spec.validate(),
        Err(EstimError::InvalidSpec {
            field: "delay",
            value: 0,
            ..
        })
    ));
    let spec = ArxSpec {
        n_inputs: 0,
        ..ArxSpec::siso(2, 1)
    };
    assert!(matches!(
        spec.validate(),
        Err(EstimError::InvalidSpec {
            field: "n_inputs",
            ..
        })
    ));
}

/// A mistyped order or delay (`na = 100000`) is an error naming the field, not an
/// n × n allocation that aborts the process; the largest accepted values still validate.
#[test]
fn huge_orders_and_delays_are_rejected_before_allocating() {
    let ok = ArxSpec {
        delay: ArxSpec::MAX_DELAY,
        ..ArxSpec::siso(ArxSpec::MAX_ORDER, ArxSpec::MAX_ORDER)
    };
    assert!(ok.validate().is_ok());
    for (spec, name) in [
        (ArxSpec::siso(ArxSpec::MAX_ORDER + 1, 2), "na"),
        (ArxSpec::siso(100_000, 2), "na"),
        (ArxSpec::siso(3, ArxSpec::MAX_ORDER + 1), "nb"),
        (
            ArxSpec {
                delay: ArxSpec::MAX_DELAY + 1,
                ..ArxSpec::siso(3, 2)
            },
            "delay",
        ),
    ] {
        let e = spec.validate().unwrap_err();
        assert!(
            matches!(e, EstimError::InvalidSpec { field, .. } if field == name),
            "{spec:?}: {e}"
        );
        assert!(e.to_string().contains("at most"), "{e}");
    }
    // identify_series validates before it builds anything.
    let y = vec![0.0; 10];
    let u = vec![0.0; 10];
    assert!(identify_series(
        &ArxSpec::siso(1_000_000, 2),
        &y,
        &[&u],
        &IdentifyMethod::Batch { lambda: 1.0 }
    )
    .is_err());
}
