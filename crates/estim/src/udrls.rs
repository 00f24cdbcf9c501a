//! Bierman's U-D factorized RLS (3-21) with the regularization of the thesis — the
//! per-element cap (3-22) and the chapter-6 bounds on the sums of D and U — gating, and a
//! windup guard from the literature.
//!
//! The update has two implementations with the same floating-point operations in the same
//! order: a generic one for any n on scratch vectors, and fixed-size kernels for the
//! model sizes in use (n = 3..=9 and 19), whose scratch lives in local arrays (registers)
//! and whose loops unroll. `tests/fixed_kernels.rs` checks they agree bit for bit.

use crate::{check_finite, check_lambda, check_p0, dot, EstimError, Estimator, Result};

/// Smallest value a D element may take. Exact arithmetic keeps D positive; this floor
/// only catches round-off or underflow to zero, far below any meaningful variance.
pub const D_FLOOR: f64 = 1e-100;
/// Largest value a D element may take, so that an unbounded, unexcited U-D RLS saturates
/// instead of overflowing to infinity. Configure `d_cap` or `d_sum_bounds` for real use.
pub const D_CEIL: f64 = 1e100;

/// A guard against covariance windup (P growing as `lambda^-t` when the data are not
/// exciting), beyond the thesis.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum WindupGuard {
    /// No guard (the thesis' regularization, if configured, still applies).
    #[default]
    Off,
    /// Constant-trace bound: after each update, if `tr P > max_trace`, P is scaled by
    /// `max_trace / tr P` (all of D scaled uniformly, U untouched, so the shape of P is
    /// kept and P stays positive definite). This is the bounded form of the constant-trace
    /// algorithm of G. C. Goodwin and K. S. Sin, *Adaptive Filtering, Prediction and
    /// Control*, Prentice-Hall, 1984 (see also K. J. Åström and B. Wittenmark, *Adaptive
    /// Control*, 2nd ed., 1995, on covariance resetting and trace bounds). With exciting
    /// data the trace is small and the guard is inactive, so tracking with forgetting is
    /// unaffected; without excitation the trace cannot exceed `max_trace`.
    ConstantTrace {
        /// The largest allowed trace of P.
        max_trace: f64,
    },
    /// Variable forgetting factor that keeps the information content of the estimator
    /// constant: `lambda(t) = 1 - e(t)^2 / (sigma0 (1 + phi^T P phi))`, clamped to
    /// `[lambda_min, 1]` (T. R. Fortescue, L. S. Kershenbaum and B. E. Ydstie,
    /// "Implementation of self-tuning regulators with variable forgetting factors",
    /// Automatica 17(6), 1981). When the data bring no new information (small prediction
    /// errors, e.g. a rig at rest) lambda goes to 1 and P stops growing; a plant change
    /// raises the errors, lowers lambda and lets the estimate track. While this guard is
    /// active the configured `lambda` is not used; [`UdRls::last_forgetting`] reports the
    /// value of the last update. `sigma0` is the expected error variance times the
    /// asymptotic memory length (e.g. `noise variance × 1000`).
    VariableForgetting {
        /// Information constant Σ0 (> 0).
        sigma0: f64,
        /// Smallest forgetting factor allowed, in (0, 1].
        lambda_min: f64,
    },
}

