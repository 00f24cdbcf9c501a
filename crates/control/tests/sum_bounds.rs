//! The chapter-6 bounds on the sums of D and U reach the on-line model's U-D estimator:
//! a model configured with `d_sum_bounds`/`u_sum_bounds` gives, step for step and bit for
//! bit, the estimates of a `UdRls` built with the same bounds on the same regressors, and
//! the bounds change the result (so the comparison can fail); an RLS model refuses them.

use hydrac_control::{config::EstimatorKind, ControlError, ModelConfig, OnlineModel};
use hydrac_estim::{Estimator, UdRls, UdRlsConfig};

/// A third-order plant near the rig's position model (6-12), driven by a square wave.
fn run(model: &mut OnlineModel, mut reference: Option<&mut UdRls>) -> Vec<f64> {
    let (a, b) = ([-2.3, 1.82, -0.48], [1.1e-4, 2.5e-4, 1.8e-4]);
    let (mut y, mut u) = ([0.15; 3], [0.0; 3]);
    model.start(0.15, &[0.0]);
    for t in 0..400 {
        let yt = -a[0] * y[0] - a[1] * y[1] - a[2] * y[2]
            + b[0] * u[0]
            + b[1] * u[1]
            + b[2] * u[2]
            + 0.006;
        if let Some(r) = reference.as_deref_mut() {
            let phi = model.phi().to_vec();
            r.update(&phi, yt);
        }
        model.update(yt);
        if let Some(r) = reference.as_deref() {
            assert_eq!(model.theta(), r.theta(), "sample {t}");
        }
        let ut = if (t / 40) % 2 == 0 { 1.0 } else { -1.0 };
        model.push(yt, &[ut]);
        y = [yt, y[0], y[1]];
        u = [ut, u[0], u[1]];
    }
    model.theta().to_vec()
}

fn cfg(bounds: bool) -> ModelConfig {
    ModelConfig {
        theta0: Some(vec![-2.3, 1.82, -0.48, 1e-4, 2e-4, 2e-4, 0.0]),
        p0_diag: 100.0 / 7.0,
        d_sum_bounds: bounds.then_some([10.0, 100.0]),
        u_sum_bounds: bounds.then_some([0.0, 1.2]),
        ..ModelConfig::default()
    }
}

#[test]
fn sum_bounds_reach_the_estimator() {
    let c = cfg(true);
    let mut model = OnlineModel::new("x", &c, 1, "model.").unwrap();
    let mut reference = UdRls::new(UdRlsConfig {
        d_sum_bounds: Some((10.0, 100.0)),
        u_sum_bounds: Some((0.0, 1.2)),
        ..UdRlsConfig::new(c.lambda_f, c.p0_diag, c.theta0.clone().unwrap())
    })
    .unwrap();
    let bounded = run(&mut model, Some(&mut reference));
    let mut free = OnlineModel::new("x", &cfg(false), 1, "model.").unwrap();
    let unbounded = run(&mut free, None);
    assert_ne!(bounded, unbounded, "the bounds must change the estimates");
}

#[test]
fn rls_refuses_sum_bounds() {
    let c = ModelConfig {
        estimator: EstimatorKind::Rls,
        ..cfg(true)
    };
    match OnlineModel::new("x", &c, 1, "model.") {
        Err(ControlError::InvalidSetting { name, .. }) => assert_eq!(name, "model.estimator"),
        other => panic!("expected an invalid setting, got {other:?}"),
    }
}
