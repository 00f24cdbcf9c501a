//! The per-output GPC design: the Diophantine recursion (3-4) on the differenced model,
//! the step-response coefficients (3-5b), and the free response f of (3-6), with Clarke's
//! optional T-filter (C polynomial).
//!
//! # The model and the forcing term h
//!
//! The estimators identify the non-differenced ARX model (4-4)/(4-16)/(5-11):
//!
//! ```text
//! A(q⁻¹) y(t) = Σ_k B_k(q⁻¹) u_k(t − d) + h
//! ```
//!
//! Applying Δ = 1 − q⁻¹ to both sides removes a constant (or slowly varying) h, which gives
//! the CARIMA form (3-1) that GPC designs on:
//!
//! ```text
//! Ã(q⁻¹) y(t) = Σ_k B_k(q⁻¹) Δu_k(t − d) + C(q⁻¹) ξ(t),   Ã = A·Δ.
//! ```
//!
//! So h is estimated (it keeps a and b unbiased under gravity) but it does **not** enter
//! the design. The free response computed here from Ã is *not* the forward simulation of
//! the ARX model with the estimated h: it equals that simulation with h replaced by
//! `h + ε(t)`, where `ε(t) = y(t) − ŷ(t | t−1)` is the current one-step model error. When
//! the model is exact (ε = 0) the two coincide (tested to 1e-10). When it is not, the
//! difference is the disturbance estimate that gives GPC its integral action: any constant
//! error in h, a or b is seen in y(t) and carried into every prediction, so the steady
//! state is offset-free.
//!
//! # The recursion
//!
//! With C = 1 + c₁q⁻¹ + … (C = 1 without the T-filter) the Diophantine identity
//! C = E_j Ã + q⁻ʲ F_j is solved by (3-4): F₁ = q(C − Ã), e_j = F_j,0,
//! F_{j+1} = q(F_j − e_j Ã), E_{j+1} = E_j + e_j q⁻ʲ. With C = 1 this is exactly (3-4c,d).
//! The second identity E_j B = G_j C + q⁻ʲ Γ_j splits E_j B into the future part G_j, whose
//! coefficients g_0 … g_{j−1} are the step response (the columns of G), and the past part
//! Γ_j acting on the filtered past increments. The j-step predictor is
//!
//! ```text
//! ŷ(t+j) = F_j y^f(t) + Γ_j Δu^f(t−1) + Σ_{k<j} g_k Δu(t+j−1−k),  y^f = y / C, Δu^f = Δu / C
//! ```
//!
//! and the free response is the first two terms. One pass over j = 1..N2 computes all of
//! it in O(N2 · (na + m·(nb + nc))) with no matrix products and no allocation: Γ_j is
//! updated from Γ_{j−1} (see [`ChannelDesign::design`]) instead of being re-multiplied.

/// The GPC design of one output channel with `m` inputs (SISO: m = 1).
///
/// Holds the filtered signal histories it needs and, after [`ChannelDesign::design`], the
/// step-response coefficients g_k of each input and the free response f(t+1..t+N2).
#[derive(Debug, Clone)]
pub struct ChannelDesign {
    na: usize,
    /// Highest b index after padding the delay: B has `nbp + 1` coefficients per input.
    nbp: usize,
    /// delay − 1 leading zeros in each B row.
    delay_pad: usize,
    m: usize,
    n2: usize,
    /// Ã = A·Δ, `atil[0] = 1`, length na + 2.
    atil: Vec<f64>,
    /// B_k padded with `delay − 1` leading zeros, row-major m × (nbp + 1).
    b: Vec<f64>,
    /// C = 1 + c1 q⁻¹ + …, `c[0] = 1`.
    c: Vec<f64>,
    /// Number of F coefficients, max(na + 1, nc).
    nf: usize,
    /// Number of Γ coefficients, max(nbp, nc).
    ngam: usize,
    /// Stored filtered increments per input, max(ngam, nc + 1, 1) (the filter needs nc).
    nds: usize,
    fpoly: Vec<f64>,
    e: Vec<f64>,
    /// Step response, row-major m × n2: `g[k * n2 + i]` = g_i of input k.
    g: Vec<f64>,
    /// Free response f(t+j) at index j − 1.
    free: Vec<f64>,
    /// Γ_j coefficients per input (ngam + 1 each, the last always 0), updated in j.
    gam: Vec<f64>,
    /// y^f(t), y^f(t−1), …, length max(nf, nc + 1).
    yf: Vec<f64>,
    /// Δu_k^f(t−1−i) at `duf[k * nds + i]`.
    duf: Vec<f64>,
}

