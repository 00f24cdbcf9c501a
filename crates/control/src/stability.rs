//! Where the poles of an estimated model lie: the Schur–Cohn (Jury) step-down test of
//! whether every root of A(z) = z^n + a1 z^(n−1) + … + an lies strictly inside a circle of
//! radius r, in O(n²) operations and without allocating (the caller owns the scratch).
//!
//! The test scales the polynomial to A(r w)/rⁿ = wⁿ + (a1/r) w^(n−1) + … + an/rⁿ, whose
//! roots are those of A divided by r, and runs the backward Levinson recursion on it: with
//! k = the constant coefficient of the monic degree-m polynomial p, the degree-(m−1)
//! polynomial q_i = (p_i − k p_(m−i)) / (1 − k²) has all its roots inside the unit circle
//! together with p if and only if |k| < 1. The roots are all inside exactly when every
//! such |k| < 1.
//!
//! Used by GPC's optional model-admissibility check (`pole_radius_max` of a channel): a
//! joint or force model sampled at 1 ms has its poles near z = 1, and an estimate with a
//! pole well outside (say at 1.10, a growth of 10 % per sample) is a transient of the
//! estimator, not the plant, which a long-range prediction would extrapolate.

/// Whether every root of z^n + a[0] z^(n−1) + … + a[n−1] lies strictly inside the circle of
/// radius `radius` (> 0). `scratch` must hold at least `a.len() + 1` values. A degree-0
/// polynomial (empty `a`) has no roots and passes. Non-finite input fails.
pub fn roots_within(a: &[f64], radius: f64, scratch: &mut [f64]) -> bool {
    let n = a.len();
    if !(radius > 0.0 && radius.is_finite()) {
        return false;
    }
    let p = &mut scratch[..n + 1];
    p[0] = 1.0;
    let mut scale = 1.0;
    for (pi, &ai) in p[1..].iter_mut().zip(a) {
        scale /= radius;
        *pi = ai * scale;
        if !pi.is_finite() {
            return false;
        }
    }
    for m in (1..=n).rev() {
        let k = p[m];
        let den = 1.0 - k * k;
        // |k| >= 1 (or NaN): a root on or outside the circle.
        if den.is_nan() || den <= 0.0 {
            return false;
        }
        // In place, pairing i with m − i so each pair is read before either is written.
        let (mut i, mut j) = (1, m - 1);
        while i < j {
            let (pi, pj) = (p[i], p[j]);
            p[i] = (pi - k * pj) / den;
            p[j] = (pj - k * pi) / den;
            i += 1;
            j -= 1;
        }
        if i == j {
            p[i] = (p[i] - k * p[i]) / den;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Largest root modulus by the companion matrix's eigenvalues (independent reference).
    fn max_root_modulus(a: &[f64]) -> f64 {
        let n = a.len();
        let mut c = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            c[(0, j)] = -a[j];
        }
        for i in 1..n {
            c[(i, i - 1)] = 1.0;
        }
        c.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// Monic coefficients [a1..an] of the polynomial with the given real roots and
    /// complex-conjugate pairs (modulus, angle).
    fn from_roots(real: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
        let mut p = vec![1.0];
        let mut mul = |q: &[f64]| {
            let mut r = vec![0.0; p.len() + q.len() - 1];
            for (i, pi) in p.iter().enumerate() {
                for (j, qj) in q.iter().enumerate() {
                    r[i + j] += pi * qj;
                }
            }
            p = r;
        };
        for &x in real {
            mul(&[1.0, -x]);
        }
        for &(m, th) in pairs {
            mul(&[1.0, -2.0 * m * th.cos(), m * m]);
        }
        p[1..].to_vec()
    }

    #[test]
    fn agrees_with_companion_eigenvalues() {
        let mut scratch = [0.0; 16];
        // A small deterministic generator: many polynomials of degree 1..8, roots spread
        // on both sides of the test radii.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = 0;
        for _ in 0..4000 {
            let n = 1 + (next() * 8.0) as usize;
            let a: Vec<f64> = (0..n).map(|_| (next() - 0.5) * 4.0).collect();
            let m = max_root_modulus(&a);
            for r in [0.5, 1.0, 1.02, 1.5] {
                // Skip the borderline, where rounding decides.
                if (m - r).abs() < 1e-6 {
                    continue;
                }
                assert_eq!(
                    roots_within(&a, r, &mut scratch),
                    m < r,
                    "a = {a:?}, max |z| = {m}, r = {r}"
                );
                checked += 1;
            }
        }
        assert!(checked > 15_000);
    }

    #[test]
    fn known_models() {
        let mut scratch = [0.0; 8];
        // (4-7)'s denominator: poles at 1 (the integrator) and a pair of modulus < 1.
        let a47 = [-2.965052, 2.938502, -0.973449];
        let m = max_root_modulus(&a47);
        assert!(m > 0.99 && m < 1.01, "{m}");
        assert!(roots_within(&a47, 1.02, &mut scratch));
        // The transient estimate of Fig. 5-23's trace, a pole at 1.10.
        let bad = from_roots(&[1.10, 0.5], &[(0.9, 0.3)]);
        assert!(!roots_within(&bad, 1.02, &mut scratch));
        assert!(roots_within(&bad, 1.11, &mut scratch));
        // A pole exactly on the circle is not strictly inside.
        assert!(!roots_within(&from_roots(&[1.0], &[]), 1.0, &mut scratch));
        assert!(roots_within(&[], 1.0, &mut scratch));
        assert!(!roots_within(&[f64::NAN], 1.0, &mut scratch));
        assert!(!roots_within(&[0.1], 0.0, &mut scratch));
    }
}
