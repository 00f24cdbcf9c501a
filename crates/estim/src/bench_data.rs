//! Deterministic data for the estimator benchmarks: a fixed stream of regression rows with
//! known parameters, from a tiny seeded normal generator (SplitMix64 + Box–Muller, so the
//! library needs no `rand` at run time). The divan benches of this crate and
//! `hydrac_control::bench_cases` (behind `hydrac bench`) use the same rows.

/// Rows in a [`RegressorStream`].
pub const STREAM_ROWS: usize = 1024;

/// The data of the estimator benchmarks (`ud_rls_7`, `ud_rls_19`): [`STREAM_ROWS`]
/// regressors of standard-normal entries and targets y = φᵀθ + 0.01·noise with
/// θ_i = 0.1·i, from a fixed seed. Shared by `cargo bench -p hydrac-estim` and
/// `hydrac_control::bench_cases` (so `hydrac bench` times exactly the divan updates).
#[derive(Debug, Clone)]
pub struct RegressorStream {
    n: usize,
    phis: Vec<f64>,
    ys: Vec<f64>,
}

impl RegressorStream {
    /// The stream for `n` parameters (seeded with `n`).
    pub fn new(n: usize) -> Self {
        let mut rng = NormalGen::new(n as u64);
        let theta: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        let mut phis = Vec::with_capacity(STREAM_ROWS * n);
        let mut ys = Vec::with_capacity(STREAM_ROWS);
        for _ in 0..STREAM_ROWS {
            let row: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            ys.push(row.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>() + 0.01 * rng.next());
            phis.extend_from_slice(&row);
        }
        Self { n, phis, ys }
    }

    /// Row `t` (wrapping at [`STREAM_ROWS`]): (φ, y).
    #[inline]
    pub fn row(&self, t: usize) -> (&[f64], f64) {
        let k = t % STREAM_ROWS;
        (&self.phis[k * self.n..(k + 1) * self.n], self.ys[k])
    }
}

/// Standard-normal numbers from SplitMix64 and the Box–Muller transform (a tiny seeded
/// generator, so the library needs no `rand`).
struct NormalGen {
    state: u64,
    spare: Option<f64>,
}

impl NormalGen {
    fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }

    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits in (0, 1].
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let a = std::f64::consts::TAU * self.uniform();
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regressor_stream_is_standard_normal_with_the_stated_targets() {
        let s = RegressorStream::new(7);
        let (mut sum, mut sq, mut k) = (0.0, 0.0, 0.0);
        for t in 0..STREAM_ROWS {
            let (phi, y) = s.row(t);
            let fit: f64 = phi
                .iter()
                .enumerate()
                .map(|(i, p)| 0.1 * i as f64 * p)
                .sum();
            // Noise 0.01·N(0, 1): 6 σ.
            assert!((y - fit).abs() < 0.06, "row {t}: y {y}, φᵀθ {fit}");
            for p in phi {
                sum += p;
                sq += p * p;
                k += 1.0;
            }
        }
        // 7168 samples: the mean within 4.5/sqrt(k) ≈ 0.05, the variance within 0.1.
        assert!((sum / k).abs() < 0.05, "mean {}", sum / k);
        assert!((sq / k - 1.0).abs() < 0.1, "variance {}", sq / k);
    }
}
