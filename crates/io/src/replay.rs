//! [`ReplayPlant`]: a recorded log as a [`hydrac_plant::Plant`], so the runner closes a
//! scenario's loops on measurements that were logged before (a simulated run's
//! `run.mcap`, a DAQ run on the real rig, or a CSV from another acquisition system) and
//! records what its controllers would have commanded, sample by sample.
//!
//! The loop is open: the log's measurements do not answer the replayed commands. What a
//! replay shows is how a law (and its estimator) reacts to the recorded data: a new
//! tuning on rig data, a plugin against a reference run, or, replaying a run through the
//! script that made it, that the controllers reproduce the logged commands exactly
//! ([`ReplayStats`] holds the largest difference per input).
//!
//! # The log
//! - **MCAP:** the scenario plant's signals are read from `/plant.<name>`, and, if the
//!   log has the topic, the logged commands from `/actuator.u[i]`. The log's `/plant`
//!   messages are the clock.
//! - **CSV:** the signals are the columns named as the plant's signals (`x`, `f`, ...), with
//!   a time column (`t`, `time` or `time_s`); commands from columns named as the inputs
//!   (`u`, `u1`, ...), if present.
//! - Units are those of the log contract (angles in degrees, positions in m, forces in N,
//!   pressures in Pa), as every hydrac log writes them.
//!
//! [`ReplayPlan::scan`] reads the log once before the run: it finds which of the plant's
//! signals the log has, checks that sample `i` lies at `t0 + i·dt` (the scenario's sample
//! time), and counts the samples. A log damaged or truncated after some samples is
//! replayed up to the damage, and the plan says why it stops there
//! ([`ReplayPlan::stopped_early`]). The run then streams the log a second time: memory does
//! not grow with its length. Reading a sample parses its JSON messages, which allocates:
//! a replay is not real time, and the controllers' steps stay allocation-free.
//!
//! In shadow mode ([`ReplayPlant::set_estimate_on_log`]) the plant reports the logged
//! commands as the applied ones ([`Plant::commands_applied`]).
//!
//! A replayed plant cannot change its parameters (they are in the data): `set_param` is an
//! error, and the runner's caller removes parameter events before the run. Signals the log
//! does not have measure as NaN; the caller checks that no loop needs one.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use hydrac_plant::{Plant, PlantError};

use crate::read::{Format, ReaderConfig, SignalReader};
use crate::Error;

/// What the scenario's plant looks like, which the replayed log stands in for.
#[derive(Debug, Clone)]
pub struct PlantShape {
    /// Signal names, in the plant's order.
    pub signals: Vec<&'static str>,
    /// Input names, in the plant's order.
    pub inputs: Vec<&'static str>,
    /// The inputs' unit.
    pub input_unit: &'static str,
    /// The inputs' limits.
    pub input_limits: (f64, f64),
}

impl PlantShape {
    /// The shape of `plant`.
    pub fn of(plant: &dyn Plant) -> Self {
        Self {
            signals: plant.signal_names().to_vec(),
            inputs: plant.input_names().to_vec(),
            input_unit: plant.input_unit(),
            input_limits: plant.input_limits(),
        }
    }
}

/// The result of scanning a log for a replay: which signals it has, its time base and
/// length.
#[derive(Debug, Clone)]
pub struct ReplayPlan {
    /// The log.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// For each plant signal, whether the log has it.
    pub has_signal: Vec<bool>,
    /// For each plant input, whether the log has its command.
    pub has_command: Vec<bool>,
    /// The log time of the first sample, s (0 for hydrac's own logs).
    pub t0_s: f64,
    /// Replayable samples: consecutive, on the scenario's sample time, before any damage.
    pub samples: u64,
    /// Why the replay stops before the end of the file (damage, truncation, a non-finite
    /// value), or `None` when it reaches the end.
    pub stopped_early: Option<String>,
}

/// The names the log is asked for, per format.
fn log_names(format: Format, shape: &PlantShape, sig: &[bool], cmd: &[bool]) -> Vec<String> {
    let mut v = Vec::new();
    for (i, s) in shape.signals.iter().enumerate() {
        if sig[i] {
            v.push(match format {
                Format::Mcap => format!("/plant.{s}"),
                Format::Csv => s.to_string(),
            });
        }
    }
    for (i, u) in shape.inputs.iter().enumerate() {
        if cmd[i] {
            v.push(match format {
                Format::Mcap => format!("/actuator.u[{i}]"),
                Format::Csv => u.to_string(),
            });
        }
    }
    v
}

