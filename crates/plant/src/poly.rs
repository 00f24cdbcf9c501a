//! Real polynomials and rational transfer functions in descending powers of the variable
//! (`[c_n, ..., c_1, c_0]` means `c_n s^n + ... + c_0`), the convention of `hydrac linearize`.
//!
//! Only what the closed-form transfer functions of chapters 2 and 6 need: products, sums,
//! exact cancellation of common factors `s^k`, evaluation at a complex point.

/// A polynomial in descending powers: `c[0] s^n + ... + c[n]`.
pub type Poly = Vec<f64>;

/// Removes leading exact zeros (keeps at least one coefficient).
pub fn trim(mut p: Poly) -> Poly {
    while p.len() > 1 && p[0] == 0.0 {
        p.remove(0);
    }
    if p.is_empty() {
        p.push(0.0);
    }
    p
}

/// Product of two polynomials.
pub fn mul(a: &[f64], b: &[f64]) -> Poly {
    if a.is_empty() || b.is_empty() {
        return vec![0.0];
    }
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Sum of two polynomials (aligned at the constant term).
pub fn add(a: &[f64], b: &[f64]) -> Poly {
    let n = a.len().max(b.len());
    let mut out = vec![0.0; n];
    for (k, x) in a.iter().rev().enumerate() {
        out[n - 1 - k] += x;
    }
    for (k, y) in b.iter().rev().enumerate() {
        out[n - 1 - k] += y;
    }
    trim(out)
}

/// Difference `a - b`.
pub fn sub(a: &[f64], b: &[f64]) -> Poly {
    add(a, &scale(b, -1.0))
}

/// `k * a`.
pub fn scale(a: &[f64], k: f64) -> Poly {
    a.iter().map(|x| x * k).collect()
}

/// Value at the complex point `s = re + j im`, returned as `(re, im)` (Horner).
pub fn eval_c(p: &[f64], re: f64, im: f64) -> (f64, f64) {
    let (mut yr, mut yi) = (0.0, 0.0);
    for &c in p {
        let nr = yr * re - yi * im + c;
        let ni = yr * im + yi * re;
        yr = nr;
        yi = ni;
    }
    (yr, yi)
}

/// A SISO rational transfer function `num(s)/den(s)`, both in descending powers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tf {
    /// Numerator, descending powers.
    pub num: Poly,
    /// Denominator, descending powers.
    pub den: Poly,
}

impl Tf {
    /// Builds `num/den`, trimming leading zeros and cancelling common factors `s^k`
    /// (exact trailing zeros of both polynomials); a zero numerator gives `0/1`.
    pub fn new(num: Poly, den: Poly) -> Self {
        let mut num = trim(num);
        let mut den = trim(den);
        if num.iter().all(|c| *c == 0.0) {
            return Tf {
                num: vec![0.0],
                den: vec![1.0],
            };
        }
        while num.len() > 1
            && den.len() > 1
            && num[num.len() - 1] == 0.0
            && den[den.len() - 1] == 0.0
        {
            num.pop();
            den.pop();
        }
        Tf { num, den }
    }

    /// The same transfer function with a monic denominator (leading coefficient 1).
    pub fn monic(&self) -> Tf {
        let k = self.den[0];
        Tf {
            num: scale(&self.num, 1.0 / k),
            den: scale(&self.den, 1.0 / k),
        }
    }

    /// Frequency response at `s = j omega`, as `(re, im)`.
    pub fn freq(&self, omega_rad_s: f64) -> (f64, f64) {
        let (nr, ni) = eval_c(&self.num, 0.0, omega_rad_s);
        let (dr, di) = eval_c(&self.den, 0.0, omega_rad_s);
        let d2 = dr * dr + di * di;
        ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2)
    }

    /// Static gain `num(0)/den(0)` (infinite for a pole at the origin).
    pub fn dc_gain(&self) -> f64 {
        self.num[self.num.len() - 1] / self.den[self.den.len() - 1]
    }

    /// Largest relative difference of the frequency responses of `self` and `other`
    /// over the given frequencies, `|G1 - G2| / |G2|`.
    pub fn max_rel_freq_diff(&self, other: &Tf, omegas_rad_s: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for &w in omegas_rad_s {
            let (ar, ai) = self.freq(w);
            let (br, bi) = other.freq(w);
            let d = ((ar - br).powi(2) + (ai - bi).powi(2)).sqrt();
            let m = (br * br + bi * bi).sqrt();
            worst = worst.max(d / m);
        }
        worst
    }
}

/// A 2x2 matrix of polynomials, for the MIMO closed forms (2-43), (2-46), (2-51).
pub type PolyMat2 = [[Poly; 2]; 2];

/// Determinant of a 2x2 polynomial matrix.
pub fn det2(m: &PolyMat2) -> Poly {
    sub(&mul(&m[0][0], &m[1][1]), &mul(&m[0][1], &m[1][0]))
}

/// Adjugate of a 2x2 polynomial matrix: `[[m11, -m01], [-m10, m00]]`.
pub fn adj2(m: &PolyMat2) -> PolyMat2 {
    [
        [m[1][1].clone(), scale(&m[0][1], -1.0)],
        [scale(&m[1][0], -1.0), m[0][0].clone()],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_sum_match_hand_expansion() {
        // (s + 2)(s - 3) = s^2 - s - 6
        assert_eq!(mul(&[1.0, 2.0], &[1.0, -3.0]), vec![1.0, -1.0, -6.0]);
        assert_eq!(add(&[1.0, 0.0, 0.0], &[2.0, 1.0]), vec![1.0, 2.0, 1.0]);
        assert_eq!(sub(&[1.0, 2.0], &[1.0, 2.0]), vec![0.0]);
    }

    #[test]
    fn common_powers_of_s_cancel() {
        let tf = Tf::new(vec![2.0, 0.0], vec![1.0, 3.0, 0.0, 0.0]);
        assert_eq!(tf.num, vec![2.0]);
        assert_eq!(tf.den, vec![1.0, 3.0, 0.0]);
    }

    #[test]
    fn frequency_response_of_first_order_lag() {
        let tf = Tf::new(vec![1.0], vec![1.0, 1.0]);
        let (re, im) = tf.freq(1.0);
        assert!((re - 0.5).abs() < 1e-15 && (im + 0.5).abs() < 1e-15);
    }
}
