//! The force figures of chapter 5 (single-link force control, environment changes, hybrid
//! position/force control): their runs, the thesis' claims in our words, the criteria and
//! the measurements. The joint figures of chapter 4 are in `figs.rs`.

use std::path::Path;

use super::figs::steps_of;
use super::{
    decimate, max_err, plot_compare, plot_curves, sig, Ctx, Eval, Figure, LoopView, RunDef, Verdict,
};

/// The force runs of the report.
pub fn force_runs() -> Vec<RunDef> {
    let r = |id, script, sets, quick_s| RunDef {
        id,
        script,
        sets,
        quick_s,
    };
    vec![
        r("fig5-2", "fig5-2.rhai", &[], 5.5),
        r("fig5-15", "fig5-15.rhai", &[], 11.0),
        r("fig5-31", "fig5-31.rhai", &[], 10.0),
    ]
}

/// The force figures of the report, in order.
pub fn force_figures() -> Vec<Figure> {
    vec![
        Figure {
            id: "fig5-2",
            title: "SISO GPC force step, link 2, no prior model (Figs. 5-2, 5-3)",
            short: "force steps without overshoot or offset",
            claim: "With (5-6) GPC steps the contact force fast, without overshoot and without \
                    offset, after a learning phase of about 1.1 s.",
            setting: "`fig5-2.rhai`: 100 N at 0.5 s (learning), then 200 N, 50 N and 150 N.",
            runs: &["fig5-2"],
            eval: eval_force_step,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Fig. 5-2: SISO GPC force",
                    &[("fig5-2", "fx", "GPC fx")],
                )
            },
        },
        Figure {
            id: "fig5-15",
            title: "Environment changes under SISO GPC force control (Fig. 5-15)",
            short: "GPC recovers from k_ex × 4 in about 1 s; d_ex change has no effect",
            claim: "When the environment stiffens four-fold at 4.5 s the GPC force loop needs \
                    about a second to settle again; the damping change at 8.5 s hardly shows.",
            setting: "`fig5-15.rhai`: 100 N held from 0.5 s; k_ex 5000 → 20000 N/m at 4.5 s, \
                      d_ex 80 → 20 N s/m at 8.5 s.",
            runs: &["fig5-15"],
            eval: eval_env,
            plot: |c, p, _| {
                plot_compare(
                    c,
                    p,
                    "Fig. 5-15: environment changes",
                    &[("fig5-15", "fx", "GPC fx")],
                )
            },
        },
        Figure {
            id: "fig5-31",
            title: "Hybrid: 1500 N along x, y on a trajectory, MIMO GPC (Figs. 5-31 .. 5-33)",
            short: "after learning |fx − 1500| ≤ 20 N, |y − y_ref| ≤ 1 mm",
            claim: "One MIMO GPC on (fx, y), tuned N2 = 17, λc = 1, λr = 0.3, λf = 0.999 for \
                    both channels, holds 1500 N against a stiff wall (k = 1e4 N/m) while the \
                    tip moves along the wall from t = 5 s; after the learning phase the force \
                    error stays within 20 N and the position error within 1 mm.",
            setting: "`fig5-31.rhai`: the thesis' start (θ1 = 100°, θ2 = −90°) with the wall \
                      moved to x = 0.66116 m so the start is exactly 1500 N; y goes 0.1 m up \
                      in 4 s and back in 4 s from t = 5 s.",
            runs: &["fig5-31"],
            eval: |c| eval_hybrid(c, "fig5-31"),
            plot: |c, p, _| plot_hybrid(c, p, "fig5-31"),
        },
    ]
}

fn eval_force_step(c: &Ctx<'_>) -> Eval {
    let crit = "overshoot < 2 % and |steady-state error| < 0.1 % of the step on every \
                post-learning force step (windows from 3 s).";
    let Some((os, sse, n)) = steps_of(c, "fig5-2", "fx", &["step 3 s", "step 5.5 s", "step 8 s"])
    else {
        return Eval::missing(crit, &c.why_missing("fig5-2"));
    };
    let mut e = Eval::new(crit);
    e.num(
        "overshoot_pct",
        &format!("worst overshoot over {n} steps"),
        os,
        "%",
    );
    e.num("sse_pct", "worst |steady-state error| / step", sse, "%");
    for w in ["step 3 s", "step 5.5 s", "step 8 s"] {
        if let (Some(o), Some(mx)) = (
            c.wnum("fig5-2", "fx", w, "overshoot_pct"),
            c.wnum("fig5-2", "fx", w, "max_abs_error"),
        ) {
            e.row(
                &format!("{w}: overshoot / max |error|"),
                format!("{} % / {} N", sig(o), sig(mx)),
            );
        }
    }
    let ok = os < 2.0 && sse < 0.1;
    e.verdict = Verdict::from(ok, false);
    e.headline = format!("overshoot {}%, offset {}% of step", sig(os), sig(sse));
    e.why = if ok {
        "every post-learning force step is clean.".into()
    } else {
        format!(
            "the worst post-learning step overshoots {} % with an offset of {} % of the step; \
             the tip can leave the environment (fx = 0, no information for the estimator) when \
             the force is lowered, and the model relearns from there.",
            sig(os),
            sig(sse)
        )
    };
    e
}

