//! The estimator on T-filtered data (`t_filter_estimation`, Clarke, Mohtadi & Tuffs 1987):
//! without a T-filter it is the raw-data controller bit for bit; with one, on a noise-free
//! plant it identifies the plant's own A and B (the reference is the simulated plant) and
//! h / C(1); SISO and one-channel MIMO GPC still agree step for step.

mod common;

use common::ArxPlant;
use hydrac_control::{
    Controller, GpcConfig, GpcMimo, GpcSiso, MimoChannelConfig, MimoGpcConfig, ModelConfig,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const A_TRUE: [f64; 2] = [-1.6, 0.64];
const B_TRUE: [f64; 2] = [0.5, 0.3];
const H_TRUE: f64 = 0.2;

fn square_wave(t: usize, n: usize, amp: f64) -> Vec<f64> {
    (1..=n)
        .map(|j| if ((t + j) / 150) % 2 == 0 { amp } else { -amp })
        .collect()
}

fn cfg(t_filter: &[f64], filtered: bool) -> GpcConfig {
    GpcConfig {
        n2: 25,
        lambda_c: 0.5,
        lambda_r: 0.4,
        t_filter: t_filter.to_vec(),
        t_filter_estimation: filtered,
        model: ModelConfig {
            na: 2,
            nb: 1,
            p0_diag: 100.0,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    }
}

fn mimo_of(c: &GpcConfig) -> GpcMimo {
    GpcMimo::new(MimoGpcConfig {
        channels: vec![MimoChannelConfig {
            name: "y".into(),
            n1: c.n1,
            n2: c.n2,
            lambda_c: c.lambda_c,
            lambda_r: c.lambda_r,
            t_filter: c.t_filter.clone(),
            t_filter_estimation: c.t_filter_estimation,
            model: c.model.clone(),
            pole_radius_max: None,
            constraints: None,
        }],
        nu: c.nu,
        ..MimoGpcConfig::default()
    })
    .unwrap()
}

/// Runs `c` in closed loop on the ARX plant (equation noise `eq_noise`) with measurement
/// noise uniform in ±`meas_noise`/2; returns the commands and the final estimates.
fn run(c: &mut dyn Controller, eq_noise: f64, meas_noise: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut p = ArxPlant::new(&A_TRUE, &[B_TRUE.to_vec()], H_TRUE, eq_noise, 3);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    c.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let mut us = Vec::with_capacity(n);
    for t in 0..n {
        let w = square_wave(t, 25, 1.0);
        let ym = p.y() + meas_noise * (rng.gen::<f64>() - 0.5);
        c.step(&[ym], &w, &mut u);
        us.push(u[0]);
        p.advance(&u);
    }
    (us, c.model(0).unwrap().theta.to_vec())
}

#[test]
fn without_a_t_filter_filtered_estimation_is_bit_identical() {
    for (eq, meas) in [(0.0, 0.0), (0.01, 0.02)] {
        let (u_raw, th_raw) = run(&mut GpcSiso::new(cfg(&[], false)).unwrap(), eq, meas, 1500);
        let (u_f, th_f) = run(&mut GpcSiso::new(cfg(&[], true)).unwrap(), eq, meas, 1500);
        assert_eq!(u_raw.len(), u_f.len());
        for (t, (a, b)) in u_raw.iter().zip(&u_f).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "SISO t = {t}: {a} vs {b}");
        }
        for (a, b) in th_raw.iter().zip(&th_f) {
            assert_eq!(a.to_bits(), b.to_bits(), "SISO theta {a} vs {b}");
        }
        let (u_m, th_m) = run(&mut mimo_of(&cfg(&[], true)), eq, meas, 1500);
        let (u_m0, th_m0) = run(&mut mimo_of(&cfg(&[], false)), eq, meas, 1500);
        for (t, (a, b)) in u_m0.iter().zip(&u_m).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "MIMO t = {t}: {a} vs {b}");
        }
        for (a, b) in th_m0.iter().zip(&th_m) {
            assert_eq!(a.to_bits(), b.to_bits(), "MIMO theta {a} vs {b}");
        }
    }
}

#[test]
fn filtered_estimation_identifies_the_plant_and_h_over_c1() {
    // Noise-free plant: A y^f = B u^f + h / C(1) exactly, so the filtered estimator must
    // converge to the plant's own a and b, and to h / C(1) = 0.2 / 0.2 = 1.
    for tf in [[-0.8], [0.5]] {
        let c1: f64 = 1.0 + tf[0];
        let mut c = GpcSiso::new(cfg(&tf, true)).unwrap();
        run(&mut c, 0.0, 0.0, 3000);
        let m = c.online_model();
        for i in 1..=2 {
            assert!(
                (m.a(i) - A_TRUE[i - 1]).abs() < 1e-6,
                "T {tf:?}: a{i} = {}",
                m.a(i)
            );
        }
        for i in 0..=1 {
            assert!(
                (m.b(0, i) - B_TRUE[i]).abs() < 1e-6,
                "T {tf:?}: b{i} = {}",
                m.b(0, i)
            );
        }
        assert!(
            (m.h() - H_TRUE / c1).abs() < 1e-6,
            "T {tf:?}: h = {}",
            m.h()
        );
    }
}

#[test]
fn siso_equals_one_channel_mimo_with_filtered_estimation() {
    let c = cfg(&[-0.8], true);
    let (u_s, th_s) = run(&mut GpcSiso::new(c.clone()).unwrap(), 0.01, 0.02, 1500);
    let (u_m, th_m) = run(&mut mimo_of(&c), 0.01, 0.02, 1500);
    for (t, (a, b)) in u_s.iter().zip(&u_m).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
            "t = {t}: {a} vs {b}"
        );
    }
    for (a, b) in th_s.iter().zip(&th_m) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "theta {a} vs {b}");
    }
}
