//! `hydrac run SCRIPT`: loads a Rhai scenario, runs it, and writes `DIR/run.mcap`,
//! `DIR/summary.json` and PNG plots; prints a one-screen summary (and, with `--profile`,
//! the per-sample time breakdown). With `--daq PORT --map FILE` a `rig*` scenario runs on
//! the real rig through its DAQ (`hydrac_io::daq`; Modbus RTU on a serial port, or Modbus
//! TCP with `--daq tcp://HOST:PORT`), in real time, with the same
//! loops and log topics; `summary.json` then has a `daq` entry (samples, missed deadlines).
//! With `--replay LOG` the scenario's controllers run on a recorded log's measurements
//! instead of the plant (`hydrac_io::replay`), open loop; `summary.json` then has a
//! `replay` entry (samples, and per input the largest difference from the logged command).
//! With `--replay-estimate-on-log` as well (the shadow replay) the laws' estimators regress
//! on the log's commands instead of their own (the replay plant reports them through
//! `Plant::commands_applied`; docs/replay.md).

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::Context as _;
use serde_json::{json, Value};

use crate::metrics::{loop_metrics, timing_stats, Series};
use hydrac_io::record::RecordCompression;

use crate::runlog::{McapRecorder, RunLogConfig};
use crate::runner::{self, EndReason, Outcome, RunConfig};
use crate::scenario::{self, Limits, Registry, Window};

/// Arguments of `hydrac run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario script (.rhai).
    pub script: PathBuf,
    /// Output directory (default: runs/<script stem>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario parameter declared with param(): NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// No progress bar and no text summary.
    #[arg(long)]
    pub quiet: bool,
    /// Print the per-sample time breakdown (plant, controller, set-points, events, logging, script).
    #[arg(long)]
    pub profile: bool,
    /// Fault when a controller holds its command this many samples in a row.
    #[arg(long, default_value_t = 1000)]
    pub held_limit: u32,
    /// Do not write PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Chunk compression of run.mcap.
    #[arg(long, value_enum, default_value_t = LogCompression::None)]
    pub log_compression: LogCompression,
    /// Format and write the log on the control thread instead of a writer thread.
    #[arg(long)]
    pub log_inline: bool,
    /// Run on the real rig through its DAQ at this port instead of the simulation: a serial
    /// device (Modbus RTU, e.g. /dev/ttyUSB0, or the device `hydrac rig serve` prints) or
    /// `tcp://HOST:PORT` (Modbus TCP, e.g. tcp://192.168.0.10:502); the script must choose
    /// a `rig*` plant. Needs --map.
    #[arg(long, value_name = "PORT", requires = "map")]
    pub daq: Option<String>,
    /// The DAQ's register map (TOML, see scripts/daq/rig-map.toml). Needs --daq.
    #[arg(long, value_name = "FILE", requires = "daq")]
    pub map: Option<PathBuf>,
    /// Run the scenario's controllers on a recorded log's measurements (MCAP `/plant`, or a
    /// CSV with columns named as the plant's signals) instead of the plant, open loop, and
    /// compare their commands with the logged ones (`/actuator`, or CSV columns named as the
    /// inputs). The log must be sampled at the scenario's sample_time.
    #[arg(long, value_name = "LOG", conflicts_with = "daq")]
    pub replay: Option<PathBuf>,
    /// Shadow replay (with --replay): the replayed laws' estimators regress on the log's
    /// commands (what the logged plant really got) instead of on their own, so they learn
    /// from the data as the logged run did while their laws run on their own commands.
    /// Needs a log with the commands.
    #[arg(long, requires = "replay")]
    pub replay_estimate_on_log: bool,
}

/// `--log-compression` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogCompression {
    /// No compression (fastest to write; the default).
    None,
    /// LZ4 chunks.
    Lz4,
    /// Zstandard chunks (smallest file).
    Zstd,
}

impl LogCompression {
    fn record(self) -> RecordCompression {
        match self {
            LogCompression::None => RecordCompression::None,
            LogCompression::Lz4 => RecordCompression::Lz4,
            LogCompression::Zstd => RecordCompression::Zstd,
        }
    }
}

