//! The GPC design against independent references: the predictor f + G·Δu equals the ARX
//! model simulated forward (with its forcing term h) from the same past, and the first
//! column of G equals the model's step response, with and without the T-filter.

use hydrac_control::gpc::ChannelDesign;
use proptest::prelude::*;

/// A random model: a (stable-ish, small), b, h, delay, plus a T-filter.
#[derive(Debug, Clone)]
struct Case {
    a: Vec<f64>,
    b: Vec<f64>,
    h: f64,
    delay: usize,
    n2: usize,
    c: Vec<f64>,
    u_past: Vec<f64>,
    du_future: Vec<f64>,
    /// Output before t = 0 (u = 0 there); `None` = the ARX equilibrium h / A(1), which
    /// makes the past consistent with the differenced model from the start (otherwise the
    /// T-filter remembers the start-up step of h for a while).
    y_init: Option<f64>,
}

fn case() -> impl Strategy<Value = Case> {
    (1usize..=4, 0usize..=3, 1usize..=3, 1usize..=45, 0usize..=2).prop_flat_map(
        |(na, nb, delay, n2, nc)| {
            (
                prop::collection::vec(-0.2f64..0.2, na),
                prop::collection::vec(-2.0f64..2.0, nb + 1),
                -1.0f64..1.0,
                prop::collection::vec(-0.4f64..0.4, nc),
                prop::collection::vec(-1.0f64..1.0, 60),
                prop::collection::vec(-1.0f64..1.0, n2),
            )
                .prop_map(move |(a, b, h, c, u_past, du_future)| Case {
                    a,
                    b,
                    h,
                    delay,
                    n2,
                    c,
                    u_past,
                    du_future,
                    y_init: None,
                })
        },
    )
}

/// One ARX output y(t) = −Σ a_i y(t−i) + Σ b_i u(t−d−i) + h, with y = y0 and u = 0
/// before t = 0.
fn arx_next(
    a: &[f64],
    b: &[f64],
    h: f64,
    d: usize,
    y: &[f64],
    u: &[f64],
    t: usize,
    y0: f64,
) -> f64 {
    let mut v = h;
    for (i, ai) in a.iter().enumerate() {
        let k = i + 1;
        v -= ai * if t >= k { y[t - k] } else { y0 };
    }
    for (i, bi) in b.iter().enumerate() {
        let k = d + i;
        if t >= k {
            v += bi * u[t - k];
        }
    }
    v
}

