//! The GPC control law (3-8)/(3-13): the normal equations (GᵀG + Λ) Δu = Gᵀ(w − f) built
//! directly from the step-response coefficients (G is Toeplitz, never stored), and a
//! small allocation-free Cholesky solver for them.

use super::design::ChannelDesign;

/// The horizons and weights of the cost (3-12) for one output channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelHorizon {
    /// Minimum output horizon N1 (≥ 1).
    pub n1: usize,
    /// Maximum output horizon N2 (≥ N1).
    pub n2: usize,
}

/// Entry of the stacked G of (3-11) for output channel `ch`, step j (1-based) and decision
/// variable `v = l·m + k` (Δu_k(t+l)): g^{ch,k}_{j−1−l}, or 0 before the input acts.
#[inline]
pub fn g_entry(design: &ChannelDesign, j: usize, v: usize) -> f64 {
    let m = design.n_inputs();
    let l = v / m;
    let k = v % m;
    if j > l {
        design.step_response(k)[j - 1 - l]
    } else {
        0.0
    }
}

/// Builds H = GᵀG + Λ (row-major, n×n with n = m·Nu) and r = Gᵀ(w − f) of (3-13).
///
/// `w` is time-major with stride p = `designs.len()`: `w[(j−1)·p + i]` = w_i(t+j).
/// `lambda[k]` weights Δu_k at every step of the control horizon. Allocation-free.
pub fn normal_equations(
    designs: &[ChannelDesign],
    horizons: &[ChannelHorizon],
    nu: usize,
    lambda: &[f64],
    w: &[f64],
    h: &mut [f64],
    r: &mut [f64],
) {
    let p = designs.len();
    let m = designs[0].n_inputs();
    let n = m * nu;
    h[..n * n].fill(0.0);
    r[..n].fill(0.0);
    if nu == 1 {
        // Nu = 1: column k of G is the step response of input k, no index arithmetic.
        for (i, d) in designs.iter().enumerate() {
            let hz = horizons[i];
            let f = d.free_response();
            for j in hz.n1..=hz.n2 {
                let err = w[(j - 1) * p + i] - f[j - 1];
                for k in 0..m {
                    let gk = d.step_response(k)[j - 1];
                    r[k] += gk * err;
                    for k2 in k..m {
                        h[k * n + k2] += gk * d.step_response(k2)[j - 1];
                    }
                }
            }
        }
    } else {
        accumulate_general(designs, horizons, n, w, h, r);
    }
    for v in 0..n {
        h[v * n + v] += lambda[v % m];
        for v2 in 0..v {
            h[v * n + v2] = h[v2 * n + v];
        }
    }
}

/// GᵀG and Gᵀ(w − f) for Nu > 1 (upper triangle of `h`).
fn accumulate_general(
    designs: &[ChannelDesign],
    horizons: &[ChannelHorizon],
    n: usize,
    w: &[f64],
    h: &mut [f64],
    r: &mut [f64],
) {
    let p = designs.len();
    for (i, d) in designs.iter().enumerate() {
        let hz = horizons[i];
        let f = d.free_response();
        for j in hz.n1..=hz.n2 {
            let err = w[(j - 1) * p + i] - f[j - 1];
            for v in 0..n {
                let gv = g_entry(d, j, v);
                if gv == 0.0 {
                    continue;
                }
                r[v] += gv * err;
                for v2 in v..n {
                    h[v * n + v2] += gv * g_entry(d, j, v2);
                }
            }
        }
    }
}

/// Solves H x = r in place for symmetric positive-definite H (row-major n×n) by Cholesky;
/// `r` is overwritten with x and `h` with the factor. Returns false if H is not positive
/// definite or the result is not finite. Allocation-free.
pub fn cholesky_solve(h: &mut [f64], r: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = h[j * n + j];
        for k in 0..j {
            d -= h[j * n + k] * h[j * n + k];
        }
        if !(d.is_finite() && d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        h[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = h[i * n + j];
            for k in 0..j {
                s -= h[i * n + k] * h[j * n + k];
            }
            h[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = r[i];
        for k in 0..i {
            s -= h[i * n + k] * r[k];
        }
        r[i] = s / h[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = r[i];
        for k in (i + 1)..n {
            s -= h[k * n + i] * r[k];
        }
        r[i] = s / h[i * n + i];
    }
    r[..n].iter().all(|x| x.is_finite())
}
