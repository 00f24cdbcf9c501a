//! The excitation of [`Controller::set_excitation`] (the runner's `dither` loop option) on
//! the SISO and the MIMO GPC (every test runs both kinds): the written command is the law's command plus d, bit for bit, within the
//! law's limits; the law's own commands do not integrate d; the estimator regresses on the
//! written command; zeros are the unexcited controller bit for bit.

mod common;

use common::ArxPlant;
use hydrac_control::{
    Controller, GpcConfig, GpcMimo, GpcSiso, MimoChannelConfig, MimoGpcConfig, ModelConfig,
    OnlineModel, StepStatus,
};

const A_TRUE: [f64; 2] = [-1.6, 0.64];
const B_TRUE: [f64; 2] = [0.5, 0.3];

fn model(adapt: bool) -> ModelConfig {
    ModelConfig {
        na: 2,
        nb: 1,
        p0_diag: 100.0,
        adapt,
        // Fixed-gain runs hold the true model; adaptive ones start from (4-8a).
        theta0: (!adapt).then(|| vec![A_TRUE[0], A_TRUE[1], B_TRUE[0], B_TRUE[1], 0.0]),
        ..ModelConfig::default()
    }
}

/// The two GPC kinds that take an excitation.
const KINDS: [&str; 2] = ["gpc", "mimo_gpc"];

/// The same law (N2 = 10, λc = 0.5, λr = 0.4) as the `kind`: SISO GPC or one-channel MIMO
/// GPC.
fn gpc(kind: &str, adapt: bool, u_limits: Option<[f64; 2]>) -> Box<dyn Controller> {
    match kind {
        "gpc" => Box::new(
            GpcSiso::new(GpcConfig {
                name: "y".into(),
                n2: 10,
                lambda_c: 0.5,
                lambda_r: 0.4,
                u_limits,
                model: model(adapt),
                ..GpcConfig::default()
            })
            .unwrap(),
        ),
        _ => Box::new(
            GpcMimo::new(MimoGpcConfig {
                u_limits,
                channels: vec![MimoChannelConfig {
                    name: "y".into(),
                    n2: 10,
                    lambda_c: 0.5,
                    lambda_r: 0.4,
                    model: model(adapt),
                    ..MimoChannelConfig::default()
                }],
                ..MimoGpcConfig::default()
            })
            .unwrap(),
        ),
    }
}

/// A ±amp dither that changes sign irregularly (not a PRBS: any sequence will do).
fn dither(t: usize, amp: f64) -> f64 {
    if (t * 7 + t / 3) % 5 < 2 {
        amp
    } else {
        -amp
    }
}

/// The set-point window: a square wave of ±1 with period 100.
fn window(t: usize, n: usize) -> Vec<f64> {
    (1..=n)
        .map(|j| if ((t + j) / 50) % 2 == 0 { 1.0 } else { -1.0 })
        .collect()
}

#[test]
fn the_written_command_is_the_law_plus_the_excitation_and_the_law_does_not_integrate_it() {
    // Fixed-gain models, both controllers fed the same outputs (the excited one's plant):
    // the laws see the same y and w, so their own commands agree bit for bit, and the
    // excited one writes exactly law + d; with narrow limits, the sum clamped.
    for (kind, limits) in KINDS
        .iter()
        .flat_map(|k| [(*k, None), (*k, Some([-0.06, 0.06]))])
    {
        let (mut plain, mut excited) = (gpc(kind, false, limits), gpc(kind, false, limits));
        assert!(excited.accepts_excitation());
        let mut plant = ArxPlant::new(&A_TRUE, &[B_TRUE.to_vec()], 0.0, 0.0, 1);
        plain.start(&[0.0], &[0.0]);
        excited.start(&[0.0], &[0.0]);
        let (mut up, mut ue) = ([0.0], [0.0]);
        let mut clamped = 0;
        for t in 0..600 {
            let y = [plant.y()];
            let w = window(t, 10);
            let d = dither(t, 0.05);
            excited.set_excitation(&[d]);
            plain.step(&y, &w, &mut up);
            excited.step(&y, &w, &mut ue);
            let law = excited.law_commands().unwrap()[0];
            assert_eq!(
                law.to_bits(),
                up[0].to_bits(),
                "{kind} t = {t}: the law's own command"
            );
            let want = match limits {
                None => up[0] + d,
                Some([lo, hi]) => (up[0] + d).clamp(lo, hi),
            };
            if want != up[0] + d {
                clamped += 1;
            }
            assert_eq!(
                ue[0].to_bits(),
                want.to_bits(),
                "{kind} t = {t}: law {} + d {d}",
                up[0]
            );
            plant.advance(&ue);
        }
        assert_eq!(
            clamped > 0,
            limits.is_some(),
            "{kind} {limits:?}: {clamped} clamped"
        );
    }
}

