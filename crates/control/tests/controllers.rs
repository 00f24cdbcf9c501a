//! Controller-level checks: MIMO GPC with p = 1 equals SISO GPC, with and without the
//! no-overshoot bound; constrained GPC (SISO and MIMO) respects its limits and equals the
//! unconstrained law when they are inactive; MVC equals (4-13) and (5-8) written out by
//! hand; degenerate models hold; invalid settings are refused.

mod common;

use common::{coupled_47_gpc, coupled_47_plants, coupled_window, ArxPlant, A47, B47};
use hydrac_control::{
    ControlError, Controller, GpcConfig, GpcConstraints, GpcMimo, GpcSiso, MimoChannelConfig,
    MimoGpcConfig, ModelConfig, Mvc, MvcConfig, MvcMode, Pid, PidConfig, StepStatus,
};
use proptest::prelude::*;

fn square_wave(t: usize, n: usize, amp: f64) -> Vec<f64> {
    (1..=n)
        .map(|j| if ((t + j) / 300) % 2 == 0 { amp } else { -amp })
        .collect()
}

fn siso_cfg() -> GpcConfig {
    GpcConfig {
        n2: 25,
        lambda_c: 0.5,
        lambda_r: 0.4,
        model: ModelConfig {
            p0_diag: 100.0,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    }
}

/// Runs SISO GPC with `scfg` and the one-channel MIMO GPC with the same settings 800 steps
/// on the same noisy plant and square wave, asserting the same status, command and
/// estimate (to 1e-9) at every step; returns both controllers.
fn same_steps_as_one_channel_mimo(scfg: GpcConfig) -> (GpcSiso, GpcMimo) {
    let mcfg = MimoGpcConfig {
        channels: vec![MimoChannelConfig {
            name: "y".into(),
            n1: scfg.n1,
            n2: scfg.n2,
            lambda_c: scfg.lambda_c,
            lambda_r: scfg.lambda_r,
            t_filter: vec![],
            t_filter_estimation: false,
            model: scfg.model.clone(),
            pole_radius_max: None,
            constraints: scfg.constraints,
        }],
        nu: scfg.nu,
        u_limits: scfg.u_limits,
        ..MimoGpcConfig::default()
    };
    let mut s = GpcSiso::new(scfg).unwrap();
    let mut m = GpcMimo::new(mcfg).unwrap();
    let mut ps = ArxPlant::new(&[-1.6, 0.64], &[vec![0.5, 0.3, 0.0]], 0.2, 0.01, 7);
    let mut pm = ArxPlant::new(&[-1.6, 0.64], &[vec![0.5, 0.3, 0.0]], 0.2, 0.01, 7);
    s.start(&[0.0], &[0.0]);
    m.start(&[0.0], &[0.0]);
    let (mut us, mut um) = ([0.0], [0.0]);
    for t in 0..800 {
        let w = square_wave(t, 25, 1.0);
        let st1 = s.step(&[ps.y()], &w, &mut us);
        let st2 = m.step(&[pm.y()], &w, &mut um);
        assert_eq!(st1, st2, "t = {t}");
        assert!(
            (us[0] - um[0]).abs() <= 1e-9 * (1.0 + us[0].abs()),
            "t = {t}: {} vs {}",
            us[0],
            um[0]
        );
        let ts = s.model(0).unwrap().theta;
        let tm = m.model(0).unwrap().theta;
        for (a, b) in ts.iter().zip(tm) {
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                "t = {t}: theta {a} vs {b}"
            );
        }
        ps.advance(&us);
        pm.advance(&um);
    }
    (s, m)
}

#[test]
fn mimo_with_one_channel_equals_siso_step_for_step() {
    for nu in [1usize, 3] {
        same_steps_as_one_channel_mimo(GpcConfig { nu, ..siso_cfg() });
    }
}

#[test]
fn mimo_one_channel_with_the_no_overshoot_bound_equals_siso_step_for_step() {
    // The adaptive loop of the test above, Nu = 1, with the bound on the output (constraint
    // horizon 10) and the saturation: the one-channel MIMO law runs SISO GPC's closed form.
    let (s, m) = same_steps_as_one_channel_mimo(GpcConfig {
        constraints: Some(GpcConstraints {
            y_no_overshoot: true,
            y_no_overshoot_n2: Some(10),
            ..GpcConstraints::default()
        }),
        u_limits: Some([-3.0, 3.0]),
        ..siso_cfg()
    });
    assert!(
        s.qp_solves() > 20,
        "the bound acted {} times",
        s.qp_solves()
    );
    assert_eq!(s.qp_solves(), m.qp_solves());
}

