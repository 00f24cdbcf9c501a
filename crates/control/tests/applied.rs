//! `Controller::set_applied`: a law whose commands the plant saturates (no `u_limits`, so
//! the law does not know the limit) regresses, with the feedback, on the saturated
//! commands the plant got; the reference is an [`OnlineModel`] of the same configuration
//! run by hand over the (y, applied u) of the loop, which must give the law's estimate
//! bit for bit at every sample. Without the feedback the law's estimate is that reference's
//! run over the law's own commands instead, and differs from the applied-command one, so
//! the comparison can fail. For SISO GPC, MIMO GPC (one channel) and MVC (force mode).

mod common;

use common::{ArxPlant, A47, B47};
use hydrac_control::{
    Controller, GpcConfig, GpcMimo, GpcSiso, MimoChannelConfig, MimoGpcConfig, ModelConfig, Mvc,
    MvcConfig, MvcMode, OnlineModel,
};

/// What one closed-loop run gives: per sample y(t), the law's u(t), the applied u(t), and
/// the law's estimate after its update at t.
struct Trace {
    y: Vec<f64>,
    law: Vec<f64>,
    applied: Vec<f64>,
    theta: Vec<Vec<f64>>,
}

/// 600 samples of `c` on the (4-7) link with a set-point square wave of ±`w` (period 200
/// samples); the plant gets the law's command clamped to ±`limit`, and the law is told so
/// when `feedback`.
fn run(mut c: Box<dyn Controller>, w: f64, limit: f64, feedback: bool) -> Trace {
    let mut plant = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 1e-4, 7);
    c.start(&[0.0], &[0.0]);
    let n2 = c.horizon();
    let mut win = vec![0.0; n2];
    let mut u = [0.0];
    let mut t = Trace {
        y: vec![],
        law: vec![],
        applied: vec![],
        theta: vec![],
    };
    for k in 0..600usize {
        let y = plant.y();
        for (j, v) in win.iter_mut().enumerate() {
            *v = if ((k + j + 1) / 100) % 2 == 0 { w } else { -w };
        }
        let st = c.step(&[y], &win, &mut u);
        assert!(
            matches!(st, hydrac_control::StepStatus::Ok),
            "sample {k}: {st:?}"
        );
        let got = u[0].clamp(-limit, limit);
        if feedback {
            c.set_applied(&[got]);
        }
        t.y.push(y);
        t.law.push(u[0]);
        t.applied.push(got);
        t.theta.push(c.model(0).unwrap().theta.to_vec());
        plant.advance(&[got]);
    }
    t
}

/// The reference: `model` run by hand over y and `u` as the controllers feed theirs
/// (update with y(t), then push y(t), u(t)); the estimate after every update.
fn reference(mut model: OnlineModel, y: &[f64], u: &[f64]) -> Vec<Vec<f64>> {
    model.start(0.0, &[0.0]);
    let mut out = Vec::new();
    for (&yk, &uk) in y.iter().zip(u) {
        model.update(yk);
        out.push(model.theta().to_vec());
        model.push(yk, &[uk]);
    }
    out
}

fn model_cfg() -> ModelConfig {
    ModelConfig {
        theta0: Some(vec![-2.9, 2.8, -0.9, 0.003, 0.011, 0.003, 0.0]),
        p0_diag: 1.0,
        lambda_f: 0.99,
        ..ModelConfig::default()
    }
}

/// The checks of the module doc for one law, on set-points ±`w` and the plant's limit
/// ±`limit`.
fn check(make: &dyn Fn() -> Box<dyn Controller>, w: f64, limit: f64) {
    let with = run(make(), w, limit, true);
    let clamped = with.law.iter().filter(|u| u.abs() > limit).count();
    assert!(clamped >= 30, "the law must saturate: {clamped} samples");
    let model = || OnlineModel::new("y", &model_cfg(), 1, "model.").unwrap();
    let on_applied = reference(model(), &with.y, &with.applied);
    for (k, (a, b)) in with.theta.iter().zip(&on_applied).enumerate() {
        assert_eq!(a, b, "with the feedback, sample {k}");
    }
    let without = run(make(), w, limit, false);
    let on_law = reference(model(), &without.y, &without.law);
    for (k, (a, b)) in without.theta.iter().zip(&on_law).enumerate() {
        assert_eq!(a, b, "without the feedback, sample {k}");
    }
    let on_applied = reference(model(), &without.y, &without.applied);
    let last = without.theta.len() - 1;
    let gap = without.theta[last]
        .iter()
        .zip(&on_applied[last])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        gap > 1e-6,
        "without the feedback the estimate must differ from the applied-command one: {gap}"
    );
}

#[test]
fn siso_gpc_regresses_on_the_applied_command() {
    let make = || {
        Box::new(
            GpcSiso::new(GpcConfig {
                lambda_c: 1e-4,
                model: model_cfg(),
                ..GpcConfig::default()
            })
            .unwrap(),
        ) as Box<dyn Controller>
    };
    check(&make, 1.0, 0.012);
}

#[test]
fn mimo_gpc_regresses_on_the_applied_command() {
    let make = || {
        Box::new(
            GpcMimo::new(MimoGpcConfig {
                channels: vec![MimoChannelConfig {
                    name: "y".into(),
                    n2: 40,
                    lambda_c: 1e-4,
                    lambda_r: 0.4,
                    model: model_cfg(),
                    ..MimoChannelConfig::default()
                }],
                ..MimoGpcConfig::default()
            })
            .unwrap(),
        ) as Box<dyn Controller>
    };
    check(&make, 1.0, 0.012);
}

#[test]
fn mvc_regresses_on_the_applied_command() {
    let make = || {
        Box::new(
            Mvc::new(MvcConfig {
                mode: MvcMode::Force,
                lambda_r: 0.02,
                model: model_cfg(),
                ..MvcConfig::default()
            })
            .unwrap(),
        ) as Box<dyn Controller>
    };
    check(&make, 1.0, 0.05);
}
