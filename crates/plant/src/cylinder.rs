//! Lines and cylinder: the compliance dynamics (2-5), the actuating and effective forces
//! (2-7) with viscous damping and smooth Coulomb friction, and the cylinder geometry (2-6).
//!
//! **Friction model.** Coulomb friction is `f_c(v) = F_c tanh(v / v_s)`: it equals `+-F_c`
//! once `|v| >> v_s` and is smooth (slope `F_c/v_s`) through zero, so RK4 sees no
//! discontinuity. `F_c` ([`CylinderConfig::coulomb_n`]) and `v_s`
//! ([`CylinderConfig::coulomb_vel_m_s`]) are parameters; the thesis gives no values.
//!
//! **Pressure limits.** The integrator projects each line pressure onto
//! `[p_min, P_s]` after every sub-step: an ideal relief valve set at the supply pressure
//! and ideal cavitation at the tank pressure (see `integrate`).

/// Configuration of one cylinder with its two lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderConfig {
    /// Piston effective area on the I (supply-line) side, m^2.
    pub area_i_m2: f64,
    /// Piston effective area on the O (return-line) side, m^2.
    pub area_o_m2: f64,
    /// Line compliance `C_i = C_i1 = C_i2`, m^5/N.
    pub compliance_m5_per_n: f64,
    /// Viscous damping `d_i` on the piston, N s/m.
    pub damping_n_s_per_m: f64,
    /// Coulomb friction level `F_c`, N (0 disables it).
    pub coulomb_n: f64,
    /// Velocity scale `v_s` of the tanh friction model, m/s.
    pub coulomb_vel_m_s: f64,
}

impl CylinderConfig {
    /// Line pressure rates `(dP_I/dt, dP_O/dt)` of (2-5) in Pa/s, for valve flows
    /// `q_i`, `q_o` (m^3/s) and piston velocity `xdot_m_s`.
    #[inline]
    pub fn pressure_rates(&self, q_i: f64, q_o: f64, xdot_m_s: f64) -> (f64, f64) {
        let c = self.compliance_m5_per_n;
        (
            (q_i - self.area_i_m2 * xdot_m_s) / c,
            (self.area_o_m2 * xdot_m_s - q_o) / c,
        )
    }

    /// Actuating force `f_a = P_I A_I - P_O A_O` of (2-7a), N.
    #[inline]
    pub fn actuating_force(&self, p_i: f64, p_o: f64) -> f64 {
        p_i * self.area_i_m2 - p_o * self.area_o_m2
    }

    /// Smooth Coulomb friction `F_c tanh(v/v_s)`, N (module doc).
    #[inline]
    pub fn coulomb(&self, xdot_m_s: f64) -> f64 {
        if self.coulomb_n == 0.0 {
            0.0
        } else {
            self.coulomb_n * (xdot_m_s / self.coulomb_vel_m_s).tanh()
        }
    }

    /// Effective force `f_e = f_a - d x' - f_c` of (2-7b), N.
    #[inline]
    pub fn effective_force(&self, p_i: f64, p_o: f64, xdot_m_s: f64) -> f64 {
        self.actuating_force(p_i, p_o) - self.damping_n_s_per_m * xdot_m_s - self.coulomb(xdot_m_s)
    }

    /// `A_I^2 + A_O^2`, the hydraulic stiffness numerator of (2-16), m^4.
    pub fn area_sq_sum(&self) -> f64 {
        self.area_i_m2 * self.area_i_m2 + self.area_o_m2 * self.area_o_m2
    }
}

/// Cylinder mounting geometry of Fig. 2-2: distances `l_p` and `l_r` from the joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// `l_p`, metres.
    pub lp_m: f64,
    /// `l_r`, metres.
    pub lr_m: f64,
}

impl Geometry {
    /// `J_i(theta) = -l_p l_r sin(theta) / sqrt(l_p^2 + l_r^2 + 2 l_p l_r cos(theta))`,
    /// eq. (2-6), in metres of piston travel per radian; used as written (thesis-numbers.md).
    #[inline]
    pub fn j(&self, theta_rad: f64) -> f64 {
        let (s, c) = theta_rad.sin_cos();
        self.j_sc(s, c)
    }

    /// [`Geometry::j`] from a precomputed sine and cosine.
    #[inline]
    pub fn j_sc(&self, sin_theta: f64, cos_theta: f64) -> f64 {
        let (lp, lr) = (self.lp_m, self.lr_m);
        -lp * lr * sin_theta / (lp * lp + lr * lr + 2.0 * lp * lr * cos_theta).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn j2_matches_thesis_numbers() {
        let g = Geometry {
            lp_m: 0.75,
            lr_m: 0.20,
        };
        assert!((g.j((-60f64).to_radians()) - 0.149751).abs() < 1e-6);
        assert!((g.j((-100f64).to_radians()) - 0.199114).abs() < 1e-6);
    }
}
