//! Constrained GPC: limits on u, Δu and the predicted y, solved as a small convex QP with
//! clarabel, but only when the closed-form (unconstrained) plan breaks a limit; and, for a
//! single input with Nu = 1, the same problem solved exactly in closed form.
//!
//! The decision vector is the planned increment sequence x = [Δu(t), …, Δu(t+Nu−1)]
//! (time-major over the m inputs). The cost is the GPC cost (3-7)/(3-12),
//! xᵀ H x − 2 rᵀ x with H = GᵀG + Λ and r = Gᵀ(w − f), subject to
//! u_min ≤ u(t−1) + Σ_{l'≤l} Δu(t+l') ≤ u_max, |Δu(t+l)| ≤ Δu_max and
//! y_min ≤ f + G x ≤ y_max over N1..N2.
//!
//! **No overshoot** (`y_no_overshoot`, beyond the thesis): a bound that moves with the
//! set-point. [`NoOvershoot`] remembers the direction of the set-point's last change and
//! walks the window w(t+1..t+N2) the law already sees; predicted sample t+j gets
//! ŷ(t+j) ≤ w(t+j) + margin after an upward change, ŷ(t+j) ≥ w(t+j) − margin after a
//! downward one. These rows predict with the increment actually applied, λr·Δu (GPC
//! applies only λr of its plan, (3-9)), so that the bound holds for the command sent.
//!
//! **Nu = 1, one input** ([`solve_scalar`]): every row is a half-line in the one unknown,
//! so the feasible set is an interval and the optimum of the convex quadratic is the
//! unconstrained Δu clipped to it: exact and allocation-free. A no-overshoot row that no
//! command within the saturation can meet (its predicted sample is already decided by the
//! past, e.g. a noisy sample at rest just past the set-point) is left out instead of
//! making the problem infeasible, and so is a row whose g_j has the opposite sign of the
//! model's summed step response (a transient the learning model may have wrong: the bound
//! must not trust a reversed gain to push the command); if the rows that remain contradict
//! each other, the no-overshoot rows are dropped for that sample.
//!
//! **Allocation:** clarabel builds its own sparse matrices and workspace on every solve, so
//! the general path (Nu > 1) allocates. That is accepted only here: the unconstrained path
//! never calls into this module, the limits are checked on the closed-form plan first, and
//! the Nu = 1 path allocates nothing. On the general path an infeasible problem is retried
//! without output rows (static and no-overshoot alike), and finally clamped.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use super::design::ChannelDesign;
use super::law::{g_entry, ChannelHorizon};
use crate::config::GpcConstraints;

