//! The figures of the report: the runs they need, the thesis' claim in our words, the
//! criterion, and the measurement. Thresholds are the thesis' target table
//! (`thesis-numbers.md`) where it gives one; every other threshold is stated with its
//! figure.

use super::{plot_compare, sig, step_size, Ctx, Eval, Figure, RunDef, Verdict};

/// (4-7) recomputed (thesis-numbers.md), for theta in rad and the spool in m.
const ARX_4_7: [(&str, f64); 6] = [
    ("a1", -2.965052),
    ("a2", 2.938502),
    ("a3", -0.973449),
    ("b0", 0.0029540),
    ("b1", 0.0117321),
    ("b2", 0.0029146),
];

/// The runs of the report.
pub fn runs() -> Vec<RunDef> {
    let r = |id, script, sets, quick_s| RunDef {
        id,
        script,
        sets,
        quick_s,
    };
    vec![
        r("fig4-2", "fig4-2.rhai", &[], 4.0),
        r("fig4-19", "fig4-19.rhai", &[], 4.0),
        r("fig4-9", "fig4-9.rhai", &[], 7.0),
        r("fig4-20", "fig4-20.rhai", &[], 7.0),
        r("fig4-10", "fig4-10.rhai", &[], 7.0),
        r("fig4-21", "fig4-21.rhai", &[], 7.0),
        r("fig4-12", "fig4-12.rhai", &[], 9.0),
        r("fig4-13", "fig4-13.rhai", &[], 11.0),
        r("fig4-23", "fig4-23.rhai", &[], 11.0),
        r("fig4-16", "fig4-16.rhai", &[], 14.0),
        r("fig4-25", "fig4-25.rhai", &[], 14.0),
        r("fig4-22", "fig4-22.rhai", &[], 9.0),
        // Table 4-3: one setting of (4-8) changed at a time.
        r("fig4-4-n2-20", "fig4-2.rhai", &[("n2", "20")], 4.0),
        r("fig4-4-n2-80", "fig4-2.rhai", &[("n2", "80")], 4.0),
        r("fig4-5-nu-4", "fig4-2.rhai", &[("nu", "4")], 4.0),
        r(
            "fig4-6-lc-100",
            "fig4-2.rhai",
            &[("lambda_c", "100.0")],
            4.0,
        ),
        r(
            "fig4-6-lc-20000",
            "fig4-2.rhai",
            &[("lambda_c", "20000.0")],
            4.0,
        ),
        r("fig4-7-lr-0.5", "fig4-2.rhai", &[("lambda_r", "0.5")], 4.0),
        r("fig4-7-lr-0.1", "fig4-2.rhai", &[("lambda_r", "0.1")], 4.0),
        r(
            "fig4-8-lf-0.95",
            "fig4-2.rhai",
            &[("lambda_f", "0.95")],
            4.0,
        ),
        // Beyond the thesis: hydrac's best joint tuning, N2 = 60 (the thesis' own link-1
        // horizon (4-9b)) on link 2.
        r("best-fig4-2", "fig4-2.rhai", &[("n2", "60")], 4.0),
        r("best-fig4-9", "fig4-9.rhai", &[("n2", "60")], 7.0),
        r("best-fig4-10", "fig4-10.rhai", &[("n2", "60")], 7.0),
    ]
}