impl ChannelDesign {
    /// A design for an output with `na` a-coefficients, `nb + 1` b-coefficients per input
    /// (b0..b_nb) on `m` inputs with pure delay `delay >= 1`, horizon `n2`, and the T-filter
    /// `c_filter` = [c1, c2, …] (empty for no filter).
    pub fn new(na: usize, nb: usize, delay: usize, m: usize, n2: usize, c_filter: &[f64]) -> Self {
        let nbp = nb + delay.max(1) - 1;
        let nc = c_filter.len();
        let nf = (na + 1).max(nc);
        let ngam = nbp.max(nc);
        let mut c = vec![0.0; nc + 1];
        c[0] = 1.0;
        c[1..].copy_from_slice(c_filter);
        Self {
            na,
            nbp,
            delay_pad: delay.max(1) - 1,
            m,
            n2,
            atil: vec![0.0; na + 2],
            b: vec![0.0; m * (nbp + 1)],
            c,
            nf,
            ngam,
            nds: ngam.max(nc + 1),
            fpoly: vec![0.0; nf + 1],
            e: vec![0.0; n2 + 1],
            g: vec![0.0; m * n2],
            free: vec![0.0; n2],
            gam: vec![0.0; m * (ngam + 1)],
            yf: vec![0.0; nf.max(nc + 1)],
            duf: vec![0.0; m * ngam.max(nc + 1)],
        }
    }

    /// A copy with another horizon N2 that keeps the signal histories (for changing N2
    /// between samples). Allocates; not real-time.
    pub fn with_horizon(&self, n2: usize) -> Self {
        Self {
            n2,
            e: vec![0.0; n2 + 1],
            g: vec![0.0; self.m * n2],
            free: vec![0.0; n2],
            ..self.clone()
        }
    }