/// What the summary needs from the scenario besides the outcome.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Script path.
    pub file: String,
    /// Plant preset.
    pub plant: String,
    /// Seed.
    pub seed: u64,
    /// Duration, s.
    pub duration_s: f64,
    /// Windows.
    pub windows: Vec<Window>,
    /// Parameters used.
    pub params: std::collections::BTreeMap<String, String>,
    /// Controller kind per controlled signal.
    pub kinds: Vec<(String, String)>,
}

impl RunInfo {
    /// What a summary records of the scenario `sc` loaded from `file`.
    pub fn of(file: &str, sc: &crate::scenario::Scenario) -> Self {
        Self {
            file: file.to_string(),
            plant: sc.plant_name.clone(),
            seed: sc.seed,
            duration_s: sc.duration_s,
            windows: sc.windows.clone(),
            params: sc.params.clone(),
            kinds: sc
                .loops
                .iter()
                .flat_map(|l| l.signals.iter().map(|s| (s.clone(), l.kind.clone())))
                .collect(),
        }
    }
}

/// `--set NAME=VALUE` pairs; a name given twice is an error (which one was meant?).
pub fn parse_sets(sets: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    let pairs = sets
        .iter()
        .map(|s| match s.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.to_string())),
            _ => anyhow::bail!("--set {s}: expected NAME=VALUE, e.g. --set n2=60"),
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (i, (k, v)) in pairs.iter().enumerate() {
        if let Some((_, v0)) = pairs[..i].iter().find(|(k0, _)| k0 == k) {
            anyhow::bail!(
                "--set {k} is given twice ({k}={v0} and {k}={v}); give each parameter once"
            );
        }
    }
    Ok(pairs)
}

fn metrics_json(m: Option<crate::metrics::LoopMetrics>) -> Value {
    match m {
        Some(m) => serde_json::to_value(m).unwrap_or(Value::Null),
        None => Value::Null,
    }
}

/// Builds summary.json from a run.
pub fn summary(info: &RunInfo, out: &Outcome) -> Value {
    let mut loops = serde_json::Map::new();
    let t_end = out.t_s.last().copied().unwrap_or(0.0) + out.dt_s;
    for s in &out.series {
        let series = Series {
            t_s: &out.t_s,
            setpoint: &s.setpoint,
            measured: &s.measured,
            dt_s: out.dt_s,
        };
        let mut windows = serde_json::Map::new();
        for w in &info.windows {
            windows.insert(w.name.clone(), {
                let mut v = metrics_json(loop_metrics(series, w.t0_s, w.t1_s));
                if let Some(o) = v.as_object_mut() {
                    o.insert("t0_s".into(), json!(w.t0_s));
                    o.insert("t1_s".into(), json!(w.t1_s));
                }
                v
            });
        }
        let kind = info
            .kinds
            .iter()
            .find(|(sig, _)| *sig == s.signal)
            .map(|(_, k)| k.clone())
            .unwrap_or_default();
        let ctrl = out
            .controller_ns
            .iter()
            .find(|(sigs, _)| sigs.split(',').any(|x| x == s.signal))
            .map(|(_, ns)| serde_json::to_value(timing_stats(ns)).unwrap_or(Value::Null))
            .unwrap_or(Value::Null);
        loops.insert(
            s.signal.clone(),
            json!({
                "controller": kind,
                "whole_run": metrics_json(loop_metrics(series, 0.0, t_end)),
                "windows": windows,
                "controller_ns": ctrl,
            }),
        );
    }
    let all_ns: Vec<u64> = (0..out.samples as usize)
        .map(|k| {
            out.controller_ns
                .iter()
                .map(|(_, v)| v.get(k).copied().unwrap_or(0))
                .sum()
        })
        .collect();
    let (status, t_s, message) = match &out.end {
        EndReason::Completed => ("completed", None, None),
        EndReason::Interrupted { t_s } => ("interrupted", Some(*t_s), None),
        EndReason::Fault { t_s, message } => ("fault", Some(*t_s), Some(message.clone())),
    };
    let mut estimates = serde_json::Map::new();
    for e in &out.estimates {
        estimates.insert(
            e.name.clone(),
            json!({"labels": e.labels, "theta": e.theta}),
        );
    }
    json!({
        "scenario": info.file,
        "plant": info.plant,
        "seed": info.seed,
        "dt_s": out.dt_s,
        "duration_s": info.duration_s,
        "samples": out.samples,
        "end": {"status": status, "t_s": t_s, "message": message},
        "params": info.params,
        "loops": loops,
        "estimates": estimates,
        "controller_ns": timing_stats(&all_ns),
        "events": out.fired.iter().map(|(l, t)| json!({"t_s": t, "event": l})).collect::<Vec<_>>(),
        "script": {"calls": out.profile.script_calls, "total_ns": out.profile.script_ns},
        "wall_s": out.wall_s,
        "realtime_factor": if out.wall_s > 0.0 { out.samples as f64 * out.dt_s / out.wall_s } else { 0.0 },
    })
}

