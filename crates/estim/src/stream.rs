//! Streaming (one row at a time) weighted least squares by Givens rotations: the same
//! minimiser as [`crate::batch_least_squares`], `sum_t lambda^(N-t) (y_t - phi_t^T theta)^2`,
//! with memory O(n²) whatever the number of rows.
//!
//! The state is the upper-triangular factor R of the augmented, weighted matrix
//! `[W^(1/2) Phi | W^(1/2) y]`, (n+1)×(n+1). Forgetting multiplies R by sqrt(lambda) before
//! each new row; the row is then rotated into R. Like the batch QR, it never forms ΦᵀΦ,
//! so the condition number is not squared. Used by `hydrac identify` to fit logs of any
//! length in constant memory.

use nalgebra::DMatrix;

use crate::{EstimError, Result, BATCH_MAX_CONDITION};

/// Streaming weighted least squares (see the module doc).
#[derive(Debug, Clone)]
pub struct StreamingLs {
    n: usize,
    sqrt_lambda: f64,
    /// Row-major (n+1)×(n+1) upper-triangular factor.
    r: Vec<f64>,
    row: Vec<f64>,
    rows: usize,
}

impl StreamingLs {
    /// A fit of `n` parameters with forgetting factor `lambda` in (0, 1].
    pub fn new(n: usize, lambda: f64) -> Result<Self> {
        crate::check_lambda(lambda)?;
        if n == 0 {
            return Err(EstimError::LengthMismatch {
                what: "n (parameters)".into(),
                expected: 1,
                got: 0,
            });
        }
        let m = n + 1;
        Ok(Self {
            n,
            sqrt_lambda: lambda.sqrt(),
            r: vec![0.0; m * m],
            row: vec![0.0; m],
            rows: 0,
        })
    }

    /// Rows added so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds one row `(phi, y)`. Non-finite values are rejected with their index.
    /// Allocation-free.
    pub fn push(&mut self, phi: &[f64], y: f64) -> Result<()> {
        let (n, m) = (self.n, self.n + 1);
        if phi.len() != n {
            return Err(EstimError::LengthMismatch {
                what: "phi".into(),
                expected: n,
                got: phi.len(),
            });
        }
        if let Some(j) = phi.iter().position(|v| !v.is_finite()) {
            return Err(EstimError::NonFinite {
                what: format!("phi[{}][{j}]", self.rows),
                index: self.rows,
                value: phi[j],
            });
        }
        if !y.is_finite() {
            return Err(EstimError::NonFinite {
                what: format!("y[{}]", self.rows),
                index: self.rows,
                value: y,
            });
        }
        if self.sqrt_lambda != 1.0 {
            for v in &mut self.r {
                *v *= self.sqrt_lambda;
            }
        }
        self.row[..n].copy_from_slice(phi);
        self.row[n] = y;
        // Rotate the new row into R, column by column (Givens).
        for k in 0..m {
            let x = self.row[k];
            if x == 0.0 {
                continue;
            }
            let rkk = self.r[k * m + k];
            let h = rkk.hypot(x);
            let (c, s) = (rkk / h, x / h);
            self.r[k * m + k] = h;
            self.row[k] = 0.0;
            for j in k + 1..m {
                let (a, b) = (self.r[k * m + j], self.row[j]);
                self.r[k * m + j] = c * a + s * b;
                self.row[j] = -s * a + c * b;
            }
        }
        self.rows += 1;
        Ok(())
    }

    /// The least-squares estimate and the 2-norm condition number of the weighted
    /// regression matrix. Errors: `TooFewSamples` below n rows, `Singular` above
    /// [`BATCH_MAX_CONDITION`] (the same rules as the batch fit).
    pub fn solve(&self) -> Result<(Vec<f64>, f64)> {
        let (n, m) = (self.n, self.n + 1);
        if self.rows < n {
            return Err(EstimError::TooFewSamples {
                samples: self.rows,
                params: n,
            });
        }
        let r = DMatrix::from_fn(n, n, |i, j| self.r[i * m + j]);
        let sv = r.singular_values();
        let (smax, smin) = (sv.max(), sv.min());
        let condition = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        let singular = EstimError::Singular {
            condition,
            max_condition: BATCH_MAX_CONDITION,
            params: n,
            samples: self.rows,
        };
        if condition > BATCH_MAX_CONDITION {
            return Err(singular);
        }
        // Back substitution R θ = (Qᵀ W^(1/2) y)[0..n], the last column of the factor.
        let mut theta = vec![0.0; n];
        for i in (0..n).rev() {
            let mut acc = self.r[i * m + n];
            for j in i + 1..n {
                acc -= self.r[i * m + j] * theta[j];
            }
            theta[i] = acc / self.r[i * m + i];
        }
        if theta.iter().any(|v| !v.is_finite()) {
            return Err(singular);
        }
        Ok((theta, condition))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch_least_squares;

    fn data(rows: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
        // A deterministic pseudo-random regression (a 64-bit LCG, values in [-1, 1)).
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut phis = Vec::with_capacity(rows * n);
        let mut ys = Vec::with_capacity(rows);
        for t in 0..rows {
            let mut y = 0.0;
            for j in 0..n {
                let v = next();
                phis.push(v);
                y += v * (j as f64 - 1.5);
            }
            ys.push(y + 0.01 * ((t as f64) * 1.9).cos());
        }
        (phis, ys)
    }

    #[test]
    fn equals_batch_least_squares_with_and_without_forgetting() {
        for &lambda in &[1.0, 0.999, 0.99] {
            for &(rows, n) in &[(50usize, 1usize), (400, 4), (2000, 9)] {
                let (phis, ys) = data(rows, n);
                let fit = batch_least_squares(&phis, &ys, n, lambda).unwrap();
                let mut s = StreamingLs::new(n, lambda).unwrap();
                for t in 0..rows {
                    s.push(&phis[t * n..(t + 1) * n], ys[t]).unwrap();
                }
                let (theta, cond) = s.solve().unwrap();
                let scale = fit.theta.iter().map(|v| v.abs()).fold(1e-300, f64::max);
                let err = theta
                    .iter()
                    .zip(&fit.theta)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / scale;
                // Both are orthogonal factorizations of the same matrix: round-off only.
                assert!(err < 1e-10, "lambda {lambda}, {rows}x{n}: {err:e}");
                assert!((cond - fit.condition).abs() <= 1e-6 * fit.condition);
            }
        }
    }

    #[test]
    fn too_few_rows_singular_and_non_finite_are_errors() {
        let mut s = StreamingLs::new(3, 1.0).unwrap();
        s.push(&[1.0, 2.0, 3.0], 1.0).unwrap();
        assert!(matches!(
            s.solve(),
            Err(EstimError::TooFewSamples {
                samples: 1,
                params: 3
            })
        ));
        for _ in 0..10 {
            s.push(&[1.0, 2.0, 3.0], 1.0).unwrap();
        }
        assert!(matches!(s.solve(), Err(EstimError::Singular { .. })));
        assert!(matches!(
            s.push(&[f64::NAN, 0.0, 0.0], 1.0),
            Err(EstimError::NonFinite { .. })
        ));
        assert!(StreamingLs::new(2, 1.5).is_err());
    }
}