/// The figures of the report, in order.
pub fn figures() -> Vec<Figure> {
    vec![
        Figure {
            id: "fig4-2",
            title: "SISO GPC joint step, link 2, no prior model (Figs. 4-2, 4-3)",
            short: "no overshoot, no offset; model = (4-7) by 1.8 s",
            claim: "Started with no knowledge of the plant ((4-8a)) and tuned as (4-8b), GPC \
                    steps link 2 fast, without overshoot and without steady-state offset, for \
                    steps of different sizes; the on-line estimates settle by about 1.8 s on \
                    the values of the ZOH model (4-7).",
            setting: "`scripts/thesis/fig4-2.rhai`: ±5° learning steps around −60° until 2 s, \
                      then steps of 20°, 20°, 10° and 20°; link 1 unactuated (spool 0).",
            runs: &["fig4-2"],
            eval: eval_4_2,
            plot: |c, p, _| plot_compare(c, p, "Fig. 4-2: SISO GPC, link 2", &[("fig4-2", "theta2", "GPC theta2")]),
        },
        Figure {
            id: "fig4-19",
            title: "SISO MVC joint step, link 2 (Fig. 4-19)",
            short: "MVC smooth, no overshoot, slower than GPC",
            claim: "Adaptive MVC with (4-14) steps link 2 smoothly and without overshoot, but \
                    much more slowly than GPC in Fig. 4-2.",
            setting: "`scripts/thesis/fig4-19.rhai`: the set-points of fig4-2.rhai.",
            runs: &["fig4-19", "fig4-2"],
            eval: eval_4_19,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Fig. 4-19: MVC vs GPC, link 2 steps",
                    &[("fig4-19", "theta2", "MVC"), ("fig4-2", "theta2", "GPC")],
                )
            },
        },
        Figure {
            id: "fig4-9",
            title: "Payload 0 → 40 → 0 kg at 4 s and 8 s: GPC (Fig. 4-9) vs MVC (Fig. 4-20)",
            short: "GPC rejects the load at once, as good with 40 kg; MVC oscillates",
            claim: "GPC rejects a sudden 40 kg payload (and its removal) immediately, and its \
                    step response with the load is as good as without; MVC under the same \
                    change oscillates (Fig. 4-20).",
            setting: "`fig4-9.rhai` (GPC) and `fig4-20.rhai` (MVC): identical 15° steps at 2 s \
                      (no load), 6 s (40 kg) and 10 s (no load); constant set-point over the \
                      change windows [4, 5.9) s and [8, 9.9) s.",
            runs: &["fig4-9", "fig4-20"],
            eval: |c| eval_change(c, "fig4-9", "fig4-20", "step loaded", "40 kg"),
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Figs. 4-9 / 4-20: payload 0 -> 40 -> 0 kg at 4 s, 8 s",
                    &[("fig4-9", "theta2", "GPC"), ("fig4-20", "theta2", "MVC")],
                )
            },
        },
        Figure {
            id: "fig4-10",
            title: "Compliance 2.2e-12 → 4.4e-11 (4 s) → 1.1e-14 m⁵/N (8 s): GPC (Fig. 4-10) vs MVC (Fig. 4-21)",
            short: "GPC rejects compliance changes; MVC does not adapt as well",
            claim: "GPC copes with the 20-fold softer and then 4000-fold stiffer lines as it \
                    does with the payload; MVC adapts less well (Fig. 4-21).",
            setting: "`fig4-10.rhai` (GPC) and `fig4-21.rhai` (MVC): the steps of fig4-9.rhai, \
                      C2 changed at 4 s and 8 s.",
            runs: &["fig4-10", "fig4-21"],
            eval: |c| eval_change(c, "fig4-10", "fig4-21", "step soft", "C2 = 4.4e-11"),
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Figs. 4-10 / 4-21: compliance changes at 4 s, 8 s",
                    &[("fig4-10", "theta2", "GPC"), ("fig4-21", "theta2", "MVC")],
                )
            },
        },
        Figure {
            id: "fig4-12",
            title: "Ramp tracking, link 2: GPC (Fig. 4-12) vs MVC (Fig. 4-22)",
            short: "GPC: no ramp steady-state error; MVC: a steady-state error",
            claim: "Thanks to its integral action GPC follows a ramp with no steady-state \
                    error; MVC with (4-14) keeps a steady-state error on the same ramp.",
            setting: "`fig4-12.rhai` (GPC), `fig4-22.rhai` (MVC): 10° learning step at 0.5 s, \
                      then −5°/s from 3 s to 9 s; steady-state error = mean error over \
                      [5, 9) s.",
            runs: &["fig4-12", "fig4-22"],
            eval: eval_ramp,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Figs. 4-12 / 4-22: ramp tracking",
                    &[("fig4-12", "theta2", "GPC"), ("fig4-22", "theta2", "MVC")],
                )
            },
        },
        Figure {
            id: "fig4-13",
            title: "Cosine tracking, link 2: GPC (Fig. 4-13) vs MVC (Fig. 4-23)",
            short: "GPC tracks a cosine well, better than MVC",
            claim: "GPC with (4-8) follows a cosine set-point closely; the thesis shows MVC \
                    (4-14) on the same set-point for comparison.",
            setting: "`fig4-13.rhai` (GPC), `fig4-23.rhai` (MVC): 10° learning step, then a \
                      20° peak-to-peak cosine of period 4 s from 3 s to 11 s; measured over \
                      [5, 11) s.",
            runs: &["fig4-13", "fig4-23"],
            eval: eval_cosine,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Figs. 4-13 / 4-23: cosine tracking",
                    &[("fig4-13", "theta2", "GPC"), ("fig4-23", "theta2", "MVC")],
                )
            },
        },
        Figure {
            id: "fig4-25",
            title: "Cartesian square with 40 kg at 12 s: two SISO joint GPCs (Fig. 4-16) vs MIMO GPC (Fig. 4-25)",
            short: "MIMO GPC tracks the square better than two SISO GPCs",
            claim: "Controlling (x, y) with one MIMO GPC that models the coupling between the \
                    links tracks the 0.5 m square much better than two independent SISO joint \
                    GPCs.",
            setting: "`fig4-16.rhai` (SISO, joint set-points by inverse kinematics) and \
                      `fig4-25.rhai` (MIMO on x, y); RMS of the Euclidean tip error over \
                      [3, 22) s (the SISO reference is the forward kinematics of its joint \
                      set-points).",
            runs: &["fig4-16", "fig4-25"],
            eval: eval_square,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Fig. 4-25: MIMO GPC on the square (y)",
                    &[("fig4-25", "y", "MIMO y")],
                )
            },
        },
        variant(
            "fig4-4",
            "N2 = 20 and N2 = 80 (Fig. 4-4)",
            "A shorter horizon N2 = 20 responds faster but overshoots; a longer N2 = 80 is sluggish.",
            &["fig4-4-n2-20", "fig4-4-n2-80", "fig4-2"],
            |c| {
                eval_variant(
                    c,
                    &[
                        ("fig4-4-n2-20", Trend::Faster),
                        ("fig4-4-n2-20", Trend::MoreOvershoot),
                        ("fig4-4-n2-80", Trend::Slower),
                    ],
                )
            },
        ),
        variant(
            "fig4-5",
            "Nu = 4 (Fig. 4-5)",
            "A control horizon Nu = 4 gives a faster response with overshoot.",
            &["fig4-5-nu-4", "fig4-2"],
            |c| eval_variant(c, &[("fig4-5-nu-4", Trend::Faster), ("fig4-5-nu-4", Trend::MoreOvershoot)]),
        ),
        variant(
            "fig4-6",
            "λc = 100 and λc = 20000 (Fig. 4-6)",
            "Changing the control weighting from 1000 (to 100, and to 20000) gives a response \
             with overshoot and oscillation; the thesis blames the larger value.",
            &["fig4-6-lc-100", "fig4-6-lc-20000", "fig4-2"],
            |c| eval_variant(c, &[("fig4-6-lc-20000", Trend::MoreOvershoot)]),
        ),
        variant(
            "fig4-7",
            "λr = 0.5 and λr = 0.1 (Fig. 4-7)",
            "A larger relaxing factor 0.5 acts harder and worsens the response while the model \
             is still wrong; a smaller 0.1 gives overshoot and oscillation.",
            &["fig4-7-lr-0.5", "fig4-7-lr-0.1", "fig4-2"],
            |c| {
                eval_variant(
                    c,
                    &[
                        ("fig4-7-lr-0.5", Trend::WorseLearning),
                        ("fig4-7-lr-0.1", Trend::MoreOvershoot),
                    ],
                )
            },
        ),
        variant(
            "fig4-8",
            "λf = 0.95 (Fig. 4-8)",
            "A smaller forgetting factor makes the estimates converge faster and the response \
             more sensitive to errors.",
            &["fig4-8-lf-0.95", "fig4-2"],
            |c| eval_variant(c, &[("fig4-8-lf-0.95", Trend::MoreSensitive)]),
        ),
        Figure {
            id: "best-fig4-2",
            title: "Beyond the thesis: fig4-2 with N2 = 60",
            short: "as fig4-2, hydrac's tuning",
            claim: "Not a thesis claim: Fig. 4-2's criteria with N2 = 60 instead of 40.",
            setting: "`fig4-2.rhai --set n2=60`.",
            runs: &["best-fig4-2"],
            eval: |c| eval_4_2_of(c, "best-fig4-2"),
            plot: |c, p, _| plot_compare(c, p, "fig4-2 with N2 = 60", &[("best-fig4-2", "theta2", "GPC N2=60")]),
        },
        Figure {
            id: "best-fig4-9",
            title: "Beyond the thesis: the payload change with N2 = 60",
            short: "as fig4-9, hydrac's tuning",
            claim: "Not a thesis claim: Fig. 4-9's criteria with N2 = 60 (MVC as in Fig. 4-20).",
            setting: "`fig4-9.rhai --set n2=60` vs `fig4-20.rhai`.",
            runs: &["best-fig4-9", "fig4-20"],
            eval: |c| eval_change(c, "best-fig4-9", "fig4-20", "step loaded", "40 kg"),
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "payload change, GPC N2 = 60 vs MVC",
                    &[("best-fig4-9", "theta2", "GPC N2=60"), ("fig4-20", "theta2", "MVC")],
                )
            },
        },
        Figure {
            id: "best-fig4-10",
            title: "Beyond the thesis: the compliance changes with N2 = 60",
            short: "as fig4-10, hydrac's tuning",
            claim: "Not a thesis claim: Fig. 4-10's criteria with N2 = 60 (MVC as in Fig. 4-21).",
            setting: "`fig4-10.rhai --set n2=60` vs `fig4-21.rhai`.",
            runs: &["best-fig4-10", "fig4-21"],
            eval: |c| eval_change(c, "best-fig4-10", "fig4-21", "step soft", "C2 = 4.4e-11"),
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "compliance changes, GPC N2 = 60 vs MVC",
                    &[("best-fig4-10", "theta2", "GPC N2=60"), ("fig4-21", "theta2", "MVC")],
                )
            },
        },
    ]
}

