//! MIMO adaptive GPC (thesis 3.1.2): p outputs, p inputs, one ARX model per output on all
//! inputs ((4-16), (5-11), (5-12)), the stacked predictor (3-11) and the law (3-13).
//! Which plant signals form the output vector (x, y; fx, fy; fx, y) is configuration.

use super::design::ChannelDesign;
use super::feed;
use super::law::{cholesky_solve, normal_equations, ChannelHorizon};
use super::siso::clamp_command;
use crate::config::{
    check_forgetting, check_horizons, check_limits, check_nonneg, invalid, MimoGpcConfig,
};
use crate::model::OnlineModel;
use crate::stability::roots_within;
use crate::{Controller, ModelView, Result, StepStatus};

/// MIMO adaptive Generalized Predictive Control.
///
/// Per sample: each channel's estimator is updated; each channel's Diophantine recursion
/// (3-4) is solved on its own Ã_i = A_i Δ, giving the step-response coefficient matrices
/// G_j (entry (i, k) = g^{ik}_j) and the stacked free response; then
/// (gᵀg + Λ) Δu = gᵀ(w − f) of (3-13) is solved by Cholesky (a p×p system for Nu = 1)
/// and u_k(t) = u_k(t−1) + λr_k Δu_k(t).
///
/// Output channel i's horizons N1_i..N2_i select its rows (the μ_i(j) of (3-12)); channel
/// i's λc and λr apply to input i. Degenerate cases (non-finite estimate, a normal matrix
/// that is not positive definite, a non-finite command) hold the last commands and
/// return [`StepStatus::Held`]. There is no sign check on b0: cross-coupled gains of a
/// MIMO plant have no fixed sign, and the law never divides by a single b0.
///
/// With a T-filter and `t_filter_estimation`, channel i's estimator is fed y_i/C_i and
/// u_k/C_i instead of y_i, u_k (Clarke, Mohtadi & Tuffs 1987): A y^f = B u^f + h/C(1)
/// holds for the same A, B, so the design is unchanged while the regressors lose the
/// high-frequency part of the measurement noise (the estimate of h becomes h/C(1); the
/// design does not use h).
pub struct GpcMimo {
    cfg: MimoGpcConfig,
    p: usize,
    n2max: usize,
    models: Vec<OnlineModel>,
    designs: Vec<ChannelDesign>,
    horizons: Vec<ChannelHorizon>,
    lambda_c: Vec<f64>,
    u_prev: Vec<f64>,
    u_buf: Vec<f64>,
    du_buf: Vec<f64>,
    h: Vec<f64>,
    r: Vec<f64>,
    /// Scratch of the pole-radius test (max na + 1).
    pole_scratch: Vec<f64>,
    /// Samples at which a channel's estimate was not admissible (`pole_radius_max`) and
    /// the design kept its last admissible model.
    inadmissible_steps: Vec<u64>,
    /// The excitation added to the law's commands ([`Controller::set_excitation`]),
    /// whether any of it is non-zero, and the written commands law + d when it is.
    excitation: Vec<f64>,
    excited: bool,
    u_applied: Vec<f64>,
}

impl std::fmt::Debug for GpcMimo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpcMimo").field("cfg", &self.cfg).finish()
    }
}