/// Runs the coupled exact-model loop 1500 samples; returns each output's worst pass of its
/// set-point (beyond the last change) and its offset at the end of a half period.
fn coupled_run(c: &mut GpcMimo) -> ([f64; 2], [f64; 2]) {
    let mut pl = coupled_47_plants();
    c.start(&[0.0, 0.0], &[0.0, 0.0]);
    let mut u = [0.0, 0.0];
    let (mut ys, mut ws) = ([vec![], vec![]], [vec![], vec![]]);
    for t in 0..1500 {
        let w = coupled_window(t, 40);
        // The set-point in force at t is the one the window gave one sample earlier.
        let w_now = coupled_window(t.saturating_sub(1), 1);
        for i in 0..2 {
            ys[i].push(pl[i].y());
            ws[i].push(w_now[i]);
        }
        c.step(&[pl[0].y(), pl[1].y()], &w, &mut u);
        for p in &mut pl {
            p.advance(&u);
        }
    }
    // Before the preview (N2 = 40) of each channel's next change moves it.
    let settled = [1159, 1309];
    (
        [0, 1].map(|i| worst_pass(&ys[i], &ws[i])),
        [0, 1].map(|i| (ys[i][settled[i]] - ws[i][settled[i]]).abs()),
    )
}

#[test]
fn mimo_no_overshoot_keeps_a_coupled_exact_model_loop_on_its_side_of_both_set_points() {
    // Two coupled (4-7) links, each stepping while the other holds, plant = model: with
    // λc = 10 the unconstrained law passes the set-points (so the test can fail); with the
    // bound on both outputs (constraint horizon 15) neither output may pass its set-point
    // (to 1e-12 of the 0.5 step, the one-step prediction being exact and the two-input
    // plan exact), and both still reach their set-points (to 0.1 % of the step).
    let (free, _) = coupled_run(&mut coupled_47_gpc(None));
    assert!(
        free[0] > 0.01 && free[1] > 0.01,
        "unconstrained passes by only {free:?}"
    );
    let bound = GpcConstraints {
        y_no_overshoot: true,
        y_no_overshoot_n2: Some(15),
        ..GpcConstraints::default()
    };
    let mut c = coupled_47_gpc(Some(bound));
    let (pass, settled) = coupled_run(&mut c);
    assert!(pass[0] <= 1e-12 && pass[1] <= 1e-12, "passed by {pass:?}");
    assert!(
        settled[0] < 1e-3 && settled[1] < 1e-3,
        "offsets {settled:?}"
    );
    assert!(
        c.qp_solves() > 20,
        "the bound acted {} times",
        c.qp_solves()
    );
}

#[test]
fn mimo_constraints_that_never_bind_leave_the_law_bit_identical() {
    // The coupled loop with the bound at a 1e6 margin (rows built every sample, never
    // binding) and with limits so wide they never bind: the same commands to the bit as
    // without constraints, and no sample counted as constrained.
    let wide = GpcConstraints {
        u_min: Some(-1e3),
        u_max: Some(1e3),
        du_max: Some(1e3),
        y_min: Some(-1e3),
        y_max: Some(1e3),
        ..GpcConstraints::default()
    };
    let loose = GpcConstraints {
        y_no_overshoot: true,
        y_no_overshoot_margin: 1e6,
        ..GpcConstraints::default()
    };
    for cons in [loose, wide, GpcConstraints::default()] {
        let mut a = coupled_47_gpc(None);
        let mut b = coupled_47_gpc(Some(cons));
        let (mut pa, mut pb) = (coupled_47_plants(), coupled_47_plants());
        a.start(&[0.0, 0.0], &[0.0, 0.0]);
        b.start(&[0.0, 0.0], &[0.0, 0.0]);
        let (mut ua, mut ub) = ([0.0; 2], [0.0; 2]);
        for t in 0..900 {
            let w = coupled_window(t, 40);
            a.step(&[pa[0].y(), pa[1].y()], &w, &mut ua);
            b.step(&[pb[0].y(), pb[1].y()], &w, &mut ub);
            for k in 0..2 {
                assert_eq!(ua[k].to_bits(), ub[k].to_bits(), "t = {t}, u{k}");
            }
            for p in &mut pa {
                p.advance(&ua);
            }
            for p in &mut pb {
                p.advance(&ub);
            }
        }
        assert_eq!(b.qp_solves(), 0, "{cons:?}");
    }
}

#[test]
fn adaptive_siso_gpc_learns_and_tracks_without_offset() {
    // From (4-8a) (no prior model) on a plant with a forcing term h: offset-free.
    let mut c = GpcSiso::new(siso_cfg()).unwrap();
    let mut p = ArxPlant::new(&[-1.6, 0.64], &[vec![0.5, 0.3, 0.0]], 0.2, 0.0, 1);
    c.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let w = vec![1.0; 25];
    for _ in 0..2000 {
        c.step(&[p.y()], &w, &mut u);
        p.advance(&u);
    }
    assert!((p.y() - 1.0).abs() < 1e-6, "y = {}", p.y());
}

