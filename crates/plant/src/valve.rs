//! The servovalve: command-to-spool map (spool metres, or volts with gain, dead-band and
//! linear range) and the orifice flows (2-4) of a critically lapped four-way valve.
//!
//! **Zero crossings.** (2-4) switches formula with the sign of the spool. The simulated valve
//! blends the two branches with the algebraic step `sigma = (1 + x/sqrt(x^2 + eps^2))/2`
//! (`eps` = [`ValveConfig::blend_spool_m`], 1 µm by default, 0.02 % of the stroke), so the
//! flow is a smooth function of the spool. The square roots of the pressure drops are
//! replaced by the regularized signed root `r(dp) = dp / (dp^2 + delta^2)^(1/4)`
//! (`delta` = [`ValveConfig::reg_dp_pa`], 1 kPa by default): odd, smooth, finite slope
//! `1/sqrt(delta)` at zero, and within `delta^2/(4 dp^2)` relative of `sqrt(dp)` (2.5e-5 at a
//! 0.1 MPa drop, 6e-8 at 2 MPa). A reversed drop gives reversed flow instead of a NaN.

/// Configuration of one servovalve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveConfig {
    /// Metering coefficient `K = c_d sqrt(2/rho)`, in sqrt(m^3/kg) (Table 4-1: 0.03).
    pub k_metering: f64,
    /// Spool area gradient `w`, in metres (Table 4-1: 0.01).
    pub w_m: f64,
    /// Spool travel limit, in metres (Table 4-1: 5 mm).
    pub spool_limit_m: f64,
    /// Regularization pressure `delta` of the signed square root, in pascals.
    pub reg_dp_pa: f64,
    /// Width `eps` of the smooth blend between the two spool directions, in metres.
    pub blend_spool_m: f64,
}

impl Default for ValveConfig {
    fn default() -> Self {
        ValveConfig {
            k_metering: 0.03,
            w_m: 0.01,
            spool_limit_m: 5e-3,
            reg_dp_pa: 1e3,
            blend_spool_m: 1e-6,
        }
    }
}

/// How a command becomes a spool displacement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CommandMap {
    /// The command is the spool displacement in metres (the thesis' simulations).
    Spool,
    /// The command is a voltage (the chapter-6 rig).
    Voltage {
        /// Spool metres per volt beyond the dead-band.
        gain_m_per_v: f64,
        /// Half-width of the dead-band, volts (0 for none; chapter 6: 0.4 V).
        dead_band_v: f64,
        /// Commands are saturated to +- this many volts (chapter 6: 1.8 V).
        linear_range_v: f64,
    },
}

impl CommandMap {
    /// Spool displacement for a command, saturated at the spool limit. A continuous
    /// dead-band: `x_v = gain * (u - sign(u) u_db)` outside it, 0 inside.
    #[inline]
    pub fn spool_m(&self, u: f64, spool_limit_m: f64) -> f64 {
        let x = match *self {
            CommandMap::Spool => u,
            CommandMap::Voltage {
                gain_m_per_v,
                dead_band_v,
                linear_range_v,
            } => {
                let u = u.clamp(-linear_range_v, linear_range_v);
                let mag = (u.abs() - dead_band_v).max(0.0);
                gain_m_per_v * mag.copysign(u)
            }
        };
        x.clamp(-spool_limit_m, spool_limit_m)
    }

    /// Local slope d x_v / d u outside the dead-band (m per command unit); the gain the
    /// linear models use.
    pub fn gain(&self) -> f64 {
        match *self {
            CommandMap::Spool => 1.0,
            CommandMap::Voltage { gain_m_per_v, .. } => gain_m_per_v,
        }
    }
}

/// Regularized signed square root `dp / (dp^2 + delta^2)^(1/4)` (see the module doc).
#[inline]
pub fn signed_sqrt_reg(dp: f64, delta: f64) -> f64 {
    dp / (dp * dp + delta * delta).sqrt().sqrt()
}

/// Which form of (2-4) to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branch {
    /// The simulator's form: both directions blended smoothly, regularized roots.
    Smooth,
    /// The `x_v > 0` formulas (2-4a,b) with exact roots, extended to all `x_v`: the branch
    /// the thesis' linear gains `K_u`, `K_p` (2-10c) are the derivatives of.
    Positive,
}

