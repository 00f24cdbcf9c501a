//! The runner loop: one sample is events → read → set-points → control → write → record
//! (design.md, "One sample, the way data flows").
//!
//! Sample k is at t_k = k · dt_s (computed, never accumulated). Per sample, in order:
//!
//! 1. **events** due at t_k fire, once each: time events when t_k ≥ t − 1 ns; signal and
//!    script conditions are tested on the measurement of the previous sample (the initial
//!    measurement at k = 0);
//! 2. **read**: `plant.measure` gives y(t_k) in log units;
//! 3. **set-points**: each loop's trajectories give w(t_k) (logged) and the window
//!    w(t_k+1) .. w(t_k+N) (given to the controller), scaled to controller units;
//! 4. **control**: the dead-band gate switches estimation off when every command of the
//!    loop's previous sample lay inside `estimation_gate_band()` (the commands its inputs
//!    got, as told to `Controller::set_applied`); a dithered loop (the loop
//!    option `dither`) draws its PRBS sample and hands it to the law
//!    (`Controller::set_excitation`: the law writes its command plus the dither and its
//!    estimator regresses on that), until `until_s`; then `controller.step`, timed alone
//!    with `Instant`;
//! 5. **record**: the log gets y, the loops' set-point/measured/error, the commands, the
//!    estimates, the dither with the law's own command, and the compute time, all stamped
//!    t_k;
//! 6. **write**: the commands, saturated to the plant's limits, are held over one period
//!    (`plant.advance`); before the record, each law is told what its inputs got
//!    (`Controller::set_applied`: the saturated command, or with `dead_band_comp` the
//!    law's command that the saturated voltage stands for), so its estimator regresses on
//!    that.
//!
//! Faults (a non-finite plant state, a controller holding its command more than
//! `held_limit` samples in a row, a controller that fails or panics in its step, a failing
//! script callback or event, a stop request such as Ctrl-C) null the valves (u = 0,
//! logged), stop the run and leave the log finished and readable up to that point. An
//! event that changes a law's horizon (N2) resizes the loop's set-point window then, at
//! the event, never inside a step. Everything is deterministic for a given scenario and seed,
//! except the measured compute times, which only go to `/timing` and the profile.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use hydrac_control::StepStatus;

use crate::scenario::{Action, Event, Scenario, Trigger};
use crate::traj::ScriptStats;

/// Everything a recorder needs to know once, before the first sample.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The plant preset.
    pub plant_name: String,
    /// All plant signal names (the `plant` slice of [`Sample`] follows this order).
    pub signal_names: Vec<&'static str>,
    /// Indices of the signals logged on `/plant`.
    pub record_signals: Vec<usize>,
    /// Input names (order of [`Sample::u`]).
    pub input_names: Vec<&'static str>,
    /// The plant's input unit.
    pub input_unit: &'static str,
    /// Controlled signals in loop order (order of [`Sample::loops`]).
    pub loop_signals: Vec<String>,
    /// On-line models: topic name, parameter labels, offset and length in [`Sample::theta`].
    pub estimators: Vec<EstimatorLayout>,
    /// Sample time, s.
    pub dt_s: f64,
    /// The inputs of dithered loops (order of [`Sample::dither`]); empty without dither.
    pub dither_inputs: Vec<String>,
}

/// One on-line model in the log.
#[derive(Debug, Clone)]
pub struct EstimatorLayout {
    /// Name (`/estimator/<name>`).
    pub name: String,
    /// A label per parameter.
    pub labels: Vec<String>,
    /// Offset in [`Sample::theta`].
    pub offset: usize,
}

/// One sample's data, borrowed from the runner's buffers.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Sample index.
    pub k: u64,
    /// Scenario time, ns.
    pub t_ns: u64,
    /// All plant signals, log units.
    pub plant: &'a [f64],
    /// Per controlled signal: (set-point, measured, error), log units.
    pub loops: &'a [[f64; 3]],
    /// Commands applied, plant input unit.
    pub u: &'a [f64],
    /// All estimates, concatenated (see [`Layout::estimators`]).
    pub theta: &'a [f64],
    /// Total compute time of the control steps of this sample, ns.
    pub controller_ns: u64,
    /// Per dithered input (see [`Layout::dither_inputs`]): (dither, the law's command).
    pub dither: &'a [[f64; 2]],
}

