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
//! and the free response is the first two terms. Three passes over j = 1..N2 compute all
//! of it in O(N2 · (na + m·(nb + nc))) with no matrix products and no allocation (see
//! [`ChannelDesign::design`]): the recursion itself with F_j kept in registers, the step
//! responses as vectorizable multiply-adds over the whole horizon, and Γ_j updated from
//! Γ_{j−1} instead of being re-multiplied.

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
    /// ã_1 … ã_nf of Ã = A·Δ (ã_0 = 1 implied), zero beyond ã_{na+1}; length nf.
    at1: Vec<f64>,
    /// B_k padded with `delay − 1` leading zeros, row-major m × (nbp + 1).
    b: Vec<f64>,
    /// C = 1 + c1 q⁻¹ + …, `c[0] = 1`.
    c: Vec<f64>,
    /// Number of F coefficients, max(na + 1, nc).
    nf: usize,
    /// Stored filtered increments per input, max(ngam, nc + 1, 1) (the filter needs nc).
    nds: usize,
    /// F_j of (3-4), nf coefficients plus a trailing 0 (the shift reads one past the end).
    fpoly: Vec<f64>,
    /// `nbp` zeros, then e_0 … e_N2 of (3-4a): the zeros let every step-response and
    /// free-response convolution read e_{i−l} for i < l without a branch.
    epad: Vec<f64>,
    /// Number of Γ coefficients, max(nbp, nc).
    ngam: usize,
    /// b_{m+1} of each input for m = 0..ngam (zero beyond nbp), row-major m × ngam.
    bshift: Vec<f64>,
    /// c_{m+1} for m = 0..ngam (zero beyond nc).
    cshift: Vec<f64>,
    /// Γ_j coefficients per input (ngam + 1 each, the last always 0), updated in j.
    gam: Vec<f64>,
    /// Step response, row-major m × n2: `g[k * n2 + i]` = g_i of input k.
    g: Vec<f64>,
    /// Free response f(t+j) at index j − 1.
    free: Vec<f64>,
    /// y^f(t), y^f(t−1), …, length max(nf, nc + 1).
    yf: Vec<f64>,
    /// Δu_k^f(t−1−i) at `duf[k * nds + i]`.
    duf: Vec<f64>,
    /// u_k^f(t−i) = (u_k / C)(t−i) at `uf[k * (nc + 1) + i]`: the filtered inputs the
    /// estimator is fed when it works on T-filtered data (`t_filter_estimation`).
    uf: Vec<f64>,
    /// u_k^f(t) of the last [`ChannelDesign::filter_inputs`], one per input.
    uf_now: Vec<f64>,
    /// The last raw output y(t) given to [`ChannelDesign::observe`] (or `reset`).
    y_raw: f64,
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
            at1: vec![0.0; nf],
            b: vec![0.0; m * (nbp + 1)],
            c,
            nf,
            nds: ngam.max(nc + 1),
            fpoly: vec![0.0; nf + 1],
            epad: vec![0.0; nbp + n2 + 1],
            ngam,
            bshift: vec![0.0; m * ngam],
            cshift: (0..ngam)
                .map(|i| if i < nc { c_filter[i] } else { 0.0 })
                .collect(),
            gam: vec![0.0; m * (ngam + 1)],
            g: vec![0.0; m * n2],
            free: vec![0.0; n2],
            yf: vec![0.0; nf.max(nc + 1)],
            duf: vec![0.0; m * ngam.max(nc + 1)],
            uf: vec![0.0; m * (nc + 1)],
            uf_now: vec![0.0; m],
            y_raw: 0.0,
        }
    }

    /// A copy with another horizon N2 that keeps the signal histories (for changing N2
    /// between samples). Allocates; not real-time.
    pub fn with_horizon(&self, n2: usize) -> Self {
        Self {
            n2,
            epad: vec![0.0; self.nbp + n2 + 1],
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
        // ã_i = a_i − a_{i−1}, a_0 = 1, a_{na+1} = 0; at1[i − 1] = ã_i.
        let mut prev = 1.0;
        for i in 1..=self.na + 1 {
            let ai = if i <= self.na { a(i) } else { 0.0 };
            self.at1[i - 1] = ai - prev;
            prev = ai;
        }
        let nbp = self.nbp;
        let pad = self.delay_pad;
        for k in 0..self.m {
            let row = &mut self.b[k * (nbp + 1)..(k + 1) * (nbp + 1)];
            row[..pad].fill(0.0);
            for i in pad..=nbp {
                row[i] = b(k, i - pad);
            }
            let ng = self.ngam;
            let sh = &mut self.bshift[k * ng..(k + 1) * ng];
            for (mm, v) in sh.iter_mut().enumerate() {
                *v = if mm < nbp { row[mm + 1] } else { 0.0 };
            }
        }
    }

    /// Fills the histories for a plant at rest at output `y0` (Δu = 0 in the past).
    pub fn reset(&mut self, y0: f64) {
        let csum: f64 = self.c.iter().sum();
        self.yf.fill(y0 / csum);
        self.duf.fill(0.0);
        self.y_raw = y0;
    }

    /// Fills the filtered-input histories for inputs at rest at `u0` (u^f = u0 / C(1)),
    /// for an estimator fed T-filtered data. Returns u^f(0), one per input.
    pub fn reset_inputs(&mut self, u0: &[f64]) -> &[f64] {
        let csum: f64 = self.c.iter().sum();
        let n = self.c.len();
        for (k, (h, now)) in self
            .uf
            .chunks_exact_mut(n)
            .zip(&mut self.uf_now)
            .enumerate()
        {
            let v = u0.get(k).copied().unwrap_or(0.0) / csum;
            h.fill(v);
            *now = v;
        }
        &self.uf_now
    }

    /// Filters the commands u_k(t) of this sample by 1/C and returns u_k^f(t), one per
    /// input (the estimator's input data when it works on T-filtered data). Call once per
    /// sample. Allocation-free.
    pub fn filter_inputs(&mut self, u: &[f64]) -> &[f64] {
        let n = self.c.len();
        for ((h, now), &uk) in self.uf.chunks_exact_mut(n).zip(&mut self.uf_now).zip(u) {
            shift_in(h, uk);
            let mut v = uk;
            for i in 1..n {
                v -= self.c[i] * h[i];
            }
            h[0] = v;
            *now = v;
        }
        &self.uf_now
    }

    /// y^f(t) = (y / C)(t), valid after [`ChannelDesign::observe`].
    pub fn filtered_output(&self) -> f64 {
        self.yf[0]
    }

    /// y^f at rest at output `y0`: y0 / C(1).
    pub fn filtered_level(&self, y0: f64) -> f64 {
        y0 / self.c.iter().sum::<f64>()
    }

    /// The last raw output given to [`ChannelDesign::observe`] or `reset`.
    pub fn last_output(&self) -> f64 {
        self.y_raw
    }

    /// Records y(t) at the start of sample t: shifts the history and filters y by 1/C.
    /// Allocation-free.
    pub fn observe(&mut self, y: f64) {
        self.y_raw = y;
        shift_in(&mut self.yf, y);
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
        for (h, &duk) in self.duf.chunks_exact_mut(ng).zip(&du[..self.m]) {
            shift_in(h, duk);
            let mut v = duk;
            for i in 1..self.c.len() {
                v -= self.c[i] * h[i];
            }
            h[0] = v;
        }
    }

    /// Solves (3-4) for j = 1..N2 from the loaded model and computes the step responses
    /// (3-5b) and the free response f of (3-6). Allocation-free,
    /// O(N2·(na + m·nb + m·nc)).
    ///
    /// Three passes over j, each a tight loop:
    ///
    /// 1. The Diophantine recursion (3-4): F₁ = q(C − Ã), e_j = F_j,0,
    ///    F_{j+1} = q(F_j − e_j Ã), and the output part of the free response F_j y^f(t).
    /// 2. The step responses g^k_i = Σ_l e_{i−l} b^k_l − Σ_{l≥1} c_l g^k_{i−l} (the future
    ///    part of E_j B = G_j C + q⁻ʲ Γ_j), a convolution of e with each B: one
    ///    multiply-add over i per coefficient b^k_l.
    /// 3. The input part of the free response, Γ_j Δu^f(t−1), with Γ_j updated from
    ///    Γ_{j−1}: E_jB = E_{j−1}B + e_{j−1} q^{−(j−1)} B and
    ///    G_jC = G_{j−1}C + g_{j−1} q^{−(j−1)} C give
    ///    γ_{j,m} = γ_{j−1,m+1} + e_{j−1} b_{m+1} − g_{j−1} c_{m+1}, with Γ_0 = 0, instead
    ///    of re-multiplying E_j B. For one or two inputs and up to 8 coefficients Γ_j is
    ///    held in exact-size arrays that stay in registers.
    ///
    /// Pass 2 runs over j with no dependence between iterations, so it vectorizes; pass 1
    /// is the serial chain e_j → F_{j+1} (one multiply and one subtraction per j). The
    /// operations and their order are those of the earlier single-pass form (the padding
    /// of the fixed arrays only adds exact zeros), so the rounding is the same. That is on
    /// purpose: the adaptive closed loops amplify rounding (a closed-form rewrite of pass
    /// 3, equal up to round-off and passing the 1e-10 prediction tests, moved the thesis'
    /// fig. 4-25 MIMO square from under 5 mm to 21 mm RMS error).
    pub fn design(&mut self) {
        let nf = self.nf;
        let n2 = self.n2;
        let nbp = self.nbp;
        let nc = self.c.len() - 1;
        let m = self.m;
        // Pass 1: F_1 = q(C − Ã), coefficient i is c_{i+1} − ã_{i+1}; then (3-4).
        for i in 0..nf {
            let ci = if i < nc { self.c[i + 1] } else { 0.0 };
            self.fpoly[i] = ci - self.at1[i];
        }
        self.fpoly[nf] = 0.0;
        {
            let e = &mut self.epad[nbp..nbp + n2 + 1];
            e[0] = 1.0;
            let (fp, at, yf) = (&self.fpoly[..nf], &self.at1[..nf], &self.yf[..nf]);
            let (free, e) = (&mut self.free[..n2], &mut e[1..]);
            match nf {
                0..=4 => diophantine_fixed::<4>(fp, at, yf, free, e),
                5..=8 => diophantine_fixed::<8>(fp, at, yf, free, e),
                9..=16 => diophantine_fixed::<16>(fp, at, yf, free, e),
                _ => diophantine_slice(&mut self.fpoly, at, yf, free, e),
            }
        }
        // Pass 2: step responses (3-5b), g^k_i = Σ_l b^k_l e_{i−l}, as one axpy over i per
        // b coefficient (the leading delay zeros of B are skipped); then the C division
        // when the T-filter is on.
        let np1 = nbp + 1;
        let pad = self.delay_pad;
        for (grow, brow) in self.g.chunks_exact_mut(n2).zip(self.b.chunks_exact(np1)) {
            grow.fill(0.0);
            for l in pad..np1 {
                let bl = brow[l];
                for (gk, e) in grow.iter_mut().zip(&self.epad[nbp - l..]) {
                    *gk += bl * e;
                }
            }
            if nc > 0 {
                for kk in 1..n2 {
                    let mut s = grow[kk];
                    for i in 1..=nc.min(kk) {
                        s -= self.c[i] * grow[kk - i];
                    }
                    grow[kk] = s;
                }
            }
        }
        // Pass 3: the input part of the free response, Γ_j Δu^f(t−1), with Γ_j updated
        // from Γ_{j−1}: γ_{j,m} = γ_{j−1,m+1} + e_{j−1} b_{m+1} − g_{j−1} c_{m+1}, Γ_0 = 0.
        let ng = self.ngam;
        let nds = self.nds;
        {
            let e = &self.epad[nbp..nbp + n2 + 1];
            let (bsh, csh, duf, g) = (
                &self.bshift[..],
                &self.cshift[..],
                &self.duf[..],
                &self.g[..],
            );
            let free = &mut self.free[..n2];
            let args = GammaArgs {
                ng,
                nds,
                n2,
                bsh,
                csh,
                duf,
                e,
                g,
            };
            // Exact sizes (no padding) for one and two inputs and up to 8 coefficients.
            macro_rules! dispatch {
                ($(($mm:literal, $n:literal)),*) => {
                    match (m, ng) {
                        $(($mm, $n) => gamma_fixed::<$n, $mm>(&args, free),)*
                        _ => gamma_slice(&args, &mut self.gam, m, free),
                    }
                };
            }
            dispatch!(
                (1, 1),
                (1, 2),
                (1, 3),
                (1, 4),
                (1, 5),
                (1, 6),
                (1, 7),
                (1, 8),
                (2, 1),
                (2, 2),
                (2, 3),
                (2, 4),
                (2, 5),
                (2, 6),
                (2, 7),
                (2, 8)
            );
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
        &self.epad[self.nbp..]
    }

    /// The leading (un-padded) b0 coefficient of input `k` as loaded.
    pub fn b0(&self, k: usize) -> f64 {
        self.b[k * (self.nbp + 1) + self.delay_pad]
    }
}

/// Shifts `h` one place towards the end (dropping the oldest value) and stores `v` at 0.
/// The histories are a few elements long: an element loop beats a `memmove` call.
#[inline]
fn shift_in(h: &mut [f64], v: f64) {
    for i in (1..h.len()).rev() {
        h[i] = h[i - 1];
    }
    if let Some(h0) = h.first_mut() {
        *h0 = v;
    }
}

/// Pass 1 of [`ChannelDesign::design`] with F_j held in a fixed array of `N >= nf`
/// coefficients (zero beyond nf), so it stays in registers: the recursion's only serial
/// dependency is e_j = F_j,0 → F_{j+1}, one multiply and one subtraction per j.
///
/// Writes F_j y^f(t) to `free[j − 1]` and e_j to `e[j − 1]` for j = 1..=free.len().
#[inline]
fn diophantine_fixed<const N: usize>(
    f1: &[f64],
    at: &[f64],
    yf: &[f64],
    free: &mut [f64],
    e: &mut [f64],
) {
    let nf = f1.len();
    let mut f = [0.0; N];
    let mut a = [0.0; N];
    let mut y = [0.0; N];
    f[..nf].copy_from_slice(f1);
    a[..nf].copy_from_slice(at);
    y[..nf].copy_from_slice(yf);
    for (fj, ej_out) in free.iter_mut().zip(e.iter_mut()) {
        let mut s = 0.0;
        for i in 0..N {
            s += f[i] * y[i];
        }
        *fj = s;
        // e_j = F_j,0 (3-4a); F_{j+1} = q[F_j − e_j Ã] (3-4b).
        let ej = f[0];
        *ej_out = ej;
        for i in 0..N - 1 {
            f[i] = f[i + 1] - ej * a[i];
        }
        f[N - 1] = -ej * a[N - 1];
    }
}

/// Pass 1 of [`ChannelDesign::design`] for long F (nf > 16): the same recursion on the
/// stored `fpoly` (nf coefficients and a trailing 0).
fn diophantine_slice(fpoly: &mut [f64], at: &[f64], yf: &[f64], free: &mut [f64], e: &mut [f64]) {
    let nf = at.len();
    let fp = &mut fpoly[..nf + 1];
    for (fj, ej_out) in free.iter_mut().zip(e.iter_mut()) {
        *fj = fp[..nf].iter().zip(yf).map(|(a, b)| a * b).sum();
        let ej = fp[0];
        *ej_out = ej;
        for i in 0..nf {
            fp[i] = fp[i + 1] - ej * at[i];
        }
    }
}

/// The inputs of pass 3 of [`ChannelDesign::design`].
struct GammaArgs<'a> {
    /// Number of Γ coefficients per input.
    ng: usize,
    /// Stride of `duf`.
    nds: usize,
    n2: usize,
    /// b_{m+1} per input, row-major m × ng.
    bsh: &'a [f64],
    /// c_{m+1}, ng values.
    csh: &'a [f64],
    /// Filtered past increments, m × nds.
    duf: &'a [f64],
    /// e_0 … e_N2.
    e: &'a [f64],
    /// Step responses, m × n2.
    g: &'a [f64],
}