/// A Table 4-3 figure: variants of fig4-2.rhai compared with the standard run.
fn variant(
    id: &'static str,
    title: &'static str,
    claim: &'static str,
    runs: &'static [&'static str],
    eval: fn(&Ctx<'_>) -> Eval,
) -> Figure {
    Figure {
        id,
        title,
        short: claim,
        claim,
        setting: "`fig4-2.rhai` with one setting changed by `--set` (the run ids name it); \
                  compared with the standard run over the post-learning steps.",
        runs,
        eval,
        plot: |c, p, runs| {
            let curves: Vec<(&str, &str, &str)> = runs.iter().map(|r| (*r, "theta2", *r)).collect();
            plot_compare(c, p, "Table 4-3 variants of fig4-2", &curves)
        },
    }
}

/// The direction a Table 4-3 (or 5-2) variant should move a measure, relative to the
/// standard run.
#[derive(Debug, Clone, Copy)]
pub(super) enum Trend {
    /// Mean 90 % rise time of the post-learning steps shorter.
    Faster,
    /// Mean 90 % rise time longer.
    Slower,
    /// Worst overshoot ≥ 2 % and above the standard's.
    MoreOvershoot,
    /// IAE of the learning window (0–1.9 s) higher.
    WorseLearning,
    /// Summed IAE of the post-learning step windows higher.
    MoreSensitive,
}

