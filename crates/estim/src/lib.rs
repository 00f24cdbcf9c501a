//! # hydrac-estim
//!
//! Estimation of linear plant models from input-output data. This crate owns:
//!
//! - the ARX regressor model (4-4)/(4-16)/(5-11): orders, delay, any number of inputs,
//!   an optional forcing term h, and a label per parameter ([`ArxSpec`], [`ArxRegressor`]);
//! - recursive least squares with a forgetting factor (3-19) ([`Rls`]);
//! - Bierman's U-D factorized RLS (3-21) with the per-element cap (3-22), the chapter-6
//!   bounds on the sums of D and U, gating, and a windup guard from the literature
//!   ([`UdRls`], [`WindupGuard`]);
//! - batch (off-line) least squares with forgetting weights, the reference for the
//!   recursive estimators ([`batch_least_squares`]);
//! - seeded excitation signals ([`Prbs`], [`MultiSine`]);
//! - a whole-record identification over arrays ([`identify_series`]).
//!
//! **Architecture invariant:** this crate knows nothing about plants, controllers or files.
//! It does no I/O, and an estimator's update allocates nothing.
//!
//! Per-sample use by a controller:
//!
//! ```
//! use hydrac_estim::{ArxRegressor, ArxSpec, Estimator, Rls, RlsConfig};
//! let spec = ArxSpec::siso(3, 2);
//! let mut reg = ArxRegressor::new(spec.clone()).unwrap();
//! let mut est = Rls::new(RlsConfig { lambda: 0.99, p0_diag: 1e3, theta0: vec![0.0; 7] }).unwrap();
//! for t in 0..10 {
//!     let y_t = (t as f64).sin();
//!     let _err = est.update(reg.phi(), y_t); // phi(t-1) regresses y(t)
//!     let u_t = [0.1 * y_t];                  // ... computed from est.theta() ...
//!     reg.push(y_t, &u_t);
//! }
//! assert!(est.theta().iter().all(|v| v.is_finite()));
//! ```

mod arx;
mod batch;
pub mod bench_data;
mod excitation;
mod identify;
mod rls;
mod stream;
mod udrls;

pub use arx::{ArxPolynomials, ArxRegressor, ArxSpec};
pub use batch::{batch_least_squares, BatchFit, BatchLs, BATCH_MAX_CONDITION};
pub use excitation::{MultiSine, MultiSineConfig, MultiSinePhases, Prbs, PrbsConfig};
pub use identify::{identify_series, Identification, IdentifyMethod};
pub use rls::{Rls, RlsConfig};
pub use stream::StreamingLs;
pub use udrls::{UdRls, UdRlsConfig, WindupGuard, D_CEIL, D_FLOOR};

/// Errors of the estimation crate. Every variant names the offending field or index and
/// the value that was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimError {
    /// A forgetting factor outside (0, 1].
    #[error("forgetting factor lambda = {lambda} is outside (0, 1]")]
    InvalidForgetting {
        /// The value given.
        lambda: f64,
    },
    /// An invalid ARX structure.
    #[error("invalid ARX structure: {field} = {value}: {expected}")]
    InvalidSpec {
        /// The field of [`ArxSpec`], e.g. `delay`.
        field: &'static str,
        /// The value given.
        value: usize,
        /// What would be right.
        expected: &'static str,
    },
    /// An invalid numeric setting of an estimator or signal.
    #[error("invalid setting {field} = {value}: {expected}")]
    InvalidConfig {
        /// The setting's name, e.g. `p0_diag` or `d_cap[3]`.
        field: String,
        /// The value given.
        value: f64,
        /// What would be right.
        expected: &'static str,
    },
    /// A bound pair whose lower end exceeds its upper end or is not finite.
    #[error("invalid bounds {field} = [{lo}, {hi}]: need finite lo <= hi{extra}")]
    InvalidBounds {
        /// `d_sum_bounds` or `u_sum_bounds`.
        field: &'static str,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
        /// Additional requirement, e.g. ", lo > 0 for D".
        extra: &'static str,
    },
    /// A slice of the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// What was measured, e.g. `theta0` or `us[1]`.
        what: String,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A NaN or infinite sample.
    #[error("non-finite {what} at index {index}: {value}")]
    NonFinite {
        /// Which series, e.g. `y` or `u[0]`.
        what: String,
        /// The sample index (0-based).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// Fewer usable samples than parameters.
    #[error("{samples} usable samples for {params} parameters: need at least as many samples as parameters")]
    TooFewSamples {
        /// Usable regression rows.
        samples: usize,
        /// Parameters to estimate.
        params: usize,
    },
    /// The regression matrix is (numerically) singular.
    #[error("singular regression: condition number {condition:e} exceeds {max_condition:e} for {params} parameters and {samples} samples (is the input exciting enough, or a regressor constant?)")]
    Singular {
        /// The 2-norm condition number of the weighted regression matrix.
        condition: f64,
        /// The largest accepted condition number.
        max_condition: f64,
        /// Parameters to estimate.
        params: usize,
        /// Regression rows.
        samples: usize,
    },
}

