//! The controller plugin ABI: the C-compatible function table a plugin library exports,
//! the [`export_controller!`](crate::export_controller) macro that generates it from an
//! ordinary [`Controller`], and the host side that loads a library
//! ([`PluginLibrary::load`]) and drives its controllers ([`PluginController`]).
//!
//! # The shape
//!
//! A plugin is a `cdylib` exporting two symbols:
//!
//! - `hydrac_plugin_abi_version() -> u32`, which must return [`ABI_VERSION`];
//! - `hydrac_plugin_vtable() -> *const PluginVTable`, a `#[repr(C)]` table whose first
//!   field is its own size in bytes.
//!
//! The host calls the version symbol first, then reads only the table's `size` field, and
//! refuses the library (naming the file and the found and expected values) unless both
//! match, before it calls anything else. Every other entry takes an opaque instance
//! handle, plain `f64` slices as pointer and length, and returns an `i32` status from
//! [`code`]. Configuration and the loop's context travel as UTF-8 JSON text, so a config
//! struct can grow without changing the table.
//!
//! # Failure containment
//!
//! Every exported function runs its body under `catch_unwind`; a panic becomes
//! [`code::PANIC`] and its message is kept as the instance's last error, readable as
//! UTF-8 through `last_error`. The host never lets a panic cross the boundary (a plugin
//! built with `panic = "abort"` would still abort the process: do not). When a step
//! fails, [`PluginController`] writes the null command (0) and reports
//! [`StepStatus::Failed`] from then on, so the runner ends the run at once with the valve
//! at null; [`PluginController::reset`] rebuilds the instance.
//!
//! # Lifetime
//!
//! A loaded library is never unloaded: the host keeps it in a process-wide registry
//! keyed by its canonical path, and loading the same file again returns the same table.
//! This keeps every function pointer valid, and it makes the `&'static str` reason of a
//! plugin's [`StepStatus::Held`] truly `'static` in the host.
//!
//! # Fidelity
//!
//! [`PluginController`] serves the whole [`Controller`] trait: dimensions, horizon (asked
//! live, since a `set_param` may change it), `start`, `step`, the estimation gate, the
//! on-line models (names and labels are read at creation and after each `set_param`; the
//! parameter vector is read live, without copying), `param_names`, `set_param` and `stop`. A step through the
//! table allocates nothing on either side.

use std::ffi::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::{ControlError, Controller, ModelView, Result, StepStatus};

/// The ABI version this crate speaks; a plugin must report the same.
pub const ABI_VERSION: u32 = 1;

/// Name of the exported version function, `extern "C" fn() -> u32`.
pub const ABI_VERSION_SYMBOL: &str = "hydrac_plugin_abi_version";

/// Name of the exported table function, `extern "C" fn() -> *const PluginVTable`.
pub const VTABLE_SYMBOL: &str = "hydrac_plugin_vtable";

/// Status codes returned by the table's functions.
pub mod code {
    /// Success.
    pub const OK: i32 = 0;
    /// `step` only: the law held its command; the reason is in the out-parameters.
    pub const HELD: i32 = 1;
    /// The call failed with an error; the text is the instance's last error.
    pub const ERROR: i32 = -1;
    /// The call panicked; the panic message is the instance's last error.
    pub const PANIC: i32 = -2;
    /// A null handle or a null pointer with a non-zero length.
    pub const BAD_ARGUMENT: i32 = -3;
}

/// An opaque controller instance owned by the plugin.
pub type Handle = *mut c_void;

/// What the host tells a plugin about the loop it will close, as JSON at creation.
///
/// Every field has a default, so a host and a plugin built at different times agree on
/// the fields they both know.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PluginContext {
    /// Sampling period, s.
    pub dt_s: f64,
    /// Number of measured outputs p the loop gives.
    pub n_outputs: usize,
    /// Number of commands m the loop takes.
    pub n_inputs: usize,
    /// The plant's command limits `[min, max]`, in command units, if known.
    pub input_limits: Option<[f64; 2]>,
    /// The controlled signals' names (log names).
    pub signals: Vec<String>,
    /// The scenario's seed.
    pub seed: u64,
}

impl Default for PluginContext {
    fn default() -> Self {
        Self {
            dt_s: 0.001,
            n_outputs: 1,
            n_inputs: 1,
            input_limits: None,
            signals: Vec::new(),
            seed: 0,
        }
    }
}

/// Names and labels of one on-line model, as the plugin describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelDescription {
    /// The model's name ([`ModelView::name`]).
    pub name: String,
    /// Its parameter labels ([`ModelView::labels`]).
    pub labels: Vec<String>,
}

/// The static facts of an instance, sent as JSON by the table's `describe`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PluginDescription {
    /// [`Controller::n_outputs`].
    pub n_outputs: usize,
    /// [`Controller::n_inputs`].
    pub n_inputs: usize,
    /// [`Controller::horizon`] at the time of the description.
    pub horizon: usize,
    /// One entry per [`Controller::model`].
    pub models: Vec<ModelDescription>,
    /// [`Controller::param_names`].
    pub param_names: Vec<String>,
}

impl PluginDescription {
    /// Describes a controller.
    pub fn of(c: &dyn Controller) -> Self {
        let models = (0..c.model_count())
            .filter_map(|k| c.model(k))
            .map(|v| ModelDescription {
                name: v.name.to_string(),
                labels: v.labels.to_vec(),
            })
            .collect();
        Self {
            n_outputs: c.n_outputs(),
            n_inputs: c.n_inputs(),
            horizon: c.horizon(),
            models,
            param_names: c.param_names(),
        }
    }
}

