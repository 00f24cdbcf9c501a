//! Plain recursive least squares with a forgetting factor, eq. (3-19), on a dense P.

use crate::{check_finite, check_lambda, check_p0, dot, EstimError, Estimator, Result};

/// Settings of [`Rls`].
#[derive(Debug, Clone, PartialEq)]
pub struct RlsConfig {
    /// Forgetting factor lambda in (0, 1] of (3-19).
    pub lambda: f64,
    /// Initial covariance `P(0) = p0_diag * I`.
    pub p0_diag: f64,
    /// Initial estimate; its length sets the number of parameters.
    pub theta0: Vec<f64>,
}

/// RLS with forgetting factor (3-19):
///
/// `L = P phi / (lambda + phi^T P phi)`, `theta += L (y - phi^T theta)`,
/// `P = (P - P phi phi^T P / (lambda + phi^T P phi)) / lambda`.
///
/// It minimises (3-20) plus the prior term `lambda^N (theta - theta0)^T P0^-1 (theta - theta0)`.
///
/// Covariance health: P stays bitwise symmetric because the rank-one term is formed as
/// `((P phi)_i (P phi)_j) / denom`, which is the same number for (i, j) and (j, i);
/// symmetry is `debug_assert`ed at the start of each update. There is no
/// protection against windup: without excitation the unexcited directions of P grow as
/// `lambda^-t` and eventually overflow (this is what [`crate::UdRls`] with bounds fixes).
/// Theta is protected: an update whose gain is not finite leaves theta unchanged.
#[derive(Debug, Clone)]
pub struct Rls {
    n: usize,
    lambda: f64,
    enabled: bool,
    theta: Vec<f64>,
    /// Row-major n×n.
    p: Vec<f64>,
    /// Scratch: P phi.
    pphi: Vec<f64>,
}

impl Rls {
    /// Validates the settings and allocates P and the scratch vector.
    pub fn new(cfg: RlsConfig) -> Result<Self> {
        check_lambda(cfg.lambda)?;
        check_p0(cfg.p0_diag)?;
        if cfg.theta0.is_empty() {
            return Err(EstimError::LengthMismatch {
                what: "theta0".into(),
                expected: 1,
                got: 0,
            });
        }
        check_finite("theta0", &cfg.theta0)?;
        let n = cfg.theta0.len();
        let mut s = Self {
            n,
            lambda: cfg.lambda,
            enabled: true,
            theta: cfg.theta0,
            p: vec![0.0; n * n],
            pphi: vec![0.0; n],
        };
        for i in 0..n {
            s.p[i * n + i] = cfg.p0_diag;
        }
        Ok(s)
    }
}

impl Estimator for Rls {
    fn n_params(&self) -> usize {
        self.n
    }

    fn theta(&self) -> &[f64] {
        &self.theta
    }

    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        let n = self.n;
        if phi.len() != n {
            return f64::NAN;
        }
        // A NaN or infinite phi_i or y always makes the error non-finite (0 * inf = NaN).
        let err = y - dot(phi, &self.theta);
        if !err.is_finite() {
            return f64::NAN;
        }
        if !self.enabled {
            return err;
        }
        debug_assert!(
            (0..n).all(|i| (0..i).all(|j| {
                let (a, b) = (self.p[i * n + j], self.p[j * n + i]);
                a == b || (a.is_nan() && b.is_nan())
            })),
            "Rls: P lost symmetry"
        );
        // (3-19b): P phi and phi^T P phi.
        let mut r = 0.0;
        for i in 0..n {
            let v = dot(&self.p[i * n..(i + 1) * n], phi);
            self.pphi[i] = v;
            r += phi[i] * v;
        }
        let denom = self.lambda + r;
        // (3-19a), applied only if every increment is finite.
        let g = err / denom;
        if self.pphi.iter().map(|v| v * g).sum::<f64>().is_finite() {
            for (t, v) in self.theta.iter_mut().zip(&self.pphi) {
                *t += v * g;
            }
        }
        // (3-19c). (P phi)_i (P phi)_j is commutative in floating point and P is updated
        // element-wise, so P stays bitwise symmetric without a separate symmetrization.
        let inv_l = 1.0 / self.lambda;
        let inv_d = 1.0 / denom;
        for i in 0..n {
            let pi = self.pphi[i];
            let row = &mut self.p[i * n..(i + 1) * n];
            for (pij, pj) in row.iter_mut().zip(&self.pphi) {
                *pij = (*pij - (pi * pj) * inv_d) * inv_l;
            }
        }
        err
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
        self.lambda = lambda;
        Ok(())
    }

    fn covariance_into(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.p);
    }

    fn covariance_trace(&self) -> f64 {
        (0..self.n).map(|i| self.p[i * self.n + i]).sum()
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
        self.p.fill(0.0);
        for i in 0..self.n {
            self.p[i * self.n + i] = p0_diag;
        }
        Ok(())
    }
}