/// A small dense-to-sparse QP: min ½xᵀPx + qᵀx s.t. A x ≤ b (rows of `a`, row-major).
fn solve_qp(p: &[f64], q: &[f64], a: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    let rows = b.len();
    // P: upper triangle, column-major CSC.
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..n {
        for r in 0..=c {
            let v = p[r * n + c];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..n {
        for r in 0..rows {
            let v = a[r * n + c];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let am = CscMatrix::new(rows, n, colptr, rowval, nzval);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .ok()?;
    let cones = [NonnegativeConeT(rows)];
    let mut solver = DefaultSolver::new(&pm, q, &am, b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = solver.solution.x.clone();
            x.iter().all(|v| v.is_finite()).then_some(x)
        }
        _ => None,
    }
}

/// The limits of one constrained GPC problem, per input and per output.
pub(crate) struct Limits<'a> {
    /// Input limits (one entry per input).
    pub u: &'a [GpcConstraints],
    /// Output limits (one entry per output channel; only y_min/y_max are read).
    pub y: &'a [GpcConstraints],
    /// The no-overshoot bound of output channel 0 (SISO), if on.
    pub moving: Option<Moving<'a>>,
}

/// The no-overshoot rows of one SISO problem.
#[derive(Clone, Copy)]
pub(crate) struct Moving<'a> {
    /// Directions of the set-point's last change per predicted sample.
    pub bound: &'a NoOvershoot,
    /// The set-point window w(t+1..t+N2).
    pub w: &'a [f64],
    /// Tolerance, output units.
    pub margin: f64,
    /// The relaxing factor λr: the rows predict with λr·Δu.
    pub lambda_r: f64,
    /// The last predicted sample bounded (`y_no_overshoot_n2`, at most N2).
    pub n2: usize,
}

/// The no-overshoot bound's memory: the set-point in force and the direction of its last
/// change, and per predicted sample j = 1..N2 the direction of the last change at or
/// before t+j (+1 upward, −1 downward, 0 no change seen yet). Updated once per sample
/// from the window the law sees; allocates only when built or resized.
#[derive(Debug, Clone)]
pub(crate) struct NoOvershoot {
    w_now: f64,
    dir_now: f64,
    dir: Vec<f64>,
}

impl NoOvershoot {
    /// A bound for horizon `n2`, before any set-point is seen.
    pub fn new(n2: usize) -> Self {
        Self {
            w_now: f64::NAN,
            dir_now: 0.0,
            dir: vec![0.0; n2],
        }
    }

    /// Forgets the set-points seen ([`crate::Controller::start`]).
    pub fn reset(&mut self) {
        self.w_now = f64::NAN;
        self.dir_now = 0.0;
        self.dir.fill(0.0);
    }

    /// A new horizon (a `set_param`, never in the control step).
    pub fn resize(&mut self, n2: usize) {
        self.dir = vec![self.dir_now; n2];
    }

    /// Walks the window w(t+1..t+N2) (`w[j−1]` = w(t+j)) from the set-point in force at
    /// t, recording the direction per predicted sample, and moves on to t+1.
    pub fn update(&mut self, w: &[f64]) {
        let mut prev = self.w_now;
        let mut d = self.dir_now;
        for (dj, &wj) in self.dir.iter_mut().zip(w) {
            if wj > prev {
                d = 1.0;
            } else if wj < prev {
                d = -1.0;
            }
            prev = wj;
            *dj = d;
        }
        if let (Some(&w1), Some(&d1)) = (w.first(), self.dir.first()) {
            self.w_now = w1;
            self.dir_now = d1;
        }
    }

    /// The direction of the last set-point change at or before t+j (1-based j).
    pub fn dir(&self, j: usize) -> f64 {
        self.dir[j - 1]
    }
}

/// No-overshoot row j in the form k·x ≤ c (x the planned Δu(t)): `None` where no bound
/// applies. `g_lam` is λr·g_{j−1}, `fj` the free response and `wj` the set-point at t+j.
#[inline]
fn moving_row(dir: f64, g_lam: f64, fj: f64, wj: f64, margin: f64) -> Option<(f64, f64)> {
    if dir > 0.0 {
        Some((g_lam, wj + margin - fj))
    } else if dir < 0.0 {
        Some((-g_lam, fj - (wj - margin)))
    } else {
        None
    }
}

/// The interval [lo, hi] narrowed by the row k·x ≤ c; `None` if it becomes empty.
#[inline]
fn narrow(lo: f64, hi: f64, k: f64, c: f64) -> Option<(f64, f64)> {
    let (lo, hi) = if k > 0.0 {
        (lo, hi.min(c / k))
    } else if k < 0.0 {
        (lo.max(c / k), hi)
    } else if c >= 0.0 {
        (lo, hi)
    } else {
        return None;
    };
    (lo <= hi).then_some((lo, hi))
}

/// The result of [`solve_scalar`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ScalarPlan {
    /// The planned Δu(t), before λr.
    pub du: f64,
    /// Whether a limit moved it off the unconstrained optimum.
    pub active: bool,
}