/// The function table of a plugin, version [`ABI_VERSION`].
///
/// Pointer-and-length pairs are `f64` slices (or UTF-8 bytes); a length of 0 allows a
/// null pointer. Text returned through out-parameters stays valid until the next call
/// on the same handle (for `last_error` with a null handle: until the next `create` on
/// the same thread). New entries are only ever appended, with a new [`ABI_VERSION`].
#[repr(C)]
pub struct PluginVTable {
    /// `size_of::<PluginVTable>()` as the plugin was compiled; checked first.
    pub size: usize,
    /// [`ABI_VERSION`] again, checked after `size`.
    pub abi_version: u32,
    /// Builds an instance from the config JSON and the [`PluginContext`] JSON; writes the
    /// handle on [`code::OK`]. On failure the text is `last_error(null)`.
    pub create: unsafe extern "C" fn(
        config: *const u8,
        config_len: usize,
        context: *const u8,
        context_len: usize,
        out: *mut Handle,
    ) -> i32,
    /// Drops an instance. The handle is invalid afterwards.
    pub destroy: unsafe extern "C" fn(handle: Handle),
    /// The last error of an instance (or, with a null handle, of the last `create` on
    /// this thread), as UTF-8; empty if none.
    pub last_error: unsafe extern "C" fn(handle: Handle, text: *mut *const u8, len: *mut usize),
    /// The instance's [`PluginDescription`] as UTF-8 JSON.
    pub describe:
        unsafe extern "C" fn(handle: Handle, text: *mut *const u8, len: *mut usize) -> i32,
    /// Writes [`Controller::horizon`].
    pub horizon: unsafe extern "C" fn(handle: Handle, out: *mut usize) -> i32,
    /// [`Controller::start`].
    pub start: unsafe extern "C" fn(
        handle: Handle,
        y0: *const f64,
        y0_len: usize,
        u0: *const f64,
        u0_len: usize,
    ) -> i32,
    /// [`Controller::step`]; returns [`code::OK`], or [`code::HELD`] with the reason (a
    /// `'static` UTF-8 string of the plugin) in `held`/`held_len`, or an error code.
    pub step: unsafe extern "C" fn(
        handle: Handle,
        y: *const f64,
        y_len: usize,
        w: *const f64,
        w_len: usize,
        u: *mut f64,
        u_len: usize,
        held: *mut *const u8,
        held_len: *mut usize,
    ) -> i32,
    /// Rebuilds the instance from the config and context it was created with.
    pub reset: unsafe extern "C" fn(handle: Handle) -> i32,
    /// [`Controller::set_estimation_enabled`]; `enabled` is 0 or 1.
    pub set_estimation_enabled: unsafe extern "C" fn(handle: Handle, enabled: u8) -> i32,
    /// [`Controller::estimation_gate_band`]: writes 1 and the band, or 0.
    pub estimation_gate_band:
        unsafe extern "C" fn(handle: Handle, has_band: *mut u8, band: *mut f64) -> i32,
    /// The parameter vector of model `k` ([`ModelView::theta`]), borrowed from the
    /// instance until its next call; [`code::ERROR`] if there is no such model.
    pub model_theta: unsafe extern "C" fn(
        handle: Handle,
        k: usize,
        theta: *mut *const f64,
        len: *mut usize,
    ) -> i32,
    /// [`Controller::set_param`] with a UTF-8 name.
    pub set_param:
        unsafe extern "C" fn(handle: Handle, name: *const u8, name_len: usize, value: f64) -> i32,
    /// [`Controller::stop`].
    pub stop: unsafe extern "C" fn(handle: Handle) -> i32,
}