/// Receives the run, sample by sample. Implementations keep per-sample cost small.
pub trait Recorder {
    /// Called once before the first sample.
    fn start(&mut self, layout: &Layout) -> anyhow::Result<()>;
    /// Called for every recorded sample.
    fn record(&mut self, s: &Sample<'_>) -> anyhow::Result<()>;
    /// Called once at the end, also after a fault; must leave the log readable.
    fn finish(&mut self) -> anyhow::Result<()>;
    /// After [`Recorder::finish`]: the work the recorder did off the control thread (a
    /// writer thread), or `None` when it did all its work inside [`Recorder::record`].
    fn offload_stats(&self) -> Option<OffloadStats> {
        None
    }
}

/// A recorder that keeps nothing (`hydrac sweep` without `--logs`, `hydrac thesis
/// --no-log`): the run's metrics come from its [`Outcome`], not from a log.
pub struct NullRecorder;

impl Recorder for NullRecorder {
    fn start(&mut self, _layout: &Layout) -> anyhow::Result<()> {
        Ok(())
    }
    fn record(&mut self, _s: &Sample<'_>) -> anyhow::Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Work a [`Recorder`] did on its own thread.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct OffloadStats {
    /// Samples written.
    pub samples: u64,
    /// Wall time the thread spent formatting and writing (not waiting for work), ns.
    pub busy_ns: u64,
    /// CPU time of the thread, ns, where the OS reports it ([`thread_cpu_ns`]).
    pub cpu_ns: Option<u64>,
}

/// CPU time the calling thread has run, ns (Linux: the first field of
/// `/proc/thread-self/schedstat`); `None` where it is not available.
pub fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum EndReason {
    /// The scenario's duration elapsed.
    Completed,
    /// A stop request (Ctrl-C).
    Interrupted {
        /// Scenario time of the stop, s.
        t_s: f64,
    },
    /// A fault; the valves were nulled.
    Fault {
        /// Scenario time of the fault, s.
        t_s: f64,
        /// What happened.
        message: String,
    },
}

/// Runner settings that are not part of the scenario.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Measure the per-sample breakdown (plant, controller, set-points, events, logging).
    pub profile: bool,
    /// Consecutive held steps of one controller after which the run faults.
    pub held_limit: u32,
    /// Set to stop the run at the next sample (Ctrl-C).
    pub stop: Arc<AtomicBool>,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            profile: false,
            held_limit: 1000,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// Per-sample time breakdown, totals in ns (only with [`RunConfig::profile`]).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Profile {
    /// Samples run.
    pub samples: u64,
    /// Plant measure + advance.
    pub plant_ns: u64,
    /// Controller steps.
    pub controller_ns: u64,
    /// Set-point windows (native and script trajectories).
    pub setpoints_ns: u64,
    /// Events (including script conditions).
    pub events_ns: u64,
    /// Recording.
    pub logging_ns: u64,
    /// The whole loop, including finishing the log ([`Outcome::wall_s`]).
    pub total_ns: u64,
    /// Of the set-point and event time, time inside user script functions.
    pub script_ns: u64,
    /// Number of calls into user script functions.
    pub script_calls: u64,
    /// CPU time of the control thread over the loop, ns, where the OS reports it (under
    /// load it is less than `total_ns`: the difference is time the thread waited for a core).
    pub control_cpu_ns: Option<u64>,
    /// What the recorder did on its own thread, running alongside the loop (the
    /// `logging_ns` above is then only the hand-off, including any wait for a free block).
    pub offload: Option<OffloadStats>,
}

/// One controlled signal's recorded series (for metrics and plots).
#[derive(Debug, Clone, Default)]
pub struct LoopSeries {
    /// Signal name.
    pub signal: String,
    /// Set-points, log units.
    pub setpoint: Vec<f64>,
    /// Measurements, log units.
    pub measured: Vec<f64>,
}

/// Final estimates of one model.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FinalEstimate {
    /// Model name.
    pub name: String,
    /// Labels.
    pub labels: Vec<String>,
    /// Values.
    pub theta: Vec<f64>,
}