fn detect_format(path: &Path) -> Result<Format, Error> {
    use std::io::Read;
    let mut head = [0u8; 8];
    let mut f = std::fs::File::open(path).map_err(|source| Error::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let n = f.read(&mut head).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if head[..n].starts_with(mcap::MAGIC) {
        Ok(Format::Mcap)
    } else if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        Ok(Format::Csv)
    } else {
        Err(Error::UnknownFormat {
            path: path.to_path_buf(),
        })
    }
}

/// Errors of a replay set-up, with the log named.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log could not be read at all.
    #[error(transparent)]
    Read(#[from] Error),
    /// The log has none of the plant's signals.
    #[error("{path}: the log has none of the plant's signals ({expected}); {found}")]
    NoSignals {
        /// The log.
        path: PathBuf,
        /// The plant's signals, comma separated.
        expected: String,
        /// What the log has instead.
        found: String,
    },
    /// A sample is not on the scenario's sample time.
    #[error("{path}: sample {index} is at t = {time_s} s, but the scenario samples every {dt_s} s from the log's first sample at {t0_s} s (expected {expected_s} s); replay a log recorded every sample (`record_every(1)`) at the scenario's sample_time, or change sample_time to the log's")]
    Timing {
        /// The log.
        path: PathBuf,
        /// 0-based sample index.
        index: u64,
        /// Its time, s.
        time_s: f64,
        /// Where it should be, s.
        expected_s: f64,
        /// The first sample's time, s.
        t0_s: f64,
        /// The scenario's sample time, s.
        dt_s: f64,
    },
    /// The log has no usable sample.
    #[error("{path}: no sample to replay{}", .why.as_ref().map(|w| format!(": {w}")).unwrap_or_default())]
    Empty {
        /// The log.
        path: PathBuf,
        /// Why, if an error ended it.
        why: Option<String>,
    },
}

impl ReplayPlan {
    /// Scans the log at `path` for a replay on a plant of `shape`, sampled every `dt_s`.
    pub fn scan(path: &Path, shape: &PlantShape, dt_s: f64) -> Result<Self, ReplayError> {
        let format = detect_format(path)?;
        let mut sig = vec![true; shape.signals.len()];
        let mut cmd = vec![true; shape.inputs.len()];
        // Narrow the request to what the log has: each pass drops what the reader reports
        // missing, at most once per name.
        let mut passes = 0;
        let mut last_available = String::new();
        loop {
            passes += 1;
            let names = log_names(format, shape, &sig, &cmd);
            if !sig.iter().any(|&s| s) {
                return Err(ReplayError::NoSignals {
                    path: path.to_path_buf(),
                    expected: shape.signals.join(", "),
                    found: format!("it has {last_available}"),
                });
            }
            let config = ReaderConfig {
                format: Some(format),
                ..ReaderConfig::default()
            };
            match Self::count(path, &names, &config, dt_s) {
                Ok((t0_s, samples, stopped_early)) => {
                    return Ok(Self {
                        path: path.to_path_buf(),
                        format,
                        has_signal: sig,
                        has_command: cmd,
                        t0_s,
                        samples,
                        stopped_early,
                    })
                }
                Err(Missing::Names(available)) if passes <= 2 + shape.inputs.len() => {
                    last_available = available.clone();
                    let have: Vec<&str> = available.split(", ").collect();
                    let before = (sig.clone(), cmd.clone());
                    match format {
                        Format::Mcap => {
                            // Available are the fields of one message: /plant's or /actuator's.
                            if have.iter().any(|f| shape.signals.contains(f)) {
                                for (i, s) in shape.signals.iter().enumerate() {
                                    sig[i] = sig[i] && have.contains(s);
                                }
                            } else {
                                cmd.iter_mut().for_each(|c| *c = false);
                            }
                        }
                        Format::Csv => {
                            for (i, s) in shape.signals.iter().enumerate() {
                                sig[i] = sig[i] && have.contains(s);
                            }
                            for (i, s) in shape.inputs.iter().enumerate() {
                                cmd[i] = cmd[i] && have.contains(s);
                            }
                        }
                    }
                    if (sig.clone(), cmd.clone()) == before {
                        return Err(ReplayError::NoSignals {
                            path: path.to_path_buf(),
                            expected: shape.signals.join(", "),
                            found: format!("it has {available}"),
                        });
                    }
                }
                Err(Missing::NoActuator) => cmd.iter_mut().for_each(|c| *c = false),
                Err(Missing::Names(available)) => {
                    return Err(ReplayError::NoSignals {
                        path: path.to_path_buf(),
                        expected: shape.signals.join(", "),
                        found: format!("it has {available}"),
                    })
                }
                Err(Missing::Fatal(e)) => return Err(e),
            }
        }
    }