#[test]
fn mimo_two_by_two_decouples_and_is_offset_free() {
    // A coupled 2×2 plant with forcing terms; MIMO GPC reaches both set-points.
    let a = [-1.2, 0.36];
    let mut p1 = ArxPlant::new(&a, &[vec![0.4, 0.1], vec![0.2, 0.0]], 0.05, 0.0, 1);
    let mut p2 = ArxPlant::new(&a, &[vec![-0.1, 0.0], vec![0.5, 0.2]], -0.03, 0.0, 2);
    let ch = |name: &str| MimoChannelConfig {
        name: name.into(),
        n1: 1,
        n2: 15,
        lambda_c: 0.1,
        lambda_r: 0.5,
        t_filter: vec![],
        t_filter_estimation: false,
        model: ModelConfig {
            na: 2,
            nb: 1,
            p0_diag: 100.0,
            ..ModelConfig::default()
        },
        pole_radius_max: None,
        constraints: None,
    };
    let mut c = GpcMimo::new(MimoGpcConfig {
        channels: vec![ch("fx"), ch("y")],
        ..MimoGpcConfig::default()
    })
    .unwrap();
    c.start(&[0.0, 0.0], &[0.0, 0.0]);
    let mut u = [0.0, 0.0];
    let mut w = vec![0.0; 30];
    for j in 0..15 {
        w[2 * j] = 1.0;
        w[2 * j + 1] = -0.5;
    }
    for _ in 0..3000 {
        let st = c.step(&[p1.y(), p2.y()], &w, &mut u);
        assert!(u.iter().all(|v| v.is_finite()), "{st:?}");
        p1.advance(&u);
        p2.advance(&u);
    }
    assert!(
        (p1.y() - 1.0).abs() < 1e-6 && (p2.y() + 0.5).abs() < 1e-6,
        "{} {}",
        p1.y(),
        p2.y()
    );
}

fn fixed_47(constraints: Option<GpcConstraints>, nu: usize) -> GpcSiso {
    GpcSiso::new(GpcConfig {
        nu,
        constraints,
        model: ModelConfig {
            theta0: Some(vec![A47[0], A47[1], A47[2], B47[0], B47[1], B47[2], 0.0]),
            adapt: false,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    })
    .unwrap()
}

#[test]
fn constrained_equals_unconstrained_when_limits_inactive() {
    let wide = GpcConstraints {
        u_min: Some(-10.0),
        u_max: Some(10.0),
        du_max: Some(10.0),
        y_min: Some(-100.0),
        y_max: Some(100.0),
        ..GpcConstraints::default()
    };
    for nu in [1, 3] {
        let mut a = fixed_47(None, nu);
        let mut b = fixed_47(Some(wide), nu);
        let mut pa = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 0);
        let mut pb = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 0);
        a.start(&[0.0], &[0.0]);
        b.start(&[0.0], &[0.0]);
        let (mut ua, mut ub) = ([0.0], [0.0]);
        for t in 0..600 {
            let w = square_wave(t, 40, 0.5);
            a.step(&[pa.y()], &w, &mut ua);
            b.step(&[pb.y()], &w, &mut ub);
            assert_eq!(ua[0].to_bits(), ub[0].to_bits(), "t = {t}");
            pa.advance(&ua);
            pb.advance(&ub);
        }
        assert_eq!(b.qp_solves(), 0);
    }
}

#[test]
fn constrained_nu1_equals_clipped_scalar_optimum() {
    // With Nu = 1 and limits on u and Δu only, the QP optimum is the unconstrained Δu
    // clipped to the feasible interval (a convex quadratic in one variable).
    let lim = GpcConstraints {
        u_min: Some(-0.004),
        u_max: Some(0.004),
        du_max: Some(0.0015),
        y_min: None,
        y_max: None,
        ..GpcConstraints::default()
    };
    let mut con = fixed_47(Some(lim), 1);
    let mut pl = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 0);
    con.start(&[0.0], &[0.0]);
    let mut uc = [0.0];
    let mut u_prev = 0.0;
    let mut active = 0u64;
    for t in 0..400 {
        let w = square_wave(t, 40, 0.5);
        con.step(&[pl.y()], &w, &mut uc);
        let du_free = con.last_unconstrained_increment();
        let lo = (-0.0015f64).max(-0.004 - u_prev);
        let hi = 0.0015f64.min(0.004 - u_prev);
        let expect = du_free.clamp(lo, hi);
        if (expect - du_free).abs() > 1e-12 {
            active += 1;
        }
        assert!(
            (con.last_increment() - expect).abs() < 1e-7,
            "t = {t}: {} vs {expect}",
            con.last_increment()
        );
        assert!(uc[0] <= 0.004 && uc[0] >= -0.004);
        assert!((uc[0] - u_prev).abs() <= 0.0015 * (1.0 + 1e-12));
        u_prev = uc[0];
        pl.advance(&uc);
    }
    assert!(
        active > 20,
        "limits should be active in a good part of the run ({active})"
    );
    assert_eq!(con.qp_solves(), active);
}

/// Worst passing of the set-point, over the samples after the first set-point change: on
/// the far side of the last change, in output units (0 = never passed).
fn worst_pass(ys: &[f64], ws: &[f64]) -> f64 {
    let mut dir = 0.0;
    let mut worst: f64 = 0.0;
    for t in 1..ys.len() {
        if ws[t] > ws[t - 1] {
            dir = 1.0;
        } else if ws[t] < ws[t - 1] {
            dir = -1.0;
        }
        worst = worst.max(dir * (ys[t] - ws[t]));
    }
    worst
}