/// What a run produced besides the log.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// How it ended.
    pub end: EndReason,
    /// Samples run.
    pub samples: u64,
    /// Sample time, s.
    pub dt_s: f64,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Per controlled signal.
    pub series: Vec<LoopSeries>,
    /// Per loop: its signals (joined with `,`) and its step compute times, ns.
    pub controller_ns: Vec<(String, Vec<u64>)>,
    /// Commands applied, per input: names and series.
    pub inputs: Vec<(String, Vec<f64>)>,
    /// Final estimates.
    pub estimates: Vec<FinalEstimate>,
    /// Every plant signal's series (log units), for plots.
    pub plant_series: Vec<(String, Vec<f64>)>,
    /// Per model: name, labels, and one series per parameter, for plots.
    pub theta_series: Vec<(String, Vec<String>, Vec<Vec<f64>>)>,
    /// Per input of a dithered loop (the loop option `dither`), in loop order.
    pub dither: Vec<DitherSeries>,
    /// Events that fired: (label, time s).
    pub fired: Vec<(String, f64)>,
    /// Held steps per loop.
    pub held_steps: Vec<u64>,
    /// Time breakdown (zeros unless profiling, except `samples`, `total_ns` and script).
    pub profile: Profile,
    /// Wall-clock duration of the loop, including finishing the log (draining a writer
    /// thread's queue and closing the file), s.
    pub wall_s: f64,
}

/// One dithered input's series: what the loop's law asked, and the dither added to it
/// (the command written, law + dither within the law's limits, is in [`Outcome::inputs`]).
#[derive(Debug, Clone, Default)]
pub struct DitherSeries {
    /// Input name.
    pub input: String,
    /// The dither d(t_k), command units (0 from `until_s` on).
    pub dither: Vec<f64>,
    /// The law's own command, before the dither.
    pub law: Vec<f64>,
}

/// A loop's dither generators: one PRBS per input, stepped once per sample (no allocation).
struct DitherState {
    prbs: Vec<hydrac_estim::Prbs>,
    /// Samples k < until_k are dithered.
    until_k: u64,
    /// This sample's dither, per input of the loop.
    d: Vec<f64>,
    /// Offset of the loop's first input in [`Outcome::dither`].
    series: usize,
}

struct LoopState {
    y: Vec<f64>,
    w: Vec<f64>,
    win: Vec<f64>,
    u: Vec<f64>,
    /// The commands the loop's inputs got, in the law's units (`Controller::set_applied`).
    applied: Vec<f64>,
    horizon: usize,
    gate: Option<f64>,
    estimating: bool,
    held_run: u32,
    held_total: u64,
    ns: Vec<u64>,
    dither: Option<DitherState>,
}

/// Runs `f`, turning a panic into an error with the panic's message (the panic hook has
/// already printed where it happened). No allocation unless it panics.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".to_string());
        format!("panicked: {what}")
    })
}

/// Copies every loop's current model estimates into `theta`, in layout order (what the
/// `/estimator/*` topics and the estimate series record). Allocation-free.
fn copy_estimates(loops: &[crate::scenario::LoopSpec], theta: &mut [f64]) {
    let mut off = 0;
    for l in loops {
        for m in 0..l.controller.model_count() {
            if let Some(v) = l.controller.model(m) {
                let n = v.theta.len().min(theta.len() - off);
                theta[off..off + n].copy_from_slice(&v.theta[..n]);
                off += n;
            }
        }
    }
}

fn ns_since(t: Instant) -> u64 {
    t.elapsed().as_nanos() as u64
}