/// The constrained plan for one input and Nu = 1, exactly (see the module doc): `du_free`
/// is the unconstrained optimum of the convex quadratic, so the optimum under interval
/// limits is `du_free` clipped to the interval. Rows: Δu and u limits and the static y
/// limits (hard; if the y rows are infeasible they are dropped, as on the QP path), then
/// the attainable no-overshoot rows. `sat` is the plant's saturation (a no-overshoot row
/// is attainable if some applied command within it meets the row). Allocation-free.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_scalar(
    design: &ChannelDesign,
    hz: ChannelHorizon,
    du_free: f64,
    u_prev: f64,
    c: &GpcConstraints,
    sat: Option<[f64; 2]>,
    moving: Option<Moving<'_>>,
) -> ScalarPlan {
    let g = design.step_response(0);
    let f = design.free_response();
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    if let Some(d) = c.du_max {
        lo = lo.max(-d);
        hi = hi.min(d);
    }
    if let Some(v) = c.u_min {
        lo = lo.max(v - u_prev);
    }
    if let Some(v) = c.u_max {
        hi = hi.min(v - u_prev);
    }
    if lo > hi {
        // The u rows contradict each other: the clamp after the law decides.
        return ScalarPlan {
            du: du_free,
            active: false,
        };
    }
    if c.y_min.is_some() || c.y_max.is_some() {
        let mut iv = Some((lo, hi));
        for j in hz.n1..=hz.n2 {
            let (gj, fj) = (g[j - 1], f[j - 1]);
            if let (Some(v), Some((l, h))) = (c.y_max, iv) {
                iv = narrow(l, h, gj, v - fj);
            }
            if let (Some(v), Some((l, h))) = (c.y_min, iv) {
                iv = narrow(l, h, -gj, fj - v);
            }
        }
        if let Some((l, h)) = iv {
            (lo, hi) = (l, h);
        }
    }
    if let Some(mv) = moving.filter(|m| m.lambda_r > 0.0) {
        // The increments the saturation allows, as plans: u_prev + λr·x within `sat`.
        let (mut p, mut q) = (lo, hi);
        if let Some([a, b]) = sat {
            p = p.max((a - u_prev) / mv.lambda_r);
            q = q.min((b - u_prev) / mv.lambda_r);
        }
        // The model's overall direction of action: a row whose g_j has the other sign
        // (a transient the model may have wrong, e.g. b0 while it is learnt) is left out,
        // so that the bound never trusts a reversed gain to push the command.
        let s: f64 = g[hz.n1 - 1..hz.n2].iter().sum();
        if p <= q {
            let mut iv = Some((lo, hi));
            for j in hz.n1..=hz.n2.min(mv.n2) {
                let gs = g[j - 1] * s;
                if gs.is_nan() || gs <= 0.0 {
                    continue;
                }
                let Some((k, cj)) = moving_row(
                    mv.bound.dir(j),
                    mv.lambda_r * g[j - 1],
                    f[j - 1],
                    mv.w[j - 1],
                    mv.margin,
                ) else {
                    continue;
                };
                // Attainable: min over [p, q] of k·x is at most c.
                let kmin = if k > 0.0 {
                    k * p
                } else if k < 0.0 {
                    k * q
                } else {
                    0.0
                };
                if kmin.is_nan() || cj.is_nan() || kmin > cj {
                    continue;
                }
                if let Some((l, h)) = iv {
                    iv = narrow(l, h, k, cj);
                }
            }
            if let Some((l, h)) = iv {
                (lo, hi) = (l, h);
            }
        }
    }
    let du = du_free.clamp(lo, hi);
    ScalarPlan {
        du,
        active: du != du_free,
    }
}

/// Whether the plan `x` (length m·Nu) breaks any limit.
pub(crate) fn violates(
    designs: &[ChannelDesign],
    horizons: &[ChannelHorizon],
    nu: usize,
    u_prev: &[f64],
    x: &[f64],
    lim: &Limits<'_>,
) -> bool {
    const TOL: f64 = 1e-12;
    let m = u_prev.len();
    for k in 0..m {
        let c = &lim.u[k];
        let mut u = u_prev[k];
        for l in 0..nu {
            let du = x[l * m + k];
            u += du;
            if c.du_max.is_some_and(|d| du.abs() > d + TOL)
                || c.u_min.is_some_and(|lo| u < lo - TOL)
                || c.u_max.is_some_and(|hi| u > hi + TOL)
            {
                return true;
            }
        }
    }
    for (i, d) in designs.iter().enumerate() {
        let c = &lim.y[i];
        if c.y_min.is_none() && c.y_max.is_none() {
            continue;
        }
        let f = d.free_response();
        for j in horizons[i].n1..=horizons[i].n2 {
            let mut y = f[j - 1];
            for (v, xv) in x.iter().enumerate() {
                y += g_entry(d, j, v) * xv;
            }
            if c.y_min.is_some_and(|lo| y < lo - TOL) || c.y_max.is_some_and(|hi| y > hi + TOL) {
                return true;
            }
        }
    }
    if let Some(mv) = lim.moving {
        let d = &designs[0];
        let f = d.free_response();
        for j in horizons[0].n1..=horizons[0].n2.min(mv.n2) {
            let mut gx = 0.0;
            for (v, xv) in x.iter().enumerate() {
                gx += g_entry(d, j, v) * xv;
            }
            // The row with λr·G x as k·1 ≤ c.
            if let Some((k, c)) = moving_row(
                mv.bound.dir(j),
                mv.lambda_r * gx,
                f[j - 1],
                mv.w[j - 1],
                mv.margin,
            ) {
                if k > c + TOL {
                    return true;
                }
            }
        }
    }
    false
}