#[test]
fn no_overshoot_bound_keeps_the_exact_model_loop_on_its_side_of_the_set_point() {
    // Plant = model (4-7), fixed: ŷ(t+1) is then exact, so the bound on the command sent
    // must hold on the plant itself. λc = 10 overshoots unconstrained (so the test can
    // fail); with the bound it may not pass the set-point at all (Nu = 1, closed form, to
    // 1e-12 of the 0.5 step) or by more than clarabel's tolerance (Nu = 3, QP path), and
    // it still reaches the set-point within the half period (to 0.1 % of the step).
    for (nu, tol) in [(1usize, 1e-12), (3, 1e-8)] {
        let run = |c: Option<GpcConstraints>| {
            let mut g = GpcSiso::new(GpcConfig {
                nu,
                lambda_c: 10.0,
                constraints: c,
                model: ModelConfig {
                    theta0: Some(vec![A47[0], A47[1], A47[2], B47[0], B47[1], B47[2], 0.0]),
                    adapt: false,
                    ..ModelConfig::default()
                },
                ..GpcConfig::default()
            })
            .unwrap();
            let mut pl = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 0);
            g.start(&[0.0], &[0.0]);
            let mut u = [0.0];
            let (mut ys, mut ws) = (Vec::new(), Vec::new());
            for t in 0..1500 {
                let w = square_wave(t, 40, 0.5);
                ys.push(pl.y());
                ws.push(square_wave(t, 1, 0.5)[0]);
                g.step(&[pl.y()], &w, &mut u);
                pl.advance(&u);
            }
            // The window gives w(t+1); the set-point in force at t is the previous one.
            ws.rotate_right(1);
            ws[0] = ws[1];
            // At the end of the last full half period, before the preview of the next
            // change (N2 = 40 samples ahead) moves the output.
            let settled = (ys[1459] - ws[1459]).abs();
            (worst_pass(&ys, &ws), settled, g.qp_solves())
        };
        let (free, _, _) = run(None);
        assert!(
            free > 0.01,
            "Nu = {nu}: unconstrained passes by only {free}"
        );
        // A constraint horizon of 15 samples: out to N2 = 40 the bound holds every command
        // back on this integrating model (the prediction holds u constant), so the output
        // would not reach the set-point within the half period.
        let bound = GpcConstraints {
            y_no_overshoot: true,
            y_no_overshoot_n2: Some(15),
            ..GpcConstraints::default()
        };
        let (pass, settled, solves) = run(Some(bound));
        assert!(pass <= tol, "Nu = {nu}: passed the set-point by {pass}");
        assert!(settled < 1e-3, "Nu = {nu}: offset {settled}");
        assert!(
            solves > 20,
            "Nu = {nu}: the bound acted only {solves} times"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn constrained_gpc_never_exceeds_limits(
        umax in 0.001f64..0.006,
        dumax in 0.0002f64..0.003,
        amp in 0.05f64..1.0,
        nu in 1usize..4,
        ymax_margin in prop::option::of(1.05f64..2.0),
    ) {
        let lim = GpcConstraints {
            u_min: Some(-umax),
            u_max: Some(umax),
            du_max: Some(dumax),
            y_min: ymax_margin.map(|m| -m * amp),
            y_max: ymax_margin.map(|m| m * amp),
            ..GpcConstraints::default()
        };
        let mut c = fixed_47(Some(lim), nu);
        let mut pl = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 0);
        c.start(&[0.0], &[0.0]);
        let mut u = [0.0];
        let mut prev = 0.0;
        for t in 0..300 {
            let w = square_wave(t, 40, amp);
            c.step(&[pl.y()], &w, &mut u);
            prop_assert!(u[0].is_finite());
            prop_assert!(u[0] <= umax && u[0] >= -umax, "u = {}", u[0]);
            prop_assert!((u[0] - prev).abs() <= dumax * (1.0 + 1e-12), "du = {}", u[0] - prev);
            prev = u[0];
            pl.advance(&u);
        }
    }
}