/// Runs `sc` to the end (or a fault/stop), recording into `rec`. `progress(k, n)` is
/// called every 1000 samples.
pub fn run(
    mut sc: Scenario,
    rec: &mut dyn Recorder,
    cfg: &RunConfig,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<Outcome> {
    let dt = sc.dt_s;
    let n_samples = (sc.duration_s / dt + 1e-9).floor() as u64;
    let signal_names: Vec<&'static str> = sc.plant.signal_names().to_vec();
    let input_names: Vec<&'static str> = sc.plant.input_names().to_vec();
    let (u_lo, u_hi) = sc.plant.input_limits();
    let n_y = signal_names.len();

    // Buffers, allocated once.
    let mut y = vec![0.0; n_y];
    let mut y_prev = vec![0.0; n_y];
    let mut u = sc.held_inputs.clone();
    let mut loop_rows: Vec<[f64; 3]> = Vec::new();
    let mut states: Vec<LoopState> = Vec::new();
    let mut estimators = Vec::new();
    let mut theta_len = 0;
    let mut dither_series: Vec<DitherSeries> = Vec::new();
    for l in &sc.loops {
        let p = l.signals.len();
        let h = l.controller.horizon().max(1);
        let dither = match &l.dither {
            None => None,
            Some(ds) => {
                let prbs = (0..l.inputs.len())
                    .map(|j| {
                        hydrac_estim::Prbs::new(hydrac_estim::PrbsConfig {
                            register_len: crate::scenario::Dither::REGISTER_LEN,
                            clock_divider: ds.clock_samples,
                            amplitude: ds.amplitude,
                            offset: 0.0,
                            seed: ds.seed.wrapping_add(j as u64),
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| anyhow::anyhow!("dither of loop {}: {e}", l.signals.join(", ")))?;
                let series = dither_series.len();
                for name in &l.inputs {
                    dither_series.push(DitherSeries {
                        input: name.clone(),
                        dither: Vec::with_capacity(n_samples as usize),
                        law: Vec::with_capacity(n_samples as usize),
                    });
                }
                Some(DitherState {
                    prbs,
                    until_k: (ds.until_s / dt - 1e-9).ceil().max(0.0) as u64,
                    d: vec![0.0; l.inputs.len()],
                    series,
                })
            }
        };
        states.push(LoopState {
            y: vec![0.0; p],
            w: vec![0.0; h * p],
            win: vec![0.0; h],
            u: vec![0.0; l.inputs.len()],
            applied: vec![0.0; l.inputs.len()],
            horizon: h,
            gate: l.controller.estimation_gate_band(),
            estimating: true,
            held_run: 0,
            held_total: 0,
            ns: Vec::with_capacity(n_samples as usize),
            dither,
        });
        // NaN (written as null) until the loop's first sample is computed, so a fault
        // before it logs "no value", not a made-up set-point and measurement of 0.
        loop_rows.extend(std::iter::repeat_n([f64::NAN; 3], p));
        for m in 0..l.controller.model_count() {
            if let Some(v) = l.controller.model(m) {
                let mut name = v.name.to_string();
                if estimators.iter().any(|e: &EstimatorLayout| e.name == name) {
                    name = format!("{name}_{}", estimators.len());
                }
                estimators.push(EstimatorLayout {
                    name,
                    labels: v.labels.to_vec(),
                    offset: theta_len,
                });
                theta_len += v.theta.len();
            }
        }
    }
    let mut theta = vec![0.0; theta_len];
    // The models' starting estimates, so a fault before the first sample logs those.
    copy_estimates(&sc.loops, &mut theta);
    let layout = Layout {
        plant_name: sc.plant_name.clone(),
        signal_names: signal_names.clone(),
        record_signals: sc.record_signals.clone(),
        input_names: input_names.clone(),
        input_unit: sc.plant.input_unit(),
        loop_signals: sc.loops.iter().flat_map(|l| l.signals.clone()).collect(),
        estimators: estimators.clone(),
        dt_s: dt,
        dither_inputs: dither_series.iter().map(|d| d.input.clone()).collect(),
    };
    let mut dither_rows = vec![[0.0; 2]; dither_series.len()];
    let mut t_series = Vec::with_capacity(n_samples as usize);
    let mut series: Vec<LoopSeries> = layout
        .loop_signals
        .iter()
        .map(|s| LoopSeries {
            signal: s.clone(),
            setpoint: Vec::with_capacity(n_samples as usize),
            measured: Vec::with_capacity(n_samples as usize),
        })
        .collect();
    let mut u_series: Vec<(String, Vec<f64>)> = input_names
        .iter()
        .map(|n| (n.to_string(), Vec::with_capacity(n_samples as usize)))
        .collect();

    let mut plant_series: Vec<(String, Vec<f64>)> = signal_names
        .iter()
        .map(|n| (n.to_string(), Vec::with_capacity(n_samples as usize)))
        .collect();
    let mut theta_series: Vec<(String, Vec<String>, Vec<Vec<f64>>)> = estimators
        .iter()
        .map(|e| {
            (
                e.name.clone(),
                e.labels.clone(),
                // Not `vec![Vec::with_capacity(n); len]`: clones drop the capacity, and
                // the columns would reallocate inside the loop.
                (0..e.labels.len())
                    .map(|_| Vec::with_capacity(n_samples as usize))
                    .collect(),
            )
        })
        .collect();
    rec.start(&layout)?;

    // Start: initial measurement, controllers' start.
    sc.plant.measure(&mut y);
    y_prev.copy_from_slice(&y);
    for (l, st) in sc.loops.iter_mut().zip(&mut states) {
        for (i, &si) in l.signal_idx.iter().enumerate() {
            st.y[i] = y[si] * l.scale[i];
        }
        l.controller.start(&st.y, &st.u);
    }

    let mut events: Vec<(Event, bool)> = sc.events.drain(..).map(|e| (e, false)).collect();
    let mut fired = Vec::new();
    let mut prof = Profile::default();
    let mut script_event = ScriptStats::default();
    let mut end = EndReason::Completed;
    let wall0 = Instant::now();
    let cpu0 = thread_cpu_ns();
    let mut k: u64 = 0;
    let profile = cfg.profile;

    'run: while k < n_samples {
        let t = k as f64 * dt;
        if cfg.stop.load(Ordering::Relaxed) {
            end = EndReason::Interrupted { t_s: t };
            break;
        }
        // 1. events
        let te = profile.then(Instant::now);
        for (ev, done) in events.iter_mut() {
            if *done {
                continue;
            }
            let due = match &ev.trigger {
                Trigger::At(at) => t >= at - 1e-9,
                Trigger::Signal { signal, cmp, value } => cmp.holds(y_prev[*signal], *value),
                Trigger::Script(f) => {
                    let t0 = Instant::now();
                    let r = f.eval(t, &signal_names, &y_prev);
                    script_event.calls += 1;
                    script_event.total_ns += ns_since(t0);
                    match r {
                        Ok(b) => b,
                        Err(message) => {
                            end = EndReason::Fault {
                                t_s: t,
                                message: format!("when() condition failed: {message}"),
                            };
                            break 'run;
                        }
                    }
                }
            };
            if !due {
                continue;
            }
            *done = true;
            for a in &ev.actions {
                let r = match a {
                    Action::PlantParam { name, value } => {
                        sc.plant.set_param(name, *value).map_err(|e| e.to_string())
                    }
                    Action::ControllerParam {
                        loop_idx,
                        name,
                        value,
                    } => {
                        let ctrl = &mut sc.loops[*loop_idx].controller;
                        guarded(|| ctrl.set_param(name, *value).map_err(|e| e.to_string()))
                            .and_then(|r| r)
                            .map(|()| {
                                // A new N2 changes how far ahead the law reads set-points:
                                // resize the loop's window (at the event, not in the step).
                                let h = ctrl.horizon().max(1);
                                let st = &mut states[*loop_idx];
                                if h != st.horizon {
                                    let p = st.y.len();
                                    st.horizon = h;
                                    st.w.resize(h * p, 0.0);
                                    st.win.resize(h, 0.0);
                                }
                            })
                    }
                    Action::Setpoint {
                        loop_idx,
                        channel,
                        traj,
                    } => {
                        sc.loops[*loop_idx].trajs[*channel] = traj.clone();
                        Ok(())
                    }
                };
                if let Err(message) = r {
                    end = EndReason::Fault {
                        t_s: t,
                        message: format!("event `{}` failed: {message}", ev.label),
                    };
                    break 'run;
                }
            }
            fired.push((ev.label.clone(), t));
        }
        if let Some(te) = te {
            prof.events_ns += ns_since(te);
        }

        // 2. read
        let tp = profile.then(Instant::now);
        sc.plant.measure(&mut y);
        if let Some(tp) = tp {
            prof.plant_ns += ns_since(tp);
        }

        // 3-4. set-points and control, loop by loop
        let mut row = 0;
        let mut step_ns_total = 0;
        for (li, (l, st)) in sc.loops.iter_mut().zip(&mut states).enumerate() {
            let p = l.signals.len();
            let ts = profile.then(Instant::now);
            for i in 0..p {
                let traj = &mut l.trajs[i];
                let r = traj.value(t, dt).and_then(|w_now| {
                    traj.fill_window(t + dt, dt, &mut st.win)?;
                    Ok(w_now)
                });
                let w_now = match r {
                    Ok(v) => v,
                    Err(e) => {
                        end = EndReason::Fault {
                            t_s: t,
                            message: format!("set-point of `{}`: {e}", l.signals[i]),
                        };
                        break 'run;
                    }
                };
                let s = l.scale[i];
                for j in 0..st.horizon {
                    st.w[j * p + i] = st.win[j] * s;
                }
                let ym = y[l.signal_idx[i]];
                st.y[i] = ym * s;
                loop_rows[row] = [w_now, ym, w_now - ym];
                row += 1;
            }
            if let Some(ts) = ts {
                prof.setpoints_ns += ns_since(ts);
            }
            if let Some(band) = st.gate {
                // On the commands the inputs got (what the estimator regresses on), which
                // are the law's own unless the plant clamped them or a shadow replay
                // substitutes the log's.
                let want = !st.applied.iter().all(|v| v.abs() < band);
                if want != st.estimating {
                    l.controller.set_estimation_enabled(want);
                    st.estimating = want;
                }
            }
            if let Some(ds) = &mut st.dither {
                // Drawn before the step, so the law adds it and its estimator sees it;
                // switched off once, at until_s.
                if k < ds.until_k {
                    for (d, g) in ds.d.iter_mut().zip(&mut ds.prbs) {
                        *d = g.next_value();
                    }
                    l.controller.set_excitation(&ds.d);
                } else if k == ds.until_k {
                    ds.d.fill(0.0);
                    l.controller.set_excitation(&ds.d);
                }
            }
            let tc = Instant::now();
            // A panicking law is a fault like a failing one: the valves go to null and the
            // log is finished, instead of the process dying with the last command applied.
            let ctrl = &mut l.controller;
            let law = |what: String| EndReason::Fault {
                t_s: t,
                message: format!(
                    "the {} controller of loop {li} ({}) {what}",
                    l.kind,
                    l.signals.join(", ")
                ),
            };
            let status = match guarded(|| ctrl.step(&st.y, &st.w, &mut st.u)) {
                Ok(s) => s,
                Err(why) => {
                    end = law(why);
                    break 'run;
                }
            };
            let step_ns = ns_since(tc);
            st.ns.push(step_ns);
            step_ns_total += step_ns;
            match status {
                StepStatus::Ok => st.held_run = 0,
                StepStatus::Failed(why) => {
                    end = law(format!("failed: {why}"));
                    break 'run;
                }
                StepStatus::Held(why) => {
                    st.held_run += 1;
                    st.held_total += 1;
                    if st.held_run > cfg.held_limit {
                        end = law(format!(
                            "held its command for {} samples in a row: {why}",
                            st.held_run
                        ));
                        break 'run;
                    }
                }
            }
            for (j, &ii) in l.input_idx.iter().enumerate() {
                u[ii] = match &l.dead_band {
                    Some(c) => c.apply(st.u[j]),
                    None => st.u[j],
                };
            }
        }
        prof.controller_ns += step_ns_total;
        for v in u.iter_mut() {
            *v = if v.is_finite() {
                v.clamp(u_lo, u_hi)
            } else {
                0.0
            };
        }
        // Each law learns what its inputs got (`Controller::set_applied`): the clamped
        // command (or what the plant says it got, `Plant::commands_applied`), or with a
        // dead-band compensator the law's command that voltage stands for (its own
        // whenever the voltage was not clamped).
        let by_plant = sc.plant.commands_applied();
        for (l, st) in sc.loops.iter_mut().zip(&mut states) {
            for (j, &ii) in l.input_idx.iter().enumerate() {
                let got = by_plant.map_or(u[ii], |a| a[ii]);
                st.applied[j] = match &l.dead_band {
                    Some(c) if got == c.apply(st.u[j]) => st.u[j],
                    Some(c) => c.invert(got),
                    None => got,
                };
            }
            l.controller.set_applied(&st.applied);
        }

        // 5. record
        let tl = profile.then(Instant::now);
        copy_estimates(&sc.loops, &mut theta);
        t_series.push(t);
        for (sr, r) in series.iter_mut().zip(&loop_rows) {
            sr.setpoint.push(r[0]);
            sr.measured.push(r[1]);
        }
        for (us, &v) in u_series.iter_mut().zip(&u) {
            us.1.push(v);
        }
        for (ps, &v) in plant_series.iter_mut().zip(&y) {
            ps.1.push(v);
        }
        for (l, st) in sc.loops.iter().zip(&states) {
            if let Some(ds) = &st.dither {
                let law = l.controller.law_commands().unwrap_or(&st.u);
                let rows = &mut dither_series[ds.series..ds.series + ds.d.len()];
                let out = &mut dither_rows[ds.series..ds.series + ds.d.len()];
                for (((sr, o), &d), &lu) in rows.iter_mut().zip(out).zip(&ds.d).zip(law) {
                    sr.dither.push(d);
                    sr.law.push(lu);
                    *o = [d, lu];
                }
            }
        }
        for (ts, e) in theta_series.iter_mut().zip(&estimators) {
            for (i, col) in ts.2.iter_mut().enumerate() {
                col.push(theta.get(e.offset + i).copied().unwrap_or(f64::NAN));
            }
        }
        if k % sc.record_every as u64 == 0 {
            rec.record(&Sample {
                k,
                t_ns: (k as u128 * (dt * 1e9).round() as u128) as u64,
                plant: &y,
                loops: &loop_rows,
                u: &u,
                theta: &theta,
                controller_ns: step_ns_total,
                dither: &dither_rows,
            })?;
        }
        if let Some(tl) = tl {
            prof.logging_ns += ns_since(tl);
        }

        // 6. write
        let tp = profile.then(Instant::now);
        let adv = sc.plant.advance(&u, dt);
        if let Some(tp) = tp {
            prof.plant_ns += ns_since(tp);
        }
        if let Err(e) = adv {
            end = EndReason::Fault {
                t_s: t + dt,
                message: format!("plant: {e}"),
            };
            k += 1;
            break;
        }
        y_prev.copy_from_slice(&y);
        k += 1;
        if k % 1000 == 0 {
            progress(k, n_samples);
        }
    }

    // Null the valves after a fault or stop, and log it.
    if end != EndReason::Completed {
        u.iter_mut().for_each(|v| *v = 0.0);
        let t_ns = (k as u128 * (dt * 1e9).round() as u128) as u64;
        rec.record(&Sample {
            k,
            t_ns,
            plant: &y,
            loops: &loop_rows,
            u: &u,
            theta: &theta,
            controller_ns: 0,
            dither: &dither_rows,
        })?;
    }
    for l in sc.loops.iter_mut() {
        // A law that panicked in its step may panic again here; the log is finished anyway.
        let _ = guarded(|| l.controller.stop());
    }
    rec.finish()?;
    // The wall time includes draining a writer thread's queue and closing the file.
    let wall_s = wall0.elapsed().as_secs_f64();
    prof.control_cpu_ns = cpu0.zip(thread_cpu_ns()).map(|(a, b)| b.saturating_sub(a));
    prof.offload = rec.offload_stats();

    let mut script = script_event;
    for l in &sc.loops {
        for tr in &l.trajs {
            let s = tr.script_stats();
            script.calls += s.calls;
            script.total_ns += s.total_ns;
        }
    }
    prof.samples = t_series.len() as u64;
    prof.total_ns = (wall_s * 1e9) as u64;
    prof.script_ns = script.total_ns;
    prof.script_calls = script.calls;

    let mut estimates = Vec::new();
    for l in &sc.loops {
        for m in 0..l.controller.model_count() {
            if let Some(v) = l.controller.model(m) {
                estimates.push(FinalEstimate {
                    name: v.name.to_string(),
                    labels: v.labels.to_vec(),
                    theta: v.theta.to_vec(),
                });
            }
        }
    }
    let held_steps = states.iter().map(|s| s.held_total).collect();
    Ok(Outcome {
        end,
        samples: t_series.len() as u64,
        dt_s: dt,
        t_s: t_series,
        series,
        controller_ns: sc
            .loops
            .iter()
            .zip(states)
            .map(|(l, s)| (l.signals.join(","), s.ns))
            .collect(),
        inputs: u_series,
        estimates,
        plant_series,
        theta_series,
        dither: dither_series,
        fired,
        held_steps,
        profile: prof,
        wall_s,
    })
}