/// Generates a plugin's exported functions from an ordinary [`Controller`] type.
///
/// `export_controller!(Type, Config, constructor)` where `Config: serde::Deserialize` and
/// `constructor: fn(Config, &PluginContext) -> Result<Type, E>` with `E: Display`. Call
/// it once, at the root of a `cdylib` crate (`crate-type = ["cdylib"]`). It defines
/// `hydrac_plugin_abi_version` and `hydrac_plugin_vtable`; every function of the table
/// wraps its body in `catch_unwind`. A complete plugin:
///
/// ```
/// use hydrac_control::plugin::PluginContext;
/// use hydrac_control::{Controller, StepStatus};
///
/// /// A proportional law u(t) = k·(w(t+1) − y(t)).
/// pub struct Gain {
///     k: f64,
/// }
///
/// /// Its configuration: the map a scenario passes to `plugin(path, #{k: ..})`.
/// #[derive(serde::Deserialize)]
/// pub struct GainConfig {
///     k: f64,
/// }
///
/// impl Gain {
///     fn from_plugin(cfg: GainConfig, _loop: &PluginContext) -> Result<Self, String> {
///         if cfg.k.is_finite() {
///             Ok(Gain { k: cfg.k })
///         } else {
///             Err(format!("k = {} is not a finite gain", cfg.k))
///         }
///     }
/// }
///
/// impl Controller for Gain {
///     fn n_outputs(&self) -> usize { 1 }
///     fn n_inputs(&self) -> usize { 1 }
///     fn horizon(&self) -> usize { 1 }
///     fn step(&mut self, y: &[f64], w: &[f64], u: &mut [f64]) -> StepStatus {
///         u[0] = self.k * (w[0] - y[0]);
///         StepStatus::Ok
///     }
/// }
///
/// hydrac_control::export_controller!(Gain, GainConfig, Gain::from_plugin);
/// # fn main() {
/// # use hydrac_control::plugin::PluginLibrary;
/// # // The host side, here on the exports linked into this program.
/// # let lib = unsafe { PluginLibrary::from_exports("gain", hydrac_plugin_abi_version, hydrac_plugin_vtable) }.unwrap();
/// # let mut c = lib.create(r#"{"k": 2.0}"#, &PluginContext::default()).unwrap();
/// # let mut u = [0.0];
/// # assert_eq!(c.step(&[1.0], &[1.5], &mut u), StepStatus::Ok);
/// # assert_eq!(u, [1.0]);
/// # let e = lib.create("{}", &PluginContext::default()).unwrap_err();
/// # assert!(e.to_string().contains("missing field `k`"), "{e}");
/// # }
/// ```
#[macro_export]
macro_rules! export_controller {
    ($ctrl:ty, $config:ty, $ctor:expr) => {
        /// The factory the plugin table is generated for.
        #[doc(hidden)]
        pub struct __HydracPluginFactory;

        impl $crate::plugin::guest::Factory for __HydracPluginFactory {
            type Ctrl = $ctrl;
            type Config = $config;
            fn create(
                config: $config,
                context: &$crate::plugin::PluginContext,
            ) -> ::std::result::Result<$ctrl, ::std::string::String> {
                ($ctor)(config, context).map_err(|e| ::std::string::ToString::to_string(&e))
            }
        }

        /// The plugin ABI version; the host checks it before any other call.
        #[no_mangle]
        pub extern "C" fn hydrac_plugin_abi_version() -> u32 {
            $crate::plugin::ABI_VERSION
        }

        /// The plugin's function table.
        #[no_mangle]
        pub extern "C" fn hydrac_plugin_vtable() -> *const $crate::plugin::PluginVTable {
            static VTABLE: $crate::plugin::PluginVTable =
                $crate::plugin::guest::vtable::<__HydracPluginFactory>();
            &VTABLE
        }
    };
}

/// The plugin side: the generic shims [`export_controller!`](crate::export_controller)
/// puts in the table. Plugins use them through the macro; [`guest::vtable`] with a
/// hand-written [`guest::Factory`] also builds a table inside a host process (the tests
/// serve `GpcSiso` this way).
pub mod guest {
    use super::*;
    use std::cell::RefCell;