#[test]
fn mvc_position_law_equals_4_13_by_hand() {
    let (c_corr, dt) = (0.5, 0.001);
    let cfg = MvcConfig {
        lambda_r: 0.3,
        ..MvcConfig::default()
    };
    let mut m = Mvc::new(cfg).unwrap();
    let mut pl = ArxPlant::new(&A47, &[B47.to_vec()], 0.0, 0.0, 3);
    m.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    // Histories kept by hand: positions, set-points, velocities, commands.
    let mut pos = vec![0.0f64];
    let mut wsp = vec![0.0f64]; // w(t) sequence, w(0) = y0
    let mut vel = vec![0.0f64, 0.0];
    let mut cmd = vec![0.0f64, 0.0];
    for t in 0..400 {
        let w_next = 0.2 * ((t as f64) * 0.01).sin() + 0.1;
        let b0_star = m.b0_prev();
        let y = pl.y();
        let st = m.step(&[y], &[w_next], &mut u);
        let th = m.online_model().theta().to_vec(); // a1 a2 b0 b1 h
        let v_t = (y - pos[pos.len() - 1]) / dt;
        let v_tm1 = *vel.last().unwrap();
        let theta_tm1 = pos[pos.len() - 1];
        let w_t = wsp[wsp.len() - 1];
        let w_tm1 = if wsp.len() >= 2 {
            wsp[wsp.len() - 2]
        } else {
            wsp[0]
        };
        let vd_star = (w_next - w_t) / dt + c_corr * (w_tm1 - theta_tm1) / dt;
        let u_tm1 = *cmd.last().unwrap();
        let (a1, a2, b0, b1, h) = (th[0], th[1], th[2], th[3], th[4]);
        let hand = 0.3 * b0 / (b0 * b0 + b0_star * b0_star)
            * (vd_star + a1 * v_t + a2 * v_tm1 - b1 * u_tm1 - h);
        if st == StepStatus::Ok {
            assert!(
                (u[0] - hand).abs() <= 1e-12 * (1.0 + hand.abs()),
                "t = {t}: {} vs {hand}",
                u[0]
            );
        }
        pos.push(y);
        wsp.push(w_next);
        vel.push(v_t);
        cmd.push(u[0]);
        pl.advance(&[u[0].clamp(-0.005, 0.005)]);
    }
}

#[test]
fn mvc_force_law_equals_5_8_with_corrected_sign() {
    let mut m = Mvc::new(MvcConfig::thesis_force()).unwrap();
    let mut pl = ArxPlant::new(
        &[-2.935836, 2.886518, -0.950682],
        &[vec![486.721, 31.412, -459.038]],
        3.0,
        0.5,
        4,
    );
    m.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let mut f = vec![0.0f64; 3];
    let mut cmd = vec![0.0f64; 3];
    for t in 0..300 {
        let fd = 100.0 + 50.0 * ((t as f64) * 0.02).sin();
        let b0_star = m.b0_prev();
        let y = pl.y();
        let st = m.step(&[y], &[fd], &mut u);
        let th = m.online_model().theta().to_vec(); // a1 a2 a3 b0 b1 b2 h
        let n = f.len();
        let (f1, f2) = (f[n - 1], f[n - 2]);
        let (u1, u2) = (cmd[cmd.len() - 1], cmd[cmd.len() - 2]);
        let b0 = th[3];
        // (5-8) with + a3 f(t−2) (the thesis prints −a3, a misprint; see mvc.rs).
        let hand = 0.01 * b0 / (b0 * b0 + b0_star * b0_star)
            * (fd + th[0] * y + th[1] * f1 + th[2] * f2 - th[4] * u1 - th[5] * u2 - th[6]);
        if st == StepStatus::Ok {
            assert!((u[0] - hand).abs() <= 1e-12 * (1.0 + hand.abs()), "t = {t}");
        }
        f.push(y);
        cmd.push(u[0]);
        pl.advance(&u);
    }
}

#[test]
fn gpc_keeps_controlling_when_b0_estimate_crosses_zero() {
    // A plant whose b0 is slightly negative while b1, b2 carry the (positive) gain, as
    // in the thesis' third-order joint model; the (4-8a) start has b0 = +1. The b0
    // estimate must cross zero, and GPC must not hold for it: every step is Ok, and the
    // output tracks the square wave.
    let mut g = GpcSiso::new(siso_cfg()).unwrap();
    let mut p = ArxPlant::new(&[-1.2, 0.5, -0.1], &[vec![-0.003, 0.05, 0.03]], 0.0, 0.0, 3);
    g.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let (mut b0_neg, mut err_late) = (false, 0.0_f64);
    for t in 0..3000 {
        let w = square_wave(t, 25, 1.0);
        let st = g.step(&[p.y()], &w, &mut u);
        assert!(u[0].is_finite());
        assert_eq!(st, StepStatus::Ok, "t = {t}");
        b0_neg |= g.online_model().b(0, 0) < 0.0;
        // Settled half of the last period, before GPC pre-acts on the next edge (N2 = 25).
        if t >= 2700 && (150..270).contains(&((t + 1) % 300)) {
            err_late = err_late.max((p.y() - w[0]).abs());
        }
        p.advance(&[u[0] + 0.001 * ((t as f64) * 1.3).sin()]);
    }
    assert!(b0_neg, "the b0 estimate must have crossed zero");
    assert!(err_late < 0.05, "late tracking error {err_late}");
}

