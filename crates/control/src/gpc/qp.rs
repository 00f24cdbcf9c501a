//! Constrained GPC: limits on u, Δu and the predicted y, solved as a small convex QP with
//! clarabel, but only when the closed-form (unconstrained) plan breaks a limit.
//!
//! The decision vector is the planned increment sequence x = [Δu(t), …, Δu(t+Nu−1)]
//! (time-major over the m inputs). The cost is the GPC cost (3-7)/(3-12),
//! xᵀ H x − 2 rᵀ x with H = GᵀG + Λ and r = Gᵀ(w − f), subject to
//! u_min ≤ u(t−1) + Σ_{l'≤l} Δu(t+l') ≤ u_max, |Δu(t+l)| ≤ Δu_max and
//! y_min ≤ f + G x ≤ y_max over N1..N2.
//!
//! **Allocation:** clarabel builds its own sparse matrices and workspace on every solve, so
//! this path allocates. That is accepted only here: the unconstrained path never calls
//! into this module, and the limits are checked on the closed-form plan first.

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
    if b.is_empty() {
        return None;
    }
    // xᵀHx − 2rᵀx  ≡  ½xᵀ(2H)x + (−2r)ᵀx.
    let p: Vec<f64> = h.iter().map(|v| 2.0 * v).collect();
    let q: Vec<f64> = r.iter().map(|v| -2.0 * v).collect();
    solve_qp(&p, &q, &a, &b, n)
}