/// Settings of [`UdRls`].
#[derive(Debug, Clone, PartialEq)]
pub struct UdRlsConfig {
    /// Forgetting factor lambda in (0, 1], applied inside the update as `D /= lambda`.
    pub lambda: f64,
    /// Initial covariance `P(0) = p0_diag * I` (U = I, D = p0_diag).
    pub p0_diag: f64,
    /// Initial estimate; its length sets the number of parameters.
    pub theta0: Vec<f64>,
    /// R in (3-21): the variance of the equation error. With R = 1 the update equals
    /// (3-19) exactly; in general it minimises `sum lambda^(N-t) e(t)^2 / R` + prior.
    pub noise_variance: f64,
    /// (3-22): per-element caps c_i, `d_i = min(c_i, d_i)` after each update.
    pub d_cap: Option<Vec<f64>>,
    /// Chapter 6: the sum of the D elements is kept in `[lo, hi]`.
    pub d_sum_bounds: Option<(f64, f64)>,
    /// Chapter 6: the (signed) sum of the strictly-upper elements of U is kept in `[lo, hi]`.
    /// (Section 6.1.3 counts 42 elements of U for 7 parameters, i.e. all off-diagonal
    /// entries; the ones below the diagonal are zero, so the sum is the same.)
    pub u_sum_bounds: Option<(f64, f64)>,
    /// Windup guard beyond the thesis.
    pub windup: WindupGuard,
    /// Beyond the thesis: outlier rejection. `Some(r)`: a sample whose prediction error
    /// exceeds `r` in magnitude is not used at all (theta, U and D stay as they are, as
    /// when gated; `update` returns the raw error), the zero influence of a redescending
    /// ψ-function for gross errors (F. R. Hampel et al., *Robust Statistics: The Approach
    /// Based on Influence Functions*, 1986). `None` (the default): every sample is used.
    pub error_reject: Option<f64>,
}

impl UdRlsConfig {
    /// Settings with R = 1, no bounds and the guard off.
    pub fn new(lambda: f64, p0_diag: f64, theta0: Vec<f64>) -> Self {
        Self {
            lambda,
            p0_diag,
            theta0,
            noise_variance: 1.0,
            d_cap: None,
            d_sum_bounds: None,
            u_sum_bounds: None,
            windup: WindupGuard::Off,
            error_reject: None,
        }
    }

    /// The thesis' bounds for position GPC (section 6.1.3): D sum in [10, 100], U sum in [0, 1.2].
    pub fn with_thesis_gpc_bounds(mut self) -> Self {
        self.d_sum_bounds = Some((10.0, 100.0));
        self.u_sum_bounds = Some((0.0, 1.2));
        self
    }

    /// The thesis' bounds for MVC (section 6.1.3): D sum in [10, 18], U sum in [9, 100].
    pub fn with_thesis_mvc_bounds(mut self) -> Self {
        self.d_sum_bounds = Some((10.0, 18.0));
        self.u_sum_bounds = Some((9.0, 100.0));
        self
    }

    /// The thesis' bounds for force GPC (chapter 6): D sum in [0.04, 1], U sum in [-1, 2].
    pub fn with_thesis_force_bounds(mut self) -> Self {
        self.d_sum_bounds = Some((0.04, 1.0));
        self.u_sum_bounds = Some((-1.0, 2.0));
        self
    }
}