#[test]
fn mvc_keeps_controlling_when_b0_estimate_changes_sign() {
    // Started with b0 = -1 on a plant whose b0 is +0.8, the estimate must change sign.
    // (4-13)/(5-8) stay defined (they divide by b0² + b0*², not by b0), so MVC must not
    // hold for it: a held command is constant, it gives the estimator nothing to tell b0
    // from the other b's and h, and the hold never ends (Fig. 4-21 faulted that way at
    // rest, with b0 and b1 drifting along b0 + b1 = const). Every step is Ok, the estimate
    // learns b0 = 0.8, and the output settles where the law puts it: with λr = 1 and
    // b0* = b0, u = (w - 0.5 y)/(2·0.8), so y(t+1) = 0.25 y + 0.5 w and y settles at 2/3 w.
    let mut m = Mvc::new(MvcConfig {
        mode: MvcMode::Force,
        lambda_r: 1.0,
        model: ModelConfig {
            na: 1,
            nb: 1,
            theta0: Some(vec![0.0, -1.0, 0.0, 0.0]),
            ..ModelConfig::default()
        },
        ..MvcConfig::default()
    })
    .unwrap();
    let mut p = ArxPlant::new(&[-0.5], &[vec![0.8, 0.0]], 0.0, 0.01, 7);
    m.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let (mut b0_pos, mut err_late) = (false, 0.0_f64);
    for t in 0..3000 {
        let w = if (t / 300) % 2 == 0 { 1.0 } else { -1.0 };
        let st = m.step(&[p.y()], &[w], &mut u);
        assert!(u[0].is_finite());
        assert_eq!(st, StepStatus::Ok, "t = {t}");
        b0_pos |= m.online_model().b(0, 0) > 0.0;
        if t >= 2400 && (100..300).contains(&(t % 300)) {
            err_late = err_late.max((p.y() - 2.0 / 3.0 * w).abs());
        }
        p.advance(&u);
    }
    assert!(b0_pos, "the b0 estimate must have changed sign");
    let b0 = m.online_model().b(0, 0);
    assert!((b0 - 0.8).abs() < 0.04, "b0 estimate {b0}");
    assert!(err_late < 0.05, "late error against 2/3 w: {err_late}");
}