#[test]
fn the_estimator_regresses_on_the_written_command() {
    // An adaptive loop with the excitation: the same model replayed on the written
    // commands is the controller's estimate bit for bit at every step; replayed on the
    // law's own commands it is not.
    for kind in KINDS {
        estimator_on_the_written_command(kind);
    }
}

fn estimator_on_the_written_command(kind: &str) {
    let mut c = gpc(kind, true, None);
    let mut plant = ArxPlant::new(&A_TRUE, &[B_TRUE.to_vec()], 0.0, 0.0, 2);
    let mut on_written = OnlineModel::new("y", &model(true), 1, "").unwrap();
    let mut on_law = OnlineModel::new("y", &model(true), 1, "").unwrap();
    c.start(&[0.0], &[0.0]);
    on_written.start(0.0, &[0.0]);
    on_law.start(0.0, &[0.0]);
    let mut u = [0.0];
    let mut differs = 0;
    for t in 0..400 {
        let y = [plant.y()];
        c.set_excitation(&[if t < 300 { dither(t, 0.02) } else { 0.0 }]);
        c.step(&y, &window(t, 10), &mut u);
        let law = c.law_commands().unwrap()[0];
        for (m, v) in [(&mut on_written, u[0]), (&mut on_law, law)] {
            m.update(y[0]);
            m.push(y[0], &[v]);
        }
        let est = c.model(0).unwrap().theta;
        assert!(
            est.iter()
                .zip(on_written.theta())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{kind} t = {t}: {est:?} vs the replay on the written commands {:?}",
            on_written.theta()
        );
        if est.iter().zip(on_law.theta()).any(|(a, b)| a != b) {
            differs += 1;
        }
        plant.advance(&u);
    }
    assert!(
        differs > 300,
        "{kind}: the replay on the law's commands differs on {differs} steps"
    );
}

#[test]
fn a_zero_excitation_is_the_unexcited_controller_bit_for_bit() {
    for kind in KINDS {
        zero_excitation_is_none(kind);
    }
}

fn zero_excitation_is_none(kind: &str) {
    let lim = Some([-1.0, 1.0]);
    let (mut plain, mut zero) = (gpc(kind, true, lim), gpc(kind, true, lim));
    let mut plant = ArxPlant::new(&A_TRUE, &[B_TRUE.to_vec()], 0.0, 0.0, 3);
    plain.start(&[0.0], &[0.0]);
    zero.start(&[0.0], &[0.0]);
    let (mut up, mut uz) = ([0.0], [0.0]);
    for t in 0..600 {
        let y = [plant.y()];
        zero.set_excitation(&[0.0]);
        plain.step(&y, &window(t, 10), &mut up);
        zero.step(&y, &window(t, 10), &mut uz);
        assert_eq!(up[0].to_bits(), uz[0].to_bits(), "{kind} t = {t}");
        let (a, b) = (plain.model(0).unwrap().theta, zero.model(0).unwrap().theta);
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{kind} t = {t}"
        );
        plant.advance(&up);
    }
}

#[test]
fn a_held_step_writes_the_law_command_without_the_excitation() {
    // After 50 excited steps a non-finite measurement holds the law's last command: the
    // written command is that command, without d, and it stays the law's command.
    for kind in KINDS {
        let mut c = gpc(kind, false, None);
        let mut plant = ArxPlant::new(&A_TRUE, &[B_TRUE.to_vec()], 0.0, 0.0, 4);
        c.start(&[0.0], &[0.0]);
        let mut u = [0.0];
        for t in 0..50 {
            c.set_excitation(&[dither(t, 0.05)]);
            c.step(&[plant.y()], &window(t, 10), &mut u);
            plant.advance(&u);
        }
        let law = c.law_commands().unwrap()[0];
        assert_ne!(u[0], law, "{kind}: the excited step wrote law + d");
        c.set_excitation(&[0.05]);
        let st = c.step(&[f64::NAN], &window(50, 10), &mut u);
        assert!(matches!(st, StepStatus::Held(_)), "{kind}: {st:?}");
        assert_eq!(
            u[0].to_bits(),
            law.to_bits(),
            "{kind}: held {} vs law {law}",
            u[0]
        );
        assert_eq!(
            c.law_commands().unwrap()[0].to_bits(),
            law.to_bits(),
            "{kind}"
        );
    }
}