/// Solves the constrained problem. `h` and `r` are the normal equations before
/// factorization. Returns the optimal plan, or `None` if the QP is infeasible (the caller
/// then retries without output limits, and finally clamps).
pub(crate) fn solve_constrained(
    designs: &[ChannelDesign],
    horizons: &[ChannelHorizon],
    nu: usize,
    u_prev: &[f64],
    h: &[f64],
    r: &[f64],
    lim: &Limits<'_>,
    with_y: bool,
) -> Option<Vec<f64>> {
    let m = u_prev.len();
    let n = m * nu;
    let mut a: Vec<f64> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    let push = |row: &[f64], rhs: f64, a: &mut Vec<f64>, b: &mut Vec<f64>| {
        a.extend_from_slice(row);
        b.push(rhs);
    };
    let mut row = vec![0.0; n];
    for k in 0..m {
        let c = &lim.u[k];
        for l in 0..nu {
            // Cumulative input u(t+l) = u_prev + Σ_{l' ≤ l} x_{l'm+k}.
            row.fill(0.0);
            for l2 in 0..=l {
                row[l2 * m + k] = 1.0;
            }
            if let Some(hi) = c.u_max {
                push(&row, hi - u_prev[k], &mut a, &mut b);
            }
            if let Some(lo) = c.u_min {
                let neg: Vec<f64> = row.iter().map(|v| -v).collect();
                push(&neg, u_prev[k] - lo, &mut a, &mut b);
            }
            if let Some(d) = c.du_max {
                row.fill(0.0);
                row[l * m + k] = 1.0;
                push(&row, d, &mut a, &mut b);
                row[l * m + k] = -1.0;
                push(&row, d, &mut a, &mut b);
            }
        }
    }
    if with_y {
        for (i, d) in designs.iter().enumerate() {
            let c = &lim.y[i];
            if c.y_min.is_none() && c.y_max.is_none() {
                continue;
            }
            let f = d.free_response();
            for j in horizons[i].n1..=horizons[i].n2 {
                for v in 0..n {
                    row[v] = g_entry(d, j, v);
                }
                if let Some(hi) = c.y_max {
                    push(&row, hi - f[j - 1], &mut a, &mut b);
                }
                if let Some(lo) = c.y_min {
                    let neg: Vec<f64> = row.iter().map(|v| -v).collect();
                    push(&neg, f[j - 1] - lo, &mut a, &mut b);
                }
            }
        }
    }
    if let (true, Some(mv)) = (with_y, lim.moving) {
        let d = &designs[0];
        let f = d.free_response();
        for j in horizons[0].n1..=horizons[0].n2.min(mv.n2) {
            let dir = mv.bound.dir(j);
            if dir == 0.0 {
                continue;
            }
            for v in 0..n {
                row[v] = dir * mv.lambda_r * g_entry(d, j, v);
            }
            let wj = mv.w[j - 1];
            let rhs = if dir > 0.0 {
                wj + mv.margin - f[j - 1]
            } else {
                f[j - 1] - (wj - mv.margin)
            };
            push(&row, rhs, &mut a, &mut b);
        }
    }
    if b.is_empty() {
        return None;
    }
    // xᵀHx − 2rᵀx  ≡  ½xᵀ(2H)x + (−2r)ᵀx.
    let p: Vec<f64> = h.iter().map(|v| 2.0 * v).collect();
    let q: Vec<f64> = r.iter().map(|v| -2.0 * v).collect();
    solve_qp(&p, &q, &a, &b, n)
}