/// Bierman U-D RLS (3-21): `P = U D U^T` with U unit upper triangular and D diagonal.
///
/// One update, in order:
/// 1. Bierman's rank-one update (3-21a..g) with `alpha_0 = lambda * R`, giving the gain
///    `K = P phi / (lambda R + phi^T P phi)`; then forgetting `D /= lambda`.
///    (With [`WindupGuard::VariableForgetting`], lambda is that guard's lambda(t).)
///    With R = 1 this is algebraically identical to (3-19).
/// 2. Windup guard [`WindupGuard::ConstantTrace`]: scale D uniformly if the trace is too large.
/// 3. Cap (3-22): `d_i = min(c_i, d_i)`.
/// 4. D-sum bounds: if `sum d_i` is outside `[lo, hi]`, all of D is scaled by
///    `target / sum` (target = the violated bound). A positive scale keeps every `d_i > 0`,
///    so P stays positive definite. The sum bounds are applied after the caps and win over
///    them: raising the sum to `lo` may lift an element above its cap.
/// 5. U-sum bounds: if the sum s of the strictly-upper U elements is outside `[lo, hi]`,
///    those elements are scaled by `target / s` when that factor is positive; otherwise
///    (s = 0 or the bound has the other sign) `(target - s)/m` is added to each of the
///    m = n(n-1)/2 elements. Either way U stays unit upper triangular, hence non-singular,
///    and `P = U D U^T` stays positive definite for any off-diagonal values.
/// 6. Health: each `d_i` is clamped to `[D_FLOOR, D_CEIL]` (a NaN becomes `D_FLOOR`).
///
/// Steps 2–6 change P, so with any of them active the estimate is no longer the exact
/// least-squares solution; they trade optimality for boundedness, as the thesis does.
/// Gating ([`Estimator::set_enabled`]) skips all of it: theta, U and D stay unchanged;
/// so does a sample rejected by [`UdRlsConfig::error_reject`] (its prediction error, which
/// `update` still returns, exceeds the threshold).
#[derive(Debug, Clone)]
pub struct UdRls {
    n: usize,
    lambda: f64,
    r: f64,
    enabled: bool,
    theta: Vec<f64>,
    /// Column-major n×n unit upper triangular: `u[j*n + i] = U_ij` (i < j used).
    u: Vec<f64>,
    d: Vec<f64>,
    reg: Regularization,
    /// `lambda * R`, `1 / (lambda R)` and `1 / lambda` of the configured lambda, formed
    /// once (the same operations the update would do every call, so the same bits).
    /// Not used under [`WindupGuard::VariableForgetting`], whose lambda changes per call.
    alpha0: f64,
    inv_alpha0: f64,
    inv_lambda: f64,
    /// Whether `update` may use a fixed-size kernel (false only in the tests that force
    /// the generic update; see [`UdRls::update`] for the sizes that have one).
    fast: bool,
    f: Vec<f64>,
    g: Vec<f64>,
    k: Vec<f64>,
    row_sum: Vec<f64>,
    /// Scratch: 1/alpha_j of (3-21d) for j = 0..=n (alpha_0 = lambda R).
    inv_alpha: Vec<f64>,
    last_lambda: f64,
    /// [`UdRlsConfig::error_reject`] (+inf when off: no finite error exceeds it).
    error_reject: f64,
}

fn check_bounds(field: &'static str, b: Option<(f64, f64)>, positive: bool) -> Result<()> {
    if let Some((lo, hi)) = b {
        let ok =
            lo.is_finite() && hi.is_finite() && lo <= hi && (!positive || (lo >= 0.0 && hi > 0.0));
        if !ok {
            return Err(EstimError::InvalidBounds {
                field,
                lo,
                hi,
                extra: if positive {
                    ", lo >= 0 and hi > 0 for the sum of D"
                } else {
                    ""
                },
            });
        }
    }
    Ok(())
}

