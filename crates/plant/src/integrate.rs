//! Fixed-step RK4 over a control period with the command held (ZOH), and the rule that
//! picks the number of sub-steps from the fastest mode.
//!
//! **Sub-step rule.** A plant estimates two rates: `omega_max`, the fastest oscillatory
//! mode (hydraulic natural frequency `sqrt(stiffness / inertia)`, environment springs
//! included), and `lambda_max`, the fastest real decay rate (valve pressure gain `K_p/C`
//! at full spool, viscous and Coulomb-slope damping over the smallest inertia). The step
//! is `h = min(0.3 / omega_max, 2.0 / lambda_max)`. RK4 is stable for `|lambda h| < 2.78`
//! on the real axis and `omega h < 2.83` on the imaginary axis; `omega h <= 0.3` keeps the
//! per-step amplitude error of an undamped mode below `(0.3)^6/144 = 5e-6`. The period is
//! split into `ceil(dt / h)` equal sub-steps (at least 1), unless overridden.

/// Number of equal sub-steps for a period `dt_s` from the rates of the module doc.
pub fn substeps_for(dt_s: f64, omega_max_rad_s: f64, lambda_max_per_s: f64) -> u32 {
    let h_osc = if omega_max_rad_s > 0.0 {
        0.3 / omega_max_rad_s
    } else {
        f64::INFINITY
    };
    let h_real = if lambda_max_per_s > 0.0 {
        2.0 / lambda_max_per_s
    } else {
        f64::INFINITY
    };
    let h = h_osc.min(h_real);
    if !h.is_finite() {
        return 1;
    }
    ((dt_s / h).ceil() as u32).clamp(1, 100_000)
}

/// One classical RK4 step of `x' = f(x)` with step `h`, in place. Allocation-free.
#[inline]
pub fn rk4_step<const N: usize>(
    x: &mut [f64; N],
    h: f64,
    mut f: impl FnMut(&[f64; N]) -> [f64; N],
) {
    let k1 = f(x);
    let mut tmp = [0.0; N];
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    let k2 = f(&tmp);
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    let k3 = f(&tmp);
    for i in 0..N {
        tmp[i] = x[i] + h * k3[i];
    }
    let k4 = f(&tmp);
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Index of the first non-finite entry, if any.
#[inline]
pub fn first_non_finite(x: &[f64]) -> Option<usize> {
    x.iter().position(|v| !v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_exponential_decay() {
        let run = |n: u32| {
            let mut x = [1.0];
            let h = 1.0 / n as f64;
            for _ in 0..n {
                rk4_step(&mut x, h, |x| [-x[0]]);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = run(10) / run(20);
        assert!((ratio - 16.0).abs() < 1.5, "error ratio {ratio}");
    }

    #[test]
    fn substep_rule() {
        assert_eq!(substeps_for(1e-3, 100.0, 10.0), 1);
        // C = 1.1e-14: omega about 1300 rad/s -> h = 0.3/1300 s -> 5 sub-steps per ms.
        assert_eq!(substeps_for(1e-3, 1300.0, 0.0), 5);
        assert_eq!(substeps_for(1e-3, 0.0, 40_000.0), 20);
    }
}