/// Prints the one-screen text summary.
fn print_summary(info: &RunInfo, out: &Outcome, dir: &Path, sum: &Value) {
    let sim_s = out.samples as f64 * out.dt_s;
    println!(
        "{}: {} samples ({sim_s:.3} s of scenario) in {:.3} s wall ({:.0}x real time)",
        info.file,
        out.samples,
        out.wall_s,
        if out.wall_s > 0.0 {
            sim_s / out.wall_s
        } else {
            0.0
        }
    );
    match &out.end {
        EndReason::Completed => {}
        EndReason::Interrupted { t_s } => {
            println!("INTERRUPTED at t = {t_s:.3} s: valves nulled, log kept up to that point")
        }
        EndReason::Fault { t_s, message } => println!(
            "FAULT at t = {t_s:.3} s: {message}\n  valves nulled (u = 0), log kept up to the fault"
        ),
    }
    // The first column fits the longest loop name and the longest (indented) window name.
    let name_w = sum["loops"]
        .as_object()
        .map(|loops| {
            loops
                .iter()
                .flat_map(|(name, l)| {
                    let windows = l["windows"].as_object().into_iter().flatten();
                    std::iter::once(name.chars().count())
                        .chain(windows.map(|(wn, _)| wn.chars().count() + 2))
                })
                .max()
                .unwrap_or(0)
        })
        .unwrap_or(0)
        .max(10);
    println!(
        "{:<name_w$} {:>11} {:>11} {:>10} {:>10} {:>12} {:>9}",
        "loop", "iae", "max|e|", "overshoot%", "settle_s", "steady_err", "ctrl_us"
    );
    let f = |v: &Value| match v.as_f64() {
        Some(x) => format!("{x:.4}"),
        None => "-".to_string(),
    };
    if let Some(loops) = sum["loops"].as_object() {
        for (name, l) in loops {
            let m = &l["whole_run"];
            println!(
                "{:<name_w$} {:>11} {:>11} {:>10} {:>10} {:>12} {:>9}",
                name,
                f(&m["iae"]),
                f(&m["max_abs_error"]),
                f(&m["overshoot_pct"]),
                f(&m["settling_time_s"]),
                f(&m["steady_state_error"]),
                l["controller_ns"]["mean_ns"]
                    .as_f64()
                    .map(|v| format!("{:.2}", v / 1000.0))
                    .unwrap_or_else(|| "-".into())
            );
            if let Some(ws) = l["windows"].as_object() {
                let win_w = name_w - 2;
                for (wn, m) in ws {
                    println!(
                        "  {:<win_w$} {:>11} {:>11} {:>10} {:>10} {:>12}",
                        wn,
                        f(&m["iae"]),
                        f(&m["max_abs_error"]),
                        f(&m["overshoot_pct"]),
                        f(&m["settling_time_s"]),
                        f(&m["steady_state_error"])
                    );
                }
            }
        }
    }
    for e in &out.estimates {
        let pairs: Vec<String> = e
            .labels
            .iter()
            .zip(&e.theta)
            .take(8)
            .map(|(l, v)| format!("{l}={v:.5}"))
            .collect();
        println!("estimates {}: {}", e.name, pairs.join(" "));
    }
    for (l, t) in &out.fired {
        println!("event at {t:.3} s: {l}");
    }
    if out.profile.script_calls > 0 {
        println!(
            "script functions: {} calls, {:.3} ms total ({:.2} us/sample)",
            out.profile.script_calls,
            out.profile.script_ns as f64 / 1e6,
            out.profile.script_ns as f64 / 1e3 / out.samples.max(1) as f64
        );
    }
    println!("wrote {}/{{run.mcap, summary.json, *.png}}", dir.display());
}

