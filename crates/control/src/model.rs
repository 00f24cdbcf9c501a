//! The on-line model a controller owns: an ARX regressor and a recursive estimator from
//! `hydrac-estim`, with the per-sample order the estim API prescribes
//! (update with φ(t−1) and y(t), then design, then push y(t), u(t)).

use hydrac_estim::{ArxRegressor, ArxSpec, Estimator, Rls, RlsConfig, UdRls, UdRlsConfig};

use crate::config::{check_forgetting, invalid, EstimatorKind, ModelConfig};
use crate::{ModelView, Result};

/// The estimator of an [`OnlineModel`], statically dispatched (an enum rather than a
/// `Box<dyn Estimator>`: the controllers call it several times per sample, and the
/// indirect calls cost a measurable share of an MVC step).
// One per model, never in a hot array: the size difference does not matter, an indirection
// would.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum ModelEstimator {
    Ud(UdRls),
    Rls(Rls),
}

impl ModelEstimator {
    #[inline]
    fn as_dyn(&self) -> &dyn Estimator {
        match self {
            Self::Ud(e) => e,
            Self::Rls(e) => e,
        }
    }
    #[inline]
    fn as_dyn_mut(&mut self) -> &mut dyn Estimator {
        match self {
            Self::Ud(e) => e,
            Self::Rls(e) => e,
        }
    }
    #[inline]
    fn theta(&self) -> &[f64] {
        match self {
            Self::Ud(e) => e.theta(),
            Self::Rls(e) => e.theta(),
        }
    }
    #[inline]
    fn update(&mut self, phi: &[f64], y: f64) -> f64 {
        match self {
            Self::Ud(e) => e.update(phi, y),
            Self::Rls(e) => e.update(phi, y),
        }
    }
}

/// An ARX model of one output, estimated on-line (or fixed, in fixed-gain mode).
pub struct OnlineModel {
    name: String,
    spec: ArxSpec,
    labels: Vec<String>,
    reg: ArxRegressor,
    est: ModelEstimator,
    /// Cached layout of theta (a1..a_na, then b0..b_nb per input, then h), so the
    /// per-sample accessors index directly.
    na: usize,
    nb1: usize,
    h_idx: Option<usize>,
    adapt: bool,
    last_error: f64,
}

impl std::fmt::Debug for OnlineModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnlineModel")
            .field("name", &self.name)
            .field("spec", &self.spec)
            .field("theta", &self.est.theta())
            .field("adapt", &self.adapt)
            .finish()
    }
}

impl OnlineModel {
    /// Builds the model of output `name` on `n_inputs` inputs. `prefix` names the setting in
    /// errors (e.g. `channels[1].model.`).
    pub fn new(name: &str, cfg: &ModelConfig, n_inputs: usize, prefix: &str) -> Result<Self> {
        if cfg.delay < 1 {
            return Err(invalid(
                &format!("{prefix}delay"),
                cfg.delay,
                "delay >= 1 sample",
            ));
        }
        check_forgetting(&format!("{prefix}lambda_f"), cfg.lambda_f)?;
        if !(cfg.p0_diag.is_finite() && cfg.p0_diag > 0.0) {
            return Err(invalid(
                &format!("{prefix}p0_diag"),
                cfg.p0_diag,
                "a finite value > 0",
            ));
        }
        let spec = ArxSpec {
            na: cfg.na,
            nb: cfg.nb,
            delay: cfg.delay,
            n_inputs,
            offset: cfg.offset,
        };
        spec.validate().map_err(|e| match e {
            hydrac_estim::EstimError::InvalidSpec {
                field,
                value,
                expected,
            } => invalid(&format!("{prefix}{field}"), value, expected),
            other => invalid(
                &format!("{prefix}na/nb/delay"),
                other,
                "a valid ARX structure",
            ),
        })?;
        let n = spec.n_params();
        let theta0 = match &cfg.theta0 {
            Some(t) => {
                if t.len() != n {
                    return Err(invalid(
                        &format!("{prefix}theta0"),
                        format!("{} values", t.len()),
                        &format!("{n} values in the order {}", spec.labels().join(", ")),
                    ));
                }
                if t.iter().any(|v| !v.is_finite()) {
                    return Err(invalid(
                        &format!("{prefix}theta0"),
                        format!("{t:?}"),
                        "finite values",
                    ));
                }
                t.clone()
            }
            None => {
                // (4-8a): a = 0, b0 = 1 for every input, the rest 0.
                let mut t = vec![0.0; n];
                for k in 0..n_inputs {
                    t[spec.index_b(k, 0)] = 1.0;
                }
                t
            }
        };
        if let Some(c) = &cfg.d_cap {
            if c.len() != n || c.iter().any(|v| v.is_nan() || *v <= 0.0) {
                return Err(invalid(
                    &format!("{prefix}d_cap"),
                    format!("{c:?}"),
                    &format!("{n} positive values"),
                ));
            }
        }
        if cfg.estimator == EstimatorKind::Rls
            && (cfg.d_sum_bounds.is_some() || cfg.u_sum_bounds.is_some())
        {
            return Err(invalid(
                &format!("{prefix}estimator"),
                "rls",
                "ud_rls: the bounds on the sums of D and U need the U-D factors",
            ));
        }
        let map = |e: hydrac_estim::EstimError| {
            invalid(&format!("{prefix}estimator"), e, "valid estimator settings")
        };
        let mut est = match cfg.estimator {
            EstimatorKind::UdRls => {
                let mut c = UdRlsConfig::new(cfg.lambda_f, cfg.p0_diag, theta0);
                c.d_cap = cfg.d_cap.clone();
                c.d_sum_bounds = cfg.d_sum_bounds.map(|[lo, hi]| (lo, hi));
                c.u_sum_bounds = cfg.u_sum_bounds.map(|[lo, hi]| (lo, hi));
                c.error_reject = cfg.error_reject;
                ModelEstimator::Ud(UdRls::new(c).map_err(map)?)
            }
            EstimatorKind::Rls if cfg.error_reject.is_some() => {
                return Err(invalid(
                    &format!("{prefix}estimator"),
                    "rls",
                    "ud_rls (error_reject is a U-D estimator option)",
                ));
            }
            EstimatorKind::Rls => ModelEstimator::Rls(
                Rls::new(RlsConfig {
                    lambda: cfg.lambda_f,
                    p0_diag: cfg.p0_diag,
                    theta0,
                })
                .map_err(map)?,
            ),
        };
        if !cfg.adapt {
            est.as_dyn_mut().set_enabled(false);
        }
        let labels = spec.labels();
        let reg = ArxRegressor::new(spec.clone()).map_err(map)?;
        Ok(Self {
            name: name.to_string(),
            na: spec.na,
            nb1: spec.nb + 1,
            h_idx: spec.index_h(),
            spec,
            labels,
            reg,
            est,
            adapt: cfg.adapt,
            last_error: 0.0,
        })
    }