    /// How a plugin builds its controller; implemented by the macro.
    pub trait Factory: 'static {
        /// The controller type.
        type Ctrl: Controller + 'static;
        /// Its configuration, deserialized from the host's JSON.
        type Config: serde::de::DeserializeOwned;
        /// Builds a controller; the error is shown to the user.
        fn create(
            config: Self::Config,
            context: &PluginContext,
        ) -> std::result::Result<Self::Ctrl, String>;
    }

    /// A live instance: the controller and what `reset`, `describe` and `last_error` need.
    pub struct Instance<F: Factory> {
        ctrl: F::Ctrl,
        config: String,
        context: PluginContext,
        description: String,
        error: RefCell<String>,
    }

    thread_local! {
        static CREATE_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
    }

    /// The table of factory `F`.
    pub const fn vtable<F: Factory>() -> PluginVTable {
        PluginVTable {
            size: std::mem::size_of::<PluginVTable>(),
            abi_version: ABI_VERSION,
            create: create::<F>,
            destroy: destroy::<F>,
            last_error: last_error::<F>,
            describe: describe::<F>,
            horizon: horizon::<F>,
            start: start::<F>,
            step: step::<F>,
            reset: reset::<F>,
            set_estimation_enabled: set_estimation_enabled::<F>,
            estimation_gate_band: estimation_gate_band::<F>,
            model_theta: model_theta::<F>,
            set_param: set_param::<F>,
            stop: stop::<F>,
        }
    }

    fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic with a non-text payload".to_string());
        format!("panicked: {what}")
    }

    fn build<F: Factory>(
        config: &str,
        context: &PluginContext,
    ) -> std::result::Result<F::Ctrl, String> {
        let cfg: F::Config = serde_json::from_str(config)
            .map_err(|e| format!("invalid configuration: {}", json_message(&e)))?;
        F::create(cfg, context)
    }

    /// A serde_json error without its " at line 1 column 17": the position is in JSON
    /// text the host generated, not in anything the user wrote.
    fn json_message(e: &serde_json::Error) -> String {
        let text = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        text.strip_suffix(&suffix)
            .map(str::to_string)
            .unwrap_or(text)
    }

    fn description_of(c: &dyn Controller) -> String {
        serde_json::to_string(&PluginDescription::of(c)).unwrap_or_default()
    }

    /// # Safety
    /// `p` is null with `len == 0`, or points to `len` readable bytes.
    unsafe fn text<'a>(p: *const u8, len: usize) -> std::result::Result<&'a str, String> {
        if len == 0 {
            return Ok("");
        }
        if p.is_null() {
            return Err("a null text pointer with a non-zero length".to_string());
        }
        // SAFETY: the caller guarantees `len` readable bytes at `p`.
        let bytes = unsafe { std::slice::from_raw_parts(p, len) };
        std::str::from_utf8(bytes).map_err(|e| format!("text is not UTF-8: {e}"))
    }

    /// # Safety
    /// `p` is null with `len == 0`, or points to `len` readable `f64`.
    unsafe fn floats<'a>(p: *const f64, len: usize) -> Option<&'a [f64]> {
        match (len, p.is_null()) {
            (0, _) => Some(&[]),
            (_, true) => None,
            // SAFETY: the caller guarantees `len` readable values at `p`.
            _ => Some(unsafe { std::slice::from_raw_parts(p, len) }),
        }
    }

    /// # Safety
    /// `p` is null with `len == 0`, or points to `len` writable `f64`.
    unsafe fn floats_mut<'a>(p: *mut f64, len: usize) -> Option<&'a mut [f64]> {
        match (len, p.is_null()) {
            (0, _) => Some(&mut []),
            (_, true) => None,
            // SAFETY: the caller guarantees `len` writable values at `p`, not aliased.
            _ => Some(unsafe { std::slice::from_raw_parts_mut(p, len) }),
        }
    }

    /// Runs `body` on the instance under `catch_unwind`, recording a panic's message.
    ///
    /// # Safety
    /// `h` is null or a live handle of factory `F`, not used concurrently.
    unsafe fn with<F: Factory>(h: Handle, body: impl FnOnce(&mut Instance<F>) -> i32) -> i32 {
        if h.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: a non-null handle came from `create::<F>` and is still live.
        let inst = unsafe { &mut *(h as *mut Instance<F>) };
        match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
            Ok(c) => c,
            Err(p) => {
                *inst.error.borrow_mut() = panic_text(p);
                code::PANIC
            }
        }
    }

    /// [`with`] for the read-only entries: the instance is only shared, so a parameter
    /// vector lent by `model_theta` stays valid.
    ///
    /// # Safety
    /// `h` is null or a live handle of factory `F`, not used concurrently.
    unsafe fn with_ref<F: Factory>(h: Handle, body: impl FnOnce(&Instance<F>) -> i32) -> i32 {
        if h.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: a non-null handle came from `create::<F>` and is still live.
        let inst = unsafe { &*(h as *const Instance<F>) };
        match catch_unwind(AssertUnwindSafe(|| body(inst))) {
            Ok(c) => c,
            Err(p) => {
                *inst.error.borrow_mut() = panic_text(p);
                code::PANIC
            }
        }
    }

    unsafe extern "C" fn create<F: Factory>(
        config: *const u8,
        config_len: usize,
        context: *const u8,
        context_len: usize,
        out: *mut Handle,
    ) -> i32 {
        if out.is_null() {
            return code::BAD_ARGUMENT;
        }
        let made = catch_unwind(|| -> std::result::Result<Box<Instance<F>>, String> {
            // SAFETY: the host passes valid pointer-length pairs.
            let config = unsafe { text(config, config_len) }?;
            // SAFETY: as above.
            let context_text = unsafe { text(context, context_len) }?;
            let context: PluginContext = serde_json::from_str(context_text)
                .map_err(|e| format!("invalid loop context from the host: {e}"))?;
            let ctrl = build::<F>(config, &context)?;
            let description = description_of(&ctrl);
            Ok(Box::new(Instance {
                ctrl,
                config: config.to_string(),
                context,
                description,
                error: RefCell::new(String::new()),
            }))
        });
        let (status, message) = match made {
            Ok(Ok(inst)) => {
                // SAFETY: `out` is non-null and writable.
                unsafe { out.write(Box::into_raw(inst) as Handle) };
                (code::OK, String::new())
            }
            Ok(Err(e)) => (code::ERROR, e),
            Err(p) => (code::PANIC, panic_text(p)),
        };
        CREATE_ERROR.with(|e| *e.borrow_mut() = message);
        status
    }

    unsafe extern "C" fn destroy<F: Factory>(h: Handle) {
        if h.is_null() {
            return;
        }
        // A panicking Drop must not unwind into the host; the instance is gone either way.
        let _ = catch_unwind(|| {
            // SAFETY: the handle came from `create::<F>`; the host destroys it once.
            drop(unsafe { Box::from_raw(h as *mut Instance<F>) });
        });
    }

    unsafe extern "C" fn last_error<F: Factory>(h: Handle, out: *mut *const u8, len: *mut usize) {
        if out.is_null() || len.is_null() {
            return;
        }
        let (p, n) = if h.is_null() {
            CREATE_ERROR.with(|e| {
                let e = e.borrow();
                (e.as_ptr(), e.len())
            })
        } else {
            // SAFETY: a non-null handle is live.
            let inst = unsafe { &*(h as *const Instance<F>) };
            let e = inst.error.borrow();
            (e.as_ptr(), e.len())
        };
        // SAFETY: both out-pointers are non-null and writable.
        unsafe {
            out.write(p);
            len.write(n);
        }
    }

    unsafe extern "C" fn describe<F: Factory>(
        h: Handle,
        out: *mut *const u8,
        len: *mut usize,
    ) -> i32 {
        if out.is_null() || len.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: `h` is null or live.
        unsafe {
            with_ref::<F>(h, |inst| {
                out.write(inst.description.as_ptr());
                len.write(inst.description.len());
                code::OK
            })
        }
    }

    unsafe extern "C" fn horizon<F: Factory>(h: Handle, out: *mut usize) -> i32 {
        if out.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: `h` is null or live; `out` is writable.
        unsafe {
            with_ref::<F>(h, |inst| {
                out.write(inst.ctrl.horizon());
                code::OK
            })
        }
    }

    unsafe extern "C" fn start<F: Factory>(
        h: Handle,
        y0: *const f64,
        y0_len: usize,
        u0: *const f64,
        u0_len: usize,
    ) -> i32 {
        // SAFETY: the host passes valid slices.
        let (Some(y0), Some(u0)) = (unsafe { floats(y0, y0_len) }, unsafe { floats(u0, u0_len) })
        else {
            return code::BAD_ARGUMENT;
        };
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| {
                inst.ctrl.start(y0, u0);
                code::OK
            })
        }
    }

    unsafe extern "C" fn step<F: Factory>(
        h: Handle,
        y: *const f64,
        y_len: usize,
        w: *const f64,
        w_len: usize,
        u: *mut f64,
        u_len: usize,
        held: *mut *const u8,
        held_len: *mut usize,
    ) -> i32 {
        if held.is_null() || held_len.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: the host passes valid, non-overlapping slices.
        let slices = unsafe { (floats(y, y_len), floats(w, w_len), floats_mut(u, u_len)) };
        let (Some(y), Some(w), Some(u)) = slices else {
            return code::BAD_ARGUMENT;
        };
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| match inst.ctrl.step(y, w, u) {
                StepStatus::Ok => code::OK,
                StepStatus::Held(why) => {
                    held.write(why.as_ptr());
                    held_len.write(why.len());
                    code::HELD
                }
                StepStatus::Failed(why) => {
                    *inst.error.borrow_mut() = why.to_string();
                    code::ERROR
                }
            })
        }
    }

    unsafe extern "C" fn reset<F: Factory>(h: Handle) -> i32 {
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| match build::<F>(&inst.config, &inst.context) {
                Ok(c) => {
                    inst.description = description_of(&c);
                    inst.ctrl = c;
                    inst.error.borrow_mut().clear();
                    code::OK
                }
                Err(e) => {
                    *inst.error.borrow_mut() = e;
                    code::ERROR
                }
            })
        }
    }

    unsafe extern "C" fn set_estimation_enabled<F: Factory>(h: Handle, enabled: u8) -> i32 {
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| {
                inst.ctrl.set_estimation_enabled(enabled != 0);
                code::OK
            })
        }
    }

    unsafe extern "C" fn estimation_gate_band<F: Factory>(
        h: Handle,
        has: *mut u8,
        band: *mut f64,
    ) -> i32 {
        if has.is_null() || band.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: `h` is null or live; the out-pointers are writable.
        unsafe {
            with_ref::<F>(h, |inst| {
                match inst.ctrl.estimation_gate_band() {
                    Some(b) => {
                        has.write(1);
                        band.write(b);
                    }
                    None => {
                        has.write(0);
                        band.write(0.0);
                    }
                }
                code::OK
            })
        }
    }

    unsafe extern "C" fn model_theta<F: Factory>(
        h: Handle,
        k: usize,
        theta: *mut *const f64,
        len: *mut usize,
    ) -> i32 {
        if theta.is_null() || len.is_null() {
            return code::BAD_ARGUMENT;
        }
        // SAFETY: `h` is null or live; the out-pointers are writable.
        unsafe {
            with_ref::<F>(h, |inst| match inst.ctrl.model(k) {
                Some(v) => {
                    theta.write(v.theta.as_ptr());
                    len.write(v.theta.len());
                    code::OK
                }
                None => {
                    *inst.error.borrow_mut() = format!("no model {k}");
                    code::ERROR
                }
            })
        }
    }

    unsafe extern "C" fn set_param<F: Factory>(
        h: Handle,
        name: *const u8,
        name_len: usize,
        value: f64,
    ) -> i32 {
        // SAFETY: the host passes a valid UTF-8 pointer-length pair.
        let name = match unsafe { text(name, name_len) } {
            Ok(n) => n,
            Err(_) => return code::BAD_ARGUMENT,
        };
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| match inst.ctrl.set_param(name, value) {
                Ok(()) => {
                    inst.description = description_of(&inst.ctrl);
                    code::OK
                }
                Err(e) => {
                    *inst.error.borrow_mut() = e.to_string();
                    code::ERROR
                }
            })
        }
    }

    unsafe extern "C" fn stop<F: Factory>(h: Handle) -> i32 {
        // SAFETY: `h` is null or live.
        unsafe {
            with::<F>(h, |inst| {
                inst.ctrl.stop();
                code::OK
            })
        }
    }
}