    /// Number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.m
    }

    /// The maximum output horizon N2 this design predicts to.
    pub fn n2(&self) -> usize {
        self.n2
    }

    /// Loads the model: `a(i)` returns a_i for i = 1..=na, `b(k, i)` returns b_i of input k
    /// (i = 0..=nb, before delay padding). Forms Ã = A·Δ. Allocation-free.
    pub fn set_model(&mut self, a: impl Fn(usize) -> f64, b: impl Fn(usize, usize) -> f64) {
        // Ã_i = a_i − a_{i−1}, a_0 = 1, a_{na+1} = 0.
        let mut prev = 1.0;
        self.atil[0] = 1.0;
        for i in 1..=self.na + 1 {
            let ai = if i <= self.na { a(i) } else { 0.0 };
            self.atil[i] = ai - prev;
            prev = ai;
        }
        let nbp = self.nbp;
        let pad = self.delay_pad;
        for k in 0..self.m {
            let row = &mut self.b[k * (nbp + 1)..(k + 1) * (nbp + 1)];
            row.fill(0.0);
            for i in pad..=nbp {
                row[i] = b(k, i - pad);
            }
        }
    }

    /// Fills the histories for a plant at rest at output `y0` (Δu = 0 in the past).
    pub fn reset(&mut self, y0: f64) {
        let csum: f64 = self.c.iter().sum();
        self.yf.fill(y0 / csum);
        self.duf.fill(0.0);
    }

    /// Records y(t) at the start of sample t: shifts the history and filters y by 1/C.
    /// Allocation-free.
    pub fn observe(&mut self, y: f64) {
        let len = self.yf.len();
        self.yf.copy_within(0..len - 1, 1);
        let mut v = y;
        for i in 1..self.c.len() {
            v -= self.c[i] * self.yf[i];
        }
        self.yf[0] = v;
    }

    /// Records the increments Δu_k(t) applied at sample t (after the law), filtered by 1/C.
    /// Allocation-free.
    pub fn record_increments(&mut self, du: &[f64]) {
        let ng = self.nds;
        for k in 0..self.m {
            let h = &mut self.duf[k * ng..(k + 1) * ng];
            h.copy_within(0..ng - 1, 1);
            let mut v = du[k];
            for i in 1..self.c.len() {
                v -= self.c[i] * h[i];
            }
            h[0] = v;
        }
    }

    /// Solves (3-4) for j = 1..N2 from the loaded model and computes the step responses
    /// (3-5b) and the free response f of (3-6). Allocation-free, O(N2·(na + m·(nb+nc))).
    pub fn design(&mut self) {
        let nf = self.nf;
        let ng = self.ngam;
        let nds = self.nds;
        let n2 = self.n2;
        let nbp = self.nbp;
        let nc = self.c.len() - 1;
        let na1 = self.na + 1;
        // F_1 = q(C − Ã): coefficient i is c_{i+1} − ã_{i+1}.
        for i in 0..nf {
            let ci = if i < nc { self.c[i + 1] } else { 0.0 };
            let ai = if i < na1 { self.atil[i + 1] } else { 0.0 };
            self.fpoly[i] = ci - ai;
        }
        self.fpoly[nf] = 0.0;
        self.e[0] = 1.0;
        self.gam.fill(0.0);
        for j in 1..=n2 {
            // Step-response coefficient g_{j−1} of every input, (3-5b) with the C division.
            let kk = j - 1;
            for k in 0..self.m {
                let brow = &self.b[k * (nbp + 1)..(k + 1) * (nbp + 1)];
                let grow = &mut self.g[k * n2..(k + 1) * n2];
                let mut s = 0.0;
                for i in 0..=nbp.min(kk) {
                    s += self.e[kk - i] * brow[i];
                }
                for i in 1..=nc.min(kk) {
                    s -= self.c[i] * grow[kk - i];
                }
                grow[kk] = s;
            }
            // Γ_j from Γ_{j−1}: E_jB = E_{j−1}B + e_{j−1} q^{−(j−1)} B and
            // G_jC = G_{j−1}C + g_{j−1} q^{−(j−1)} C give
            // γ_{j,m} = γ_{j−1,m+1} + e_{j−1} b_{m+1} − g_{j−1} c_{m+1}, with Γ_0 = 0.
            // Then f(t+j) = F_j y^f(t) + Γ_j Δu^f(t−1).
            let mut fj = 0.0;
            for i in 0..nf {
                fj += self.fpoly[i] * self.yf[i];
            }
            let ejm1 = self.e[j - 1];
            for k in 0..self.m {
                let brow = &self.b[k * (nbp + 1)..(k + 1) * (nbp + 1)];
                let gprev = self.g[k * n2 + j - 1];
                let gam = &mut self.gam[k * (ng + 1)..(k + 1) * (ng + 1)];
                let h = &self.duf[k * nds..k * nds + ng];
                for mm in 0..ng {
                    let bm = if mm < nbp { brow[mm + 1] } else { 0.0 };
                    let cm = if mm < nc { self.c[mm + 1] } else { 0.0 };
                    let v = gam[mm + 1] + ejm1 * bm - gprev * cm;
                    gam[mm] = v;
                    fj += v * h[mm];
                }
            }
            self.free[j - 1] = fj;
            // e_j = F_j,0 (3-4a); F_{j+1} = q[F_j − e_j Ã] (3-4b).
            let ej = self.fpoly[0];
            self.e[j] = ej;
            for i in 0..nf {
                let ai = if i < na1 { self.atil[i + 1] } else { 0.0 };
                self.fpoly[i] = self.fpoly[i + 1] - ej * ai;
            }
        }
    }

    /// The step-response coefficients g_0..g_{N2−1} of input `k` (the first column of G
    /// for that input), valid after [`ChannelDesign::design`].
    pub fn step_response(&self, k: usize) -> &[f64] {
        &self.g[k * self.n2..(k + 1) * self.n2]
    }

    /// The free response f(t+1)..f(t+N2), valid after [`ChannelDesign::design`].
    pub fn free_response(&self) -> &[f64] {
        &self.free
    }

    /// The coefficients e_0..e_{N2} of E_{N2+1} from (3-4a), valid after design.
    pub fn e_coefficients(&self) -> &[f64] {
        &self.e
    }

    /// The leading (un-padded) b0 coefficient of input `k` as loaded.
    pub fn b0(&self, k: usize) -> f64 {
        self.b[k * (self.nbp + 1) + self.delay_pad]
    }
}