fn check_prediction(cs: &Case) -> Result<(), TestCaseError> {
    let na = cs.a.len();
    let nb = cs.b.len() - 1;
    let mut des = ChannelDesign::new(na, nb, cs.delay, 1, cs.n2, &cs.c);
    des.set_model(|i| cs.a[i - 1], |_, i| cs.b[i]);
    let y0 = cs
        .y_init
        .unwrap_or_else(|| cs.h / (1.0 + cs.a.iter().sum::<f64>()));
    des.reset(y0);
    // Past: t = 0..T−1 with inputs u_past; the design sees y(t) then Δu(t).
    let t_now = cs.u_past.len() - 1;
    let mut y: Vec<f64> = Vec::new();
    let mut u: Vec<f64> = Vec::new();
    for t in 0..=t_now {
        let yt = arx_next(&cs.a, &cs.b, cs.h, cs.delay, &y, &u, t, y0);
        y.push(yt);
        des.observe(yt);
        if t < t_now {
            let ut = cs.u_past[t];
            let du = ut - u.last().copied().unwrap_or(0.0);
            u.push(ut);
            des.record_increments(&[du]);
        }
    }
    des.design();
    // Future: u(t_now + l) = u(t_now − 1) + Σ_{m ≤ l} Δu.
    let mut ucur = u.last().copied().unwrap_or(0.0);
    for l in 0..cs.n2 {
        ucur += cs.du_future[l];
        u.push(ucur);
        let t = t_now + 1 + l;
        let yt = arx_next(&cs.a, &cs.b, cs.h, cs.delay, &y, &u, t, y0);
        y.push(yt);
    }
    let f = des.free_response();
    let g = des.step_response(0);
    let scale = 1.0 + y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for j in 1..=cs.n2 {
        let mut pred = f[j - 1];
        for k in 0..j {
            pred += g[k] * cs.du_future[j - 1 - k];
        }
        let reference = y[t_now + j];
        prop_assert!(
            (pred - reference).abs() <= 1e-10 * scale,
            "j = {j}: predicted {pred}, simulated {reference}, case {cs:?}"
        );
    }
    // G's first column equals the step response of B q^-d / A from rest (no h).
    let mut ys: Vec<f64> = Vec::new();
    let mut us: Vec<f64> = Vec::new();
    for t in 0..=cs.n2 {
        us.push(1.0);
        let yt = arx_next(&cs.a, &cs.b, 0.0, cs.delay, &ys, &us, t, 0.0);
        ys.push(yt);
    }
    let sscale = 1.0 + ys.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..cs.n2 {
        prop_assert!(
            (g[k] - ys[k + 1]).abs() <= 1e-10 * sscale,
            "g_{k} = {}, step response {}",
            g[k],
            ys[k + 1]
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn predictor_equals_arx_simulation(cs in case()) {
        check_prediction(&cs)?;
    }
}

#[test]
fn thesis_model_prediction_n2_40() {
    // The recomputed (4-7) model, h = 0.01, N2 = 40, C = 1 and C = 1 − 0.8 q⁻¹.
    for c in [vec![], vec![-0.8]] {
        let cs = Case {
            a: vec![-2.965052, 2.938502, -0.973449],
            b: vec![0.0029540, 0.0117321, 0.0029146],
            h: 0.01,
            delay: 1,
            n2: 40,
            c,
            // Long enough for the T-filter's memory of the start-up (ξ(0) = h, decaying
            // as 0.8^t) to vanish below 1e-18.
            u_past: (0..240)
                .map(|k| 0.004 * ((k as f64) * 0.37).sin())
                .collect(),
            du_future: (0..40).map(|k| 1e-4 * ((k as f64) * 0.9).cos()).collect(),
            y_init: Some(0.0),
        };
        check_prediction(&cs).unwrap();
    }
}

#[test]
fn diophantine_e_is_impulse_response_of_one_over_a_delta() {
    // With C = 1, E_j = first j terms of 1/(AΔ): check e against long division.
    let a = [-1.5, 0.7];
    let mut des = ChannelDesign::new(2, 0, 1, 1, 10, &[]);
    des.set_model(|i| a[i - 1], |_, _| 1.0);
    des.reset(0.0);
    des.design();
    let at = [1.0, a[0] - 1.0, a[1] - a[0], -a[1]];
    let mut e = [0.0; 11];
    for k in 0..11 {
        let mut v = if k == 0 { 1.0 } else { 0.0 };
        for i in 1..4 {
            if k >= i {
                v -= at[i] * e[k - i];
            }
        }
        e[k] = v;
    }
    for (k, ek) in e.iter().enumerate() {
        assert!((des.e_coefficients()[k] - ek).abs() < 1e-12, "e_{k}");
    }
}

/// y(t) of a two-input ARX model, y = y0 and u = 0 before t = 0.
fn arx2_next(
    a: &[f64],
    b: &[Vec<f64>; 2],
    h: f64,
    d: usize,
    y: &[f64],
    u: &[[f64; 2]],
    t: usize,
    y0: f64,
) -> f64 {
    let mut v = h;
    for (i, ai) in a.iter().enumerate() {
        let k = i + 1;
        v -= ai * if t >= k { y[t - k] } else { y0 };
    }
    for (inp, bk) in b.iter().enumerate() {
        for (i, bi) in bk.iter().enumerate() {
            let k = d + i;
            if t >= k {
                v += bi * u[t - k][inp];
            }
        }
    }
    v
}

/// The design of a channel with two inputs (the MIMO case): f + Σ_k G_k Δu_k equals the
/// two-input ARX model simulated forward, to 1e-10, with and without the T-filter; each
/// input's g equals its own step response.
#[test]
fn two_input_predictor_equals_arx_simulation() {
    let models = [
        // na = 3, nb = 2 (F fits the 4-wide register path).
        (
            vec![-1.2, 0.5, -0.08],
            [vec![0.3, -0.2, 0.15], vec![-0.1, 0.25, 0.05]],
        ),
        // na = 5, nb = 4 per input: the (4-16) Cartesian model of fig. 4-25 (8-wide path).
        (
            vec![-1.1, 0.3, 0.05, -0.02, 0.01],
            [
                vec![0.3, -0.2, 0.15, 0.05, -0.02],
                vec![-0.1, 0.25, 0.05, -0.03, 0.01],
            ],
        ),
    ];
    let h = 0.07;
    for ((a, b), (delay, c)) in models.iter().flat_map(|m| {
        [(1usize, vec![]), (2, vec![-0.6]), (1, vec![-0.5, 0.06])]
            .into_iter()
            .map(move |dc| (m, dc))
    }) {
        let (a, b) = (a.clone(), b.clone());
        let n2 = 25;
        let mut des = ChannelDesign::new(a.len(), b[0].len() - 1, delay, 2, n2, &c);
        des.set_model(|i| a[i - 1], |k, i| b[k][i]);
        let y0 = h / (1.0 + a.iter().sum::<f64>());
        des.reset(y0);
        let t_now = 200;
        let mut y: Vec<f64> = Vec::new();
        let mut u: Vec<[f64; 2]> = Vec::new();
        for t in 0..=t_now {
            let yt = arx2_next(&a, &b, h, delay, &y, &u, t, y0);
            y.push(yt);
            des.observe(yt);
            if t < t_now {
                let ut = [(t as f64 * 0.31).sin(), 0.5 * (t as f64 * 0.17).cos()];
                let prev = u.last().copied().unwrap_or([0.0, 0.0]);
                u.push(ut);
                des.record_increments(&[ut[0] - prev[0], ut[1] - prev[1]]);
            }
        }
        des.design();
        let du: Vec<[f64; 2]> = (0..n2)
            .map(|l| {
                [
                    0.01 * (l as f64 * 0.7).cos(),
                    -0.02 * (l as f64 * 0.4).sin(),
                ]
            })
            .collect();
        let mut ucur = *u.last().unwrap();
        for l in 0..n2 {
            ucur = [ucur[0] + du[l][0], ucur[1] + du[l][1]];
            u.push(ucur);
            let t = t_now + 1 + l;
            let yt = arx2_next(&a, &b, h, delay, &y, &u, t, y0);
            y.push(yt);
        }
        let f = des.free_response();
        let scale = 1.0 + y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for j in 1..=n2 {
            let mut pred = f[j - 1];
            for k in 0..2 {
                let g = des.step_response(k);
                for l in 0..j {
                    pred += g[l] * du[j - 1 - l][k];
                }
            }
            let reference = y[t_now + j];
            assert!(
                (pred - reference).abs() <= 1e-10 * scale,
                "delay {delay}, C {c:?}, j = {j}: predicted {pred}, simulated {reference}"
            );
        }
        for k in 0..2 {
            let mut ys: Vec<f64> = Vec::new();
            let mut us: Vec<[f64; 2]> = Vec::new();
            for t in 0..=n2 {
                let mut step = [0.0; 2];
                step[k] = 1.0;
                us.push(step);
                let yt = arx2_next(&a, &b, 0.0, delay, &ys, &us, t, 0.0);
                ys.push(yt);
            }
            let g = des.step_response(k);
            for i in 0..n2 {
                assert!(
                    (g[i] - ys[i + 1]).abs() <= 1e-10 * (1.0 + ys[i + 1].abs()),
                    "input {k}: g_{i}"
                );
            }
        }
    }
}