    /// One pass over the log: the first sample's time, the number of consecutive samples
    /// on the time base, and why it stopped early.
    fn count(
        path: &Path,
        names: &[String],
        config: &ReaderConfig,
        dt_s: f64,
    ) -> Result<(f64, u64, Option<String>), Missing> {
        let mut r = SignalReader::open(path, names, config).map_err(|e| classify(e, 0))?;
        let mut t0_s = None;
        let mut n: u64 = 0;
        loop {
            match r.next_sample() {
                Ok(Some(s)) => {
                    let t0 = *t0_s.get_or_insert(s.time_s);
                    let expected_s = t0 + n as f64 * dt_s;
                    if (s.time_s - expected_s).abs() > 1e-3 * dt_s {
                        return Err(Missing::Fatal(ReplayError::Timing {
                            path: path.to_path_buf(),
                            index: n,
                            time_s: s.time_s,
                            expected_s,
                            t0_s: t0,
                            dt_s,
                        }));
                    }
                    n += 1;
                }
                Ok(None) => break,
                Err(e) => {
                    let e = classify(e, n);
                    match e {
                        Missing::Fatal(ReplayError::Read(e)) if n > 0 => {
                            return Ok((t0_s.unwrap_or(0.0), n, Some(e.to_string())))
                        }
                        other => return Err(other),
                    }
                }
            }
        }
        match t0_s {
            Some(t0) => Ok((t0, n, None)),
            None => Err(Missing::Fatal(ReplayError::Empty {
                path: path.to_path_buf(),
                why: None,
            })),
        }
    }
}

/// Why a scan pass failed.
enum Missing {
    /// Names the reader did not find; the ones it has, comma separated.
    Names(String),
    /// The log has no `/actuator` topic.
    NoActuator,
    /// Anything else.
    Fatal(ReplayError),
}

fn classify(e: Error, samples_before: u64) -> Missing {
    match e {
        Error::MissingField { available, .. } | Error::MissingColumn { available, .. }
            if samples_before == 0 =>
        {
            Missing::Names(available)
        }
        Error::MissingTopic { topic, .. } if topic == "/actuator" => Missing::NoActuator,
        e => Missing::Fatal(ReplayError::Read(e)),
    }
}

/// What a replay measured, shared with whoever started it (read it after the run).
#[derive(Debug)]
pub struct ReplayStats {
    /// Samples whose command was compared with the log's.
    pub samples: AtomicU64,
    /// Per input: the largest |replayed command − logged command| (f64 bits; inputs the log
    /// has no command for stay 0).
    pub max_abs_diff_bits: Vec<AtomicU64>,
    /// The first sample at which a command differed from the log's (`u64::MAX`: none).
    pub first_diff_sample: AtomicU64,
}

impl ReplayStats {
    /// The largest difference of input `i`'s command from the log's.
    pub fn max_abs_diff(&self, i: usize) -> f64 {
        f64::from_bits(self.max_abs_diff_bits[i].load(Ordering::Relaxed))
    }
    /// The first sample whose command differed from the log's, if any.
    pub fn first_diff(&self) -> Option<u64> {
        match self.first_diff_sample.load(Ordering::Relaxed) {
            u64::MAX => None,
            k => Some(k),
        }
    }
}

/// A recorded log standing in for a plant (module doc).
pub struct ReplayPlant {
    reader: SignalReader,
    plan: ReplayPlan,
    shape: PlantShape,
    /// For each plant signal, its column in the reader's samples.
    sig_col: Vec<Option<usize>>,
    /// For each input, its logged command's column.
    cmd_col: Vec<Option<usize>>,
    dt_s: f64,
    k: u64,
    y: Vec<f64>,
    u_logged: Vec<f64>,
    /// Shadow mode: report the logged commands as the applied ones.
    estimate_on_log: bool,
    stats: Arc<ReplayStats>,
}