impl UdRls {
    /// Validates the settings and allocates U, D and the scratch vectors.
    pub fn new(cfg: UdRlsConfig) -> Result<Self> {
        check_lambda(cfg.lambda)?;
        check_p0(cfg.p0_diag)?;
        let n = cfg.theta0.len();
        if n == 0 {
            return Err(EstimError::LengthMismatch {
                what: "theta0".into(),
                expected: 1,
                got: 0,
            });
        }
        check_finite("theta0", &cfg.theta0)?;
        if !(cfg.noise_variance.is_finite() && cfg.noise_variance > 0.0) {
            return Err(EstimError::InvalidConfig {
                field: "noise_variance".into(),
                value: cfg.noise_variance,
                expected: "a finite positive number",
            });
        }
        if let Some(c) = &cfg.d_cap {
            if c.len() != n {
                return Err(EstimError::LengthMismatch {
                    what: "d_cap".into(),
                    expected: n,
                    got: c.len(),
                });
            }
            if let Some(i) = c.iter().position(|&v| !(v.is_finite() && v > 0.0)) {
                return Err(EstimError::InvalidConfig {
                    field: format!("d_cap[{i}]"),
                    value: c[i],
                    expected: "a finite positive cap c_i",
                });
            }
        }
        check_bounds("d_sum_bounds", cfg.d_sum_bounds, true)?;
        check_bounds("u_sum_bounds", cfg.u_sum_bounds, false)?;
        if let WindupGuard::VariableForgetting { sigma0, lambda_min } = cfg.windup {
            if !(sigma0.is_finite() && sigma0 > 0.0) {
                return Err(EstimError::InvalidConfig {
                    field: "windup.sigma0".into(),
                    value: sigma0,
                    expected: "a finite positive information constant",
                });
            }
            check_lambda(lambda_min)?;
        }
        if let Some(c) = cfg.error_reject {
            if !(c.is_finite() && c > 0.0) {
                return Err(EstimError::InvalidConfig {
                    field: "error_reject".into(),
                    value: c,
                    expected: "a finite positive rejection threshold",
                });
            }
        }
        if let WindupGuard::ConstantTrace { max_trace } = cfg.windup {
            if !(max_trace.is_finite() && max_trace > 0.0) {
                return Err(EstimError::InvalidConfig {
                    field: "windup.max_trace".into(),
                    value: max_trace,
                    expected: "a finite positive trace",
                });
            }
        }
        let mut s = Self {
            n,
            lambda: cfg.lambda,
            r: cfg.noise_variance,
            enabled: true,
            theta: cfg.theta0,
            u: vec![0.0; n * n],
            d: vec![cfg.p0_diag; n],
            reg: Regularization::new(cfg.windup, cfg.d_cap, cfg.d_sum_bounds, cfg.u_sum_bounds),
            alpha0: 0.0,
            inv_alpha0: 0.0,
            inv_lambda: 0.0,
            fast: true,
            f: vec![0.0; n],
            g: vec![0.0; n],
            k: vec![0.0; n],
            row_sum: vec![0.0; n],
            inv_alpha: vec![0.0; n + 1],
            last_lambda: cfg.lambda,
            error_reject: cfg.error_reject.unwrap_or(f64::INFINITY),
        };
        s.set_lambda(cfg.lambda);
        for i in 0..n {
            s.u[i * n + i] = 1.0;
        }
        Ok(s)
    }

    /// The diagonal factor D of `P = U D U^T`.
    pub fn d(&self) -> &[f64] {
        &self.d
    }

    /// Writes U (unit upper triangular) as a dense row-major n×n matrix into `out`.
    /// Panics if `out.len() != n*n`.
    pub fn u_upper(&self, out: &mut [f64]) {
        let n = self.n;
        assert_eq!(out.len(), n * n, "u_upper: out must have n*n elements");
        for i in 0..n {
            for j in 0..n {
                out[i * n + j] = match i.cmp(&j) {
                    std::cmp::Ordering::Less => self.u[j * n + i],
                    std::cmp::Ordering::Equal => 1.0,
                    std::cmp::Ordering::Greater => 0.0,
                };
            }
        }
    }

    /// Sum of the D elements (what the chapter-6 D bound limits).
    pub fn d_sum(&self) -> f64 {
        self.d.iter().sum()
    }

    /// Signed sum of the strictly-upper U elements (what the chapter-6 U bound limits).
    pub fn u_sum(&self) -> f64 {
        let n = self.n;
        (1..n)
            .map(|j| self.u[j * n..j * n + j].iter().sum::<f64>())
            .sum()
    }

    /// The noise variance R of (3-21).
    pub fn noise_variance(&self) -> f64 {
        self.r
    }

    /// The forgetting factor used by the last (enabled) update: the configured lambda,
    /// or the variable one of [`WindupGuard::VariableForgetting`].
    pub fn last_forgetting(&self) -> f64 {
        self.last_lambda
    }

    /// The windup guard in use.
    pub fn windup(&self) -> &WindupGuard {
        &self.reg.windup
    }