    /// The ARX structure.
    pub fn spec(&self) -> &ArxSpec {
        &self.spec
    }

    /// The current parameter estimates, in the order of [`OnlineModel::labels`].
    pub fn theta(&self) -> &[f64] {
        self.est.theta()
    }

    /// The parameter labels (`a1`, `b0`, `b0_u2`, `h`).
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The read-only view the [`crate::Controller::model`] implementations hand out.
    pub fn view(&self) -> ModelView<'_> {
        ModelView {
            name: self.name(),
            labels: self.labels(),
            theta: self.theta(),
        }
    }

    /// The a-priori prediction error of the last update.
    pub fn last_error(&self) -> f64 {
        self.last_error
    }

    /// The estimator, for inspection (covariance, forgetting).
    pub fn estimator(&self) -> &dyn Estimator {
        self.est.as_dyn()
    }

    /// Whether the model adapts (false = fixed-gain mode).
    pub fn adapts(&self) -> bool {
        self.adapt
    }

    /// a_i, i = 1..=na.
    #[inline]
    pub fn a(&self, i: usize) -> f64 {
        debug_assert!(i >= 1 && i <= self.na, "a_{i} does not exist");
        self.est.theta()[i - 1]
    }

    /// b_i of input k.
    #[inline]
    pub fn b(&self, k: usize, i: usize) -> f64 {
        debug_assert!(
            k < self.spec.n_inputs && i < self.nb1,
            "b_{i} of {k} does not exist"
        );
        self.est.theta()[self.na + k * self.nb1 + i]
    }

    /// The forcing term h (0 without offset).
    #[inline]
    pub fn h(&self) -> f64 {
        self.h_idx.map_or(0.0, |i| self.est.theta()[i])
    }

    /// The regressor φ(t−1) of the next update (laid out like theta: φ of a_i is
    /// −y(t−i), φ of b_i of input k is u_k(t−delay−i), φ of h is 1).
    #[inline]
    pub fn phi(&self) -> &[f64] {
        self.reg.phi()
    }

    /// Fills the regressor history with a plant at rest.
    pub fn start(&mut self, y0: f64, u0: &[f64]) {
        self.reg.fill(y0, u0);
    }

    /// One estimator update with φ(t−1) and y(t). Allocation-free.
    #[inline]
    pub fn update(&mut self, y: f64) {
        self.last_error = self.est.update(self.reg.phi(), y);
    }

    /// Records y(t), u(t) at the end of the sample. Allocation-free.
    #[inline]
    pub fn push(&mut self, y: f64, u: &[f64]) {
        self.reg.push(y, u);
    }

    /// Past output y(t−1−k) (before this sample's push).
    #[inline]
    pub fn past_y(&self, k: usize) -> f64 {
        self.reg.past_y(k)
    }

    /// Past input u_input(t−1−k).
    #[inline]
    pub fn past_u(&self, input: usize, k: usize) -> f64 {
        self.reg.past_u(input, k)
    }

    /// The dead-band gate; ignored in fixed-gain mode.
    pub fn set_enabled(&mut self, on: bool) {
        if self.adapt {
            self.est.as_dyn_mut().set_enabled(on);
        }
    }

    /// Changes the forgetting factor.
    pub fn set_forgetting(&mut self, lambda: f64) -> Result<()> {
        check_forgetting("lambda_f", lambda)?;
        self.est
            .as_dyn_mut()
            .set_forgetting(lambda)
            .map_err(|e| invalid("lambda_f", e, "a forgetting factor in (0, 1]"))
    }

    /// Makes a U-D estimator run its generic update instead of its fixed-size kernel (see
    /// `hydrac_estim::UdRls::update`); only for the bit-identity tests. No effect on RLS.
    #[doc(hidden)]
    pub fn set_generic_estimator_update(&mut self, generic: bool) {
        if let ModelEstimator::Ud(e) = &mut self.est {
            e.set_generic_update(generic);
        }
    }

    /// Switches adaptation on or off (fixed-gain mode).
    pub fn set_adapt(&mut self, adapt: bool) {
        self.adapt = adapt;
        self.est.as_dyn_mut().set_enabled(adapt);
    }
}