/// A loaded plugin library whose ABI version and table size were checked.
///
/// Cheap to copy: the library itself stays loaded for the life of the process.
#[derive(Clone, Copy)]
pub struct PluginLibrary {
    path: &'static str,
    vtable: &'static PluginVTable,
}

impl std::fmt::Debug for PluginLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginLibrary")
            .field("path", &self.path)
            .finish()
    }
}

/// Libraries loaded so far, by canonical path; never unloaded.
static LOADED: Mutex<Vec<(PathBuf, PluginLibrary)>> = Mutex::new(Vec::new());

impl PluginLibrary {
    /// Loads a plugin library, or returns the one already loaded from the same file.
    ///
    /// Before any other call into the library it calls `hydrac_plugin_abi_version` and
    /// reads the table's `size` field; a mismatch is refused with an error naming the file
    /// and the found and expected values.
    pub fn load(path: impl AsRef<Path>) -> Result<PluginLibrary> {
        let path = path.as_ref();
        let canon = path.canonicalize().map_err(|e| ControlError::Plugin {
            path: path.display().to_string(),
            message: format!("cannot open the plugin library: {e}"),
        })?;
        let fail = |message: String| ControlError::Plugin {
            path: canon.display().to_string(),
            message,
        };
        let mut loaded = LOADED.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, lib)) = loaded.iter().find(|(p, _)| *p == canon) {
            return Ok(*lib);
        }
        // SAFETY: loading runs the library's initializers; a hydrac plugin is a Rust
        // cdylib with none beyond the standard library's. This is the trust the user
        // gives a plugin by naming it.
        let lib = unsafe { libloading::Library::new(&canon) }
            .map_err(|e| fail(format!("cannot load the plugin library: {e}")))?;
        let vtable = Self::checked_vtable(&lib).map_err(fail)?;
        // Never unloaded: every pointer into the library stays valid.
        std::mem::forget(lib);
        let lib = PluginLibrary {
            path: Box::leak(canon.display().to_string().into_boxed_str()),
            vtable,
        };
        loaded.push((canon, lib));
        Ok(lib)
    }

    /// A plugin linked into this process instead of loaded from a file (a plugin crate
    /// used as an `rlib`, whose exports are ordinary functions), checked exactly as
    /// [`PluginLibrary::load`] checks a library. `name` stands for the path in messages.
    ///
    /// # Safety
    /// `abi_version` and `vtable` must be a plugin's two exports (as generated by
    /// [`export_controller!`](crate::export_controller)) or functions of the same
    /// contract: if the version and size match, the table is used as a [`PluginVTable`].
    pub unsafe fn from_exports(
        name: &'static str,
        abi_version: unsafe extern "C" fn() -> u32,
        vtable: unsafe extern "C" fn() -> *const PluginVTable,
    ) -> Result<PluginLibrary> {
        // SAFETY: per this function's contract.
        let vtable = unsafe { checked(abi_version, || Ok(vtable)) }.map_err(|message| {
            ControlError::Plugin {
                path: name.to_string(),
                message,
            }
        })?;
        Ok(PluginLibrary { path: name, vtable })
    }

    /// Looks up a library's two exports and checks them.
    fn checked_vtable(
        lib: &libloading::Library,
    ) -> std::result::Result<&'static PluginVTable, String> {
        // SAFETY: the symbol's type is fixed by the ABI; a library that exports the name
        // with another type is not a hydrac plugin, which the user vouched for.
        let version: unsafe extern "C" fn() -> u32 = unsafe {
            *lib.get::<unsafe extern "C" fn() -> u32>(ABI_VERSION_SYMBOL.as_bytes())
                .map_err(|_| {
                    format!(
                        "not a hydrac plugin: it exports no `{ABI_VERSION_SYMBOL}` function \
                         (generate the exports with hydrac_control::export_controller!)"
                    )
                })?
        };
        let table = || {
            // SAFETY: as for the version symbol.
            unsafe {
                lib.get::<unsafe extern "C" fn() -> *const PluginVTable>(VTABLE_SYMBOL.as_bytes())
                    .map(|s| *s)
                    .map_err(|_| format!("the plugin exports no `{VTABLE_SYMBOL}` function"))
            }
        };
        // SAFETY: the library is never unloaded (the caller forgets it on success).
        unsafe { checked(version, table) }
    }
}