/// What a family of variants is compared on: the standard run, its loop, its post-learning
/// step windows, its learning window (with its span for the criterion text) and the unit of
/// the loop.
pub(super) struct VariantBase {
    /// The standard run's id.
    pub standard: &'static str,
    /// The compared loop.
    pub signal: &'static str,
    /// The post-learning step windows.
    pub steps: &'static [&'static str],
    /// The learning window's name.
    pub learning: &'static str,
    /// The learning window's span, for the criterion text.
    pub learning_span: &'static str,
    /// The loop's unit.
    pub unit: &'static str,
}

/// The Table 4-3 base: fig4-2, theta2.
const JOINT_BASE: VariantBase = VariantBase {
    standard: "fig4-2",
    signal: "theta2",
    steps: &POST_STEPS,
    learning: "learning",
    learning_span: "0–1.9 s",
    unit: "deg",
};

/// Mean time from each post-learning step to 90 % of it, s; and the summed IAE of those
/// windows.
fn rise_and_iae(c: &Ctx<'_>, b: &VariantBase, id: &str) -> Option<(f64, f64)> {
    let v = c.loop_view(id, b.signal)?;
    let t_end = *v.t_s.last()?;
    let (mut rise, mut n, mut iae) = (0.0, 0usize, 0.0);
    for w in b.steps {
        let Some(m) = c.window(id, b.signal, w) else {
            continue;
        };
        let (t0, t1) = (m["t0_s"].as_f64()?, m["t1_s"].as_f64()?);
        if t_end < t1 - 0.01 {
            continue;
        }
        iae += m["iae"].as_f64()?;
        let a = v.t_s.partition_point(|&t| t < t0 - 1e-9);
        let (y0, w1) = (v.sp[a.checked_sub(1)?], v.sp[a]);
        let d = w1 - y0;
        let k = (a..v.t_s.len())
            .take_while(|&k| v.t_s[k] < t1)
            .find(|&k| (v.y[k] - y0) * d.signum() >= 0.9 * d.abs())?;
        rise += v.t_s[k] - t0;
        n += 1;
    }
    (n > 0).then(|| (rise / n as f64, iae))
}

/// (rise time, step IAE, overshoot, learning IAE) of a variant run.
fn variant_measures(c: &Ctx<'_>, b: &VariantBase, id: &str) -> Option<(f64, f64, f64, f64)> {
    let (rise, iae) = rise_and_iae(c, b, id)?;
    let (os, _, _) = steps_of(c, id, b.signal, b.steps)?;
    let l = c.wnum(id, b.signal, b.learning, "iae")?;
    Some((rise, iae, os, l))
}

fn eval_variant(c: &Ctx<'_>, checks: &[(&str, Trend)]) -> Eval {
    eval_variant_on(c, &JOINT_BASE, checks)
}

