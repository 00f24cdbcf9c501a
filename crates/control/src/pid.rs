//! A discrete PID baseline (not in the thesis), for comparison with GPC and MVC.
//!
//! u(t) = kp·e(t) + I(t) + D(t), with e(t) = w(t+1) − y(t) (the first set-point of the
//! window the runner passes), I(t) = I(t−1) + ki·T·e(t) (backward Euler), and a derivative
//! on the measurement, filtered by a first-order lag tf:
//! D(t) = tf/(tf+T)·D(t−1) − kd/(tf+T)·(y(t) − y(t−1)). While the command saturates and the
//! error would push it further, the integrator is frozen (clamping anti-windup).

use crate::config::{check_limits, check_nonneg, invalid, PidConfig};
use crate::{Controller, Result, StepStatus};

/// PID controller, see the module docs.
#[derive(Debug, Clone)]
pub struct Pid {
    cfg: PidConfig,
    integ: f64,
    deriv: f64,
    y_prev: f64,
    u_prev: f64,
}

impl Pid {
    /// Builds the controller, validating its settings.
    pub fn new(cfg: PidConfig) -> Result<Self> {
        for (n, v) in [("kp", cfg.kp), ("ki", cfg.ki), ("kd", cfg.kd)] {
            if !v.is_finite() {
                return Err(invalid(n, v, "a finite gain"));
            }
        }
        check_nonneg("tf_s", cfg.tf_s)?;
        if !(cfg.dt_s.is_finite() && cfg.dt_s > 0.0) {
            return Err(invalid("dt_s", cfg.dt_s, "a sampling period > 0 s"));
        }
        check_limits("u_limits", cfg.u_limits)?;
        Ok(Self {
            cfg,
            integ: 0.0,
            deriv: 0.0,
            y_prev: 0.0,
            u_prev: 0.0,
        })
    }
}

impl Controller for Pid {
    fn n_outputs(&self) -> usize {
        1
    }
    fn n_inputs(&self) -> usize {
        1
    }
    fn horizon(&self) -> usize {
        1
    }
    fn start(&mut self, y0: &[f64], u0: &[f64]) {
        self.y_prev = y0.first().copied().unwrap_or(0.0);
        self.u_prev = u0.first().copied().unwrap_or(0.0);
        // Bumpless start: the integrator carries the initial command.
        self.integ = self.u_prev;
        self.deriv = 0.0;
    }
    fn step(&mut self, y: &[f64], w: &[f64], u: &mut [f64]) -> StepStatus {
        let (yt, wt) = (y[0], w[0]);
        if !yt.is_finite() || !wt.is_finite() {
            u[0] = self.u_prev;
            return StepStatus::Held("non-finite measurement or set-point");
        }
        let c = &self.cfg;
        let e = wt - yt;
        let den = c.tf_s + c.dt_s;
        self.deriv = c.tf_s / den * self.deriv - c.kd / den * (yt - self.y_prev);
        self.y_prev = yt;
        let trial_i = self.integ + c.ki * c.dt_s * e;
        let mut ut = c.kp * e + trial_i + self.deriv;
        let mut keep_integral = true;
        if let Some([lo, hi]) = c.u_limits {
            if (ut > hi && e * c.ki > 0.0) || (ut < lo && e * c.ki < 0.0) {
                keep_integral = false;
            }
            ut = ut.clamp(lo, hi);
        }
        if keep_integral {
            self.integ = trial_i;
        }
        if !ut.is_finite() {
            u[0] = self.u_prev;
            return StepStatus::Held("non-finite command");
        }
        self.u_prev = ut;
        u[0] = ut;
        StepStatus::Ok
    }
    fn param_names(&self) -> Vec<String> {
        ["kp", "ki", "kd"].map(String::from).to_vec()
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<()> {
        if !value.is_finite() {
            return Err(invalid(name, value, "a finite gain"));
        }
        match name {
            "kp" => self.cfg.kp = value,
            "ki" => self.cfg.ki = value,
            "kd" => self.cfg.kd = value,
            _ => {
                return Err(crate::ControlError::UnknownParam {
                    name: name.to_string(),
                    valid: self.param_names().join(", "),
                })
            }
        }
        Ok(())
    }
}