fn print_profile(out: &Outcome) {
    let p = &out.profile;
    let n = p.samples.max(1) as f64;
    let us = |ns: u64| ns as f64 / n / 1000.0;
    let other = p
        .total_ns
        .saturating_sub(p.plant_ns + p.controller_ns + p.setpoints_ns + p.events_ns + p.logging_ns);
    let sim_s = p.samples as f64 * out.dt_s;
    println!(
        "profile: {} samples, per sample (us of wall time on the control thread):",
        p.samples
    );
    println!("  plant        {:8.3}", us(p.plant_ns));
    println!("  controller   {:8.3}", us(p.controller_ns));
    println!("  set-points   {:8.3}", us(p.setpoints_ns));
    println!("  events       {:8.3}", us(p.events_ns));
    match p.offload {
        Some(_) => println!(
            "  logging      {:8.3}  (copy to the writer thread, incl. waits for a free block)",
            us(p.logging_ns)
        ),
        None => println!(
            "  logging      {:8.3}  (JSON + MCAP, inline)",
            us(p.logging_ns)
        ),
    }
    println!(
        "  other        {:8.3}  (series for plots/metrics, timers, finishing the log)",
        us(other)
    );
    println!(
        "  total        {:8.3}  wall, everything included ({:.0}x real time)",
        us(p.total_ns),
        if p.total_ns > 0 {
            sim_s / (p.total_ns as f64 * 1e-9)
        } else {
            0.0
        }
    );
    let cpu = |v: Option<u64>| v.map_or_else(|| "n/a".to_string(), |ns| format!("{:8.3}", us(ns)));
    println!("  control thread CPU {}", cpu(p.control_cpu_ns));
    if let Some(o) = p.offload {
        println!(
            "  writer thread (alongside): busy {:8.3}, CPU {}  (JSON + MCAP)",
            us(o.busy_ns),
            cpu(o.cpu_ns)
        );
        if let (Some(a), Some(b)) = (p.control_cpu_ns, o.cpu_ns) {
            println!("  CPU, both threads {:8.3}", us(a + b));
        }
    }
    println!(
        "  (script functions, inside set-points/events: {:.3} us/sample, {} calls)",
        us(p.script_ns),
        p.script_calls
    );
}

/// Replaces the scenario's simulated rig by the real one behind the DAQ at `port`: the
/// script must choose a `rig*` preset and must not change plant parameters in events (a
/// physical rig cannot honour them). Parameters the script set before the run were set on
/// the simulation only: they are listed as a warning. Returns what the summary records.
fn attach_daq(
    sc: &mut crate::scenario::Scenario,
    port: &str,
    map_path: &Path,
    quiet: bool,
) -> anyhow::Result<(String, PathBuf, std::sync::Arc<hydrac_io::daq::DaqStats>)> {
    use hydrac_io::daq::{DaqPlant, RegisterMap, SerialLink, TcpLink};
    if !sc.plant_name.starts_with("rig")
        || sc.plant.signal_names() != hydrac_plant::rig::RIG_SIGNAL_NAMES
    {
        anyhow::bail!(
            "--daq runs the chapter-6 rig; the scenario {} chooses plant(\"{}\"), which exists only in simulation (choose rig, rig_load, rig_spring or rig_spring_stiff)",
            sc.file,
            sc.plant_name
        );
    }
    for ev in &sc.events {
        for a in &ev.actions {
            if let crate::scenario::Action::PlantParam { name, .. } = a {
                anyhow::bail!(
                    "--daq: the event `{}` changes the plant parameter `{name}`, which the physical rig cannot do; remove it to run on the DAQ",
                    ev.label
                );
            }
        }
    }
    let map = RegisterMap::load(map_path)?;
    if !quiet {
        if let Ok(fresh) = hydrac_plant::preset(&sc.plant_name) {
            let changed: Vec<String> = sc
                .plant
                .param_names()
                .iter()
                .filter_map(|n| {
                    let (a, b) = (sc.plant.param(n).ok()?, fresh.param(n).ok()?);
                    (a != b).then(|| format!("{n} = {a}"))
                })
                .collect();
            if !changed.is_empty() {
                eprintln!(
                    "warning: the script sets {} on the simulated rig; the DAQ ignores it and drives the physical rig as it is",
                    changed.join(", ")
                );
            }
        }
    }
    fn install<L: hydrac_io::daq::Link + 'static>(
        sc: &mut crate::scenario::Scenario,
        map: RegisterMap,
        link: L,
        port: &str,
    ) -> anyhow::Result<std::sync::Arc<hydrac_io::daq::DaqStats>> {
        let plant = DaqPlant::connect(map, link, sc.dt_s)
            .map_err(|e| anyhow::anyhow!("--daq {port}: {e}"))?;
        let stats = plant.stats();
        sc.plant = Box::new(plant);
        Ok(stats)
    }
    let stats = match port.strip_prefix("tcp://") {
        // Modbus TCP: the same map; its slave_id is the unit id, its baud is not used.
        Some(addr) => {
            let timeout = std::time::Duration::from_millis(map.timeout_ms.max(1000));
            let link = TcpLink::connect(addr, timeout)?;
            install(sc, map, link, port)?
        }
        None => {
            let link = SerialLink::open(port, map.baud)?;
            install(sc, map, link, port)?
        }
    };
    Ok((port.to_string(), map_path.to_path_buf(), stats))
}