/// The version check, then the size check, then the table: nothing else is called or
/// read before both match.
///
/// # Safety
/// `version` and the function `table` yields follow the plugin export contract, and the
/// memory behind them is never unloaded.
unsafe fn checked(
    version: unsafe extern "C" fn() -> u32,
    table: impl FnOnce() -> std::result::Result<unsafe extern "C" fn() -> *const PluginVTable, String>,
) -> std::result::Result<&'static PluginVTable, String> {
    // SAFETY: the function takes nothing and returns a number.
    let found = unsafe { version() };
    if found != ABI_VERSION {
        return Err(format!(
            "plugin ABI version mismatch: the library reports version {found}, this hydrac \
                 expects version {ABI_VERSION}; rebuild the plugin against this hydrac-control"
        ));
    }
    let table = table()?;
    // SAFETY: as above.
    let vt = unsafe { table() };
    if vt.is_null() {
        return Err(format!("`{VTABLE_SYMBOL}` returned a null table"));
    }
    // Only the leading size field is read until it matches ours.
    // SAFETY: every table version starts with its size as a usize.
    let size = unsafe { (vt as *const usize).read() };
    let expected = std::mem::size_of::<PluginVTable>();
    if size != expected {
        return Err(format!(
            "plugin vtable size mismatch: the library's table is {size} bytes, this hydrac \
                 expects {expected} bytes (ABI version {ABI_VERSION}); rebuild the plugin \
                 against this hydrac-control"
        ));
    }
    // SAFETY: the size matches, so the pointer is a whole table, in a library that
    // is never unloaded.
    let vt: &'static PluginVTable = unsafe { &*vt };
    if vt.abi_version != ABI_VERSION {
        return Err(format!(
            "plugin ABI version mismatch: the table reports version {}, this hydrac \
                 expects version {ABI_VERSION}",
            vt.abi_version
        ));
    }
    Ok(vt)
}

