//! The ARX model structure (4-4)/(4-16)/(5-11): parameter layout, labels, the regressor
//! built from past outputs and inputs, and the conversion of theta to polynomials.

use crate::{EstimError, Result};

/// ARX structure (4-4)/(4-16)/(5-11):
///
/// `y(t) = -a1 y(t-1) - ... - a_na y(t-na) + sum_k sum_{i=0..nb} b_i^(k) u_k(t - delay - i) + h`
///
/// For the thesis, `delay = 1` (b0 multiplies u(t-1)), `nb` counts b1..b_nb after b0, so
/// (4-4) is `na = 3, nb = 2, delay = 1, offset = true`: 7 parameters. A MIMO channel
/// (5-11) regresses on all `n_inputs` inputs with the same orders.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxSpec {
    /// Order of A: number of past outputs.
    pub na: usize,
    /// Order of B: each input has nb + 1 coefficients b0..b_nb.
    pub nb: usize,
    /// Delay of b0 in samples, at least 1.
    pub delay: usize,
    /// Number of inputs, at least 1.
    pub n_inputs: usize,
    /// Whether the forcing term h (constant regressor 1) is estimated.
    pub offset: bool,
}

impl ArxSpec {
    /// A SISO structure with delay 1 and the forcing term: (4-4) is `siso(3, 2)`.
    pub fn siso(na: usize, nb: usize) -> Self {
        Self {
            na,
            nb,
            delay: 1,
            n_inputs: 1,
            offset: true,
        }
    }

    /// Checks `delay >= 1` and `n_inputs >= 1`.
    pub fn validate(&self) -> Result<()> {
        if self.delay < 1 {
            return Err(EstimError::InvalidSpec {
                field: "delay",
                value: self.delay,
                expected: "at least 1 (b0 multiplies u(t-delay); the output cannot react to u(t) in the same sample)",
            });
        }
        if self.n_inputs < 1 {
            return Err(EstimError::InvalidSpec {
                field: "n_inputs",
                value: self.n_inputs,
                expected: "at least 1",
            });
        }
        Ok(())
    }

    /// Number of parameters: `na + n_inputs*(nb+1) + offset as usize`.
    pub fn n_params(&self) -> usize {
        self.na + self.n_inputs * (self.nb + 1) + self.offset as usize
    }

    /// Labels in parameter order: a1..a_na, then for input 1: b0..b_nb, for input k >= 2:
    /// `b0_u2`.., then `h`. E.g. `["a1","a2","a3","b0","b1","b2","h"]`.
    pub fn labels(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.n_params());
        for i in 1..=self.na {
            out.push(format!("a{i}"));
        }
        for k in 0..self.n_inputs {
            for i in 0..=self.nb {
                if k == 0 {
                    out.push(format!("b{i}"));
                } else {
                    out.push(format!("b{i}_u{}", k + 1));
                }
            }
        }
        if self.offset {
            out.push("h".into());
        }
        out
    }

    /// Index of a_i in theta (1-based i, `1 <= i <= na`).
    pub fn index_a(&self, i: usize) -> usize {
        assert!(
            i >= 1 && i <= self.na,
            "a_{i} does not exist for na = {}",
            self.na
        );
        i - 1
    }

    /// Index of b_i of input `input` (0-based input, `0 <= i <= nb`).
    pub fn index_b(&self, input: usize, i: usize) -> usize {
        assert!(
            input < self.n_inputs && i <= self.nb,
            "b_{i} of input {input} does not exist"
        );
        self.na + input * (self.nb + 1) + i
    }

    /// Index of h, if the structure has the forcing term.
    pub fn index_h(&self) -> Option<usize> {
        self.offset.then(|| self.n_params() - 1)
    }

    /// Splits theta into the polynomials A (a1..a_na, without the leading 1), B per input
    /// (b0..b_nb) and h (0 when the structure has no forcing term).
    pub fn polynomials(&self, theta: &[f64]) -> Result<ArxPolynomials> {
        if theta.len() != self.n_params() {
            return Err(EstimError::LengthMismatch {
                what: "theta".into(),
                expected: self.n_params(),
                got: theta.len(),
            });
        }
        let a = theta[..self.na].to_vec();
        let b = (0..self.n_inputs)
            .map(|k| theta[self.index_b(k, 0)..=self.index_b(k, self.nb)].to_vec())
            .collect();
        let h = self.index_h().map_or(0.0, |i| theta[i]);
        Ok(ArxPolynomials { a, b, h })
    }
}