#[cfg(test)]
mod tests {
    //! The no-overshoot bound's set-point walk by hand, and the closed-form Nu = 1 plan
    //! against an independent reference: a brute-force grid over Δu of the GPC cost
    //! written out from its definition, with every row checked on the predicted outputs.

    use super::*;

    const A47: [f64; 3] = [-2.965052, 2.938502, -0.973449];
    const B47: [f64; 3] = [0.0029540, 0.0117321, 0.0029146];

    #[test]
    fn the_walk_records_the_direction_of_the_last_change_per_sample() {
        let mut b = NoOvershoot::new(5);
        b.update(&[1.0, 1.0, 2.0, 2.0, 0.5]);
        assert_eq!(b.dir, [0.0, 0.0, 1.0, 1.0, -1.0]);
        // One sample on: w(t) = 1 in force, the change to 2 now two samples ahead.
        b.update(&[1.0, 2.0, 2.0, 0.5, 0.5]);
        assert_eq!(b.dir, [0.0, 1.0, 1.0, -1.0, -1.0]);
        b.update(&[2.0, 2.0, 0.5, 0.5, 0.5]);
        assert_eq!(b.dir, [1.0, 1.0, -1.0, -1.0, -1.0]);
        // The direction of a change already passed persists while the set-point rests.
        b.update(&[2.0, 0.5, 0.5, 0.5, 0.5]);
        b.update(&[0.5, 0.5, 0.5, 0.5, 0.5]);
        b.update(&[0.5, 0.5, 0.5, 0.5, 0.5]);
        assert_eq!(b.dir, [-1.0; 5]);
        b.reset();
        b.update(&[0.5, 0.5, 0.5, 0.5, 0.5]);
        assert_eq!(b.dir, [0.0; 5]);
    }

    /// A (4-7) design after a few seeded random moves, so that the free response moves.
    fn moving_design(n2: usize, seed: u64) -> ChannelDesign {
        let mut d = ChannelDesign::new(3, 2, 1, 1, n2, &[]);
        d.set_model(|i| A47[i - 1], |_, i| B47[i]);
        d.reset(0.0);
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut y = 0.0;
        for _ in 0..12 {
            y += 0.01 * rnd();
            d.observe(y);
            d.record_increments(&[0.002 * rnd()]);
        }
        d.observe(y);
        d.design();
        d
    }