impl PluginLibrary {
    /// The library's canonical path (or the name given to [`PluginLibrary::from_exports`]).
    pub fn path(&self) -> &'static str {
        self.path
    }

    fn error(&self, message: String) -> ControlError {
        ControlError::Plugin {
            path: self.path.to_string(),
            message,
        }
    }

    /// Creates a controller from its configuration (JSON text, deserialized by the
    /// plugin into its own config type) and the loop's context.
    pub fn create(&self, config_json: &str, context: &PluginContext) -> Result<PluginController> {
        let context_json = serde_json::to_string(context)
            .map_err(|e| self.error(format!("cannot encode the loop context: {e}")))?;
        let mut handle: Handle = std::ptr::null_mut();
        // SAFETY: valid UTF-8 pointer-length pairs and a writable out-pointer.
        let c = unsafe {
            (self.vtable.create)(
                config_json.as_ptr(),
                config_json.len(),
                context_json.as_ptr(),
                context_json.len(),
                &mut handle,
            )
        };
        if c != code::OK || handle.is_null() {
            // SAFETY: a null handle asks for this thread's last create error.
            let why = unsafe { read_error(self.vtable, std::ptr::null_mut()) };
            return Err(self.error(match c {
                // The plugin's own message says what was wrong (a panic's starts with
                // "panicked").
                code::ERROR | code::PANIC => why,
                _ => format!("creating the controller failed ({}): {why}", code_name(c)),
            }));
        }
        let mut ctrl = PluginController {
            lib: *self,
            handle,
            desc: PluginDescription {
                n_outputs: 0,
                n_inputs: 0,
                horizon: 0,
                models: Vec::new(),
                param_names: Vec::new(),
            },
            faulted: false,
        };
        ctrl.desc = ctrl.read_description()?;
        Ok(ctrl)
    }
}

/// A short name of a status code, for messages.
fn code_name(c: i32) -> &'static str {
    match c {
        code::OK => "ok",
        code::HELD => "held",
        code::ERROR => "error",
        code::PANIC => "panic",
        code::BAD_ARGUMENT => "bad argument",
        _ => "unknown status",
    }
}

/// Copies the last error of `h` (or of the last create, for a null handle).
///
/// # Safety
/// `h` is null or a live handle of `vt`.
unsafe fn read_error(vt: &PluginVTable, h: Handle) -> String {
    let mut p: *const u8 = std::ptr::null();
    let mut n = 0usize;
    // SAFETY: writable out-pointers; `h` per the caller.
    unsafe { (vt.last_error)(h, &mut p, &mut n) };
    if p.is_null() || n == 0 {
        return "(the plugin gave no message)".to_string();
    }
    // SAFETY: the plugin returns `n` readable bytes, valid until its next call.
    let bytes = unsafe { std::slice::from_raw_parts(p, n) };
    String::from_utf8_lossy(bytes).into_owned()
}

/// The reason of a step that failed inside the plugin (an error or a panic).
const STEP_FAILED: &str =
    "the plugin's step failed (error or panic; see PluginController::last_error); command set to null";
/// The reason of a step that wrote a non-finite command.
const NON_FINITE: &str = "the plugin wrote a non-finite command; command set to null";
/// The reason given when a plugin's held reason is not valid UTF-8.
const HELD_NO_REASON: &str = "held (the plugin's reason is not valid UTF-8)";

/// A controller living in a plugin library, driven through its table.
///
/// Implements [`Controller`]; see the [module docs](self) for what happens on failure.
pub struct PluginController {
    lib: PluginLibrary,
    handle: Handle,
    desc: PluginDescription,
    faulted: bool,
}

// SAFETY: the handle is owned by this value alone and used through `&mut self` (or
// `&self` for read-only entries); the plugin's controller type is `Controller: Send`, so
// moving it to another thread is sound.
unsafe impl Send for PluginController {}

impl std::fmt::Debug for PluginController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginController")
            .field("path", &self.lib.path)
            .field("description", &self.desc)
            .field("faulted", &self.faulted)
            .finish()
    }
}

impl PluginController {
    fn read_description(&self) -> Result<PluginDescription> {
        let mut p: *const u8 = std::ptr::null();
        let mut n = 0usize;
        // SAFETY: live handle, writable out-pointers.
        let c = unsafe { (self.lib.vtable.describe)(self.handle, &mut p, &mut n) };
        if c != code::OK || p.is_null() {
            return Err(self.lib.error(format!(
                "describing the controller failed ({}): {}",
                code_name(c),
                self.last_error()
            )));
        }
        // SAFETY: `n` readable bytes, valid until the next call on the handle.
        let bytes = unsafe { std::slice::from_raw_parts(p, n) };
        serde_json::from_slice(bytes).map_err(|e| {
            self.lib
                .error(format!("the plugin's description is not valid: {e}"))
        })
    }

    /// The library this controller lives in.
    pub fn library(&self) -> PluginLibrary {
        self.lib
    }

    /// The plugin's last error message, as UTF-8 text.
    pub fn last_error(&self) -> String {
        // SAFETY: live handle.
        unsafe { read_error(self.lib.vtable, self.handle) }
    }

    /// Whether a call failed, so that every step now writes the null command.
    pub fn is_faulted(&self) -> bool {
        self.faulted
    }

    /// Rebuilds the controller from the configuration and context it was created with,
    /// clearing a fault.
    pub fn reset(&mut self) -> Result<()> {
        // SAFETY: live handle.
        let c = unsafe { (self.lib.vtable.reset)(self.handle) };
        if c != code::OK {
            self.faulted = true;
            return Err(self.lib.error(format!(
                "reset failed ({}): {}",
                code_name(c),
                self.last_error()
            )));
        }
        self.desc = self.read_description()?;
        self.faulted = false;
        Ok(())
    }