fn eval_env(c: &Ctx<'_>) -> Eval {
    let crit = "max |error| over [5.5, 8.5) s (from 1 s after the stiffening) and over \
                [8.5, 11) s (after the damping change) below 5 % of the 100 N set-point.";
    let (Some(r), Some(d), Some(s0)) = (
        c.wnum("fig5-15", "fx", "recovered", "max_abs_error"),
        c.wnum("fig5-15", "fx", "less damped", "max_abs_error"),
        c.wnum("fig5-15", "fx", "stiffer", "max_abs_error"),
    ) else {
        return Eval::missing(crit, &c.end_note("fig5-15"));
    };
    let mut e = Eval::new(crit);
    e.num(
        "max_err_stiffer_n",
        "max |error| over [4.5, 8.5) s",
        s0,
        "N",
    );
    e.num(
        "max_err_recovered_n",
        "max |error| over [5.5, 8.5) s",
        r,
        "N",
    );
    e.num(
        "max_err_less_damped_n",
        "max |error| over [8.5, 11) s",
        d,
        "N",
    );
    let ok = r < 5.0 && d < 5.0;
    e.verdict = Verdict::from(ok, false);
    e.headline = format!(
        "1 s after stiffening: {} N; after the damping change: {} N",
        sig(r),
        sig(d)
    );
    e.why = if ok {
        "the loop has settled within a second of the stiffening and ignores the damping change."
            .into()
    } else if r >= 5.0 {
        format!(
            "one second after the stiffening the force error still reaches {} N: the loop takes \
             longer than the thesis' second to re-learn the four times stiffer environment.",
            sig(r)
        )
    } else {
        format!("the damping change disturbs the force by {} N.", sig(d))
    };
    e
}
/// After t = 5 s: max force error and max y error.
fn hybrid_errors(c: &Ctx<'_>, id: &str) -> Option<(f64, f64, f64, f64)> {
    let fx = c.loop_view(id, "fx")?;
    let y = c.loop_view(id, "y")?;
    let t_end = *fx.t_s.last()? + 1e-3;
    let f_max = max_err(&fx, 5.0, t_end)?;
    let y_max = max_err(&y, 5.0, t_end)?;
    let f_learn = max_err(&fx, 0.0, 5.0)?;
    let y_rms = rms_err(&y, 5.0, t_end)?;
    Some((f_max, y_max, f_learn, y_rms))
}

fn rms_err(v: &LoopView<'_>, t0_s: f64, t1_s: f64) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for k in 0..v.t_s.len() {
        if v.t_s[k] >= t0_s - 1e-9 && v.t_s[k] < t1_s - 1e-9 {
            s += (v.sp[k] - v.y[k]).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

fn eval_hybrid(c: &Ctx<'_>, id: &str) -> Eval {
    let crit = "after t = 5 s: max |fx − 1500 N| ≤ 20 N and max |y − y_ref| ≤ 1 mm (the thesis' \
                numbers). Better: ≤ 10 N and ≤ 0.5 mm.";
    let Some((f, y, fl, yr)) = hybrid_errors(c, id) else {
        return Eval::missing(crit, &c.why_missing(id));
    };
    let mut e = Eval::new(crit);
    e.num("fx_max_err_n", "max |fx − 1500 N| after 5 s", f, "N");
    e.num(
        "y_max_err_mm",
        "max |y − y_ref| after 5 s",
        1000.0 * y,
        "mm",
    );
    e.num("y_rms_err_mm", "RMS y error after 5 s", 1000.0 * yr, "mm");
    e.num(
        "fx_max_err_learning_n",
        "max |fx − 1500 N| while learning (0–5 s)",
        fl,
        "N",
    );
    if let Some(ns) = c.ctrl_mean_ns(id) {
        e.values.insert("ctrl_mean_ns".into(), ns);
    }
    let claim = f <= 20.0 && y <= 1e-3;
    let better = f <= 10.0 && y <= 0.5e-3;
    e.verdict = Verdict::from(claim, better);
    e.headline = format!("{} N, {} mm", sig(f), sig(1000.0 * y));
    e.why = match (claim, better) {
        (true, true) => {
            "both errors are within the stricter 10 N / 0.5 mm bounds. The simulation \
                         has no force or position sensor noise, which the thesis' 20 N may include."
                .into()
        }
        (true, false) => "both errors are within the thesis' bounds.".into(),
        _ => format!(
            "{}{}",
            if f > 20.0 {
                format!("the force error reaches {} N (> 20 N). ", sig(f))
            } else {
                String::new()
            },
            if y > 1e-3 {
                format!(
                    "The position error reaches {} mm (> 1 mm).",
                    sig(1000.0 * y)
                )
            } else {
                String::new()
            }
        ),
    };
    e
}

fn plot_hybrid(c: &Ctx<'_>, dst: &Path, id: &str) -> anyhow::Result<bool> {
    let (Some(fx), Some(y)) = (c.loop_view(id, "fx"), c.loop_view(id, "y")) else {
        return Ok(false);
    };
    let t = decimate(fx.t_s);
    let ey_mm: Vec<f64> =
        y.sp.iter()
            .zip(y.y)
            .map(|(s, m)| 1000.0 * (s - m))
            .collect();
    plot_curves(
        dst,
        &format!("{id}: hybrid force (x) / position (y), MIMO GPC"),
        &[
            (
                "fx: set-point and contact force (N)".into(),
                vec![
                    ("set-point".into(), t.clone(), decimate(fx.sp)),
                    ("fx".into(), t.clone(), decimate(fx.y)),
                ],
            ),
            (
                "y tracking error y_ref - y (mm)".into(),
                vec![("y error".into(), t, decimate(&ey_mm))],
            ),
        ],
    )?;
    Ok(true)
}