    /// `tr P = sum_j d_j * sum_{i<=j} U_ij^2`, O(n²).
    fn trace(&self) -> f64 {
        trace(self.n, &self.u, &self.d)
    }

    /// Sets lambda and the constants formed from it.
    fn set_lambda(&mut self, lambda: f64) {
        self.lambda = lambda;
        self.alpha0 = lambda * self.r;
        self.inv_alpha0 = 1.0 / self.alpha0;
        self.inv_lambda = 1.0 / lambda;
    }

    /// The update for any n, on the scratch vectors (the reference the fixed-size
    /// kernels are tested against). `phi.len() == n` is checked by the caller.
    fn update_generic(&mut self, phi: &[f64], y: f64) -> f64 {
        let n = self.n;
        // A NaN or infinite phi_i or y always makes the error non-finite (0 * inf = NaN),
        // so this one check rejects every non-finite sample.
        let err = y - dot(phi, &self.theta);
        if !err.is_finite() {
            return f64::NAN;
        }
        if !self.enabled || err.abs() > self.error_reject {
            return err;
        }
        // (3-21a, b): f = U^T phi, g = v = D f.
        for j in 0..n {
            let fj = phi[j] + dot(&self.u[j * n..j * n + j], &phi[..j]);
            self.f[j] = fj;
            self.g[j] = self.d[j] * fj;
        }
        let lam = match self.reg.windup {
            WindupGuard::VariableForgetting { sigma0, lambda_min } => {
                variable_lambda(&self.f, &self.g, err, sigma0, lambda_min)
            }
            _ => self.lambda,
        };
        self.last_lambda = lam;
        // (3-21c..g) with alpha_0 = lambda R; one division per column. The row sums of the
        // new strictly-upper U are accumulated on the way for the chapter-6 U bound.
        let track_u = self.reg.u_sum_bounds.is_some();
        if track_u {
            self.row_sum.fill(0.0);
        }
        // alpha_j = alpha_{j-1} + f_j g_j is a chain of additions only; computing every
        // alpha first makes the n + 1 divisions independent of each other (they overlap
        // in the pipeline instead of each waiting for the last). Same operations, same
        // order, so the result is bit-identical to the fused loop.
        let mut alpha = lam * self.r;
        self.inv_alpha[0] = alpha;
        for j in 0..n {
            alpha += self.f[j] * self.g[j];
            self.inv_alpha[j + 1] = alpha;
        }
        for a in self.inv_alpha.iter_mut() {
            *a = 1.0 / *a;
        }
        let mut alpha = lam * self.r;
        for j in 0..n {
            let fj = self.f[j];
            let gj = self.g[j];
            let a_old = alpha;
            alpha = a_old + fj * gj;
            let inv = self.inv_alpha[j + 1];
            self.d[j] *= a_old * inv;
            let mu = -fj * self.inv_alpha[j];
            let col = &mut self.u[j * n..j * n + j];
            let k = &mut self.k[..j];
            if track_u {
                for ((uij, ki), si) in col
                    .iter_mut()
                    .zip(k.iter_mut())
                    .zip(self.row_sum[..j].iter_mut())
                {
                    let old = *uij;
                    let new = old + mu * *ki;
                    *uij = new;
                    *si += new;
                    *ki += old * gj;
                }
            } else {
                for (uij, ki) in col.iter_mut().zip(k.iter_mut()) {
                    let old = *uij;
                    *uij = old + mu * *ki;
                    *ki += old * gj;
                }
            }
            self.k[j] = gj;
        }
        // theta += K e / alpha_n, applied only if every increment is finite.
        let gain = err * self.inv_alpha[n];
        let mut check = 0.0;
        for k in self.k.iter_mut() {
            *k *= gain;
            check += *k;
        }
        if check.is_finite() {
            for (t, k) in self.theta.iter_mut().zip(&self.k) {
                *t += k;
            }
        }
        let inv_l = 1.0 / lam;
        self.d.iter_mut().for_each(|d| *d *= inv_l);
        let u_sum = if track_u {
            self.row_sum.iter().sum()
        } else {
            0.0
        };
        self.reg.apply(n, &mut self.d, &mut self.u, u_sum);
        debug_assert!(self.d.iter().all(|&d| d > 0.0), "UdRls: D lost positivity");
        err
    }