impl ReplayPlant {
    /// Opens the log of `plan` for a replay on a plant of `shape` sampled every `dt_s`, and
    /// reads its first sample.
    pub fn open(plan: ReplayPlan, shape: PlantShape, dt_s: f64) -> Result<Self, ReplayError> {
        let names = log_names(plan.format, &shape, &plan.has_signal, &plan.has_command);
        let config = ReaderConfig {
            format: Some(plan.format),
            ..ReaderConfig::default()
        };
        let reader = SignalReader::open(&plan.path, &names, &config)?;
        let mut col = 0;
        let mut next = |has: bool| {
            has.then(|| {
                col += 1;
                col - 1
            })
        };
        let sig_col: Vec<Option<usize>> = plan.has_signal.iter().map(|&h| next(h)).collect();
        let cmd_col: Vec<Option<usize>> = plan.has_command.iter().map(|&h| next(h)).collect();
        let stats = Arc::new(ReplayStats {
            samples: AtomicU64::new(0),
            max_abs_diff_bits: shape.inputs.iter().map(|_| AtomicU64::new(0)).collect(),
            first_diff_sample: AtomicU64::new(u64::MAX),
        });
        let mut p = Self {
            reader,
            y: vec![f64::NAN; shape.signals.len()],
            u_logged: vec![f64::NAN; shape.inputs.len()],
            plan,
            shape,
            sig_col,
            cmd_col,
            dt_s,
            k: 0,
            estimate_on_log: false,
            stats,
        };
        p.load().map_err(|e| ReplayError::Empty {
            path: p.plan.path.clone(),
            why: Some(e.to_string()),
        })?;
        Ok(p)
    }

    /// The counters of this replay.
    pub fn stats(&self) -> Arc<ReplayStats> {
        self.stats.clone()
    }

    /// The plan it replays.
    pub fn plan(&self) -> &ReplayPlan {
        &self.plan
    }

    /// Shadow mode: [`Plant::commands_applied`] reports the log's commands of the current
    /// sample (NaN for an input the log has none for), so the replayed laws' estimators
    /// regress on what the logged plant really got.
    pub fn set_estimate_on_log(&mut self, on: bool) {
        self.estimate_on_log = on;
    }

    fn backend(&self, message: String) -> PlantError {
        PlantError::Backend {
            backend: "replay",
            message: format!("{}: {message}", self.plan.path.display()),
        }
    }

    /// Reads sample `self.k` into `y` and `u_logged`.
    fn load(&mut self) -> hydrac_plant::Result<()> {
        let s = match self.reader.next_sample() {
            Ok(Some(s)) => s,
            Ok(None) => {
                let m = format!("the log ended before sample {}", self.k);
                return Err(self.backend(m));
            }
            Err(e) => return Err(self.backend(e.to_string())),
        };
        let expected = self.plan.t0_s + self.k as f64 * self.dt_s;
        if (s.time_s - expected).abs() > 1e-3 * self.dt_s {
            let m = format!(
                "sample {} is at t = {} s, expected {expected} s (the log changed since it was scanned)",
                self.k, s.time_s
            );
            return Err(self.backend(m));
        }
        for (y, c) in self.y.iter_mut().zip(&self.sig_col) {
            if let Some(c) = c {
                *y = s.values[*c];
            }
        }
        for (u, c) in self.u_logged.iter_mut().zip(&self.cmd_col) {
            if let Some(c) = c {
                *u = s.values[*c];
            }
        }
        Ok(())
    }
}

