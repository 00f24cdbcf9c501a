//! Whole-record identification over arrays: builds the ARX regressors from y/u series,
//! runs a batch or recursive estimator and scores the one-step-ahead prediction.

use crate::{
    batch_least_squares, ArxPolynomials, ArxRegressor, ArxSpec, EstimError, Estimator, Result, Rls,
    RlsConfig, UdRls, UdRlsConfig,
};

/// The estimation method of [`identify_series`].
#[derive(Debug, Clone, PartialEq)]
pub enum IdentifyMethod {
    /// Batch weighted least squares (3-20).
    Batch {
        /// Forgetting factor of the weights, (0, 1].
        lambda: f64,
    },
    /// Plain RLS (3-19) from theta = 0 and `P = p0 I`.
    Rls {
        /// Forgetting factor, (0, 1].
        lambda: f64,
        /// Initial covariance diagonal.
        p0: f64,
    },
    /// U-D RLS (3-21) with its regularization. An empty `cfg.theta0` means zeros.
    UdRls {
        /// The estimator settings.
        cfg: UdRlsConfig,
    },
}

/// Result of [`identify_series`].
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The final estimate, in the order of `labels`.
    pub theta: Vec<f64>,
    /// Parameter labels of the spec (`a1`, `b0`, `b0_u2`, `h`).
    pub labels: Vec<String>,
    /// Theta split into polynomials.
    pub poly: ArxPolynomials,
    /// One-step-ahead NRMSE of the final theta, see [`identify_series`].
    pub nrmse: f64,
    /// Number of regression rows used.
    pub samples: usize,
    /// Condition number of the regression (batch method only).
    pub condition: Option<f64>,
}

/// Identifies an ARX model from an output series `ys` and one input series per input
/// (`us[k][t]` is input k at sample t; all of length `ys.len()`).
///
/// Regression rows are the samples `t >= max(na, delay + nb)` (those whose regressor uses
/// only recorded data); row t is the regressor built from samples before t with
/// [`ArxRegressor`] and its target is `y(t)`.
///
/// `nrmse = rms(y - yhat) / rms(y - mean(y))` over those rows, where `yhat(t) = phi(t)^T theta`
/// is the one-step-ahead prediction of the FINAL theta (for the recursive methods too, so the
/// number is comparable across methods). 0 is a perfect fit; 1 is no better than the mean.
/// If y is constant over the rows, the denominator is 0 and `nrmse` is 0 for an exact fit,
/// else infinity.
///
/// Errors: length mismatches, NaN/inf samples (naming the series and index), fewer rows
/// than parameters, and the batch method's singular regression.
pub fn identify_series(
    spec: &ArxSpec,
    ys: &[f64],
    us: &[&[f64]],
    method: &IdentifyMethod,
) -> Result<Identification> {
    spec.validate()?;
    if us.len() != spec.n_inputs {
        return Err(EstimError::LengthMismatch {
            what: "us (input series)".into(),
            expected: spec.n_inputs,
            got: us.len(),
        });
    }
    for (k, u) in us.iter().enumerate() {
        if u.len() != ys.len() {
            return Err(EstimError::LengthMismatch {
                what: format!("us[{k}]"),
                expected: ys.len(),
                got: u.len(),
            });
        }
        crate::check_finite(&format!("u[{k}]"), u)?;
    }
    crate::check_finite("y", ys)?;
    let n = spec.n_params();
    let t0 = spec.na.max(spec.delay + spec.nb);
    let rows = ys.len().saturating_sub(t0);
    if rows < n {
        return Err(EstimError::TooFewSamples {
            samples: rows,
            params: n,
        });
    }
    let mut reg = ArxRegressor::new(spec.clone())?;
    let mut phis = Vec::with_capacity(rows * n);
    let mut u_t = vec![0.0; spec.n_inputs];
    for t in 0..ys.len() {
        if t >= t0 {
            phis.extend_from_slice(reg.phi());
        }
        for (k, u) in us.iter().enumerate() {
            u_t[k] = u[t];
        }
        reg.push(ys[t], &u_t);
    }
    let targets = &ys[t0..];
    let (theta, condition) = match method {
        IdentifyMethod::Batch { lambda } => {
            let fit = batch_least_squares(&phis, targets, n, *lambda)?;
            (fit.theta, Some(fit.condition))
        }
        IdentifyMethod::Rls { lambda, p0 } => {
            let mut est = Rls::new(RlsConfig {
                lambda: *lambda,
                p0_diag: *p0,
                theta0: vec![0.0; n],
            })?;
            run(&mut est, &phis, targets, n);
            (est.theta().to_vec(), None)
        }
        IdentifyMethod::UdRls { cfg } => {
            let mut cfg = cfg.clone();
            if cfg.theta0.is_empty() {
                cfg.theta0 = vec![0.0; n];
            }
            let mut est = UdRls::new(cfg)?;
            if est.n_params() != n {
                return Err(EstimError::LengthMismatch {
                    what: "theta0".into(),
                    expected: n,
                    got: est.n_params(),
                });
            }
            run(&mut est, &phis, targets, n);
            (est.theta().to_vec(), None)
        }
    };
    let mean = targets.iter().sum::<f64>() / rows as f64;
    let mut se = 0.0;
    let mut sv = 0.0;
    for (t, &y) in targets.iter().enumerate() {
        let yhat: f64 = phis[t * n..(t + 1) * n]
            .iter()
            .zip(&theta)
            .map(|(a, b)| a * b)
            .sum();
        se += (y - yhat).powi(2);
        sv += (y - mean).powi(2);
    }
    let nrmse = if sv > 0.0 {
        (se / sv).sqrt()
    } else if se == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    Ok(Identification {
        poly: spec.polynomials(&theta)?,
        labels: spec.labels(),
        theta,
        nrmse,
        samples: rows,
        condition,
    })
}

fn run(est: &mut dyn Estimator, phis: &[f64], ys: &[f64], n: usize) {
    for (t, &y) in ys.iter().enumerate() {
        est.update(&phis[t * n..(t + 1) * n], y);
    }
}