/// What `--replay` reports after the run.
struct ReplayInfo {
    plan: hydrac_io::replay::ReplayPlan,
    inputs: Vec<&'static str>,
    stats: std::sync::Arc<hydrac_io::replay::ReplayStats>,
    removed_events: Vec<String>,
    shortened_from_s: Option<f64>,
}

/// Replaces the scenario's plant by the log at `log` (module doc of `hydrac_io::replay`):
/// checks that the log has every signal a loop or a signal trigger reads, removes
/// plant-parameter actions from the events (the recorded plant already went through
/// them), and ends the run with the log if it is shorter than the script.
fn attach_replay(
    sc: &mut crate::scenario::Scenario,
    log: &Path,
    estimate_on_log: bool,
) -> anyhow::Result<ReplayInfo> {
    use hydrac_io::replay::{PlantShape, ReplayPlan, ReplayPlant};
    let shape = PlantShape::of(sc.plant.as_ref());
    let plan =
        ReplayPlan::scan(log, &shape, sc.dt_s).map_err(|e| anyhow::anyhow!("--replay: {e}"))?;
    let present: Vec<&str> = shape
        .signals
        .iter()
        .zip(&plan.has_signal)
        .filter_map(|(s, &h)| h.then_some(*s))
        .collect();
    let missing = |i: usize| !plan.has_signal[i];
    for l in &sc.loops {
        for (name, &i) in l.signals.iter().zip(&l.signal_idx) {
            if missing(i) {
                anyhow::bail!(
                    "--replay {}: the loop `{name}` reads the signal `{}`, which the log does not have; it has {} (record it in the run that made the log: record([...]) or the default, every signal)",
                    log.display(),
                    shape.signals[i],
                    present.join(", ")
                );
            }
        }
    }
    let mut removed_events = Vec::new();
    for ev in &mut sc.events {
        if let crate::scenario::Trigger::Signal { signal, .. } = &ev.trigger {
            if missing(*signal) {
                anyhow::bail!(
                    "--replay {}: the event `{}` watches the signal `{}`, which the log does not have; it has {}",
                    log.display(),
                    ev.label,
                    shape.signals[*signal],
                    present.join(", ")
                );
            }
        }
        let before = ev.actions.len();
        ev.actions
            .retain(|a| !matches!(a, crate::scenario::Action::PlantParam { .. }));
        if ev.actions.len() != before {
            let at_s = match &ev.trigger {
                crate::scenario::Trigger::At(t) => Some(*t),
                _ => None,
            };
            removed_events.push((ev.label.clone(), at_s));
        }
    }
    // An event left without actions did nothing: it is not reported as fired either.
    sc.events.retain(|ev| !ev.actions.is_empty());
    let n_script = (sc.duration_s / sc.dt_s + 1e-9).floor() as u64;
    let mut shortened_from_s = None;
    if plan.samples < n_script {
        shortened_from_s = Some(sc.duration_s);
        sc.duration_s = plan.samples as f64 * sc.dt_s;
    }
    // Only the changes the (possibly shortened) run would have reached are worth a word.
    let removed_events: Vec<String> = removed_events
        .into_iter()
        .filter(|(_, at_s)| at_s.is_none_or(|t| t < sc.duration_s))
        .map(|(label, _)| label)
        .collect();
    // Signals the log lacks measure as NaN: keep them out of /plant.
    sc.record_signals.retain(|&i| plan.has_signal[i]);
    let inputs = shape.inputs.clone();
    let mut plant = ReplayPlant::open(plan.clone(), shape, sc.dt_s)
        .map_err(|e| anyhow::anyhow!("--replay: {e}"))?;
    if estimate_on_log {
        if !plan.has_command.iter().any(|&h| h) {
            anyhow::bail!(
                "--replay-estimate-on-log: the log {} has no commands ({}) to estimate on",
                log.display(),
                match plan.format {
                    hydrac_io::read::Format::Mcap => "/actuator",
                    hydrac_io::read::Format::Csv => "columns named as the inputs",
                }
            );
        }
        plant.set_estimate_on_log(true);
    }
    let stats = plant.stats();
    sc.plant = Box::new(plant);
    Ok(ReplayInfo {
        plan,
        inputs,
        stats,
        removed_events,
        shortened_from_s,
    })
}