    /// [`Estimator::update`] for n = N: the operations of [`UdRls::update_generic`] in
    /// the same order, on fixed-size local arrays. The constants of the configured
    /// lambda (`alpha0`, `1/alpha0`, `1/lambda`) are the values the generic update forms
    /// each call. `phi.len() == N == self.n` is checked by the caller.
    #[inline]
    fn update_fixed<const N: usize>(&mut self, phi: &[f64], y: f64) -> f64 {
        let phi: &[f64; N] = phi.try_into().expect("phi has N elements");
        let theta: &mut [f64; N] = self
            .theta
            .as_mut_slice()
            .try_into()
            .expect("theta has N elements");
        let err = y - dot(phi, theta);
        if !err.is_finite() {
            return f64::NAN;
        }
        if !self.enabled || err.abs() > self.error_reject {
            return err;
        }
        let u = &mut self.u[..N * N];
        let d_ref: &mut [f64; N] = self.d.as_mut_slice().try_into().expect("d has N elements");
        let mut d = *d_ref;
        // (3-21a, b): f = U^T phi, g = v = D f.
        let mut f = [0.0; N];
        let mut g = [0.0; N];
        for j in 0..N {
            let fj = phi[j] + dot(&u[j * N..j * N + j], &phi[..j]);
            f[j] = fj;
            g[j] = d[j] * fj;
        }
        let (lam, alpha0, inv_alpha0, inv_l) = match self.reg.windup {
            WindupGuard::VariableForgetting { sigma0, lambda_min } => {
                let lam = variable_lambda(&f, &g, err, sigma0, lambda_min);
                let alpha0 = lam * self.r;
                (lam, alpha0, 1.0 / alpha0, 1.0 / lam)
            }
            _ => (self.lambda, self.alpha0, self.inv_alpha0, self.inv_lambda),
        };
        self.last_lambda = lam;
        // alpha_{j+1} = alpha_j + f_j g_j (a[j] = alpha_{j+1}), then the N independent
        // divisions.
        let mut a = [0.0; N];
        let mut alpha = alpha0;
        for j in 0..N {
            alpha += f[j] * g[j];
            a[j] = alpha;
        }
        let inv_a = a.map(|v| 1.0 / v);
        // (3-21c..g).
        let track_u = self.reg.u_sum_bounds.is_some();
        let mut row_sum = [0.0; N];
        let mut k = [0.0; N];
        for j in 0..N {
            let fj = f[j];
            let gj = g[j];
            let (a_old, inv_old) = if j == 0 {
                (alpha0, inv_alpha0)
            } else {
                (a[j - 1], inv_a[j - 1])
            };
            d[j] *= a_old * inv_a[j];
            let mu = -fj * inv_old;
            let col = &mut u[j * N..j * N + j];
            for i in 0..j {
                let old = col[i];
                let new = old + mu * k[i];
                col[i] = new;
                if track_u {
                    row_sum[i] += new;
                }
                k[i] += old * gj;
            }
            k[j] = gj;
        }
        // theta += K e / alpha_n, applied only if every increment is finite.
        let gain = err * inv_a[N - 1];
        let mut check = 0.0;
        for k in k.iter_mut() {
            *k *= gain;
            check += *k;
        }
        if check.is_finite() {
            for (t, k) in theta.iter_mut().zip(&k) {
                *t += k;
            }
        }
        d.iter_mut().for_each(|d| *d *= inv_l);
        let u_sum = if track_u { row_sum.iter().sum() } else { 0.0 };
        self.reg.apply(N, &mut d, u, u_sum);
        debug_assert!(d.iter().all(|&d| d > 0.0), "UdRls: D lost positivity");
        *d_ref = d;
        err
    }

