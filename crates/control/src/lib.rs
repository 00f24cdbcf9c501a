//! # hydrac-control
//!
//! Control laws. This crate owns the [`Controller`] trait, SISO and MIMO adaptive
//! Generalized Predictive Control (thesis 3.1), Minimum Variance Control (3.2), a PID
//! baseline, constrained GPC, hybrid task mapping, and the plugin ABI with its loader.
//!
//! | item | thesis |
//! |---|---|
//! | [`GpcSiso`] | 3.1.1, (3-4)–(3-9), tuning (4-8) |
//! | [`GpcMimo`] | 3.1.2, (3-11)–(3-13), models (4-16)/(5-11)/(5-12) |
//! | [`Mvc`] | 3.2, (3-18); position (4-12)/(4-13), force (5-2)/(5-8) |
//! | [`Pid`] | baseline, not in the thesis |
//! | [`gpc::ChannelDesign`] | the Diophantine recursion and free response |
//!
//! **Units.** The laws are unit-agnostic; the runner scales signals. The thesis' (4-7)
//! model maps spool metres to radians; its GPC tuning λc = 1000 (4-8b) assumes the output
//! in **radians**: only there is λc a weight that matters (≈1% of GᵀG; in degrees GᵀG is
//! 3283 times larger and λc has no effect), and the thesis' estimates converge to (4-7),
//! which is in rad/m. `tests/gpc_closed_loop.rs` measures both units.
//!
//! **Architecture invariant:** this crate knows nothing about plants or files. Control
//! laws do no I/O and allocate nothing per step after construction (the constrained GPC
//! path, which calls clarabel, is the documented exception).

pub mod bench_cases;
pub mod config;
mod controller;
pub mod deadband;
pub mod gpc;
pub mod model;
pub mod mvc;
mod pending;
pub mod pid;
pub mod plugin;
pub mod stability;

pub use config::{
    EstimatorKind, GpcConfig, GpcConstraints, MimoChannelConfig, MimoGpcConfig, ModelConfig,
    MvcConfig, MvcMode, PidConfig,
};
pub use controller::Controller;
pub use gpc::{GpcMimo, GpcSiso};
pub use model::OnlineModel;
pub use mvc::Mvc;
pub use pid::Pid;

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
    /// A runner tolerates a run of these (it may recover) up to a limit.
    Held(&'static str),
    /// The controller has failed and will not recover by itself (e.g. a plugin's step
    /// returned an error or panicked); the command was set to null. A runner ends the run
    /// at once. The reason is static text.
    Failed(&'static str),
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