impl ReplayInfo {
    fn json(&self, out: &Outcome) -> Value {
        let inputs: serde_json::Map<String, Value> = self
            .inputs
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let v = if self.plan.has_command[i] {
                    json!({"logged": true, "max_abs_diff": self.stats.max_abs_diff(i)})
                } else {
                    json!({"logged": false})
                };
                (name.to_string(), v)
            })
            .collect();
        let first = self
            .stats
            .first_diff()
            .map(|k| json!({"sample": k, "t_s": k as f64 * out.dt_s}));
        json!({
            "log": self.plan.path.display().to_string(),
            "log_t0_s": self.plan.t0_s,
            "log_samples": self.plan.samples,
            "samples_compared": self.stats.samples.load(Ordering::Relaxed),
            "stopped_early": self.plan.stopped_early,
            "script_duration_s": self.shortened_from_s,
            "plant_events_removed": self.removed_events,
            "commands": inputs,
            "first_difference": first,
        })
    }
}

/// Reads a scenario script: its name as summaries record it (the path as given) and its
/// source text.
pub fn read_script(path: &Path) -> anyhow::Result<(String, String)> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the scenario {file}"))?;
    Ok((file, source))
}

/// Loads a scenario from its source with `--set` overrides, as `hydrac run` does (built-in
/// registry, default limits).
pub fn load_scenario(
    file: &str,
    source: &str,
    overrides: &[(String, String)],
) -> anyhow::Result<scenario::Scenario> {
    let registry = Registry::builtin();
    scenario::load(file, source, overrides, &registry, Limits::default())
        .map_err(|e| anyhow::anyhow!("{e}"))
}

/// The output directory: `out` if given, else `runs/<script stem><suffix>/`.
pub fn out_dir(out: &Option<PathBuf>, script: &Path, suffix: &str) -> PathBuf {
    out.clone().unwrap_or_else(|| {
        let stem = script
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "run".into());
        PathBuf::from("runs").join(format!("{stem}{suffix}"))
    })
}

