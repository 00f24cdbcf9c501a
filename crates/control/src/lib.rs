//! # hydrac-control
//!
//! Control laws. This crate owns the [`Controller`] trait, SISO and MIMO adaptive
//! Generalized Predictive Control (thesis 3.1), Minimum Variance Control (3.2), a PID
//! baseline, constrained GPC, hybrid task mapping, and the plugin ABI with its loader.
//!
//! **Architecture invariant:** this crate knows nothing about plants or files. Control
//! laws do no I/O and allocate nothing per step after construction.

/// Errors of the control crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// An invalid setting, found at construction or when a parameter is changed.
    #[error("invalid setting {name} = {value}: {expected}")]
    InvalidSetting {
        /// The setting's name, e.g. `n2` or `lambda_f`.
        name: String,
        /// The value given, as text.
        value: String,
        /// What would be right.
        expected: String,
    },
    /// A parameter name that this controller does not know.
    #[error("unknown controller parameter `{name}`; valid names: {valid}")]
    UnknownParam {
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// The number of signals given does not match the controller.
    #[error("expected {expected} {what}, got {got}")]
    Dimension {
        /// What was counted.
        what: &'static str,
        /// How many the controller has.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A plugin could not be loaded or failed.
    #[error("plugin {path}: {message}")]
    Plugin {
        /// The library's path.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Result alias of this crate.
pub type Result<T, E = ControlError> = std::result::Result<T, E>;

/// What a control step did, besides writing the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// A normal step.
    Ok,
    /// The law could not be evaluated safely (e.g. a degenerate model with b0 ≈ 0 or a
    /// non-finite result); the previous command was held. The reason is static text.
    Held(&'static str),
}

/// A read-only view of one on-line model of a controller.
#[derive(Debug, Clone, Copy)]
pub struct ModelView<'a> {
    /// The model's name, e.g. the loop or channel name (`theta2`, `x`).
    pub name: &'a str,
    /// A label per parameter (`a1`, `b0`, `b1_u2`, `h`).
    pub labels: &'a [String],
    /// The current parameter estimates, in the order of `labels`.
    pub theta: &'a [f64],
}

/// A discrete-time controller with p measured outputs and m commands.
///
/// Lifecycle, in the order the runner calls it:
/// 1. construction (may allocate; validates settings);
/// 2. [`Controller::start`] once, before the first sample;
/// 3. every sample: [`Controller::set_estimation_enabled`] if the runner gates estimation
///    (e.g. the last command was inside the valve dead-band), then [`Controller::step`];
///    [`Controller::set_param`] may be called between samples by scenario events;
/// 4. [`Controller::stop`] once, at the end (also after a fault).
///
/// `step` runs in the hard real-time path: it must not allocate, lock, or do I/O, and at
/// 1 kHz its budget is a few microseconds (see BENCHMARKS.md for the measured medians).
pub trait Controller: Send {
    /// Number of measured outputs p (length of `y` in [`Controller::step`]).
    fn n_outputs(&self) -> usize;
    /// Number of commands m (length of `u` in [`Controller::step`]).
    fn n_inputs(&self) -> usize;
    /// Number of future set-point samples the law needs (N2 for GPC, 1 for MVC/PID).
    fn horizon(&self) -> usize;
    /// Called once before the first sample with the initial outputs and commands.
    /// Not time-critical.
    fn start(&mut self, _y0: &[f64], _u0: &[f64]) {}
    /// One control step at sample t.
    ///
    /// - `y`: the outputs y(t), length p;
    /// - `w`: the future set-points w(t+1) .. w(t+horizon), time-major:
    ///   `w[(j - 1) * p + i]` is w_i(t + j);
    /// - `u`: written with the commands u(t), length m.
    ///
    /// Never writes a non-finite command. Allocation-free; hard real-time budget.
    fn step(&mut self, y: &[f64], w: &[f64], u: &mut [f64]) -> StepStatus;
    /// Switches on-line estimation on or off (the dead-band gate). Default: ignored.
    fn set_estimation_enabled(&mut self, _enabled: bool) {}
    /// Whether the runner should gate estimation when a command lies in `|u| < band`.
    /// Returns the band in command units, or `None` for no gating. Default: `None`.
    fn estimation_gate_band(&self) -> Option<f64> {
        None
    }
    /// Number of on-line models exposed by [`Controller::model`].
    fn model_count(&self) -> usize {
        0
    }
    /// The k-th on-line model, if any.
    fn model(&self, _k: usize) -> Option<ModelView<'_>> {
        None
    }
    /// Names of the parameters that [`Controller::set_param`] accepts.
    fn param_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// Changes a tuning parameter between samples (e.g. `lambda_c`, `n2`). Not real-time.
    fn set_param(&mut self, name: &str, _value: f64) -> Result<()> {
        Err(ControlError::UnknownParam {
            name: name.to_string(),
            valid: self.param_names().join(", "),
        })
    }
    /// Called once at the end of a run, also after a fault. Not time-critical.
    fn stop(&mut self) {}
}