impl GpcMimo {
    /// Builds the controller, validating every channel's settings.
    pub fn new(cfg: MimoGpcConfig) -> Result<Self> {
        let p = cfg.channels.len();
        if p == 0 {
            return Err(invalid("channels", 0, "at least one channel"));
        }
        if cfg.nu < 1 {
            return Err(invalid("nu", cfg.nu, "Nu >= 1"));
        }
        check_limits("u_limits", cfg.u_limits)?;
        let mut models = Vec::with_capacity(p);
        let mut designs = Vec::with_capacity(p);
        let mut horizons = Vec::with_capacity(p);
        for (i, ch) in cfg.channels.iter().enumerate() {
            let pre = format!("channels[{i}].");
            check_horizons(&pre, ch.n1, ch.n2, cfg.nu)?;
            check_nonneg(&format!("{pre}lambda_c"), ch.lambda_c)?;
            check_nonneg(&format!("{pre}lambda_r"), ch.lambda_r)?;
            check_forgetting(&format!("{pre}model.lambda_f"), ch.model.lambda_f)?;
            if let Some(r) = ch.pole_radius_max {
                if !(r.is_finite() && r > 0.0) {
                    return Err(invalid(
                        &format!("{pre}pole_radius_max"),
                        r,
                        "a finite radius > 0 (e.g. 1.02), or absent",
                    ));
                }
            }
            models.push(OnlineModel::new(
                &ch.name,
                &ch.model,
                p,
                &format!("{pre}model."),
            )?);
            designs.push(ChannelDesign::new(
                ch.model.na,
                ch.model.nb,
                ch.model.delay,
                p,
                ch.n2,
                &ch.t_filter,
            ));
            horizons.push(ChannelHorizon {
                n1: ch.n1,
                n2: ch.n2,
            });
        }
        let n = p * cfg.nu;
        Ok(Self {
            p,
            n2max: cfg.channels.iter().map(|c| c.n2).max().unwrap_or(1),
            lambda_c: cfg.channels.iter().map(|c| c.lambda_c).collect(),
            models,
            designs,
            horizons,
            u_prev: vec![0.0; p],
            u_buf: vec![0.0; p],
            du_buf: vec![0.0; p],
            h: vec![0.0; n * n],
            r: vec![0.0; n],
            pole_scratch: vec![0.0; cfg.channels.iter().map(|c| c.model.na).max().unwrap_or(0) + 1],
            inadmissible_steps: vec![0; p],
            excitation: vec![0.0; p],
            excited: false,
            u_applied: vec![0.0; p],
            cfg,
        })
    }

    /// How many samples channel `i`'s estimate was not admissible (a pole on or outside
    /// its `pole_radius_max`), so that its design kept the last admissible model.
    pub fn inadmissible_steps(&self, i: usize) -> u64 {
        self.inadmissible_steps[i]
    }

    /// The configuration in force.
    pub fn config(&self) -> &MimoGpcConfig {
        &self.cfg
    }

    /// The on-line model of output channel `i`.
    pub fn online_model(&self, i: usize) -> &OnlineModel {
        &self.models[i]
    }

    /// The design of output channel `i` (its step responses to every input and its free
    /// response), valid after a step.
    pub fn design(&self, i: usize) -> &ChannelDesign {
        &self.designs[i]
    }

    fn hold(&mut self, y: &[f64], u: &mut [f64], why: &'static str) -> StepStatus {
        u[..self.p].copy_from_slice(&self.u_prev);
        self.du_buf.fill(0.0);
        self.record_sample(y, true);
        StepStatus::Held(why)
    }

    /// Records the sample's increments (`du_buf`) in every channel's design and pushes y and
    /// the applied commands (`u_buf`, or `u_prev` when the command was `held`) into its
    /// design and model.
    fn record_sample(&mut self, y: &[f64], held: bool) {
        let applied = if held {
            &self.u_prev
        } else if self.excited {
            &self.u_applied
        } else {
            &self.u_buf
        };
        for i in 0..self.p {
            self.designs[i].record_increments(&self.du_buf);
            let filtered = self.cfg.channels[i].t_filter_estimation;
            feed::push(
                &mut self.designs[i],
                &mut self.models[i],
                filtered,
                y[i],
                applied,
            );
        }
    }
}

impl Controller for GpcMimo {
    fn n_outputs(&self) -> usize {
        self.p
    }
    fn n_inputs(&self) -> usize {
        self.p
    }
    fn horizon(&self) -> usize {
        self.n2max
    }
    fn start(&mut self, y0: &[f64], u0: &[f64]) {
        for i in 0..self.p {
            self.u_prev[i] = u0.get(i).copied().unwrap_or(0.0);
        }
        for i in 0..self.p {
            let yi = y0.get(i).copied().unwrap_or(0.0);
            let filtered = self.cfg.channels[i].t_filter_estimation;
            feed::start(
                &mut self.designs[i],
                &mut self.models[i],
                filtered,
                yi,
                &self.u_prev,
            );
        }
    }