/// Pass 3 of [`ChannelDesign::design`] with Γ_j of each of the `M` inputs in a fixed array
/// of `N = ng` coefficients, so it stays in registers. Adds Γ_j Δu^f(t−1) to
/// `free[j − 1]` in the same order of operations as [`gamma_slice`], so both give
/// identical results.
#[inline]
fn gamma_fixed<const N: usize, const M: usize>(a: &GammaArgs<'_>, free: &mut [f64]) {
    let ng = a.ng;
    debug_assert_eq!(ng, N);
    let mut b = [[0.0; N]; M];
    let mut h = [[0.0; N]; M];
    let mut c = [0.0; N];
    for k in 0..M {
        b[k][..ng].copy_from_slice(&a.bsh[k * ng..(k + 1) * ng]);
        h[k][..ng].copy_from_slice(&a.duf[k * a.nds..k * a.nds + ng]);
    }
    c[..ng].copy_from_slice(&a.csh[..ng]);
    let mut gam = [[0.0; N]; M];
    for (j, fo) in free.iter_mut().enumerate() {
        let ejm1 = a.e[j];
        let mut fj = *fo;
        for k in 0..M {
            let gprev = a.g[k * a.n2 + j];
            for mm in 0..N {
                let next = if mm + 1 < N { gam[k][mm + 1] } else { 0.0 };
                let v = next + ejm1 * b[k][mm] - gprev * c[mm];
                gam[k][mm] = v;
                fj += v * h[k][mm];
            }
        }
        *fo = fj;
    }
}

/// Pass 3 of [`ChannelDesign::design`] for any m and ng, on the stored `gam`
/// (m × (ng + 1), the last coefficient of each input always 0).
fn gamma_slice(a: &GammaArgs<'_>, gam: &mut [f64], m: usize, free: &mut [f64]) {
    let ng = a.ng;
    gam.fill(0.0);
    for (j, fo) in free.iter_mut().enumerate() {
        let ejm1 = a.e[j];
        let mut fj = *fo;
        for k in 0..m {
            let bsh = &a.bsh[k * ng..(k + 1) * ng];
            let gprev = a.g[k * a.n2 + j];
            let gk = &mut gam[k * (ng + 1)..(k + 1) * (ng + 1)];
            let h = &a.duf[k * a.nds..k * a.nds + ng];
            for mm in 0..ng {
                let v = gk[mm + 1] + ejm1 * bsh[mm] - gprev * a.csh[mm];
                gk[mm] = v;
                fj += v * h[mm];
            }
        }
        *fo = fj;
    }
}