/// The trend checks of a variant family against its standard run.
pub(super) fn eval_variant_on(c: &Ctx<'_>, b: &VariantBase, checks: &[(&str, Trend)]) -> Eval {
    let crit = format!(
        "against the standard run ({}): Faster/Slower = mean 90 % rise time of the \
         post-learning steps shorter/longer; MoreOvershoot = worst overshoot ≥ 2 % and \
         above the standard's; WorseLearning = higher IAE over {}; MoreSensitive = \
         higher summed IAE over the post-learning steps. Checks: ",
        b.standard, b.learning_span
    ) + checks
        .iter()
        .map(|(r, t)| format!("{r} {t:?}"))
        .collect::<Vec<_>>()
        .join(", ")
        .as_str();
    let (Some((rise0, iae0)), Some((os0, _, _)), Some(l0)) = (
        rise_and_iae(c, b, b.standard),
        steps_of(c, b.standard, b.signal, b.steps),
        c.wnum(b.standard, b.signal, b.learning, "iae"),
    ) else {
        return Eval::missing(crit, &c.why_missing(b.standard));
    };
    let mut e = Eval::new(crit);
    e.row(
        "standard: rise / overshoot / learning IAE / step IAE",
        format!(
            "{} s / {} % / {} / {} {}·s",
            sig(rise0),
            sig(os0),
            sig(l0),
            sig(iae0),
            b.unit
        ),
    );
    let mut all = true;
    let mut failed = Vec::new();
    let mut shown: Vec<&str> = Vec::new();
    for (id, trend) in checks {
        let got = variant_measures(c, b, id);
        let Some((rise, iae, os, l)) = got else {
            all = false;
            failed.push(format!("{id}: not measurable ({})", c.end_note(id)));
            continue;
        };
        if !shown.contains(id) {
            e.row(
                &format!("{id}: rise / overshoot / learning IAE / step IAE"),
                format!(
                    "{} s / {} % / {} / {} {}·s",
                    sig(rise),
                    sig(os),
                    sig(l),
                    sig(iae),
                    b.unit
                ),
            );
            e.values.insert(format!("{id}_rise_s"), rise);
            e.values.insert(format!("{id}_overshoot_pct"), os);
            shown.push(id);
        }
        let ok = match trend {
            Trend::Faster => rise < rise0,
            Trend::Slower => rise > rise0,
            Trend::MoreOvershoot => os >= 2.0 && os > os0,
            Trend::WorseLearning => l > l0,
            Trend::MoreSensitive => iae > iae0,
        };
        if !ok {
            all = false;
            failed.push(format!("{id} is not {trend:?}"));
        }
    }
    e.verdict = Verdict::from(all, false);
    e.headline = if all {
        "every trend as the thesis says".into()
    } else {
        failed.join("; ")
    };
    e.why = if all {
        "each changed setting moves the response the way the thesis describes.".into()
    } else {
        format!("{}.", failed.join("; "))
    };
    e
}

const POST_STEPS: [&str; 4] = ["step 2 s", "step 4 s", "step 6 s", "step 8 s"];

/// Worst overshoot and worst steady-state error relative to the step over the post-learning
/// step windows of a run; (overshoot %, |sse|/|step| %, number of steps).
fn step_quality(c: &Ctx<'_>, id: &str) -> Option<(f64, f64, usize)> {
    steps_of(c, id, "theta2", &POST_STEPS)
}

/// [`step_quality`] of any loop over the named step windows.
pub(super) fn steps_of(
    c: &Ctx<'_>,
    id: &str,
    signal: &str,
    windows: &[&str],
) -> Option<(f64, f64, usize)> {
    let v = c.loop_view(id, signal)?;
    let mut os = 0.0f64;
    let mut sse = 0.0f64;
    let mut n = 0;
    for w in windows {
        let Some(m) = c.window(id, signal, w) else {
            continue;
        };
        let (t0, t1) = (m["t0_s"].as_f64()?, m["t1_s"].as_f64()?);
        // Only windows the run covers fully: a cut window has no steady state yet.
        if c.t(id)?.last().copied().unwrap_or(0.0) < t1 - 0.01 {
            continue;
        }
        let d = step_size(&v, t0, t1)?;
        os = os.max(m["overshoot_pct"].as_f64().unwrap_or(f64::INFINITY));
        sse = sse.max(100.0 * m["steady_state_error"].as_f64()?.abs() / d.abs());
        n += 1;
    }
    (n > 0).then_some((os, sse, n))
}

fn eval_4_2(c: &Ctx<'_>) -> Eval {
    eval_4_2_of(c, "fig4-2")
}