    /// Forces the generic (any-n) update even where a fixed-size kernel exists, or
    /// re-enables the kernels. Only for the tests that prove both give the same bits.
    #[doc(hidden)]
    pub fn set_generic_update(&mut self, generic: bool) {
        self.fast = !generic;
    }
}

/// `tr P = sum_j d_j * sum_{i<=j} U_ij^2` for column-major U and diagonal D.
fn trace(n: usize, u: &[f64], d: &[f64]) -> f64 {
    (0..n)
        .map(|j| {
            let col = &u[j * n..j * n + j];
            d[j] * (1.0 + col.iter().map(|v| v * v).sum::<f64>())
        })
        .sum()
}

/// The optional regularization of [`UdRls`] (steps 2–5 of the update).
#[derive(Debug, Clone)]
struct Regularization {
    windup: WindupGuard,
    d_cap: Option<Vec<f64>>,
    d_sum_bounds: Option<(f64, f64)>,
    u_sum_bounds: Option<(f64, f64)>,
    /// Whether any of steps 2–5 is configured (else only the health clamp runs).
    any: bool,
}

impl Regularization {
    fn new(
        windup: WindupGuard,
        d_cap: Option<Vec<f64>>,
        d_sum_bounds: Option<(f64, f64)>,
        u_sum_bounds: Option<(f64, f64)>,
    ) -> Self {
        let any = matches!(windup, WindupGuard::ConstantTrace { .. })
            || d_cap.is_some()
            || d_sum_bounds.is_some()
            || u_sum_bounds.is_some();
        Self {
            windup,
            d_cap,
            d_sum_bounds,
            u_sum_bounds,
            any,
        }
    }

    /// Steps 2–6 of the update on D and the column-major U of size n; `u_sum` is the
    /// current sum of the strictly-upper U.
    #[inline]
    fn apply(&self, n: usize, d: &mut [f64], u: &mut [f64], u_sum: f64) {
        if self.any {
            self.bound(n, d, u, u_sum);
        }
        clamp_health(d);
    }

    /// Steps 2–5.
    #[inline]
    fn bound(&self, n: usize, d: &mut [f64], u: &mut [f64], u_sum: f64) {
        if let WindupGuard::ConstantTrace { max_trace } = self.windup {
            let tr = trace(n, u, d);
            if tr > max_trace {
                let s = max_trace / tr;
                d.iter_mut().for_each(|d| *d *= s);
            }
        }
        if let Some(c) = &self.d_cap {
            for (d, &ci) in d.iter_mut().zip(c) {
                *d = d.min(ci);
            }
        }
        if let Some((lo, hi)) = self.d_sum_bounds {
            let s: f64 = d.iter().sum();
            let target = s.clamp(lo, hi);
            if target != s && s > 0.0 && s.is_finite() {
                let f = target / s;
                d.iter_mut().for_each(|d| *d *= f);
            }
        }
        if let (Some((lo, hi)), true) = (self.u_sum_bounds, n >= 2) {
            let s = u_sum;
            let target = s.clamp(lo, hi);
            if target != s && s.is_finite() {
                let f = target / s;
                if f > 0.0 && f.is_finite() {
                    for j in 1..n {
                        u[j * n..j * n + j].iter_mut().for_each(|v| *v *= f);
                    }
                } else {
                    let m = (n * (n - 1) / 2) as f64;
                    let add = (target - s) / m;
                    for j in 1..n {
                        u[j * n..j * n + j].iter_mut().for_each(|v| *v += add);
                    }
                }
            }
        }
    }
}