impl Plant for ReplayPlant {
    fn signal_names(&self) -> &[&'static str] {
        &self.shape.signals
    }
    fn input_names(&self) -> &[&'static str] {
        &self.shape.inputs
    }
    fn input_unit(&self) -> &'static str {
        self.shape.input_unit
    }
    fn input_limits(&self) -> (f64, f64) {
        self.shape.input_limits
    }
    fn measure(&mut self, out: &mut [f64]) {
        out.copy_from_slice(&self.y);
    }
    fn commands_applied(&self) -> Option<&[f64]> {
        self.estimate_on_log.then_some(&self.u_logged[..])
    }
    /// Compares `u` with the log's command of this sample, then moves to the next sample.
    /// Past the plan's last sample it is an error naming where the log ends.
    fn advance(&mut self, u: &[f64], dt_s: f64) -> hydrac_plant::Result<()> {
        hydrac_plant::check_fixed_period_args(
            u,
            self.shape.inputs.len(),
            dt_s,
            self.dt_s,
            "the sample time the replay was scanned with",
        )?;
        let mut differs = false;
        for (i, (&a, &b)) in u.iter().zip(&self.u_logged).enumerate() {
            if self.cmd_col[i].is_some() {
                let d = (a - b).abs();
                differs |= d != 0.0;
                // Non-negative f64s order as their bits.
                self.stats.max_abs_diff_bits[i].fetch_max(d.to_bits(), Ordering::Relaxed);
            }
        }
        if differs {
            self.stats
                .first_diff_sample
                .fetch_min(self.k, Ordering::Relaxed);
        }
        self.stats.samples.fetch_add(1, Ordering::Relaxed);
        self.k += 1;
        if self.k < self.plan.samples {
            self.load()
        } else if self.k == self.plan.samples {
            // The run ends here (the caller sized it to the plan); nothing more to read.
            Ok(())
        } else {
            let m = format!(
                "the replay has {} samples; there is no sample {}",
                self.plan.samples, self.k
            );
            Err(self.backend(m))
        }
    }
    fn time_s(&self) -> f64 {
        self.k as f64 * self.dt_s
    }
    fn param_names(&self) -> &[&'static str] {
        &[]
    }
    fn param(&self, name: &str) -> hydrac_plant::Result<f64> {
        Err(self.backend(format!(
            "a replayed log has no parameter `{name}` (its plant is in the data)"
        )))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> hydrac_plant::Result<()> {
        Err(self.backend(format!(
            "cannot change `{name}`: a replayed log's plant is in the data"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape() -> PlantShape {
        PlantShape {
            signals: vec!["x", "v", "f"],
            inputs: vec!["u"],
            input_unit: "volt",
            input_limits: (-10.0, 10.0),
        }
    }

    fn csv(dir: &Path, text: &str) -> PathBuf {
        let p = dir.join("log.csv");
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_csv_with_an_offset_clock_and_a_missing_column_replays_what_it_has() {
        let dir = tempfile::tempdir().unwrap();
        // No `v` column; the clock starts at 100 s; four samples every 10 ms.
        let p = csv(
            dir.path(),
            "time_s,f,x,u\n100.00,1.5,0.1,0.25\n100.01,2.5,0.2,0.5\n100.02,3.5,0.3,0.75\n100.03,4.5,0.4,1.0\n",
        );
        let plan = ReplayPlan::scan(&p, &shape(), 0.01).unwrap();
        assert_eq!(plan.has_signal, vec![true, false, true]);
        assert_eq!(plan.has_command, vec![true]);
        assert_eq!(plan.t0_s, 100.0);
        assert_eq!(plan.samples, 4);
        assert_eq!(plan.stopped_early, None);
        let mut rp = ReplayPlant::open(plan, shape(), 0.01).unwrap();
        let stats = rp.stats();
        let mut y = [0.0; 3];
        let mut seen = Vec::new();
        for k in 0..4 {
            rp.measure(&mut y);
            assert!(y[1].is_nan(), "v is not in the log");
            seen.push((y[0], y[2]));
            // Sample 2's command differs from the log's by 0.125.
            let u = 0.25 * (k + 1) as f64 + if k == 2 { 0.125 } else { 0.0 };
            rp.advance(&[u], 0.01).unwrap();
        }
        assert_eq!(seen, vec![(0.1, 1.5), (0.2, 2.5), (0.3, 3.5), (0.4, 4.5)]);
        assert_eq!(stats.max_abs_diff(0), 0.125);
        assert_eq!(stats.first_diff(), Some(2));
        assert_eq!(stats.samples.load(Ordering::Relaxed), 4);
        // There is no fifth sample to move to.
        let e = rp.advance(&[0.0], 0.01).unwrap_err().to_string();
        assert!(
            e.contains("the replay has 4 samples; there is no sample 5"),
            "{e}"
        );
        assert!(rp.set_param("k_env", 1.0).is_err());
    }

    #[test]
    fn a_bad_row_ends_the_replay_before_it_and_a_gap_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = csv(
            dir.path(),
            "t,x,v,f\n0,1,0,5\n0.01,1,0,5\n0.02,1,oops,5\n0.03,1,0,5\n",
        );
        let plan = ReplayPlan::scan(&p, &shape(), 0.01).unwrap();
        assert_eq!(plan.samples, 2);
        assert_eq!(plan.has_command, vec![false]);
        let why = plan.stopped_early.unwrap();
        assert!(why.contains("line 4") && why.contains("oops"), "{why}");

        let p = csv(dir.path(), "t,x,v,f\n0,1,0,5\n0.01,1,0,5\n0.03,1,0,5\n");
        let e = ReplayPlan::scan(&p, &shape(), 0.01)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sample 2 is at t = 0.03 s") && e.contains("expected 0.02 s"),
            "{e}"
        );

        let p = csv(dir.path(), "t,a,b\n0,1,2\n");
        let e = ReplayPlan::scan(&p, &shape(), 0.01)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("none of the plant's signals (x, v, f)") && e.contains("t, a, b"),
            "{e}"
        );
    }
}