#[test]
fn degenerate_b0_holds_and_never_outputs_nan() {
    // b = 0 in a fixed model: GPC (zero step response) and MVC (b0 = 0) hold the last
    // command.
    let mut g = GpcSiso::new(GpcConfig {
        model: ModelConfig {
            theta0: Some(vec![0.1, 0.0, 0.0, 0.0, 0.2, 0.0, 0.0]),
            adapt: false,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    })
    .unwrap();
    g.start(&[0.0], &[0.002]);
    let mut u = [f64::NAN];
    // b0 = 0 but b1 = 0.2: a valid model (one more sample of delay), GPC controls.
    let st = g.step(&[0.0], &vec![1.0; 40], &mut u);
    assert_eq!(st, StepStatus::Ok);
    assert!(u[0].is_finite() && u[0] > 0.002, "u = {}", u[0]);
    // Every b = 0: the model says u has no effect, GPC holds.
    let mut g = GpcSiso::new(GpcConfig {
        model: ModelConfig {
            theta0: Some(vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            adapt: false,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    })
    .unwrap();
    g.start(&[0.0], &[0.002]);
    let st = g.step(&[0.0], &vec![1.0; 40], &mut u);
    assert_eq!(st, StepStatus::Held("model step response is zero"));
    assert_eq!(u[0], 0.002);
    // A measurement NaN holds too.
    let st = g.step(&[f64::NAN], &vec![1.0; 40], &mut u);
    assert!(matches!(st, StepStatus::Held(_)) && u[0] == 0.002);

    // Sign flip: start with b0 = +1 on a plant whose gain is negative. GPC does not hold
    // (its law never divides by b0); the estimate learns the negative gain, every command
    // is finite, and the output ends up tracking.
    let mut g = GpcSiso::new(siso_cfg()).unwrap();
    let mut p = ArxPlant::new(&[-0.5], &[vec![-0.8, 0.0, 0.0]], 0.0, 0.01, 5);
    g.start(&[0.0], &[0.0]);
    let mut err_late = 0.0_f64;
    for t in 0..1500 {
        let w = square_wave(t, 25, 1.0);
        let st = g.step(&[p.y()], &w, &mut u);
        assert!(u[0].is_finite());
        assert!(!matches!(st, StepStatus::Held(_)), "t = {t}: {st:?}");
        if t >= 1200 && (150..270).contains(&((t + 1) % 300)) {
            err_late = err_late.max((p.y() - w[0]).abs());
        }
        p.advance(&[u[0] + 0.01 * ((t as f64) * 1.3).sin()]);
    }
    assert!(
        g.online_model().b(0, 0) < 0.0,
        "the negative gain must be learnt"
    );
    assert!(err_late < 0.1, "late tracking error {err_late}");

    let mut m = Mvc::new(MvcConfig {
        mode: MvcMode::Force,
        model: ModelConfig {
            na: 3,
            nb: 2,
            theta0: Some(vec![0.0; 7]),
            adapt: false,
            ..ModelConfig::default()
        },
        ..MvcConfig::default()
    })
    .unwrap();
    m.start(&[0.0], &[0.001]);
    assert_eq!(
        m.step(&[0.0], &[1.0], &mut u),
        StepStatus::Held("b0 is zero")
    );
    assert_eq!(u[0], 0.001);
}

fn setting_name(e: ControlError) -> String {
    match e {
        ControlError::InvalidSetting { name, .. } => name,
        other => panic!("expected InvalidSetting, got {other:?}"),
    }
}

#[test]
fn invalid_settings_are_refused_with_the_field_name() {
    let bad = |f: fn(&mut GpcConfig)| {
        let mut c = GpcConfig::default();
        f(&mut c);
        setting_name(GpcSiso::new(c).unwrap_err())
    };
    assert_eq!(bad(|c| c.n1 = 0), "n1");
    assert_eq!(bad(|c| c.n2 = 0), "n2");
    assert_eq!(
        bad(|c| {
            c.n1 = 5;
            c.n2 = 4
        }),
        "n2"
    );
    assert_eq!(bad(|c| c.nu = 41), "nu");
    assert_eq!(bad(|c| c.nu = 0), "nu");
    // A mistyped horizon or model order is refused before anything is sized by it (it
    // used to hang the design or abort on an 80 GB allocation).
    assert_eq!(bad(|c| c.n2 = hydrac_control::config::MAX_N2 + 1), "n2");
    assert_eq!(bad(|c| c.n2 = 100_000_000), "n2");
    assert_eq!(
        bad(|c| {
            c.n2 = 500;
            c.nu = hydrac_control::config::MAX_NU + 1
        }),
        "nu"
    );
    assert_eq!(bad(|c| c.model.na = 100_000), "model.na");
    assert_eq!(bad(|c| c.model.nb = 100_000_000), "model.nb");
    assert_eq!(bad(|c| c.model.delay = usize::MAX), "model.delay");
    assert!(GpcSiso::new(GpcConfig {
        n2: hydrac_control::config::MAX_N2,
        ..GpcConfig::default()
    })
    .is_ok());
    let mut g = GpcSiso::new(GpcConfig::default()).unwrap();
    assert!(g.set_param("n2", 1e12).is_err());
    assert_eq!(g.horizon(), 40);
    assert_eq!(bad(|c| c.lambda_c = -1.0), "lambda_c");
    assert_eq!(bad(|c| c.lambda_r = f64::NAN), "lambda_r");
    assert_eq!(bad(|c| c.model.lambda_f = 0.0), "model.lambda_f");
    assert_eq!(bad(|c| c.model.lambda_f = 1.01), "model.lambda_f");
    assert_eq!(bad(|c| c.model.theta0 = Some(vec![1.0; 3])), "model.theta0");
    let e = GpcSiso::new(GpcConfig {
        nu: 41,
        ..GpcConfig::default()
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid setting nu = 41: 1 <= Nu <= N2 - N1 + 1 = 40"
    );

    let mut m = MimoGpcConfig::default();
    m.channels[1].n2 = 0;
    assert_eq!(setting_name(GpcMimo::new(m).unwrap_err()), "channels[1].n2");
    let mut m = MimoGpcConfig::default();
    m.channels[0].model.lambda_f = -0.5;
    assert_eq!(
        setting_name(GpcMimo::new(m).unwrap_err()),
        "channels[0].model.lambda_f"
    );
    let mut m = MimoGpcConfig::default();
    m.channels[0].lambda_c = -1.0;
    assert_eq!(
        setting_name(GpcMimo::new(m).unwrap_err()),
        "channels[0].lambda_c"
    );

    let mut c = MvcConfig::default();
    c.model.lambda_f = 2.0;
    assert_eq!(setting_name(Mvc::new(c).unwrap_err()), "model.lambda_f");
    let c = MvcConfig {
        lambda_r: -1.0,
        ..MvcConfig::default()
    };
    assert_eq!(setting_name(Mvc::new(c).unwrap_err()), "lambda_r");
    let c = PidConfig {
        dt_s: 0.0,
        ..PidConfig::default()
    };
    assert_eq!(setting_name(Pid::new(c).unwrap_err()), "dt_s");

    // set_param validates too.
    let mut g = GpcSiso::new(GpcConfig::default()).unwrap();
    assert_eq!(
        setting_name(g.set_param("lambda_f", 0.0).unwrap_err()),
        "lambda_f"
    );
    assert!(matches!(
        g.set_param("nonsense", 1.0),
        Err(ControlError::UnknownParam { .. })
    ));
    g.set_param("n2", 60.0).unwrap();
    assert_eq!(g.horizon(), 60);
}

#[test]
fn configs_deserialize_with_thesis_defaults() {
    let c: GpcConfig =
        serde_json::from_str(r#"{"n2": 60, "lambda_c": 1.0, "lambda_r": 0.06}"#).unwrap();
    assert_eq!((c.n1, c.n2, c.nu, c.model.na, c.model.nb), (1, 60, 1, 3, 2));
    let d = GpcConfig::default();
    assert_eq!(
        (d.n2, d.lambda_c, d.lambda_r, d.model.lambda_f),
        (40, 1000.0, 0.4, 0.99)
    );
    let m: MimoGpcConfig = serde_json::from_str(
        r#"{"channels": [{"name": "fx", "n2": 17}, {"name": "y", "n2": 17}]}"#,
    )
    .unwrap();
    assert_eq!(m.channels.len(), 2);
    let v: MvcConfig =
        serde_json::from_str(r#"{"mode": {"kind": "force"}, "lambda_r": 0.01}"#).unwrap();
    assert_eq!(v.mode, MvcMode::Force);
    assert!(serde_json::from_str::<GpcConfig>(r#"{"n3": 1}"#).is_err());
}

#[test]
fn pid_integrates_to_zero_error() {
    let mut c = Pid::new(PidConfig {
        kp: 0.5,
        ki: 20.0,
        kd: 0.0,
        dt_s: 0.001,
        u_limits: Some([-1.0, 1.0]),
        ..PidConfig::default()
    })
    .unwrap();
    let mut p = ArxPlant::new(&[-0.9], &[vec![0.1]], 0.05, 0.0, 0);
    c.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    for _ in 0..20000 {
        c.step(&[p.y()], &[1.0], &mut u);
        assert!(u[0].abs() <= 1.0);
        p.advance(&u);
    }
    assert!((p.y() - 1.0).abs() < 1e-6, "{}", p.y());
}

/// One-channel GPC with first-order model on `y(t) = -a1 y(t-1) + 0.5 u(t-1)`, run 1500
/// samples on a square wave; returns the commands and the count of inadmissible samples.
fn pole_check_run(a1: f64, radius: Option<f64>) -> (Vec<f64>, u64) {
    let mut c = GpcMimo::new(MimoGpcConfig {
        channels: vec![MimoChannelConfig {
            name: "y".into(),
            n1: 1,
            n2: 10,
            lambda_c: 0.1,
            lambda_r: 1.0,
            t_filter: vec![],
            model: ModelConfig {
                na: 1,
                nb: 0,
                p0_diag: 100.0,
                ..ModelConfig::default()
            },
            t_filter_estimation: false,
            pole_radius_max: radius,
            constraints: None,
        }],
        nu: 1,
        ..MimoGpcConfig::default()
    })
    .unwrap();
    let mut p = ArxPlant::new(&[a1], &[vec![0.5, 0.0, 0.0]], 0.0, 0.001, 3);
    c.start(&[0.0], &[0.0]);
    let mut u = [0.0];
    let mut us = Vec::new();
    for t in 0..1500 {
        let w = square_wave(t, 10, 1.0);
        c.step(&[p.y()], &w, &mut u);
        assert!(u[0].is_finite(), "t = {t}");
        us.push(u[0]);
        p.advance(&u);
    }
    (us, c.inadmissible_steps(0))
}

#[test]
fn pole_radius_check_refuses_unstable_estimates_and_is_inert_otherwise() {
    // A stable plant (pole 0.9): the estimate's pole stays inside 1.02, so the check never
    // acts and the commands equal those without it bit for bit.
    let (free, n0) = pole_check_run(-0.9, None);
    let (checked, n1) = pole_check_run(-0.9, Some(1.02));
    assert_eq!(n0, 0);
    assert_eq!(n1, 0);
    assert!(free
        .iter()
        .zip(&checked)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    // An unstable plant (pole 1.05): once the estimate has learnt the pole, the design
    // refuses it with a radius of 1.02 and keeps the last admissible model; the commands
    // then differ, and every one is finite. A radius of 1.1 admits the pole again.
    let (free, _) = pole_check_run(-1.05, None);
    let (checked, n) = pole_check_run(-1.05, Some(1.02));
    assert!(n > 1000, "inadmissible samples: {n}");
    assert!(free.iter().zip(&checked).any(|(a, b)| a != b));
    let (wide, n_wide) = pole_check_run(-1.05, Some(1.1));
    assert_eq!(n_wide, 0);
    assert!(free
        .iter()
        .zip(&wide)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn pole_radius_must_be_a_positive_radius() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = GpcMimo::new(MimoGpcConfig {
            channels: vec![MimoChannelConfig {
                pole_radius_max: Some(bad),
                ..MimoChannelConfig::default()
            }],
            ..MimoGpcConfig::default()
        })
        .unwrap_err();
        assert_eq!(setting_name(e), "channels[0].pole_radius_max");
    }
}

#[test]
fn mimo_channel_constraints_are_validated_with_the_channel_named() {
    let e = GpcMimo::new(MimoGpcConfig {
        channels: vec![
            MimoChannelConfig::default(),
            MimoChannelConfig {
                constraints: Some(GpcConstraints {
                    y_no_overshoot: true,
                    y_no_overshoot_margin: -1.0,
                    ..GpcConstraints::default()
                }),
                ..MimoChannelConfig::default()
            },
        ],
        ..MimoGpcConfig::default()
    })
    .unwrap_err();
    assert_eq!(
        setting_name(e),
        "channels[1].constraints.y_no_overshoot_margin"
    );
}