    #[test]
    fn scalar_plan_equals_a_brute_force_grid_over_du() {
        let (n1, n2, lambda_c, lambda_r, sat) = (1usize, 40usize, 1000.0, 0.7, [-0.005, 0.005]);
        let mut active_cases = 0;
        for seed in 0..40u64 {
            let d = moving_design(n2, seed);
            let (g, f) = (d.step_response(0), d.free_response());
            let u_prev = 0.001 * ((seed % 7) as f64 - 3.0);
            // A set-point that steps up or down 10 samples ahead, from a level near y.
            let y0 = f[0];
            let up = seed % 2 == 0;
            let step = if up { 0.02 } else { -0.02 } * (1.0 + (seed % 5) as f64);
            let mut bound = NoOvershoot::new(n2);
            bound.update(&vec![y0; n2]);
            let w: Vec<f64> = (1..=n2)
                .map(|j| if j >= 10 { y0 + step } else { y0 })
                .collect();
            bound.update(&w);
            let margin = 0.001 * (seed % 3) as f64;
            let nc = [n2, 15, 25][(seed % 3) as usize];
            // The unconstrained optimum (3-8), Nu = 1.
            let (mut num, mut den) = (0.0, lambda_c);
            for j in n1..=n2 {
                num += g[j - 1] * (w[j - 1] - f[j - 1]);
                den += g[j - 1] * g[j - 1];
            }
            let du_free = num / den;
            let c = GpcConstraints {
                y_no_overshoot: true,
                y_no_overshoot_margin: margin,
                ..GpcConstraints::default()
            };
            let mv = Moving {
                bound: &bound,
                w: &w,
                margin,
                lambda_r,
                n2: nc,
            };
            let plan = solve_scalar(
                &d,
                ChannelHorizon { n1, n2 },
                du_free,
                u_prev,
                &c,
                Some(sat),
                Some(mv),
            );
            // Reference: the plans whose applied command lies within the saturation.
            let (p, q) = ((sat[0] - u_prev) / lambda_r, (sat[1] - u_prev) / lambda_r);
            let n = 400_000;
            let grid: Vec<f64> = (0..=n).map(|i| p + (q - p) * i as f64 / n as f64).collect();
            let s: f64 = g[n1 - 1..n2].iter().sum();
            // The bound on each predicted sample t+j, written out: ŷ = f + λr·g·x.
            let breaks = |j: usize, x: f64| {
                let yhat = f[j - 1] + lambda_r * g[j - 1] * x;
                if bound.dir(j) > 0.0 {
                    yhat > w[j - 1] + margin
                } else if bound.dir(j) < 0.0 {
                    yhat < w[j - 1] - margin
                } else {
                    false
                }
            };
            // A row counts if the model's g_j has its overall sign and some plan meets it.
            let rows: Vec<usize> = (n1..=nc.min(n2))
                .filter(|&j| g[j - 1] * s > 0.0 && grid.iter().any(|&x| !breaks(j, x)))
                .collect();
            let cost = |x: f64| {
                let mut j_ = lambda_c * x * x;
                for j in n1..=n2 {
                    let e = w[j - 1] - f[j - 1] - g[j - 1] * x;
                    j_ += e * e;
                }
                j_
            };
            let feasible: Vec<f64> = grid
                .iter()
                .copied()
                .filter(|&x| rows.iter().all(|&j| !breaks(j, x)))
                .collect();
            let h = (q - p) / n as f64;
            let expect = if feasible.is_empty() {
                // Contradicting rows: dropped, so the unconstrained optimum.
                du_free
            } else {
                let lo = feasible[0];
                let hi = *feasible.last().unwrap();
                // The feasible set is an interval (every row is a half-line).
                assert!(
                    feasible.len() as f64 >= ((hi - lo) / h).round(),
                    "seed {seed}: the feasible set is not one interval"
                );
                if du_free < lo - h || du_free > hi + h {
                    active_cases += 1;
                    *feasible
                        .iter()
                        .min_by(|a, b| cost(**a).total_cmp(&cost(**b)))
                        .unwrap()
                } else {
                    du_free
                }
            };
            // The controller saturates what it applies afterwards; compare the commands sent.
            let sent = (u_prev + lambda_r * plan.du).clamp(sat[0], sat[1]);
            let sent_ref = (u_prev + lambda_r * expect).clamp(sat[0], sat[1]);
            assert!(
                (sent - sent_ref).abs() <= 1.5 * lambda_r * h,
                "seed {seed}: closed form {} vs grid {expect} (grid step {h})",
                plan.du
            );
            // The optimal cost agrees to the grid's resolution of the quadratic.
            let x = (sent - u_prev) / lambda_r;
            let x_ref = (sent_ref - u_prev) / lambda_r;
            let dc = (cost(x) - cost(x_ref)).abs();
            assert!(dc <= 1e-9 * cost(x_ref).max(1.0), "seed {seed}: cost {dc}");
        }
        assert!(
            active_cases >= 8,
            "the bound was active in only {active_cases} cases"
        );
    }

    #[test]
    fn rows_by_hand() {
        // Hand-solved rows of k·x ≤ c.
        assert_eq!(narrow(-1.0, 1.0, 2.0, 1.0), Some((-1.0, 0.5)));
        assert_eq!(narrow(-1.0, 1.0, -2.0, 1.0), Some((-0.5, 1.0)));
        assert_eq!(narrow(-1.0, 1.0, 0.0, -1e-9), None);
        assert_eq!(narrow(0.6, 1.0, 2.0, 1.0), None);
        // Upward: f + 0.5·x ≤ 1 + 0.25; downward: f + 0.5·x ≥ −1 − 0.25.
        assert_eq!(moving_row(1.0, 0.5, 0.5, 1.0, 0.25), Some((0.5, 0.75)));
        assert_eq!(moving_row(-1.0, 0.5, 0.5, -1.0, 0.25), Some((-0.5, 1.75)));
        assert_eq!(moving_row(0.0, 0.5, 0.5, 1.0, 0.25), None);
    }
}