/// Result alias of this crate.
pub type Result<T, E = EstimError> = std::result::Result<T, E>;

/// A recursive estimator of theta in `y = phi^T theta + e`.
///
/// Lifecycle: construction (allocates and validates), then per sample one
/// [`Estimator::update`] with the regressor that predicts the new output; optionally
/// [`Estimator::set_enabled`] before the update to gate estimation (the thesis switches
/// estimation off when the command is inside the valve dead-band, section 6.1.3).
/// All methods except [`Estimator::reset`] and the accessors are allocation-free and
/// O(n²) at most.
pub trait Estimator: Send {
    /// Number of parameters n.
    fn n_params(&self) -> usize;
    /// The current estimate, length n.
    fn theta(&self) -> &[f64];
    /// One update; returns the a-priori prediction error `y - phi^T theta_old`.
    ///
    /// When disabled (gated), returns the error and leaves theta and P unchanged.
    /// Allocation-free. Never makes theta non-finite: a non-finite phi or y, or a phi of
    /// the wrong length, is rejected (returns NaN, state unchanged).
    fn update(&mut self, phi: &[f64], y: f64) -> f64;
    /// Switches estimation on or off (gating).
    fn set_enabled(&mut self, enabled: bool);
    /// Whether updates change the estimate.
    fn enabled(&self) -> bool;
    /// The forgetting factor lambda of (3-19).
    fn forgetting(&self) -> f64;
    /// Sets the forgetting factor; rejects values outside (0, 1].
    fn set_forgetting(&mut self, lambda: f64) -> Result<()>;
    /// The covariance P as a dense row-major n×n matrix written into `out` (for logs and
    /// tests). Panics if `out.len() != n*n`.
    fn covariance_into(&self, out: &mut [f64]);
    /// The trace of P.
    fn covariance_trace(&self) -> f64;
    /// Restarts from `theta0` with `P = p0_diag * I`.
    fn reset(&mut self, theta0: &[f64], p0_diag: f64) -> Result<()>;
}

/// Checks a forgetting factor is in (0, 1].
pub(crate) fn check_lambda(lambda: f64) -> Result<()> {
    if lambda > 0.0 && lambda <= 1.0 {
        Ok(())
    } else {
        Err(EstimError::InvalidForgetting { lambda })
    }
}

/// Checks an initial covariance diagonal is finite and positive.
pub(crate) fn check_p0(p0_diag: f64) -> Result<()> {
    if p0_diag.is_finite() && p0_diag > 0.0 {
        Ok(())
    } else {
        Err(EstimError::InvalidConfig {
            field: "p0_diag".into(),
            value: p0_diag,
            expected: "a finite positive number",
        })
    }
}

/// Checks theta0 is finite (its length is checked by the caller).
pub(crate) fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(EstimError::NonFinite {
            what: what.into(),
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Dot product with four independent accumulators (breaks the add-latency chain).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}
