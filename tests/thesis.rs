//! End-to-end checks of `hydrac thesis`: a shortened run of the key figures through the
//! binary, asserting the thesis' claims that hydrac reproduces, from the numbers the command
//! computes and writes to `results.json`. A regression in the arm's physics, the estimator
//! or the controllers moves these numbers and fails the test.
//!
//! Claims the report marks "worse" (e.g. Fig. 4-3's b-estimates within 10 % of (4-7)) are
//! not asserted; the a-coefficients, which hydrac does reproduce, are, and so is the
//! measurement that explains the b's (batch least squares on the whole learning phase).

use std::path::PathBuf;
use std::process::Command;

fn scripts() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/thesis")
}

/// Runs `hydrac thesis --quick --no-log --only FIGS` and returns results.json.
fn thesis(figs: &str) -> (serde_json::Value, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = Command::new(env!("CARGO_BIN_EXE_hydrac"))
        .args(["thesis", "--quick", "--no-log", "--only", figs, "--scripts"])
        .arg(scripts())
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("run hydrac");
    assert!(
        out.status.success(),
        "hydrac thesis failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("results.json")).expect("results.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert!(dir.path().join("REPORT.md").exists());
    (v, dir)
}

fn num(v: &serde_json::Value, fig: &str, key: &str) -> f64 {
    v["figures"][fig]["values"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("{fig}.{key} missing in {}", v["figures"][fig]))
}

#[test]
fn key_claims_hold_in_a_shortened_run() {
    let (v, dir) = thesis(
        "fig4-2,best-fig4-2,fig4-19,fig4-9,fig4-10,best-fig4-9,best-fig4-10,fig4-14,fig4-4,fig4-5,fig4-6,fig4-7,fig4-8,fig4-12,fig4-13,fig4-25,fig5-31,best-noise",
    );

    // Fig. 4-2: no overshoot (< 2 %), no offset (< 0.1 % of the step) after learning, and
    // a1..a3 within 10 % of (4-7) at t = 2 s.
    assert!(
        num(&v, "fig4-2", "overshoot_pct") < 2.0,
        "{}",
        v["figures"]["fig4-2"]
    );
    assert!(
        num(&v, "fig4-2", "sse_pct") < 0.1,
        "{}",
        v["figures"]["fig4-2"]
    );
    assert!(
        num(&v, "fig4-2", "est_worst_a_rel_2s") < 0.10,
        "{}",
        v["figures"]["fig4-2"]
    );

    // With link 1 locked the plant's own third-order model is (4-7): batch least squares
    // on the run's whole learning phase [0.5, 2) s lands within 15 % of it (11 % measured),
    // while the ~100 samples a forgetting factor of 0.99 keeps at 2 s are far worse
    // conditioned (condition number above 10x that of the whole phase).
    assert!(
        num(&v, "fig4-2", "batch_all_worst_rel") < 15.0,
        "{}",
        v["figures"]["fig4-2"]
    );
    assert!(
        num(&v, "fig4-2", "batch_lf_condition") > 10.0 * num(&v, "fig4-2", "batch_all_condition"),
        "{}",
        v["figures"]["fig4-2"]
    );

    // Beyond the thesis (the thesis tuning + a 0.6 mm PRBS dither until 2 s): every
    // estimate a1..b2 within 10 % of (4-7) at 2 s (3.4 % measured) on dither seeds 1-5
    // (4.8 % the worst) and at N2 = 35 and 45 on the same seeds (6.9 % the worst of the 15
    // runs, all of them within the step bounds), and the fig4-2 step bounds; the same
    // estimator on (4-7)'s own response to the run's commands within 1 % (0.09 % measured;
    // without the dither the earlier best, N2 = 60 and lambda_c = 500, is 81 % off there).
    assert!(
        num(&v, "best-fig4-2", "est_worst_rel_2s") < 10.0,
        "{}",
        v["figures"]["best-fig4-2"]
    );
    assert!(num(&v, "best-fig4-2", "seeds_est_worst_rel_2s") < 10.0);
    assert!(num(&v, "best-fig4-2", "horizon_est_worst_rel_2s") < 10.0);
    assert!(num(&v, "best-fig4-2", "horizon_overshoot_pct") < 2.0);
    assert!(num(&v, "best-fig4-2", "horizon_sse_pct") < 0.1);
    assert_eq!(num(&v, "best-fig4-2", "horizon_runs_meeting"), 15.0);
    assert!(num(&v, "best-fig4-2", "replay_twin_p1000") < 1.0);
    assert!(num(&v, "best-fig4-2", "overshoot_pct") < 2.0);
    assert!(num(&v, "best-fig4-2", "sse_pct") < 0.1);
    // The "better" bound (within 10 % at 1.5 s) is missed on every seed (15.9 % the
    // closest, measured), which the report's text explains; a change that meets it must
    // change that text (and the verdict, which the next line pins).
    assert!(num(&v, "best-fig4-2", "seeds_est_best_rel_1_5s") > 10.0);
    assert_eq!(v["figures"]["best-fig4-2"]["verdict"], "reproduced");

    // Fig. 4-19: MVC steps without overshoot and settles more slowly than GPC.
    assert!(num(&v, "fig4-19", "mvc_overshoot_pct") < 2.0);
    assert!(
        num(&v, "fig4-19", "mvc_settle_s") > num(&v, "fig4-19", "gpc_settle_s"),
        "{}",
        v["figures"]["fig4-19"]
    );

    // Fig. 4-9 vs 4-20: GPC's IAE over the payload change period from 4 s (the change at
    // rest and the two steps after it) is below MVC's, and so is the IAE at rest alone;
    // GPC's step with 40 kg does not overshoot.
    let g = num(&v, "fig4-9", "gpc_iae_period_4_s");
    let m = num(&v, "fig4-9", "mvc_iae_period_4_s");
    assert!(g < m, "GPC IAE {g} not below MVC IAE {m}");
    let g = num(&v, "fig4-9", "gpc_iae_change_4_s");
    let m = num(&v, "fig4-9", "mvc_iae_change_4_s");
    assert!(g < m, "GPC IAE {g} not below MVC IAE {m}");
    assert!(num(&v, "fig4-9", "gpc_step_overshoot_changed") < 2.0);
    // Why 5° steps: on the first version's 15° steps the spool saturates, held at its limit
    // the arm is at least 25 % slower with 40 kg (209.6 vs 317.2 deg/s measured), and the
    // slew floor of the loaded step is above 1.2x the unloaded step's IAE (0.537 vs 0.285
    // deg·s): no law could pass there. On the 5° steps the floor is below that bound.
    let f9 = &v["figures"]["fig4-9"];
    assert!(
        num(&v, "fig4-9", "peak_speed_changed_15deg")
            < 0.75 * num(&v, "fig4-9", "peak_speed_before_15deg"),
        "{f9}"
    );
    assert!(
        num(&v, "fig4-9", "slew_floor_changed_15deg")
            > 1.2 * num(&v, "fig4-9", "gpc_step_iae_before_15deg"),
        "{f9}"
    );
    assert!(
        num(&v, "fig4-9", "slew_floor_changed") < 1.2 * num(&v, "fig4-9", "gpc_step_iae_before"),
        "{f9}"
    );
    // hydrac's setting (a sixth-order model na = 6, nb = 5, N2 = 150, λc = 500, λr = 1, the
    // no-overshoot constraint over 30 samples) meets "as good as" on both changes with one
    // setting: step IAE with the change ≤ 1.2x the one before (1.07 with 40 kg, 0.77 with
    // the soft line measured), overshoot < 2 % (0 measured). It stays within the whole
    // criterion on its robustness neighbours, Coulomb friction 25 N and 100 N instead of 50
    // and 10° steps (worst ratio 1.14, 100 N with 40 kg), each against MVC with the same
    // change.
    for (fig, changed) in [("best-fig4-9", "40 kg"), ("best-fig4-10", "soft line")] {
        let f = &v["figures"][fig];
        assert!(
            num(&v, fig, "gpc_step_iae_changed") <= 1.2 * num(&v, fig, "gpc_step_iae_before"),
            "{fig} ({changed}): {f}"
        );
        assert!(
            num(&v, fig, "gpc_step_overshoot_changed") < 2.0,
            "{fig} ({changed}): {f}"
        );
        assert_eq!(f["verdict"], "reproduced", "{fig}: {f}");
        for n in ["c25", "c100", "10deg"] {
            assert!(
                num(&v, fig, &format!("{n}_step_ratio")) <= 1.2,
                "{fig} {n}: {f}"
            );
            assert!(
                num(&v, fig, &format!("{n}_step_overshoot_changed")) < 2.0,
                "{fig} {n}: {f}"
            );
            assert_eq!(num(&v, fig, &format!("{n}_meets")), 1.0, "{fig} {n}: {f}");
        }
        assert_eq!(num(&v, fig, "neighbours_failed"), 0.0, "{fig}: {f}");
    }
    // A model that can hold the plant's lightly damped mode does not by itself make the
    // thesis tuning's soft-line step as good as before: with (na, nb) = (4, 3), (5, 4),
    // (6, 5) it still overshoots past the 2 % bound (29.7, 17.9, 26.6 % measured). With
    // 40 kg (5, 4) meets the step bounds (x1.17, 0.54 %).
    for o in ["order_4_3", "order_5_4", "order_6_5"] {
        assert!(
            num(&v, "fig4-10", &format!("{o}_step_overshoot_changed")) > 2.0,
            "{o}: {}",
            v["figures"]["fig4-10"]
        );
    }
    assert!(num(&v, "fig4-9", "order_5_4_step_ratio") <= 1.2);
    assert!(num(&v, "fig4-9", "order_5_4_step_overshoot_changed") < 2.0);
    // Fig. 4-10 vs 4-21: MVC no longer faults (it held on a b0 sign change at rest, with a
    // constant command that could never correct b0), it runs through the soft period and
    // its IAE there is above GPC's (12.6 vs 3.4 deg·s measured).
    let g = num(&v, "fig4-10", "gpc_iae_period_4_s");
    let m = num(&v, "fig4-10", "mvc_iae_period_4_s");
    assert!(g < m, "GPC IAE {g} not below MVC IAE {m}");

    // Fig. 4-14: with both links under SISO GPC, link 2 steps without overshoot and both
    // links without offset (link 1's overshoot and the coupling are "worse" in the report).
    assert!(num(&v, "fig4-14", "theta2_overshoot_pct") < 2.0);
    assert!(num(&v, "fig4-14", "theta1_sse_pct") < 0.1);
    assert!(num(&v, "fig4-14", "theta2_sse_pct") < 0.1);
    // fig4-14 with higher-order models (the report's model-order rows): none meets
    // fig4-14's criterion in the shortened run either (link 1 (4,3), (5,4), (6,5), both
    // links (5,4)); the report's text says the model order is not the cause.
    for id in [
        "fig4-14-l1-o43",
        "fig4-14-l1-o54",
        "fig4-14-l1-o65",
        "fig4-14-o54-both",
    ] {
        assert_eq!(
            num(&v, "fig4-14", &format!("{id}_meets")),
            0.0,
            "{}",
            v["figures"]["fig4-14"]
        );
    }

    // Table 4-3 (Figs. 4-4 .. 4-6): N2 = 20 rises faster (10-90 %) and overshoots, N2 = 80
    // is slower; Nu = 4 rises faster and overshoots; lambda_c = 20000 overshoots (>= 2 %
    // and more than the standard (4-8)).
    for fig in ["fig4-4", "fig4-5", "fig4-6"] {
        assert_eq!(
            v["figures"][fig]["verdict"], "reproduced",
            "{fig}: {}",
            v["figures"][fig]
        );
    }
    assert!(num(&v, "fig4-5", "fig4-5-nu-4_overshoot_pct") >= 2.0);

    // Table 4-3, the trends hydrac reproduces of Figs. 4-7 and 4-8 (fig4-7 stays "worse"
    // for its learning IAE): lambda_r = 0.5 acts harder while learning (total variation of the spool
    // command over 0-1.9 s 1.49x the standard's measured), and lambda_f = 0.95 brings
    // a1..a3 within 10 % of (4-7) (for 0.1 s) well before the standard (0.354 vs 1.5 s).
    assert!(
        num(&v, "fig4-7", "fig4-7-lr-0.5_action_tv")
            > 1.2 * num(&v, "fig4-7", "standard_action_tv"),
        "{}",
        v["figures"]["fig4-7"]
    );
    assert!(
        num(&v, "fig4-8", "fig4-8-lf-0.95_a_reach_s") + 0.5
            < num(&v, "fig4-8", "standard_a_reach_s"),
        "{}",
        v["figures"]["fig4-8"]
    );
    // ... and, with the same seeded 0.01 deg angle noise in both, its post-learning steps'
    // error integral is well above the standard's (6.48 vs 2.89 deg·s; both runs are
    // full length in the quick report too): "more sensitive to errors".
    assert!(
        num(&v, "fig4-8", "fig4-8-lf-0.95-noise_step_iae")
            > 1.5 * num(&v, "fig4-8", "noise-thesis_step_iae"),
        "{}",
        v["figures"]["fig4-8"]
    );

    // Issue 6, with the same seeded 0.01 deg angle noise (full-length runs): the T-filter
    // with the estimator on filtered data cuts the thesis tuning's post-learning step IAE
    // to 0.64x (1.85 vs 2.89 deg·s; 0.59x..0.70x on noise seeds 1..6), and hydrac's best
    // (that and lambda_f raised from 0.99 to 1 at 1 s) keeps every post-learning step under
    // 2 % overshoot (1.33 % measured; 1.17..1.40 % on seeds 1..6) with a step IAE below the
    // thesis tuning's with noise (1.66 vs 2.89) and without (2.04): "better".
    assert!(
        num(&v, "best-noise", "noise-t-est_step_iae")
            < 0.75 * num(&v, "best-noise", "noise-thesis_step_iae"),
        "{}",
        v["figures"]["best-noise"]
    );
    assert!(
        num(&v, "best-noise", "best-noise_overshoot_pct") < 1.6,
        "{}",
        v["figures"]["best-noise"]
    );
    assert!(
        num(&v, "best-noise", "best-noise_step_iae")
            < 0.9 * num(&v, "best-noise", "noise-none_step_iae"),
        "{}",
        v["figures"]["best-noise"]
    );
    assert_eq!(
        v["figures"]["best-noise"]["verdict"], "better",
        "{}",
        v["figures"]["best-noise"]
    );

    // Figs. 4-12 vs 4-22: GPC's ramp error is under 1 % of MVC's.
    assert!(
        num(&v, "fig4-12", "ratio_pct") < 1.0,
        "{}",
        v["figures"]["fig4-12"]
    );
    assert_eq!(v["figures"]["fig4-12"]["verdict"], "reproduced");

    // Figs. 4-13 vs 4-23: GPC's max error on the cosine is below MVC's and below 0.2 deg.
    let g = num(&v, "fig4-13", "gpc_cos_max_err");
    assert!(
        g < 0.2 && g < num(&v, "fig4-13", "mvc_cos_max_err"),
        "{}",
        v["figures"]["fig4-13"]
    );

    // Figs. 4-16 vs 4-25: the MIMO GPC's RMS tip error on the square is below the SISO pair's.
    let mimo = num(&v, "fig4-25", "mimo_rms_mm");
    let siso = num(&v, "fig4-25", "siso_rms_mm");
    assert!(mimo < siso, "MIMO {mimo} mm not below SISO {siso} mm");
    assert!(mimo < 5.0, "MIMO RMS tip error {mimo} mm");
    // ... and also below the SISO pair's when that pair learns first (fig4-16-learn), so
    // the verdict does not rest on the SISO run's link 1 sitting on its stop.
    let siso_learn = num(&v, "fig4-25", "siso_learn_rms_mm");
    assert!(
        mimo < siso_learn,
        "MIMO {mimo} mm not below the learning SISO pair's {siso_learn} mm"
    );

    // Fig. 5-31: after t = 5 s, |fx - 1500 N| <= 20 N and |y - y_ref| <= 1 mm.
    assert!(
        num(&v, "fig5-31", "fx_max_err_n") <= 20.0,
        "{}",
        v["figures"]["fig5-31"]
    );
    assert!(
        num(&v, "fig5-31", "y_max_err_mm") <= 1.0,
        "{}",
        v["figures"]["fig5-31"]
    );
    assert_ne!(v["figures"]["fig5-31"]["verdict"], "worse");

    // Every run completed and reported its controller compute time.
    for (id, r) in v["runs"].as_object().expect("runs") {
        assert_eq!(r["end"]["status"], "completed", "run {id}: {}", r["end"]);
        assert!(
            r["controller_ns"]["mean_ns"].as_f64().unwrap_or(0.0) > 0.0,
            "run {id}"
        );
    }
    // One small plot per figure.
    for fig in ["fig4-2", "fig4-9", "fig4-14", "fig4-12", "fig5-31"] {
        let png = dir.path().join("plots").join(format!("{fig}.png"));
        let len = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
        assert!(
            len > 1000 && len < 200_000,
            "{}: {len} bytes",
            png.display()
        );
    }
}

/// `hydrac run scripts/thesis/SCRIPT --set k=v ...` and the run's summary.json.
fn run(script: &str, sets: &[(&str, String)]) -> serde_json::Value {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hydrac"));
    cmd.arg("run").arg(scripts().join(script));
    for (k, v) in sets {
        cmd.arg("--set").arg(format!("{k}={v}"));
    }
    let out = cmd
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("run hydrac");
    assert!(
        out.status.success(),
        "hydrac run {script} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("valid JSON")
}

#[test]
fn an_independent_dither_on_both_links_does_not_cure_fig4_14() {
    // fig4-14's report text ("tried"): the thesis tuning with a 0.3 mm PRBS on each link's
    // spool command, independent seeds, until the end of learning (2.2 s), on seed pairs
    // (1, 2) .. (9, 10). Every run keeps both links off their stops and free of offset
    // (|steady-state error| < 0.1 % of every step), but link 1 still overshoots (6.3 % the
    // least, measured; Fig. 4-2's bound is 2 %) and its b1 estimate stays negative (−0.0046
    // the highest), as without the dither. A change that makes the dither a cure fails
    // this test: then the report's fig4-14 text must change with it.
    let steps = [
        ("step 2.2 s", 10.0),
        ("link 1 moves", 15.0),
        ("step 8 s", 10.0),
    ];
    for k in 1..=5u64 {
        let v = run(
            "fig4-14.rhai",
            &[
                ("dither_mm", "0.3".into()),
                ("dither_until_s", "2.2".into()),
                ("dither_seed1", (2 * k - 1).to_string()),
                ("dither_seed2", (2 * k).to_string()),
            ],
        );
        assert_eq!(v["end"]["status"], "completed", "seed pair {k}");
        let w = &v["loops"]["theta1"]["windows"];
        let mut os = 0.0f64;
        for (name, d) in steps {
            let sse = w[name]["steady_state_error"].as_f64().unwrap().abs();
            assert!(
                100.0 * sse / d < 0.1,
                "seed pair {k}, {name}: offset {sse} deg"
            );
            os = os.max(w[name]["overshoot_pct"].as_f64().unwrap_or(0.0));
        }
        assert!(os > 2.0, "seed pair {k}: link 1 overshoots only {os} %");
        let b1 = v["estimates"]["theta1"]["theta"][4].as_f64().unwrap();
        assert!(b1 < 0.0, "seed pair {k}: link 1's b1 = {b1}");
    }
}

#[test]
fn unknown_figure_is_an_error_listing_the_figures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = Command::new(env!("CARGO_BIN_EXE_hydrac"))
        .args(["thesis", "--quick", "--only", "fig9-99", "--scripts"])
        .arg(scripts())
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("run hydrac");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fig9-99") && err.contains("fig4-2"), "{err}");
}

#[test]
fn force_claims_hold_in_a_shortened_run() {
    let (v, _dir) = thesis(
        "fig5-2,fig5-11,fig5-13,fig5-15,fig5-17,fig5-18,fig5-25,best-fig5-25,fig5-28,fig5-8,\
         fig5-9,best-fig5-23",
    );
    let fig = |f: &str| v["figures"][f].clone();

    // Fig. 5-2 (8 s: the steps at 3 s and at 5.5 s, the 200 -> 50 N step that used to lose
    // the contact): no overshoot (< 2 %), no offset (< 0.1 % of the step), and at 1.1 s
    // a1..a3 within 1 % of (5-5) and b0..b2 within 12 % of |b0| of (5-5); against a
    // one-sided wall the steps are clean too.
    assert!(
        num(&v, "fig5-2", "overshoot_pct") < 2.0,
        "{}",
        fig("fig5-2")
    );
    assert!(num(&v, "fig5-2", "sse_pct") < 0.1, "{}", fig("fig5-2"));
    assert!(
        num(&v, "fig5-2", "est_worst_a_rel_1_1s") <= 1.0,
        "{}",
        fig("fig5-2")
    );
    assert!(
        num(&v, "fig5-2", "est_worst_b_rel_1_1s") <= 12.0,
        "{}",
        fig("fig5-2")
    );
    assert!(
        num(&v, "fig5-2", "onesided_overshoot_pct") < 2.0,
        "{}",
        fig("fig5-2")
    );
    assert!(
        num(&v, "fig5-2", "onesided_sse_pct") < 0.1,
        "{}",
        fig("fig5-2")
    );

    // Fig. 5-15: from 1 s after k_ex x 4 (and after the damping change) the force error
    // stays below 5 N (5 % of the 100 N set-point); it settles within 1 s.
    assert!(
        num(&v, "fig5-15", "max_err_recovered_n") < 5.0,
        "{}",
        fig("fig5-15")
    );
    assert!(
        num(&v, "fig5-15", "max_err_less_damped_n") < 5.0,
        "{}",
        fig("fig5-15")
    );
    assert!(
        num(&v, "fig5-15", "settle_after_stiffening_s") <= 1.0,
        "{}",
        fig("fig5-15")
    );

    // best-fig5-23: with samples of |prediction error| > 50 N skipped by its estimator,
    // GPC's IAE after the stiffening is below the thesis' MVC's (13.6 vs 23.9 N·s
    // measured), the median GPC / MVC ratio over the five changes is below 1 (0.57), and
    // thresholds of 5 and 250 N skip the same three samples (the same IAE to 1e-9).
    let b = |k: &str| num(&v, "best-fig5-23", k);
    assert!(
        b("gpc_iae_stiffer") < 0.7 * b("mvc_iae_stiffer"),
        "{}",
        fig("best-fig5-23")
    );
    assert!(b("median_ratio") < 1.0, "{}", fig("best-fig5-23"));
    for k in ["iae_best_fig5_15_rej5", "iae_best_fig5_15_rej250"] {
        assert!(
            (b(k) - b("gpc_iae_stiffer")).abs() < 1e-9 * b("gpc_iae_stiffer"),
            "{}",
            fig("best-fig5-23")
        );
    }

    // Fig. 5-11: GPC follows the 25 N/s force ramp with a mean error below 0.1 N (0.1 % of
    // its rise) and below 1 % of MVC's (issue 6's ramp claim), before the ramp's end.
    assert!(
        num(&v, "fig5-11", "gpc_ramp_sse_n").abs() < 0.1,
        "{}",
        fig("fig5-11")
    );
    assert!(
        num(&v, "fig5-11", "gpc_mvc_ramp_ratio_pct") < 1.0,
        "{}",
        fig("fig5-11")
    );

    // Fig. 5-13: GPC follows the 100 N peak-to-peak force cosine within 1 N, closer than MVC.
    let (g, m) = (
        num(&v, "fig5-13", "gpc_cos_max_err_n"),
        num(&v, "fig5-13", "mvc_cos_max_err_n"),
    );
    assert!(g < 1.0 && g < m, "GPC {g} N, MVC {m} N");

    // Fig. 5-17: MVC steps the force without overshoot, with a larger error integral than
    // GPC's (more sluggish).
    assert!(
        num(&v, "fig5-17", "mvc_overshoot_pct") < 2.0,
        "{}",
        fig("fig5-17")
    );
    assert!(
        num(&v, "fig5-17", "mvc_steps_iae") > num(&v, "fig5-17", "gpc_steps_iae"),
        "{}",
        fig("fig5-17")
    );

    // Fig. 5-18: with 2.5 times larger set-points MVC still steps without overshoot (< 2 %)
    // and without offset (< 0.1 % of the step).
    assert!(
        num(&v, "fig5-18", "mvc_overshoot_pct") < 2.0,
        "{}",
        fig("fig5-18")
    );
    assert!(
        num(&v, "fig5-18", "mvc_sse_pct") < 0.1,
        "{}",
        fig("fig5-18")
    );

    // Fig. 5-25: after the staggered learning MIMO GPC steps both forces without offset
    // (< 0.1 % of the step), and a step in one channel moves the other by less than 10 N.
    // The overshoot is the report's "worse" (10.78 % on fy measured, the claim's line is
    // 10 %); the bound here, 12 %, catches a regression beyond that.
    for ch in ["fx", "fy"] {
        assert!(
            num(&v, "fig5-25", &format!("{ch}_overshoot_pct")) < 12.0,
            "{}",
            fig("fig5-25")
        );
        assert!(
            num(&v, "fig5-25", &format!("{ch}_sse_pct")) < 0.1,
            "{}",
            fig("fig5-25")
        );
    }
    for key in ["fy_max_err_in_x_steps_n", "fx_max_err_in_y_steps_n"] {
        assert!(num(&v, "fig5-25", key) < 10.0, "{}", fig("fig5-25"));
    }

    // best-fig5-25: with the no-overshoot bound on both forces (constraint horizon 8) the
    // post-learning steps overshoot less than 2 % (0.0078 % measured) without offset, at
    // fig5-25's caps and at the four neighbours c_i = 0.3, 0.5, 2, 3 of the a's caps (at
    // most 0.0076 % there; the thesis' tuning 4.8 .. 10.8 %), and at c_i = 1 the coupling
    // is below the thesis' tuning's both ways (3.73 / 1.41 N against 4.38 / 1.55 N). The
    // coupling at the neighbours is not asserted: it is not robust (the report's rows).
    let bf = |k: &str| num(&v, "best-fig5-25", k);
    for ch in ["fx", "fy"] {
        assert!(
            bf(&format!("{ch}_overshoot_pct")) < 2.0,
            "{}",
            fig("best-fig5-25")
        );
        assert!(
            bf(&format!("{ch}_sse_pct")) < 0.1,
            "{}",
            fig("best-fig5-25")
        );
    }
    for key in ["ca0_3", "ca0_5", "ca2", "ca3"] {
        assert!(
            bf(&format!("{key}_overshoot_pct")) < 2.0,
            "{key}: {}",
            fig("best-fig5-25")
        );
    }
    for key in ["fy_max_err_in_x_steps_n", "fx_max_err_in_y_steps_n"] {
        assert!(
            bf(key) < num(&v, "fig5-25", key),
            "{key}: {}",
            fig("best-fig5-25")
        );
    }
    assert_ne!(
        fig("best-fig5-25")["verdict"],
        "worse",
        "{}",
        fig("best-fig5-25")
    );

    // Fig. 5-28: MIMO GPC follows both force ramps within 1 % of their rise, and both forces
    // are within 5 N from 1 s after the stiffness doubles.
    assert!(
        num(&v, "fig5-28", "fx_ramp_max_err_n") < 1.5,
        "{}",
        fig("fig5-28")
    );
    assert!(
        num(&v, "fig5-28", "fy_ramp_max_err_n") < 1.0,
        "{}",
        fig("fig5-28")
    );
    assert!(
        num(&v, "fig5-28", "fx_max_err_recovered_n") < 5.0,
        "{}",
        fig("fig5-28")
    );
    assert!(
        num(&v, "fig5-28", "fy_max_err_recovered_n") < 5.0,
        "{}",
        fig("fig5-28")
    );

    // Table 5-2: lambda_r = 0.12 worsens the learning, lambda_f = 0.98 makes the steps more
    // sensitive (both against fig5-2 over the shortened run).
    // (fig5-25 is not in the list: its overshoot is the report's "worse", bounded above.)
    for f in [
        "fig5-2", "fig5-11", "fig5-13", "fig5-15", "fig5-17", "fig5-18", "fig5-28", "fig5-8",
        "fig5-9",
    ] {
        assert_ne!(fig(f)["verdict"], "worse", "{f}: {}", fig(f));
    }
    for (id, r) in v["runs"].as_object().expect("runs") {
        assert_eq!(r["end"]["status"], "completed", "run {id}: {}", r["end"]);
    }
}

#[test]
fn rig_claims_hold_in_a_shortened_run() {
    let (v, _dir) = thesis(
        "fig6-6,best-fig6-6,fig6-18,fig6-27,best-fig6-27,fig6-36,best-fig6-36,fig6-40,fig6-44",
    );
    let fig = |f: &str| v["figures"][f].clone();

    // best-fig6-6: with the inverse dead-band the thesis' tuning steps the piston within
    // 0.1 mm and under 2 % overshoot (0.037 mm, 1.60 % measured), where the thesis' own
    // settings end 9.4 mm off: a broken compensator (or a runner that drops it) fails this.
    assert!(
        num(&v, "best-fig6-6", "sse_mm") < 0.1,
        "{}",
        fig("best-fig6-6")
    );
    assert!(
        num(&v, "best-fig6-6", "overshoot_pct") < 2.0,
        "{}",
        fig("best-fig6-6")
    );
    assert!(num(&v, "fig6-6", "sse_mm") > 1.0, "{}", fig("fig6-6"));
    // best-fig6-27: the same compensation on the force loop (0.0018 N, 0 % measured; the
    // thesis' settings 0.50 N, 3.3 %).
    assert!(
        num(&v, "best-fig6-27", "sse_n") < 0.1,
        "{}",
        fig("best-fig6-27")
    );
    assert!(
        num(&v, "best-fig6-27", "overshoot_pct") < 2.0,
        "{}",
        fig("best-fig6-27")
    );

    // Fig. 6-6: the estimation gate holds every estimate exactly still on a sample whose
    // previous command lay inside the ±0.4 V dead-band, and without the gate they move
    // (4e-4 measured), so the check can see a broken gate.
    assert_eq!(num(&v, "fig6-6", "gated_drift"), 0.0, "{}", fig("fig6-6"));
    assert!(
        num(&v, "fig6-6", "nogate_drift") > 1e-5,
        "{}",
        fig("fig6-6")
    );

    // Fig. 6-18: MVC's position steps stop at least 1 mm short (5.3 mm measured), at least
    // ten times the offset of the same run without the dead-band (42x measured): the
    // dead-band causes it.
    assert!(
        num(&v, "fig6-18", "mvc_sse_mm") >= 1.0,
        "{}",
        fig("fig6-18")
    );
    assert!(num(&v, "fig6-18", "db_ratio") >= 10.0, "{}", fig("fig6-18"));

    // Fig. 6-40: MVC's force offset reaches at least 5 N (7.6 N measured; the thesis
    // about 11.5 N), at least 5 times that without the dead-band (11x measured), and at
    // least ten times GPC's worst offset on the same steps (0.50 N measured, Fig. 6-27).
    let mvc = num(&v, "fig6-40", "mvc_sse_n");
    assert!(mvc >= 5.0, "{}", fig("fig6-40"));
    assert!(num(&v, "fig6-40", "db_ratio") >= 5.0, "{}", fig("fig6-40"));
    let gpc = num(&v, "fig6-27", "sse_n");
    assert!(10.0 * gpc < mvc, "GPC {gpc} N, MVC {mvc} N");
    // GPC holds the 40 N preload within 0.1 N on the 3404 N/m springs.
    assert!(
        num(&v, "fig6-27", "preload_max_err_n") < 0.1,
        "{}",
        fig("fig6-27")
    );

    // Fig. 6-40's tail of 10 N steps: on the 6940 N/m spring MVC misses at least one
    // (the settled force moves under 5 N: 0 N measured at 20 and 23 s); on 3404 N/m it
    // follows all four (9.6 to 16.4 N measured): they all go the way the valve opens.
    let moves = |id: &str| {
        ["step_11_s", "step_17_s", "step_20_s", "step_23_s"]
            .map(|w| num(&v, "fig6-40", &format!("{id}_moved_{w}")).abs())
    };
    assert!(
        moves("fig6_44_tens").iter().any(|m| *m < 5.0),
        "{}",
        fig("fig6-40")
    );
    assert!(
        moves("fig6_40_tens").iter().all(|m| *m > 5.0),
        "{}",
        fig("fig6-40")
    );

    // The activation band: from the 80 N step's settled state (7.6 N above its set-point)
    // a rise must exceed 10 N to open the valve (16.07 N computed), and the probe's +10 N
    // at 17 s leaves the force where it was (1e-8 N measured). Over all 14 probes (+10 and
    // -10 N from each of the 7 settled states) the band, computed from the logged command
    // and estimates alone, tells right whether the force moves at all (14 of 14): a wrong
    // gain (λr / 2 b0), a wrong recursion or a mis-read sample breaks this.
    assert!(
        num(&v, "fig6-40", "band_up_n_17") > 10.0,
        "{}",
        fig("fig6-40")
    );
    assert!(
        num(&v, "fig6-40", "probe_up_moved_n_17").abs() < 1e-3,
        "{}",
        fig("fig6-40")
    );
    assert_eq!(
        num(&v, "fig6-40", "band_predicted"),
        14.0,
        "{}",
        fig("fig6-40")
    );
    assert_eq!(
        num(&v, "fig6-40", "band_agree"),
        num(&v, "fig6-40", "band_predicted"),
        "{}",
        fig("fig6-40")
    );
    assert!(
        num(&v, "fig6-40", "probes_still") >= 1.0,
        "{}",
        fig("fig6-40")
    );
    // The target table's line for it is computed from fig6-40's verdict.
    let mvc_target = v["targets"]
        .as_array()
        .expect("targets in results.json")
        .iter()
        .find(|t| t["figures"] == "6-27, 6-40" && t["claim"].as_str().unwrap().contains("MVC"))
        .expect("the 6-40 target claim")
        .clone();
    assert_eq!(mvc_target["status"], "met_thesis_settings", "{mvc_target}");

    // best-fig6-36: on the 6940 N/m spring, set before the run, the start rests under it:
    // the preload holds within 0.1 N (7e-14 N measured; 2.4 N when the start pressures
    // were those of the 3404 N/m preset, before Plant::settle_start).
    assert!(
        num(&v, "best-fig6-36", "preload_max_err_n") < 0.1,
        "{}",
        fig("best-fig6-36")
    );

    // Fig. 6-44: on the 6940 N/m spring MVC overshoots by more than 10 % (25.1 % measured).
    assert!(
        num(&v, "fig6-44", "mvc_overshoot_pct") > 10.0,
        "{}",
        fig("fig6-44")
    );
}