fn eval_4_2_of(c: &Ctx<'_>, id: &str) -> Eval {
    let crit = "overshoot < 2 % and |steady-state error| < 0.1 % of the step on every \
                post-learning step (t > 2 s); every estimate a1..b2 within 10 % of (4-7) \
                (the loop sees rad and spool m, (4-7)'s units) at t = 2 s. Better: the estimates \
                are within 10 % already at t = 1.5 s.";
    let Some((os, sse, n)) = step_quality(c, id) else {
        return Eval::missing(crit, &c.why_missing(id));
    };
    let mut e = Eval::new(crit);
    e.num(
        "overshoot_pct",
        &format!("worst overshoot over {n} steps"),
        os,
        "%",
    );
    e.num("sse_pct", "worst |steady-state error| / step", sse, "%");
    let est_ok = |t_s: f64, e: &mut Eval, rows: bool| -> Option<(bool, f64)> {
        let th = c.theta_at(id, "theta2", t_s)?;
        let mut worst = 0.0f64;
        let mut worst_a = 0.0f64;
        for (label, reference) in ARX_4_7 {
            // The loop sees radians (scale π/180) and the spool in metres: (4-7)'s units.
            let want = reference;
            let got = th.iter().find(|(l, _)| l == label)?.1;
            let rel = (got - want).abs() / want.abs();
            worst = worst.max(rel);
            if label.starts_with('a') {
                worst_a = worst_a.max(rel);
            }
            if rows {
                e.row(
                    &format!("{label} at {t_s} s (ref {})", sig(want)),
                    format!("{} ({:+.1} %)", sig(got), 100.0 * (got - want) / want.abs()),
                );
            }
        }
        if rows {
            e.values.insert(format!("est_worst_a_rel_{t_s}s"), worst_a);
        }
        Some((worst <= 0.10, worst))
    };
    let Some((at2, worst2)) = est_ok(2.0, &mut e, true) else {
        return Eval::missing(e.criterion, "no estimates of theta2 at t = 2 s");
    };
    let (at15, worst15) = est_ok(1.5, &mut e, false).unwrap_or((false, f64::NAN));
    e.num(
        "est_worst_rel_2s",
        "worst estimate error at 2 s",
        100.0 * worst2,
        "%",
    );
    e.num(
        "est_worst_rel_1_5s",
        "worst estimate error at 1.5 s",
        100.0 * worst15,
        "%",
    );
    if let Some(l) = c.wnum(id, "theta2", "learning", "max_abs_error") {
        e.num(
            "learning_max_err",
            "max |error| while learning (0–2 s)",
            l,
            "deg",
        );
    }
    let steps_ok = os < 2.0 && sse < 0.1;
    let claim = steps_ok && at2;
    e.verdict = Verdict::from(claim, at15);
    e.headline = format!(
        "overshoot {}%, offset {}% of step; estimates within {}% at 2 s",
        sig(os),
        sig(sse),
        sig(100.0 * worst2)
    );
    e.why = match (steps_ok, at2) {
        (true, true) if at15 => "every bound holds, and the model is already within 10 % at 1.5 s, earlier than the thesis' 1.8 s.".into(),
        (true, true) => "every bound holds.".into(),
        (false, _) => format!(
            "the step bounds fail (overshoot {} %, offset {} % of the step).",
            sig(os),
            sig(sse)
        ),
        (true, false) => format!(
            "the steps are clean and a1..a3 are close, but at 2 s the worst estimate is {} % from (4-7), in \
             the b-coefficients. (4-7) models link 2 alone; in our arm link 1's locked but compliant \
             cylinder couples in, and link 2's response is fifth order with a lightly damped 56 rad/s \
             mode (`hydrac linearize --method numeric-full`), which the third-order model (4-4) can \
             fit only approximately; the individual b's are weakly determined by closed-loop data.",
            sig(100.0 * worst2)
        ),
    };
    e
}

fn eval_4_19(c: &Ctx<'_>) -> Eval {
    let crit = "MVC's worst overshoot < 2 % on the post-learning steps, and MVC's 2 % settling \
                time on the step at 2 s longer than GPC's (fig4-2).";
    let (Some((os, sse, n)), Some(ts_m), Some(ts_g)) = (
        step_quality(c, "fig4-19"),
        c.wnum("fig4-19", "theta2", "step 2 s", "settling_time_s"),
        c.wnum("fig4-2", "theta2", "step 2 s", "settling_time_s"),
    ) else {
        return Eval::missing(
            crit,
            &format!(
                "{}; {} (or a step did not settle within its window)",
                c.why_missing("fig4-19"),
                c.why_missing("fig4-2")
            ),
        );
    };
    let mut e = Eval::new(crit);
    e.num(
        "mvc_overshoot_pct",
        &format!("MVC worst overshoot over {n} steps"),
        os,
        "%",
    );
    e.num(
        "mvc_sse_pct",
        "MVC worst |steady-state error| / step",
        sse,
        "%",
    );
    e.num("mvc_settle_s", "MVC settling time, step at 2 s", ts_m, "s");
    e.num("gpc_settle_s", "GPC settling time, step at 2 s", ts_g, "s");
    let ok = os < 2.0 && ts_m > ts_g;
    e.verdict = Verdict::from(ok, false);
    e.headline = format!(
        "MVC overshoot {}%, settles in {} s vs GPC {} s",
        sig(os),
        sig(ts_m),
        sig(ts_g)
    );
    e.why = if ok {
        format!(
            "MVC is overshoot-free and {:.1}× slower than GPC.",
            ts_m / ts_g
        )
    } else if os >= 2.0 {
        format!("MVC overshoots by {} %.", sig(os))
    } else {
        "MVC settles no slower than GPC here.".into()
    };
    e
}