/// Runs `hydrac run`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let overrides = parse_sets(&args.set)?;
    let (file, source) = read_script(&args.script)?;
    let sc = load_scenario(&file, &source, &overrides)?;
    let dir = out_dir(&args.out, &args.script, "");
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!(
            "--out {}: a file of that name exists; the output is a directory (run.mcap, summary.json, plots)",
            dir.display()
        );
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;

    let mut sc = sc;
    let daq = match (&args.daq, &args.map) {
        (Some(port), Some(map)) => Some(attach_daq(&mut sc, port, map, args.quiet)?),
        _ => None,
    };
    let replay = match &args.replay {
        Some(log) => {
            let r = attach_replay(&mut sc, log, args.replay_estimate_on_log)?;
            if !args.quiet {
                if let Some(why) = &r.plan.stopped_early {
                    eprintln!(
                        "warning: --replay: the log is replayed up to its sample {} only: {why}",
                        r.plan.samples
                    );
                }
                if let Some(d) = r.shortened_from_s {
                    eprintln!(
                        "note: --replay: the log holds {} s ({} samples), the script {d} s: the run ends with the log",
                        sc.duration_s, r.plan.samples
                    );
                }
                if !r.removed_events.is_empty() {
                    eprintln!(
                        "note: --replay: plant changes of the events {} are left out: the log's data went through them",
                        r.removed_events.join(", ")
                    );
                }
            }
            Some(r)
        }
        None => None,
    };
    let info = RunInfo::of(&file, &sc);

    let cfg = RunConfig {
        profile: args.profile,
        held_limit: args.held_limit,
        ..RunConfig::default()
    };
    let stop = cfg.stop.clone();
    // A second Ctrl-C while the first is handled falls through to the default action.
    let _ = ctrlc::set_handler(move || {
        if stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });

    let log_config = RunLogConfig {
        compression: args.log_compression.record(),
        background: !args.log_inline,
        ..RunLogConfig::default()
    };
    let mut rec = McapRecorder::create_with(&dir.join("run.mcap"), &log_config)?;
    let wall0 = Instant::now();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let quiet = args.quiet;
    let mut progress = |k: u64, n: u64| {
        if quiet {
            return;
        }
        if bar.is_none() && wall0.elapsed().as_secs_f64() > 1.0 {
            let b = indicatif::ProgressBar::new(n);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} samples  {elapsed_precise} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position(k);
        }
    };
    let mut out = runner::run(sc, &mut rec, &cfg, &mut progress)?;
    if let Some(b) = bar.take() {
        b.finish_and_clear();
    }

    if let Some(r) = &replay {
        // Signals the log does not have were NaN throughout: no plot, no summary for them.
        let has: Vec<bool> = r.plan.has_signal.clone();
        let mut i = 0;
        out.plant_series.retain(|_| {
            i += 1;
            has[i - 1]
        });
    }
    let mut sum = summary(&info, &out);
    if let Some(r) = &replay {
        let j = r.json(&out);
        if !args.quiet {
            let diffs: Vec<String> = r
                .inputs
                .iter()
                .enumerate()
                .filter(|(i, _)| r.plan.has_command[*i])
                .map(|(i, n)| format!("{n} {:.3e}", r.stats.max_abs_diff(i)))
                .collect();
            println!(
                "replayed {} ({} samples); largest difference from the logged commands: {}",
                r.plan.path.display(),
                j["samples_compared"],
                if diffs.is_empty() {
                    "no commands in the log".to_string()
                } else {
                    diffs.join(", ")
                }
            );
        }
        if let Some(o) = sum.as_object_mut() {
            o.insert("replay".into(), j);
        }
    }
    if let Some((port, map, stats)) = &daq {
        let st = stats.as_ref();
        let daq_json = json!({
            "port": port,
            "map": map.display().to_string(),
            "samples": st.samples.load(Ordering::Relaxed),
            "missed_deadlines": st.missed_deadlines.load(Ordering::Relaxed),
            "max_late_us": st.max_late_us.load(Ordering::Relaxed),
            "nulls_written": st.nulls_written.load(Ordering::Relaxed),
        });
        if !args.quiet {
            println!(
                "DAQ {port}: {} samples, {} missed deadlines (worst {} us late), {} null commands written",
                daq_json["samples"], daq_json["missed_deadlines"], daq_json["max_late_us"], daq_json["nulls_written"]
            );
        }
        if let Some(o) = sum.as_object_mut() {
            o.insert("daq".into(), daq_json);
        }
    }
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&sum)? + "\n",
    )
    .with_context(|| format!("cannot write {}/summary.json", dir.display()))?;
    if !args.no_plots {
        if let Err(e) = crate::runplot::plot_run(&dir, &out) {
            eprintln!("warning: plots not written: {e:#}");
        }
    }
    if !args.quiet {
        print_summary(&info, &out, &dir, &sum);
    }
    if args.profile {
        print_profile(&out);
    }
    match out.end {
        EndReason::Completed => Ok(()),
        EndReason::Interrupted { t_s } => anyhow::bail!(
            "run interrupted at t = {t_s:.3} s; the log {}/run.mcap is complete up to that point",
            dir.display()
        ),
        EndReason::Fault { t_s, message } => anyhow::bail!(
            "run stopped by a fault at t = {t_s:.3} s: {message}\nvalves nulled; the log {}/run.mcap is complete up to the fault",
            dir.display()
        ),
    }
}
