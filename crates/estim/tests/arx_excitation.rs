//! ARX regressor layout and labels, and the excitation signals (PRBS period and balance,
//! determinism for a seed, multi-sine values).

use hydrac_estim::{
    ArxRegressor, ArxSpec, MultiSine, MultiSineConfig, MultiSinePhases, Prbs, PrbsConfig,
};

#[test]
fn thesis_structure_labels_and_indices() {
    let s = ArxSpec::siso(3, 2);
    assert_eq!(s.n_params(), 7);
    assert_eq!(s.labels(), ["a1", "a2", "a3", "b0", "b1", "b2", "h"]);
    assert_eq!(
        (s.index_a(1), s.index_b(0, 0), s.index_b(0, 2), s.index_h()),
        (0, 3, 5, Some(6))
    );
    // The 19-parameter MIMO channel of the benchmark: na = nb = 6, two inputs, h.
    let m = ArxSpec {
        na: 6,
        nb: 5,
        delay: 1,
        n_inputs: 2,
        offset: true,
    };
    assert_eq!(m.n_params(), 6 + 2 * 6 + 1);
    let l = m.labels();
    assert_eq!(l[6], "b0");
    assert_eq!(l[12], "b0_u2");
    assert_eq!(l[13], "b1_u2");
    assert_eq!(l[18], "h");
    assert_eq!(m.index_b(1, 1), 13);
    let no_h = ArxSpec {
        offset: false,
        ..ArxSpec::siso(2, 1)
    };
    assert_eq!(no_h.index_h(), None);
    assert_eq!(no_h.labels(), ["a1", "a2", "b0", "b1"]);
    let p = no_h.polynomials(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!((p.a, p.b, p.h), (vec![1.0, 2.0], vec![vec![3.0, 4.0]], 0.0));
}

#[test]
fn regressor_matches_the_difference_equation() {
    // Delay 2 with two inputs: phi = [-y(t-1), -y(t-2), u1(t-2), u1(t-3), u2(t-2), u2(t-3), 1].
    let spec = ArxSpec {
        na: 2,
        nb: 1,
        delay: 2,
        n_inputs: 2,
        offset: true,
    };
    let mut reg = ArxRegressor::new(spec).unwrap();
    let y = |t: usize| 10.0 + t as f64;
    let u1 = |t: usize| 100.0 + t as f64;
    let u2 = |t: usize| 200.0 + t as f64;
    for t in 0..6 {
        reg.push(y(t), &[u1(t), u2(t)]);
    }
    // Next output is y(6).
    assert_eq!(reg.phi(), &[-y(5), -y(4), u1(4), u1(3), u2(4), u2(3), 1.0]);
    assert_eq!(reg.past_y(0), y(5));
    assert_eq!(reg.past_u(1, 2), u2(3));
    reg.fill(1.5, &[2.0, 3.0]);
    assert_eq!(reg.phi(), &[-1.5, -1.5, 2.0, 2.0, 3.0, 3.0, 1.0]);
}

#[test]
fn prbs_has_maximum_length_period_for_every_register() {
    // The sequence repeats after 2^n - 1 samples and has 2^(n-1) ones in that window.
    // Together these prove the minimal period is 2^n - 1: a shorter period d would divide
    // 2^n - 1 (an odd number), and the count of ones would be a multiple of the odd
    // factor (2^n - 1)/d > 1, which cannot equal the power of two 2^(n-1).
    for n in 2..=24u32 {
        let mut p = Prbs::new(PrbsConfig {
            register_len: n,
            clock_divider: 1,
            amplitude: 1.0,
            offset: 0.0,
            seed: n as u64,
        })
        .unwrap();
        let period = (1u64 << n) - 1;
        assert_eq!(p.period(), period);
        let m = (2 * n as u64).min(period) as usize;
        let first: Vec<f64> = (0..m).map(|_| p.next_value()).collect();
        let mut ones = first.iter().filter(|&&v| v > 0.0).count() as u64;
        for _ in m as u64..period {
            ones += (p.next_value() > 0.0) as u64;
        }
        assert_eq!(
            ones,
            1u64 << (n - 1),
            "register {n}: {ones} ones in a period"
        );
        let again: Vec<f64> = (0..m).map(|_| p.next_value()).collect();
        assert_eq!(
            again, first,
            "register {n}: sequence did not repeat after 2^n - 1"
        );
    }
}

#[test]
fn prbs_divider_amplitude_offset_and_seed() {
    let cfg = PrbsConfig {
        register_len: 7,
        clock_divider: 4,
        amplitude: 0.25,
        offset: 1.0,
        seed: 9,
    };
    let a = Prbs::new(cfg.clone()).unwrap().generate(1000);
    let b = Prbs::new(cfg.clone()).unwrap().generate(1000);
    assert_eq!(a, b, "same seed, same sequence");
    let c = Prbs::new(PrbsConfig {
        seed: 10,
        ..cfg.clone()
    })
    .unwrap()
    .generate(1000);
    assert_ne!(a, c);
    assert!(a.iter().all(|&v| v == 1.25 || v == 0.75));
    for chunk in a.chunks(4) {
        assert!(
            chunk.iter().all(|&v| v == chunk[0]),
            "each bit is held 4 samples"
        );
    }
    assert!(Prbs::new(PrbsConfig {
        register_len: 25,
        ..cfg.clone()
    })
    .is_err());
    assert!(Prbs::new(PrbsConfig {
        clock_divider: 0,
        ..cfg
    })
    .is_err());
}

#[test]
fn multisine_values_and_phases() {
    let cfg = MultiSineConfig {
        freqs_hz: vec![1.0, 2.0, 3.0],
        amplitudes: vec![1.0, 0.5, 0.25],
        dt_s: 0.01,
        offset: 0.1,
        phases: MultiSinePhases::Schroeder,
    };
    let mut m = MultiSine::new(cfg.clone()).unwrap();
    let want_phases = [
        0.0,
        -2.0 * std::f64::consts::PI / 3.0,
        -2.0 * std::f64::consts::PI,
    ];
    for (p, w) in m.phases().iter().zip(want_phases) {
        assert!((p - w).abs() < 1e-15);
    }
    let v: Vec<f64> = m.generate(200);
    for (t, &x) in v.iter().enumerate() {
        let tt = t as f64 * 0.01;
        let want = 0.1
            + (std::f64::consts::TAU * tt + want_phases[0]).sin()
            + 0.5 * (std::f64::consts::TAU * 2.0 * tt + want_phases[1]).sin()
            + 0.25 * (std::f64::consts::TAU * 3.0 * tt + want_phases[2]).sin();
        assert!((x - want).abs() < 1e-12, "t = {t}: {x} vs {want}");
    }
    let r1 = MultiSine::new(MultiSineConfig {
        phases: MultiSinePhases::Random { seed: 3 },
        ..cfg.clone()
    })
    .unwrap();
    let r2 = MultiSine::new(MultiSineConfig {
        phases: MultiSinePhases::Random { seed: 3 },
        ..cfg.clone()
    })
    .unwrap();
    let r3 = MultiSine::new(MultiSineConfig {
        phases: MultiSinePhases::Random { seed: 4 },
        ..cfg.clone()
    })
    .unwrap();
    assert_eq!(r1.phases(), r2.phases());
    assert_ne!(r1.phases(), r3.phases());
    assert!(r1
        .phases()
        .iter()
        .all(|p| (0.0..std::f64::consts::TAU).contains(p)));
    assert!(MultiSine::new(MultiSineConfig {
        freqs_hz: vec![1.0, 2.0, 50.0],
        ..cfg.clone()
    })
    .is_err());
    assert!(MultiSine::new(MultiSineConfig {
        amplitudes: vec![1.0],
        ..cfg
    })
    .is_err());
}

proptest::proptest! {
    /// For any orders, delay and input count, phi after a run of pushes equals the
    /// regressor written out from the recorded series.
    #[test]
    fn regressor_equals_direct_indexing(na in 0usize..5, nb in 0usize..4, delay in 1usize..4, n_inputs in 1usize..4, offset: bool, len in 12usize..40) {
        let spec = ArxSpec { na, nb, delay, n_inputs, offset };
        let mut reg = ArxRegressor::new(spec.clone()).unwrap();
        let y = |t: usize| (t as f64 * 0.7).sin();
        let u = |k: usize, t: usize| (t as f64 * 0.3 + k as f64).cos();
        for t in 0..len {
            let ut: Vec<f64> = (0..n_inputs).map(|k| u(k, t)).collect();
            reg.push(y(t), &ut);
        }
        // Predicting y(len): phi = [-y(len-1)..-y(len-na), u_k(len-delay-i), 1].
        let mut want = Vec::new();
        for i in 1..=na { want.push(-y(len - i)); }
        for k in 0..n_inputs { for i in 0..=nb { want.push(u(k, len - delay - i)); } }
        if offset { want.push(1.0); }
        proptest::prop_assert_eq!(reg.phi(), &want[..]);
        proptest::prop_assert_eq!(reg.phi().len(), spec.n_params());
        proptest::prop_assert_eq!(spec.labels().len(), spec.n_params());
    }
}