    fn step(&mut self, y: &[f64], w: &[f64], u: &mut [f64]) -> StepStatus {
        let p = self.p;
        if y[..p].iter().any(|v| !v.is_finite()) {
            for i in 0..p {
                self.u_buf[i] = self.designs[i].last_output();
                self.designs[i].observe(self.u_buf[i]);
            }
            let last = std::mem::take(&mut self.u_buf);
            let st = self.hold(&last, u, "non-finite measurement");
            self.u_buf = last;
            return st;
        }
        for i in 0..p {
            let filtered = self.cfg.channels[i].t_filter_estimation;
            feed::observe(&mut self.designs[i], &mut self.models[i], filtered, y[i]);
        }
        if self
            .models
            .iter()
            .any(|m| m.theta().iter().any(|v| !v.is_finite()))
        {
            return self.hold(y, u, "non-finite model estimate");
        }
        for i in 0..p {
            let m = &self.models[i];
            let admissible = match self.cfg.channels[i].pole_radius_max {
                None => true,
                Some(r) => roots_within(&m.theta()[..m.spec().na], r, &mut self.pole_scratch),
            };
            if admissible {
                self.designs[i].set_model(|a| m.a(a), |k, b| m.b(k, b));
            } else {
                self.inadmissible_steps[i] += 1;
            }
            self.designs[i].design();
        }
        let nu = self.cfg.nu;
        normal_equations(
            &self.designs,
            &self.horizons,
            nu,
            &self.lambda_c,
            w,
            &mut self.h,
            &mut self.r,
        );
        if !cholesky_solve(&mut self.h, &mut self.r, p * nu) {
            return self.hold(y, u, "normal equations not positive definite");
        }
        for k in 0..p {
            let lr = self.cfg.channels[k].lambda_r;
            let target = self.u_prev[k] + lr * self.r[k];
            let uk = clamp_command(target, self.u_prev[k], self.cfg.u_limits, None);
            if !uk.is_finite() {
                return self.hold(y, u, "non-finite command");
            }
            self.u_buf[k] = uk;
        }
        for k in 0..p {
            self.du_buf[k] = self.u_buf[k] - self.u_prev[k];
        }
        if self.excited {
            for k in 0..p {
                let v = self.u_buf[k] + self.excitation[k];
                self.u_applied[k] = clamp_command(v, v, self.cfg.u_limits, None);
            }
        }
        self.record_sample(y, false);
        self.u_prev.copy_from_slice(&self.u_buf);
        let written = if self.excited {
            &self.u_applied
        } else {
            &self.u_buf
        };
        u[..p].copy_from_slice(written);
        StepStatus::Ok
    }

    fn accepts_excitation(&self) -> bool {
        true
    }
    fn set_excitation(&mut self, d: &[f64]) {
        for (e, &v) in self.excitation.iter_mut().zip(d) {
            *e = v;
        }
        self.excited = self.excitation.iter().any(|&v| v != 0.0);
    }
    fn law_commands(&self) -> Option<&[f64]> {
        // After a normal step u_prev is that step's law command; after a held one, the
        // command held.
        Some(&self.u_prev)
    }

    fn set_estimation_enabled(&mut self, enabled: bool) {
        for m in &mut self.models {
            m.set_enabled(enabled);
        }
    }
    fn estimation_gate_band(&self) -> Option<f64> {
        self.cfg.gate_band
    }
    fn model_count(&self) -> usize {
        self.p
    }
    fn model(&self, k: usize) -> Option<ModelView<'_>> {
        self.models.get(k).map(OnlineModel::view)
    }
    fn param_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for i in 0..self.p {
            for n in ["lambda_c", "lambda_r", "lambda_f"] {
                v.push(format!("{n}[{i}]"));
            }
        }
        v.push("adapt".into());
        v
    }
    /// Names are `lambda_c[i]`, `lambda_r[i]`, `lambda_f[i]` (channel i) and `adapt`.
    fn set_param(&mut self, name: &str, value: f64) -> Result<()> {
        if name == "adapt" {
            for m in &mut self.models {
                m.set_adapt(value != 0.0);
            }
            return Ok(());
        }
        let parsed = name.split_once('[').and_then(|(n, rest)| {
            rest.strip_suffix(']')
                .and_then(|i| i.parse::<usize>().ok())
                .map(|i| (n, i))
        });
        match parsed {
            Some(("lambda_c", i)) if i < self.p => {
                check_nonneg(name, value)?;
                self.lambda_c[i] = value;
                self.cfg.channels[i].lambda_c = value;
            }
            Some(("lambda_r", i)) if i < self.p => {
                check_nonneg(name, value)?;
                self.cfg.channels[i].lambda_r = value;
            }
            Some(("lambda_f", i)) if i < self.p => self.models[i].set_forgetting(value)?,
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