impl ValveConfig {
    /// Orifice flows `(Q_I, Q_O)` of (2-4) in m^3/s for spool `xv_m` (already limited),
    /// line pressures `p_i`, `p_o`, supply `p_s` and return `p_r`, all in pascals.
    /// `Q_I` flows into the I side, `Q_O` out of the O side.
    #[inline]
    pub fn flows(
        &self,
        xv_m: f64,
        p_i: f64,
        p_o: f64,
        p_s: f64,
        p_r: f64,
        branch: Branch,
    ) -> (f64, f64) {
        let kw = self.k_metering * self.w_m * xv_m;
        match branch {
            Branch::Smooth => {
                let d = self.reg_dp_pa;
                let e = self.blend_spool_m;
                let sigma = 0.5 * (1.0 + xv_m / (xv_m * xv_m + e * e).sqrt());
                let qi = kw
                    * (sigma * signed_sqrt_reg(p_s - p_i, d)
                        + (1.0 - sigma) * signed_sqrt_reg(p_i - p_r, d));
                let qo = kw
                    * (sigma * signed_sqrt_reg(p_o - p_r, d)
                        + (1.0 - sigma) * signed_sqrt_reg(p_s - p_o, d));
                (qi, qo)
            }
            Branch::Positive => {
                let qi = kw * (p_s - p_i).max(0.0).sqrt();
                let qo = kw * (p_o - p_r).max(0.0).sqrt();
                (qi, qo)
            }
        }
    }

    /// Linearized flow gain `K_u = K w sqrt((P_s - P_L)/2)` of (2-10c), in m^3/s per metre
    /// of spool, with `P_L = P_I - P_O` (return pressure taken as the reference).
    pub fn ku(&self, p_load_pa: f64, p_s: f64, p_r: f64) -> f64 {
        self.k_metering * self.w_m * ((p_s - p_r - p_load_pa) / 2.0).max(0.0).sqrt()
    }

    /// Linearized pressure gain `K_p = K w x_v / sqrt(2 (P_s - P_L))` of (2-10c), m^5/(N s).
    pub fn kp(&self, xv_m: f64, p_load_pa: f64, p_s: f64, p_r: f64) -> f64 {
        let dp = (2.0 * (p_s - p_r - p_load_pa)).max(f64::MIN_POSITIVE);
        self.k_metering * self.w_m * xv_m / dp.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regularized_root_is_close_to_sqrt_and_finite_at_zero() {
        let d = 1e3;
        assert_eq!(signed_sqrt_reg(0.0, d), 0.0);
        let r = signed_sqrt_reg(1e5, d);
        assert!((r / 1e5f64.sqrt() - 1.0).abs() < 2.6e-5);
        assert!((signed_sqrt_reg(2e6, d) / 2e6f64.sqrt() - 1.0).abs() < 7e-8);
        assert!((signed_sqrt_reg(-1e5, d) + r).abs() < 1e-12);
    }

    #[test]
    fn smooth_flows_match_2_4_away_from_zero() {
        let v = ValveConfig::default();
        let (ps, pi, po) = (6.2046e6, 2.0e6, 3.0e6);
        let (qi, qo) = v.flows(1e-3, pi, po, ps, 0.0, Branch::Smooth);
        let kw = 0.03 * 0.01 * 1e-3;
        assert!((qi / (kw * (ps - pi).sqrt()) - 1.0).abs() < 1e-6);
        assert!((qo / (kw * po.sqrt()) - 1.0).abs() < 1e-6);
        let (qi, qo) = v.flows(-1e-3, pi, po, ps, 0.0, Branch::Smooth);
        assert!((qi / (-kw * pi.sqrt()) - 1.0).abs() < 1e-6);
        assert!((qo / (-kw * (ps - po).sqrt()) - 1.0).abs() < 1e-6);
        // Closed spool: no flow, and reversed drops give finite values.
        assert_eq!(v.flows(0.0, pi, po, ps, 0.0, Branch::Smooth), (0.0, 0.0));
        let (a, b) = v.flows(1e-3, 7e6, -1e5, ps, 0.0, Branch::Smooth);
        assert!(a < 0.0 && b < 0.0 && a.is_finite() && b.is_finite());
    }

    #[test]
    fn dead_band_and_linear_range() {
        let m = CommandMap::Voltage {
            gain_m_per_v: 1e-3,
            dead_band_v: 0.4,
            linear_range_v: 1.8,
        };
        assert_eq!(m.spool_m(0.3, 5e-3), 0.0);
        assert!((m.spool_m(1.0, 5e-3) - 0.6e-3).abs() < 1e-15);
        assert!((m.spool_m(-3.0, 5e-3) + 1.4e-3).abs() < 1e-15);
        assert_eq!(CommandMap::Spool.spool_m(9e-3, 5e-3), 5e-3);
    }
}