/// GPC vs MVC over the change windows, and GPC's step with the change vs without.
fn eval_change(c: &Ctx<'_>, gpc: &str, mvc: &str, changed_step: &str, what: &str) -> Eval {
    let crit = format!(
        "GPC's IAE lower than MVC's over each change window present ([4, 5.9) s and [8, 9.9) s); \
         GPC's step with {what} (\"{changed_step}\") overshoots < 2 % and has an IAE at most \
         1.25× that of the same step before the change (\"step unloaded\")."
    );
    let mut e = Eval::new(crit.clone());
    let mut all_lower = true;
    let mut windows = 0;
    for w in ["change 4 s", "change 8 s"] {
        let (Some(g), Some(m)) = (
            c.wnum(gpc, "theta2", w, "iae"),
            c.wnum(mvc, "theta2", w, "iae"),
        ) else {
            continue;
        };
        windows += 1;
        let key = w.replace(' ', "_");
        e.num(
            &format!("gpc_iae_{key}"),
            &format!("GPC IAE, {w} window"),
            g,
            "deg·s",
        );
        e.num(
            &format!("mvc_iae_{key}"),
            &format!("MVC IAE, {w} window"),
            m,
            "deg·s",
        );
        if let (Some(gm), Some(mm)) = (
            c.wnum(gpc, "theta2", w, "max_abs_error"),
            c.wnum(mvc, "theta2", w, "max_abs_error"),
        ) {
            e.row(
                &format!("max |error|, {w}: GPC / MVC"),
                format!("{} / {} deg", sig(gm), sig(mm)),
            );
        }
        all_lower &= g < m;
    }
    let (Some(iae0), Some(iae1), Some(os1)) = (
        c.wnum(gpc, "theta2", "step unloaded", "iae"),
        c.wnum(gpc, "theta2", changed_step, "iae"),
        c.wnum(gpc, "theta2", changed_step, "overshoot_pct"),
    ) else {
        return Eval::missing(
            crit,
            &format!("{}; {}", c.why_missing(gpc), c.why_missing(mvc)),
        );
    };
    if windows == 0 {
        return Eval::missing(crit, "no change window in the runs");
    }
    e.num(
        "gpc_step_iae_before",
        "GPC step IAE before the change",
        iae0,
        "deg·s",
    );
    e.num(
        "gpc_step_iae_changed",
        &format!("GPC step IAE with {what}"),
        iae1,
        "deg·s",
    );
    e.num(
        "gpc_step_overshoot_changed",
        &format!("GPC step overshoot with {what}"),
        os1,
        "%",
    );
    if let Some(ctrl) = c.ctrl_mean_ns(gpc) {
        e.values.insert("gpc_ctrl_mean_ns".into(), ctrl);
    }
    let as_good = os1 < 2.0 && iae1 <= 1.25 * iae0;
    e.verdict = Verdict::from(all_lower && as_good, false);
    let ratio: Vec<String> = ["change_4_s", "change_8_s"]
        .iter()
        .filter_map(|k| {
            Some(format!(
                "{:.2}",
                e.values.get(&format!("mvc_iae_{k}"))? / e.values.get(&format!("gpc_iae_{k}"))?
            ))
        })
        .collect();
    e.headline = format!(
        "MVC/GPC IAE over change windows: {}; GPC step IAE with change / before: {:.2}",
        ratio.join(", "),
        iae1 / iae0
    );
    e.why = match (all_lower, as_good) {
        (true, true) => "GPC does better than MVC over every change window, and its step with the change is as good as before it.".into(),
        (false, _) => format!(
            "MVC's IAE is not higher than GPC's over every change window present (MVC run: {}).",
            c.end_note(mvc)
        ),
        (true, false) => format!(
            "GPC beats MVC over the change windows, but its step with {what} is worse than before it (IAE ×{:.2}, overshoot {} %).",
            iae1 / iae0,
            sig(os1)
        ),
    };
    e
}

fn eval_ramp(c: &Ctx<'_>) -> Eval {
    let crit = "|GPC's steady-state (mean) error over the ramp [5, 9) s| < 1 % of MVC's.";
    let (Some(g), Some(m)) = (
        c.wnum("fig4-12", "theta2", "ramp", "steady_state_error"),
        c.wnum("fig4-22", "theta2", "ramp", "steady_state_error"),
    ) else {
        return Eval::missing(
            crit,
            &format!("{}; {}", c.why_missing("fig4-12"), c.why_missing("fig4-22")),
        );
    };
    let mut e = Eval::new(crit);
    e.num("gpc_ramp_sse", "GPC mean error on the ramp", g, "deg");
    e.num("mvc_ramp_sse", "MVC mean error on the ramp", m, "deg");
    for (id, who) in [("fig4-12", "GPC"), ("fig4-22", "MVC")] {
        if let Some(x) = c.wnum(id, "theta2", "ramp", "max_abs_error") {
            e.row(
                &format!("{who} max |error| on the ramp"),
                format!("{} deg", sig(x)),
            );
        }
    }
    let ratio = g.abs() / m.abs();
    e.num("ratio_pct", "|GPC| / |MVC|", 100.0 * ratio, "%");
    e.verdict = Verdict::from(ratio < 0.01, false);
    e.headline = format!(
        "ramp error GPC {} deg, MVC {} deg ({}%)",
        sig(g),
        sig(m),
        sig(100.0 * ratio)
    );
    e.why = if ratio < 0.01 {
        "GPC's ramp error is negligible next to MVC's, which lags the ramp.".into()
    } else {
        format!(
            "GPC's mean ramp error is {} % of MVC's, above the 1 % bound.",
            sig(100.0 * ratio)
        )
    };
    e
}