/// Step 6: each `d_i` clamped to `[D_FLOOR, D_CEIL]` (a NaN becomes `D_FLOOR`).
#[inline]
fn clamp_health(d: &mut [f64]) {
    for d in d.iter_mut() {
        // f64::max returns the non-NaN operand, so a NaN becomes D_FLOOR; `clamp`
        // would propagate the NaN.
        #[allow(clippy::manual_clamp)]
        let v = d.max(D_FLOOR).min(D_CEIL);
        *d = v;
    }
}

/// lambda(t) of [`WindupGuard::VariableForgetting`] from `f = U^T phi`, `g = D f`.
#[inline]
fn variable_lambda(f: &[f64], g: &[f64], err: f64, sigma0: f64, lambda_min: f64) -> f64 {
    // phi^T P phi = sum_j f_j d_j f_j.
    let r: f64 = f.iter().zip(g).map(|(f, g)| f * g).sum();
    (1.0 - err * err / (sigma0 * (1.0 + r))).clamp(lambda_min, 1.0)
}

impl Estimator for UdRls {
    fn n_params(&self) -> usize {
        self.n
    }

    fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// Bierman's update (3-21) followed by the regularization steps listed on [`UdRls`].
    ///
    /// For the model sizes of the thesis (n in 3..=9 and 19) this runs `update_fixed::<n>`, the
    /// same floating-point operations in the same order on fixed-size arrays (so the
    /// scratch vectors stay in registers and the loops unroll); the result is bit for
    /// bit that of the generic update (tests `fixed_kernels_match_the_generic_update`).
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        if phi.len() != self.n {
            return f64::NAN;
        }
        if !self.fast {
            return self.update_generic(phi, y);
        }
        // Every small size (the MVC velocity model (4-12) has 5 parameters, (4-4) and (5-2)
        // have 7, na = nb = 3 has 8) and the 19 of the MIMO channel (5-11).
        match self.n {
            3 => self.update_fixed::<3>(phi, y),
            4 => self.update_fixed::<4>(phi, y),
            5 => self.update_fixed::<5>(phi, y),
            6 => self.update_fixed::<6>(phi, y),
            7 => self.update_fixed::<7>(phi, y),
            8 => self.update_fixed::<8>(phi, y),
            9 => self.update_fixed::<9>(phi, y),
            19 => self.update_fixed::<19>(phi, y),
            _ => self.update_generic(phi, y),
        }
    }

    fn set_enabled(&mut self, enabled: bool) {
        self.enabled = enabled;
    }

    fn enabled(&self) -> bool {
        self.enabled
    }

    fn forgetting(&self) -> f64 {
        self.lambda
    }

    fn set_forgetting(&mut self, lambda: f64) -> Result<()> {
        check_lambda(lambda)?;
        self.set_lambda(lambda);
        Ok(())
    }

    fn covariance_into(&self, out: &mut [f64]) {
        let n = self.n;
        assert_eq!(
            out.len(),
            n * n,
            "covariance_into: out must have n*n elements"
        );
        // P_ij = sum_{k >= max(i,j)} U_ik d_k U_jk.
        let uu = |i: usize, k: usize| if i == k { 1.0 } else { self.u[k * n + i] };
        for i in 0..n {
            for j in i..n {
                let v: f64 = (j..n).map(|k| uu(i, k) * self.d[k] * uu(j, k)).sum();
                out[i * n + j] = v;
                out[j * n + i] = v;
            }
        }
    }

    fn covariance_trace(&self) -> f64 {
        self.trace()
    }

    fn reset(&mut self, theta0: &[f64], p0_diag: f64) -> Result<()> {
        if theta0.len() != self.n {
            return Err(EstimError::LengthMismatch {
                what: "theta0".into(),
                expected: self.n,
                got: theta0.len(),
            });
        }
        check_finite("theta0", theta0)?;
        check_p0(p0_diag)?;
        self.theta.copy_from_slice(theta0);
        self.u.fill(0.0);
        for i in 0..self.n {
            self.u[i * self.n + i] = 1.0;
        }
        self.d.fill(p0_diag);
        Ok(())
    }
}