    /// Records a failed call: from now on every step writes the null command.
    fn fault(&mut self, c: i32) {
        if c != code::OK {
            self.faulted = true;
        }
    }
}

impl Drop for PluginController {
    fn drop(&mut self) {
        // SAFETY: the handle is live and dropped exactly once, here.
        unsafe { (self.lib.vtable.destroy)(self.handle) };
    }
}

impl Controller for PluginController {
    fn n_outputs(&self) -> usize {
        self.desc.n_outputs
    }
    fn n_inputs(&self) -> usize {
        self.desc.n_inputs
    }
    fn horizon(&self) -> usize {
        let mut n = 0usize;
        // SAFETY: live handle, writable out-pointer.
        match unsafe { (self.lib.vtable.horizon)(self.handle, &mut n) } {
            code::OK => n,
            _ => self.desc.horizon,
        }
    }
    fn start(&mut self, y0: &[f64], u0: &[f64]) {
        // SAFETY: live handle and valid slices.
        let c = unsafe {
            (self.lib.vtable.start)(self.handle, y0.as_ptr(), y0.len(), u0.as_ptr(), u0.len())
        };
        self.fault(c);
    }
    fn step(&mut self, y: &[f64], w: &[f64], u: &mut [f64]) -> StepStatus {
        if self.faulted {
            u.fill(0.0);
            return StepStatus::Failed(STEP_FAILED);
        }
        let mut held: *const u8 = std::ptr::null();
        let mut held_len = 0usize;
        // SAFETY: live handle; `y`, `w` and `u` are valid, `u` is exclusively borrowed.
        let c = unsafe {
            (self.lib.vtable.step)(
                self.handle,
                y.as_ptr(),
                y.len(),
                w.as_ptr(),
                w.len(),
                u.as_mut_ptr(),
                u.len(),
                &mut held,
                &mut held_len,
            )
        };
        let status = match c {
            code::OK => StepStatus::Ok,
            code::HELD => {
                let why = if held.is_null() {
                    None
                } else {
                    // SAFETY: the plugin's reason is a `&'static str` of a library that
                    // is never unloaded, so it lives as long as the process.
                    let bytes: &'static [u8] =
                        unsafe { std::slice::from_raw_parts(held, held_len) };
                    std::str::from_utf8(bytes).ok()
                };
                StepStatus::Held(why.unwrap_or(HELD_NO_REASON))
            }
            _ => {
                self.faulted = true;
                u.fill(0.0);
                return StepStatus::Failed(STEP_FAILED);
            }
        };
        if u.iter().any(|v| !v.is_finite()) {
            u.fill(0.0);
            return StepStatus::Held(NON_FINITE);
        }
        status
    }
    fn set_estimation_enabled(&mut self, enabled: bool) {
        // SAFETY: live handle.
        let c = unsafe { (self.lib.vtable.set_estimation_enabled)(self.handle, u8::from(enabled)) };
        self.fault(c);
    }
    fn estimation_gate_band(&self) -> Option<f64> {
        let (mut has, mut band) = (0u8, 0.0f64);
        // SAFETY: live handle, writable out-pointers.
        let c = unsafe { (self.lib.vtable.estimation_gate_band)(self.handle, &mut has, &mut band) };
        (c == code::OK && has != 0).then_some(band)
    }
    fn model_count(&self) -> usize {
        self.desc.models.len()
    }
    fn model(&self, k: usize) -> Option<ModelView<'_>> {
        let m = self.desc.models.get(k)?;
        let mut p: *const f64 = std::ptr::null();
        let mut n = 0usize;
        // SAFETY: live handle, writable out-pointers.
        let c = unsafe { (self.lib.vtable.model_theta)(self.handle, k, &mut p, &mut n) };
        if c != code::OK || n != m.labels.len() || (p.is_null() && n > 0) {
            return None;
        }
        let theta: &[f64] = if n == 0 {
            &[]
        } else {
            // SAFETY: the plugin lends its own parameter vector until its next call on
            // this handle; no such call can happen while `&self` is borrowed.
            unsafe { std::slice::from_raw_parts(p, n) }
        };
        Some(ModelView {
            name: &m.name,
            labels: &m.labels,
            theta,
        })
    }
    fn param_names(&self) -> Vec<String> {
        self.desc.param_names.clone()
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<()> {
        if !self.desc.param_names.iter().any(|n| n == name) {
            return Err(ControlError::UnknownParam {
                name: name.to_string(),
                valid: self.desc.param_names.join(", "),
            });
        }
        // SAFETY: live handle, valid UTF-8 pointer-length pair.
        let c =
            unsafe { (self.lib.vtable.set_param)(self.handle, name.as_ptr(), name.len(), value) };
        match c {
            code::OK => {
                // A parameter may reshape the law (e.g. its models): describe it again.
                self.desc = self.read_description()?;
                Ok(())
            }
            code::ERROR => Err(self.lib.error(self.last_error())),
            _ => {
                self.faulted = true;
                Err(self.lib.error(format!(
                    "set_param failed ({}): {}",
                    code_name(c),
                    self.last_error()
                )))
            }
        }
    }
    fn stop(&mut self) {
        // SAFETY: live handle.
        let c = unsafe { (self.lib.vtable.stop)(self.handle) };
        self.fault(c);
    }
}
