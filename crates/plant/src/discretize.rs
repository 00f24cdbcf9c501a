//! Zero-order-hold discretization to ARX polynomials in the thesis' convention (4-3):
//! `y(z)/u(z) = (b0 z^-1 + b1 z^-2 + ...) / (1 + a1 z^-1 + a2 z^-2 + ...)`.
//!
//! The held input is exact for a linear system: `[[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] T)`.
//! The matrix exponential uses scaling and squaring with a diagonal (6,6) Padé approximant
//! (norm scaled below 0.5, truncation error below 1e-16). The discrete transfer function
//! then comes from the Faddeev-LeVerrier recursion on `Ad`. A continuous transfer function
//! is first rewritten in the time unit `T` (`sigma = s T`) so its companion realization is
//! well scaled whatever the size of its coefficients.

use nalgebra::DMatrix;

use crate::linearize::{ss_to_tf, StateSpace};
use crate::poly::Tf;
use crate::{PlantError, Result};

/// ARX polynomials of (4-3): `a = [a1, ..., an]`, `b = [b0, ..., b_{n-1}]`, `b0` multiplying
/// `z^-1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Arx {
    /// Denominator coefficients after the leading 1.
    pub a: Vec<f64>,
    /// Numerator coefficients, the first multiplying `z^-1`.
    pub b: Vec<f64>,
}

/// Matrix exponential by scaling and squaring with a (6,6) Padé approximant.
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = m.iter().map(|v| v.abs()).fold(0.0f64, |a, b| a.max(b)) * n as f64;
    let mut s = 0i32;
    if norm > 0.5 {
        s = (norm / 0.5).log2().ceil() as i32;
    }
    let a = m / 2f64.powi(s);
    // Pade (6,6) coefficients c_k = (2q-k)! q! / ((2q)! k! (q-k)!), q = 6.
    let c = [
        1.0,
        0.5,
        5.0 / 44.0,
        1.0 / 66.0,
        1.0 / 792.0,
        1.0 / 15840.0,
        1.0 / 665280.0,
    ];
    let id = DMatrix::<f64>::identity(n, n);
    let mut num = id.clone() * c[0];
    let mut den = id.clone() * c[0];
    let mut p = id.clone();
    for (k, ck) in c.iter().enumerate().skip(1) {
        p = &p * &a;
        num += &p * *ck;
        if k % 2 == 0 {
            den += &p * *ck;
        } else {
            den -= &p * *ck;
        }
    }
    let mut e = den.lu().solve(&num).unwrap_or_else(|| id.clone());
    for _ in 0..s {
        e = &e * &e;
    }
    e
}

/// ZOH discretization `(Ad, Bd)` of `x' = A x + B u` with period `dt_s`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt_s));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt_s));
    let e = expm(&aug);
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// Discrete transfer function (in `z`, descending powers) of a SISO state-space model.
pub fn discrete_tf(ss: &StateSpace, dt_s: f64) -> Tf {
    let (ad, bd) = zoh(&ss.a, &ss.b, dt_s);
    ss_to_tf(&StateSpace {
        a: ad,
        b: bd,
        c: ss.c.clone(),
        d: ss.d.clone(),
    })
}

/// ARX polynomials of a strictly proper discrete transfer function (monic denominator
/// in `z` of degree n, numerator of degree below n).
pub fn arx_from_discrete(tf: &Tf) -> Result<Arx> {
    let tf = tf.monic();
    let n = tf.den.len() - 1;
    if tf.num.len() > n {
        let lead = tf.num[0];
        if tf.num.len() > n + 1
            || lead.abs() > 1e-12 * tf.num.iter().fold(0.0f64, |a, b| a.max(b.abs()))
        {
            return Err(PlantError::OutOfRange {
                name: "transfer function".into(),
                value: lead,
                valid: "strictly proper (no direct feedthrough) for the ARX form (4-3)".into(),
            });
        }
    }
    let mut b = vec![0.0; n];
    let k = tf.num.len().min(n);
    // num = b0 z^{n-1} + ... + b_{n-1}: align at the constant term.
    for i in 0..k {
        b[n - 1 - i] = tf.num[tf.num.len() - 1 - i];
    }
    Ok(Arx {
        a: tf.den[1..].to_vec(),
        b,
    })
}

/// Controllable-canonical realization of a proper continuous transfer function.
pub fn tf_to_ss(tf: &Tf) -> StateSpace {
    let tf = tf.monic();
    let n = tf.den.len() - 1;
    // Numerator padded to n + 1 coefficients (aligned at the constant term).
    let mut num = vec![0.0; n + 1];
    for (i, v) in tf.num.iter().rev().take(n + 1).enumerate() {
        num[n - i] = *v;
    }
    let d0 = num[0];
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, 1);
    let mut c = DMatrix::<f64>::zeros(1, n);
    if n > 0 {
        for j in 0..n {
            a[(0, j)] = -tf.den[j + 1];
            c[(0, j)] = num[j + 1] - d0 * tf.den[j + 1];
        }
        for i in 1..n {
            a[(i, i - 1)] = 1.0;
        }
        b[(0, 0)] = 1.0;
    }
    StateSpace {
        a,
        b,
        c,
        d: DMatrix::from_element(1, 1, d0),
    }
}

/// ZOH discretization of a continuous transfer function to ARX polynomials, via its
/// companion realization in the time unit `dt_s` (module doc).
pub fn tf_to_arx(tf: &Tf, dt_s: f64) -> Result<Arx> {
    let rescale = |p: &[f64]| -> Vec<f64> {
        let m = p.len() - 1;
        p.iter()
            .enumerate()
            .map(|(k, c)| c / dt_s.powi((m - k) as i32))
            .collect()
    };
    let scaled = Tf {
        num: rescale(&tf.num),
        den: rescale(&tf.den),
    };
    let ss = tf_to_ss(&scaled);
    arx_from_discrete(&discrete_tf(&ss, 1.0))
}

/// ZOH discretization of a state-space model (SISO) to ARX polynomials.
pub fn ss_to_arx(ss: &StateSpace, dt_s: f64) -> Result<Arx> {
    arx_from_discrete(&discrete_tf(ss, dt_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_rotation_generator() {
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -3.0, 3.0, 0.0]);
        let e = expm(&m);
        assert!((e[(0, 0)] - 3f64.cos()).abs() < 1e-13);
        assert!((e[(1, 0)] - 3f64.sin()).abs() < 1e-13);
    }

    #[test]
    fn first_order_lag_matches_closed_form_zoh() {
        // 1/(s+1), T = 0.1: b0 = 1 - e^-0.1, a1 = -e^-0.1.
        let arx = tf_to_arx(&Tf::new(vec![1.0], vec![1.0, 1.0]), 0.1).unwrap();
        let p = (-0.1f64).exp();
        assert!((arx.a[0] + p).abs() < 1e-14);
        assert!((arx.b[0] - (1.0 - p)).abs() < 1e-14);
    }

    #[test]
    fn double_integrator_matches_hand_result() {
        // 1/s^2, T: b = [T^2/2, T^2/2], a = [-2, 1].
        let t = 0.01;
        let arx = tf_to_arx(&Tf::new(vec![1.0], vec![1.0, 0.0, 0.0]), t).unwrap();
        assert!((arx.a[0] + 2.0).abs() < 1e-12 && (arx.a[1] - 1.0).abs() < 1e-12);
        assert!((arx.b[0] / (t * t / 2.0) - 1.0).abs() < 1e-10);
        assert!((arx.b[1] / (t * t / 2.0) - 1.0).abs() < 1e-10);
    }
}