/// Theta of an ARX model split into its polynomials.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxPolynomials {
    /// a1..a_na of `A(q^-1) = 1 + a1 q^-1 + ... + a_na q^-na` (the leading 1 is omitted).
    pub a: Vec<f64>,
    /// Per input: b0..b_nb of `B(q^-1) = b0 + b1 q^-1 + ...` (the delay is in the spec).
    pub b: Vec<Vec<f64>>,
    /// The forcing term h (0 without it).
    pub h: f64,
}

/// History of past outputs and inputs that builds the regressor phi.
///
/// Implemented as fixed Vecs shifted by one element on each push (orders are small, so a
/// shift of a few elements costs less than ring-buffer index arithmetic in [`Self::phi`]).
/// Allocates only in [`ArxRegressor::new`].
#[derive(Debug, Clone)]
pub struct ArxRegressor {
    spec: ArxSpec,
    /// y(t-1-k) at index k; length max(na, 1).
    y_hist: Vec<f64>,
    /// Per input, u(t-1-k) at index input*u_len + k; u_len = delay + nb.
    u_hist: Vec<f64>,
    u_len: usize,
    phi: Vec<f64>,
}

impl ArxRegressor {
    /// Allocates the history (all zeros) for `spec`.
    pub fn new(spec: ArxSpec) -> Result<Self> {
        spec.validate()?;
        let u_len = spec.delay + spec.nb;
        let mut reg = Self {
            y_hist: vec![0.0; spec.na.max(1)],
            u_hist: vec![0.0; spec.n_inputs * u_len],
            u_len,
            phi: vec![0.0; spec.n_params()],
            spec,
        };
        reg.rebuild_phi();
        Ok(reg)
    }

    /// The structure.
    pub fn spec(&self) -> &ArxSpec {
        &self.spec
    }

    /// The regressor for predicting the NEXT output from the stored past:
    /// `[-y(t-1)..-y(t-na), u_1(t-delay)..u_1(t-delay-nb), ..., 1]`. Allocation-free.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// Records y(t) and u(t) at the END of sample t (after u(t) was computed).
    /// Allocation-free. Panics if `u.len() != n_inputs`. Non-finite values are stored as
    /// given; the estimators reject a non-finite phi.
    pub fn push(&mut self, y: f64, u: &[f64]) {
        assert_eq!(
            u.len(),
            self.spec.n_inputs,
            "ArxRegressor::push: wrong number of inputs"
        );
        let ny = self.y_hist.len();
        self.y_hist.copy_within(0..ny - 1, 1);
        self.y_hist[0] = y;
        let l = self.u_len;
        for (k, &uk) in u.iter().enumerate() {
            let h = &mut self.u_hist[k * l..(k + 1) * l];
            h.copy_within(0..l - 1, 1);
            h[0] = uk;
        }
        self.rebuild_phi();
    }

    /// Fills the whole history with a constant y0 and u0 (e.g. a rig at rest).
    /// Panics if `u0.len() != n_inputs`.
    pub fn fill(&mut self, y0: f64, u0: &[f64]) {
        assert_eq!(
            u0.len(),
            self.spec.n_inputs,
            "ArxRegressor::fill: wrong number of inputs"
        );
        self.y_hist.fill(y0);
        let l = self.u_len;
        for (k, &uk) in u0.iter().enumerate() {
            self.u_hist[k * l..(k + 1) * l].fill(uk);
        }
        self.rebuild_phi();
    }

    /// Past output y(t-1-k) for `k < y_history_len()` (k = 0 is the last pushed y).
    pub fn past_y(&self, k: usize) -> f64 {
        self.y_hist[k]
    }

    /// Past input u_input(t-1-k) for `k < u_history_len()` (k = 0 is the last pushed u).
    pub fn past_u(&self, input: usize, k: usize) -> f64 {
        assert!(
            input < self.spec.n_inputs && k < self.u_len,
            "past_u({input}, {k}) out of range"
        );
        self.u_hist[input * self.u_len + k]
    }

    /// How many past outputs are stored: max(na, 1).
    pub fn y_history_len(&self) -> usize {
        self.y_hist.len()
    }

    /// How many past values per input are stored: delay + nb.
    pub fn u_history_len(&self) -> usize {
        self.u_len
    }

    fn rebuild_phi(&mut self) {
        let s = &self.spec;
        for i in 0..s.na {
            self.phi[i] = -self.y_hist[i];
        }
        let mut j = s.na;
        for k in 0..s.n_inputs {
            let base = k * self.u_len + s.delay - 1;
            for i in 0..=s.nb {
                self.phi[j] = self.u_hist[base + i];
                j += 1;
            }
        }
        if s.offset {
            self.phi[j] = 1.0;
        }
    }
}
