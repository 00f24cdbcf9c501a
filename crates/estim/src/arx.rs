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

    /// Largest `na` and `nb` accepted. The estimators' work and memory grow with the
    /// square of the parameter count (the U-D factors are n × n), so a mistyped order
    /// (`na = 100000`) must be an error, not an 80 GB allocation; the thesis' models have
    /// orders of at most 6.
    pub const MAX_ORDER: usize = 200;

    /// Largest `delay` accepted, samples (10 s at 1 ms): the regressor keeps that much
    /// input history.
    pub const MAX_DELAY: usize = 10_000;

    /// Checks `delay >= 1`, `n_inputs >= 1`, and the orders and the delay against
    /// [`Self::MAX_ORDER`] and [`Self::MAX_DELAY`].
    pub fn validate(&self) -> Result<()> {
        if self.na > Self::MAX_ORDER {
            return Err(EstimError::InvalidSpec {
                field: "na",
                value: self.na,
                expected: "at most 200 (the estimator's work and memory grow with the square of the parameter count)",
            });
        }
        if self.nb > Self::MAX_ORDER {
            return Err(EstimError::InvalidSpec {
                field: "nb",
                value: self.nb,
                expected: "at most 200 (the estimator's work and memory grow with the square of the parameter count)",
            });
        }
        if self.delay > Self::MAX_DELAY {
            return Err(EstimError::InvalidSpec {
                field: "delay",
                value: self.delay,
                expected: "at most 10000 samples (the regressor keeps that much input history)",
            });
        }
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
/// φ itself is the storage of the recent past: a push shifts each of its segments
/// (−y(t−1)..−y(t−na), and per input u(t−delay)..u(t−delay−nb)) by one element and writes
/// the new value at the front, with a few scalar moves for the small orders of the thesis
/// (no `memmove` call, no rebuild of φ). Only what φ does not hold is kept apart: the
/// newest `delay − 1` inputs of each input (not yet in φ), and y(t−1) when na = 0.
/// Allocates only in [`ArxRegressor::new`].
#[derive(Debug, Clone)]
pub struct ArxRegressor {
    spec: ArxSpec,
    /// `[-y(t-1)..-y(t-na), u_1(t-delay)..u_1(t-delay-nb), ..., 1]`.
    phi: Vec<f64>,
    /// Per input, u(t-1-k) for k < delay - 1 at index input*(delay-1) + k.
    u_pending: Vec<f64>,
    /// y(t-1), kept for [`Self::past_y`] when na = 0 (φ then holds no output).
    y_last: f64,
    /// delay + nb: past values per input.
    u_len: usize,
}

/// Shifts `seg` one element towards the end (dropping the last) and writes `x` at the
/// front. Exact moves; the lengths of the thesis' models get straight-line code.
#[inline]
fn shift_in(seg: &mut [f64], x: f64) {
    #[inline(always)]
    fn fixed<const L: usize>(seg: &mut [f64], x: f64) {
        let s: &mut [f64; L] = seg.try_into().expect("segment of length L");
        for i in (1..L).rev() {
            s[i] = s[i - 1];
        }
        s[0] = x;
    }
    match seg.len() {
        0 => {}
        1 => seg[0] = x,
        2 => fixed::<2>(seg, x),
        3 => fixed::<3>(seg, x),
        4 => fixed::<4>(seg, x),
        5 => fixed::<5>(seg, x),
        6 => fixed::<6>(seg, x),
        7 => fixed::<7>(seg, x),
        8 => fixed::<8>(seg, x),
        n => {
            seg.copy_within(0..n - 1, 1);
            seg[0] = x;
        }
    }
}

impl ArxRegressor {
    /// Allocates the history (all zeros) for `spec`.
    pub fn new(spec: ArxSpec) -> Result<Self> {
        spec.validate()?;
        let mut phi = vec![0.0; spec.n_params()];
        // −y of the zero history: −0.0, as the negation gives.
        phi[..spec.na].fill(-0.0);
        if spec.offset {
            phi[spec.n_params() - 1] = 1.0;
        }
        Ok(Self {
            phi,
            u_pending: vec![0.0; spec.n_inputs * (spec.delay - 1)],
            y_last: 0.0,
            u_len: spec.delay + spec.nb,
            spec,
        })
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
    #[inline]
    pub fn push(&mut self, y: f64, u: &[f64]) {
        let s = &self.spec;
        assert_eq!(
            u.len(),
            s.n_inputs,
            "ArxRegressor::push: wrong number of inputs"
        );
        let (na, nb1, dm1) = (s.na, s.nb + 1, s.delay - 1);
        if na == 0 {
            self.y_last = y;
        } else {
            shift_in(&mut self.phi[..na], -y);
        }
        for (k, &uk) in u.iter().enumerate() {
            let seg = &mut self.phi[na + k * nb1..na + (k + 1) * nb1];
            if dm1 == 0 {
                shift_in(seg, uk);
            } else {
                // u(t-delay+1) leaves the pending inputs and enters φ as u(t-delay).
                let pending = &mut self.u_pending[k * dm1..(k + 1) * dm1];
                shift_in(seg, pending[dm1 - 1]);
                shift_in(pending, uk);
            }
        }
    }

    /// Fills the whole history with a constant y0 and u0 (e.g. a rig at rest).
    /// Panics if `u0.len() != n_inputs`.
    pub fn fill(&mut self, y0: f64, u0: &[f64]) {
        let s = &self.spec;
        assert_eq!(
            u0.len(),
            s.n_inputs,
            "ArxRegressor::fill: wrong number of inputs"
        );
        let (na, nb1, dm1) = (s.na, s.nb + 1, s.delay - 1);
        self.y_last = y0;
        self.phi[..na].fill(-y0);
        for (k, &uk) in u0.iter().enumerate() {
            self.phi[na + k * nb1..na + (k + 1) * nb1].fill(uk);
            self.u_pending[k * dm1..(k + 1) * dm1].fill(uk);
        }
    }

    /// Past output y(t-1-k) for `k < y_history_len()` (k = 0 is the last pushed y).
    pub fn past_y(&self, k: usize) -> f64 {
        assert!(k < self.y_history_len(), "past_y({k}) out of range");
        if self.spec.na == 0 {
            self.y_last
        } else {
            // φ holds −y exactly; negating again gives the stored bits back.
            -self.phi[k]
        }
    }

    /// Past input u_input(t-1-k) for `k < u_history_len()` (k = 0 is the last pushed u).
    pub fn past_u(&self, input: usize, k: usize) -> f64 {
        assert!(
            input < self.spec.n_inputs && k < self.u_len,
            "past_u({input}, {k}) out of range"
        );
        let dm1 = self.spec.delay - 1;
        if k < dm1 {
            self.u_pending[input * dm1 + k]
        } else {
            self.phi[self.spec.na + input * (self.spec.nb + 1) + k - dm1]
        }
    }

    /// How many past outputs are stored: max(na, 1).
    pub fn y_history_len(&self) -> usize {
        self.spec.na.max(1)
    }

    /// How many past values per input are stored: delay + nb.
    pub fn u_history_len(&self) -> usize {
        self.u_len
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The previous implementation (histories shifted with `copy_within`, φ rebuilt after
    /// every push), kept as the reference of the in-place φ.
    struct Reference {
        spec: ArxSpec,
        y_hist: Vec<f64>,
        u_hist: Vec<f64>,
        u_len: usize,
        phi: Vec<f64>,
    }

    impl Reference {
        fn new(spec: ArxSpec) -> Self {
            let u_len = spec.delay + spec.nb;
            let mut r = Self {
                y_hist: vec![0.0; spec.na.max(1)],
                u_hist: vec![0.0; spec.n_inputs * u_len],
                u_len,
                phi: vec![0.0; spec.n_params()],
                spec,
            };
            r.rebuild_phi();
            r
        }
        fn push(&mut self, y: f64, u: &[f64]) {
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
        fn fill(&mut self, y0: f64, u0: &[f64]) {
            self.y_hist.fill(y0);
            let l = self.u_len;
            for (k, &uk) in u0.iter().enumerate() {
                self.u_hist[k * l..(k + 1) * l].fill(uk);
            }
            self.rebuild_phi();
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

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Over every structure with na ≤ 9, nb ≤ 9 (segments past the straight-line
    /// lengths too), delay 1–3, 1–2 inputs, with and without h: φ, past_y and past_u are
    /// bit for bit those of the reference after every push of a varied stream (signed
    /// zeros, a NaN and an infinity included), and after a fill.
    #[test]
    fn in_place_phi_matches_the_reference() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            match x % 23 {
                0 => -0.0,
                1 => 0.0,
                2 => f64::NAN,
                3 => f64::INFINITY,
                _ => (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
            }
        };
        for na in 0..=9 {
            for nb in 0..=9 {
                for delay in 1..=3 {
                    for n_inputs in 1..=2 {
                        for offset in [false, true] {
                            let spec = ArxSpec {
                                na,
                                nb,
                                delay,
                                n_inputs,
                                offset,
                            };
                            let mut fast = ArxRegressor::new(spec.clone()).unwrap();
                            let mut slow = Reference::new(spec.clone());
                            let check = |fast: &ArxRegressor, slow: &Reference| {
                                assert_eq!(bits(fast.phi()), bits(&slow.phi), "{spec:?}");
                                for k in 0..fast.y_history_len() {
                                    assert_eq!(
                                        fast.past_y(k).to_bits(),
                                        slow.y_hist[k].to_bits(),
                                        "{spec:?} past_y({k})"
                                    );
                                }
                                for i in 0..n_inputs {
                                    for k in 0..fast.u_history_len() {
                                        assert_eq!(
                                            fast.past_u(i, k).to_bits(),
                                            slow.u_hist[i * slow.u_len + k].to_bits(),
                                            "{spec:?} past_u({i}, {k})"
                                        );
                                    }
                                }
                            };
                            check(&fast, &slow);
                            for t in 0..40 {
                                if t == 25 {
                                    let (y0, u0) = (next(), [next(), next()]);
                                    fast.fill(y0, &u0[..n_inputs]);
                                    slow.fill(y0, &u0[..n_inputs]);
                                } else {
                                    let (y, u) = (next(), [next(), next()]);
                                    fast.push(y, &u[..n_inputs]);
                                    slow.push(y, &u[..n_inputs]);
                                }
                                check(&fast, &slow);
                            }
                        }
                    }
                }
            }
        }
    }
}
