//! Batch (off-line) weighted least squares with forgetting weights: the minimiser of
//! (3-20), used for initial values (Figs. 6-3 to 6-5) and as the reference for the
//! recursive estimators.

use crate::{EstimError, Result};
use nalgebra::{DMatrix, DVector};

/// The largest condition number of the weighted regression matrix that
/// [`batch_least_squares`] accepts. Beyond it the QR solution has fewer than about four
/// correct digits (relative error ≈ condition × 1.1e-16), and the data do not determine
/// the parameters.
pub const BATCH_MAX_CONDITION: f64 = 1e12;

/// Namespace for batch least squares; see [`batch_least_squares`].
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchLs;

impl BatchLs {
    /// Same as [`batch_least_squares`].
    pub fn fit(phis: &[f64], ys: &[f64], n: usize, lambda: f64) -> Result<BatchFit> {
        batch_least_squares(phis, ys, n, lambda)
    }
}

/// Result of [`batch_least_squares`].
#[derive(Debug, Clone, PartialEq)]
pub struct BatchFit {
    /// The weighted least-squares estimate.
    pub theta: Vec<f64>,
    /// Unweighted RMS of the residuals `y_t - phi_t^T theta` over all N rows.
    pub residual_rms: f64,
    /// 2-norm condition number of the weighted regression matrix (σ_max / σ_min).
    pub condition: f64,
}

/// Off-line weighted least squares: minimises `sum_t lambda^(N-t) (y_t - phi_t^T theta)^2`
/// (3-20), t = 1..N.
///
/// `phis` is row-major N×n (row t is phi_t). Solved by Householder QR of the weighted
/// matrix `W^(1/2) Phi` (never forming `Phi^T Phi`, which would square the condition
/// number); the condition number is the ratio of the extreme singular values of R.
/// Errors: `LengthMismatch` if `phis.len() != ys.len() * n`, `NonFinite` for a NaN/inf
/// sample, `TooFewSamples` if N < n, `Singular` if the condition exceeds
/// [`BATCH_MAX_CONDITION`], `InvalidForgetting` for lambda outside (0, 1].
pub fn batch_least_squares(phis: &[f64], ys: &[f64], n: usize, lambda: f64) -> Result<BatchFit> {
    crate::check_lambda(lambda)?;
    if n == 0 {
        return Err(EstimError::LengthMismatch {
            what: "n (parameters)".into(),
            expected: 1,
            got: 0,
        });
    }
    let rows = ys.len();
    if phis.len() != rows * n {
        return Err(EstimError::LengthMismatch {
            what: "phis (N*n)".into(),
            expected: rows * n,
            got: phis.len(),
        });
    }
    crate::check_finite("y", ys)?;
    if let Some(i) = phis.iter().position(|v| !v.is_finite()) {
        return Err(EstimError::NonFinite {
            what: format!("phi[{}][{}]", i / n, i % n),
            index: i / n,
            value: phis[i],
        });
    }
    if rows < n {
        return Err(EstimError::TooFewSamples {
            samples: rows,
            params: n,
        });
    }
    // Weight of row t (0-based) is lambda^(N-1-t); its square root scales the row.
    let ln = lambda.ln();
    let w = |t: usize| (0.5 * ln * (rows - 1 - t) as f64).exp();
    let a = DMatrix::from_fn(rows, n, |t, j| w(t) * phis[t * n + j]);
    let mut b = DVector::from_fn(rows, |t, _| w(t) * ys[t]);
    let qr = a.qr();
    let r = qr.r();
    let sv = r.singular_values();
    let smax = sv.max();
    let smin = sv.min();
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    // `condition` is never NaN here (smin > 0 or INFINITY), so `>` also catches infinity.
    if condition > BATCH_MAX_CONDITION {
        return Err(EstimError::Singular {
            condition,
            max_condition: BATCH_MAX_CONDITION,
            params: n,
            samples: rows,
        });
    }
    qr.q_tr_mul(&mut b);
    let rhs = b.rows(0, n).into_owned();
    let theta = r.solve_upper_triangular(&rhs).ok_or(EstimError::Singular {
        condition,
        max_condition: BATCH_MAX_CONDITION,
        params: n,
        samples: rows,
    })?;
    let mut ss = 0.0;
    for t in 0..rows {
        let yhat: f64 = (0..n).map(|j| phis[t * n + j] * theta[j]).sum();
        ss += (ys[t] - yhat).powi(2);
    }
    Ok(BatchFit {
        theta: theta.iter().copied().collect(),
        residual_rms: (ss / rows as f64).sqrt(),
        condition,
    })
}