fn eval_cosine(c: &Ctx<'_>) -> Eval {
    let crit = "GPC's max |error| over the cosine [5, 11) s below MVC's, and below 1 % of the \
                cosine's 20° swing (0.2°).";
    let (Some(g), Some(m)) = (
        c.wnum("fig4-13", "theta2", "cosine", "max_abs_error"),
        c.wnum("fig4-23", "theta2", "cosine", "max_abs_error"),
    ) else {
        return Eval::missing(
            crit,
            &format!("{}; {}", c.end_note("fig4-13"), c.end_note("fig4-23")),
        );
    };
    let mut e = Eval::new(crit);
    e.num("gpc_cos_max_err", "GPC max |error| on the cosine", g, "deg");
    e.num("mvc_cos_max_err", "MVC max |error| on the cosine", m, "deg");
    let ok = g < m && g < 0.2;
    e.verdict = Verdict::from(ok, false);
    e.headline = format!("max error GPC {} deg, MVC {} deg", sig(g), sig(m));
    e.why = if ok {
        "GPC follows the cosine within a small fraction of a degree, far closer than MVC.".into()
    } else {
        "GPC does not track the cosine better than the bound.".into()
    };
    e
}

/// RMS Euclidean tip error over [t0, t1) from reference and measured (x, y) series.
fn rms_xy(
    t: &[f64],
    xr: &[f64],
    yr: &[f64],
    x: &[f64],
    y: &[f64],
    t0: f64,
    t1: f64,
) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for k in 0..t.len() {
        if t[k] >= t0 - 1e-9 && t[k] < t1 - 1e-9 {
            s += (xr[k] - x[k]).powi(2) + (yr[k] - y[k]).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

/// The two-link forward kinematics (1 m links), angles in degrees.
fn fk(theta1_deg: f64, theta2_deg: f64) -> (f64, f64) {
    let (t1, t12) = (
        theta1_deg.to_radians(),
        (theta1_deg + theta2_deg).to_radians(),
    );
    (t1.cos() + t12.cos(), t1.sin() + t12.sin())
}

fn eval_square(c: &Ctx<'_>) -> Eval {
    let crit = "RMS Euclidean tip error of the MIMO run (fig4-25) over [3, 22) s (or to the \
                run's end) below that of the SISO run (fig4-16).";
    let siso = siso_rms(c);
    let mimo = mimo_rms(c);
    let (Some(s), Some(m)) = (siso, mimo) else {
        return Eval::missing(
            crit,
            &format!("{}; {}", c.end_note("fig4-16"), c.end_note("fig4-25")),
        );
    };
    eval_square_rest(c, crit, s, m)
}

fn siso_rms(c: &Ctx<'_>) -> Option<f64> {
    {
        let j1 = c.loop_view("fig4-16", "theta1")?;
        let j2 = c.loop_view("fig4-16", "theta2")?;
        let (xr, yr): (Vec<f64>, Vec<f64>) =
            j1.sp.iter().zip(j2.sp).map(|(a, b)| fk(*a, *b)).unzip();
        let (x, y) = (c.plant("fig4-16", "x")?, c.plant("fig4-16", "y")?);
        rms_xy(j1.t_s, &xr, &yr, x, y, 3.0, 22.0)
    }
}

fn mimo_rms(c: &Ctx<'_>) -> Option<f64> {
    let (x, y) = (c.loop_view("fig4-25", "x")?, c.loop_view("fig4-25", "y")?);
    rms_xy(x.t_s, x.sp, y.sp, x.y, y.y, 3.0, 22.0)
}

fn eval_square_rest(c: &Ctx<'_>, crit: &str, s: f64, m: f64) -> Eval {
    let mut e = Eval::new(crit);
    e.num(
        "siso_rms_mm",
        "SISO (fig4-16) RMS tip error",
        1000.0 * s,
        "mm",
    );
    e.num(
        "mimo_rms_mm",
        "MIMO (fig4-25) RMS tip error",
        1000.0 * m,
        "mm",
    );
    for (id, sigl) in [
        ("fig4-16", "theta1"),
        ("fig4-16", "theta2"),
        ("fig4-25", "x"),
        ("fig4-25", "y"),
    ] {
        if let Some(v) = c.wnum(id, sigl, "tracking", "max_abs_error") {
            let unit = if sigl.starts_with("theta") {
                "deg"
            } else {
                "m"
            };
            e.row(
                &format!("{id} {sigl} max |error|"),
                format!("{} {unit}", sig(v)),
            );
        }
    }
    e.verdict = Verdict::from(m < s, false);
    e.headline = format!(
        "RMS tip error SISO {} mm, MIMO {} mm",
        sig(1000.0 * s),
        sig(1000.0 * m)
    );
    e.why = if m < s {
        "the MIMO GPC's tip error is the smaller. Note that in our arm the SISO link-1 loop \
         (4-9b) loses the path (see the theta1 row), so the margin is larger than the \
         thesis' coupling argument alone would give."
            .into()
    } else {
        "the SISO pair tracks no worse than the MIMO GPC here.".into()
    };
    e
}
