//! `hydrac identify`: identifies an ARX model (4-4)/(4-16) from a logged input/output pair
//! (MCAP `TOPIC.FIELD` or CSV column) and prints it as JSON. Also owns [`ArxArgs`] and
//! [`ArxRows`], the streaming regression-row builder that `hydrac replay` shares.
//!
//! Output (one JSON object on stdout):
//! `{"a": [a1..a_na], "b": [b0..b_nb], "b_u2": [...], ..., "h": f64, "nrmse": f64,
//!   "labels": [...], "theta": [...], "samples": rows, "skipped": n, "method": "...",
//!   "delay": d, "dt_s": f64 (with --y-derivative)}`.
//! `b` is always the flat coefficient list of the FIRST `--u`; input k >= 2 adds `b_uk`.
//! `h` is 0 with `--no-offset` (and `labels` then has no `h`).
//! `nrmse` is estim's definition (see `hydrac_estim::identify_series`):
//! `rms(y - yhat) / rms(y - mean(y))` over the regression rows, with `yhat = phi^T theta`
//! the one-step-ahead prediction of the final theta, for every method.
//!
//! Memory is O(n²) whatever the log's length: the log is streamed twice, once into the
//! estimator (for batch, a Givens QR, `hydrac_estim::StreamingLs`) and once for the
//! residuals of the final estimate that give the nrmse.

use std::path::PathBuf;

use anyhow::{bail, Context};
use hydrac_estim::{
    ArxRegressor, ArxSpec, Estimator, Rls, RlsConfig, StreamingLs, UdRls, UdRlsConfig,
};
use hydrac_io::read::{NonFinitePolicy, ReaderConfig, SignalReader};
use serde_json::{json, Map, Value};

/// The model structure and the signals, shared by `identify` and `replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ArxArgs {
    /// The log: an MCAP file with JSON messages, or a CSV file with a header row.
    pub log: PathBuf,
    /// Input signal; repeat for several inputs. MCAP: TOPIC.FIELD with 0-based array
    /// indices, e.g. `/actuator.u[0]`; CSV: a column name.
    #[arg(long = "u", required = true, value_name = "SIG")]
    pub u: Vec<String>,
    /// Output signal (MCAP: TOPIC.FIELD; CSV: a column name). Samples are taken on the
    /// messages of this signal's topic; inputs take their latest value at or before each.
    #[arg(long = "y", value_name = "SIG")]
    pub y: String,
    /// Order of A: a1..a_na.
    #[arg(long)]
    pub na: usize,
    /// Order of B: b0..b_nb per input (nb + 1 coefficients).
    #[arg(long)]
    pub nb: usize,
    /// Delay in samples: b0 multiplies u(t - delay).
    #[arg(long, default_value_t = 1)]
    pub delay: usize,
    /// Leave out the forcing term h.
    #[arg(long)]
    pub no_offset: bool,
    /// Identify the velocity model (4-12) from a position signal: y is replaced by its
    /// backward difference divided by the sample period (the log must be uniformly sampled).
    #[arg(long)]
    pub y_derivative: bool,
    /// With --y-derivative: largest relative deviation of a time step from the first one.
    #[arg(long, default_value_t = 1e-3, value_name = "REL")]
    pub dt_tolerance: f64,
    /// CSV: the time column (seconds); default `t`, `time` or `time_s`.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Skip samples with a NaN/inf (or JSON null) value instead of failing; the regressor
    /// history restarts after each skipped sample. The count is reported.
    #[arg(long)]
    pub skip_bad: bool,
}

impl ArxArgs {
    /// The ARX structure these arguments describe.
    pub fn spec(&self) -> anyhow::Result<ArxSpec> {
        let spec = ArxSpec {
            na: self.na,
            nb: self.nb,
            delay: self.delay,
            n_inputs: self.u.len(),
            offset: !self.no_offset,
        };
        spec.validate()
            .context("bad model structure (--na/--nb/--delay/--u)")?;
        Ok(spec)
    }
}

/// One regression row: the regressor predicting `y` at `time_s`.
pub struct Row<'a> {
    /// The sample time in seconds.
    pub time_s: f64,
    /// The regressor phi (built from the samples before this one).
    pub phi: &'a [f64],
    /// The output to regress (the backward difference / dt with `--y-derivative`).
    pub y: f64,
}

/// Streams regression rows from a log: reads aligned samples `[y, u1, u2, ...]`, optionally
/// differentiates y, skips bad samples (restarting the history), and keeps an
/// [`ArxRegressor`] up to date. Memory is constant.
pub struct ArxRows {
    reader: SignalReader,
    reg: ArxRegressor,
    t0: usize,
    warm: usize,
    u: Vec<f64>,
    pending_push: Option<f64>,
    skip_bad: bool,
    /// Samples skipped for non-finite values.
    pub skipped: u64,
    derivative: Option<Derivative>,
    /// Set when the log turned out truncated: the warning to show (rows before it were used).
    pub truncated: Option<String>,
    path: PathBuf,
}

struct Derivative {
    tolerance: f64,
    dt_s: Option<f64>,
    prev: Option<(f64, f64)>,
}

impl ArxRows {
    /// Opens the log of `args` for the structure `spec`.
    pub fn open(args: &ArxArgs, spec: &ArxSpec) -> anyhow::Result<Self> {
        let mut signals = vec![args.y.clone()];
        signals.extend(args.u.iter().cloned());
        let config = ReaderConfig {
            time_column: args.time_column.clone(),
            non_finite: if args.skip_bad {
                NonFinitePolicy::Keep
            } else {
                NonFinitePolicy::Error
            },
            format: None,
        };
        let reader = SignalReader::open(&args.log, &signals, &config)?;
        if args.y_derivative && !(args.dt_tolerance > 0.0 && args.dt_tolerance < 1.0) {
            bail!(
                "--dt-tolerance {} must be in (0, 1) (a relative deviation)",
                args.dt_tolerance
            );
        }
        Ok(Self {
            reader,
            reg: ArxRegressor::new(spec.clone())?,
            t0: spec.na.max(spec.delay + spec.nb),
            warm: 0,
            u: vec![0.0; spec.n_inputs],
            pending_push: None,
            skip_bad: args.skip_bad,
            skipped: 0,
            derivative: args.y_derivative.then_some(Derivative {
                tolerance: args.dt_tolerance,
                dt_s: None,
                prev: None,
            }),
            truncated: None,
            path: args.log.clone(),
        })
    }

    /// Samples needed before the first row (they fill the regressor history).
    pub fn history_len(&self) -> usize {
        self.t0
    }

    /// The sample period found with `--y-derivative` (the first time step).
    pub fn dt_s(&self) -> Option<f64> {
        self.derivative.as_ref().and_then(|d| d.dt_s)
    }

    /// Samples read from the log so far.
    pub fn samples_read(&self) -> u64 {
        self.reader.samples_read()
    }

    /// The next regression row, or `None` at the end of the log (or at a truncation, which
    /// sets [`Self::truncated`]).
    pub fn next_row(&mut self) -> anyhow::Result<Option<Row<'_>>> {
        if let Some(y) = self.pending_push.take() {
            self.reg.push(y, &self.u);
            self.warm += 1;
        }
        loop {
            let sample = match self.reader.next_sample() {
                Ok(Some(s)) => s,
                Ok(None) => return Ok(None),
                Err(e) if e.is_truncation() => {
                    self.truncated = Some(e.to_string());
                    return Ok(None);
                }
                Err(e) => return Err(e.into()),
            };
            let time_s = sample.time_s;
            if !sample.is_finite() {
                debug_assert!(
                    self.skip_bad,
                    "the reader rejects non-finite values otherwise"
                );
                self.skipped += 1;
                self.warm = 0;
                if let Some(d) = self.derivative.as_mut() {
                    d.prev = None;
                }
                continue;
            }
            let y_raw = sample.values[0];
            self.u.copy_from_slice(&sample.values[1..]);
            let y = match self.derivative.as_mut() {
                None => y_raw,
                Some(d) => {
                    let Some((t_prev, y_prev)) = d.prev.replace((time_s, y_raw)) else {
                        continue;
                    };
                    let step = time_s - t_prev;
                    let dt = *d.dt_s.get_or_insert(step);
                    if ((step - dt) / dt).abs() > d.tolerance {
                        bail!(
                            "{}: --y-derivative needs uniform sampling: the step to t = {time_s} s{} is {step} s, \
                             but the first step was {dt} s (relative tolerance {}, set with --dt-tolerance)",
                            self.path.display(),
                            self.reader
                                .location()
                                .map(|l| format!(" ({l})"))
                                .unwrap_or_default(),
                            d.tolerance
                        );
                    }
                    (y_raw - y_prev) / dt
                }
            };
            if self.warm >= self.t0 {
                self.pending_push = Some(y);
                return Ok(Some(Row {
                    time_s,
                    phi: self.reg.phi(),
                    y,
                }));
            }
            self.reg.push(y, &self.u);
            self.warm += 1;
        }
    }
}

/// Arguments of `hydrac identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model structure and the signals.
    #[command(flatten)]
    pub arx: ArxArgs,
    /// Estimation method: batch least squares (3-20), RLS (3-19) or U-D RLS (3-21).
    #[arg(long, value_enum, default_value_t = Method::Batch)]
    pub method: Method,
    /// Forgetting factor lambda in (0, 1] (batch: exponential weights).
    #[arg(long, default_value_t = 1.0, value_name = "LAMBDA")]
    pub forgetting: f64,
    /// Recursive methods: initial covariance P(0) = p0 I (theta starts at 0).
    #[arg(long, default_value_t = 1e6)]
    pub p0: f64,
}

/// How `hydrac identify` estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Batch weighted least squares.
    Batch,
    /// Recursive least squares.
    Rls,
    /// Bierman U-D recursive least squares.
    UdRls,
}

impl Method {
    /// The name used on the command line and in output.
    pub fn name(self) -> &'static str {
        match self {
            Method::Batch => "batch",
            Method::Rls => "rls",
            Method::UdRls => "ud-rls",
        }
    }
}

/// Runs `hydrac identify`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let out = identify(&args)?;
    super::print_stdout(&serde_json::to_string_pretty(&out)?)
}

/// Identifies the model and returns the JSON printed by `hydrac identify`.
pub fn identify(args: &Args) -> anyhow::Result<Value> {
    let spec = args.arx.spec()?;
    let n = spec.n_params();
    let log = args.arx.log.display();
    // Pass 1 streams the log into the estimator (a Givens QR for batch, the recursion for
    // rls/ud-rls); pass 2 streams it again for the residuals of the final theta. Memory is
    // O(n²) whatever the log's length.
    let mut rows = ArxRows::open(&args.arx, &spec)?;
    let mut est: Option<Box<dyn Estimator>> = match args.method {
        Method::Batch => None,
        Method::Rls => Some(Box::new(Rls::new(RlsConfig {
            lambda: args.forgetting,
            p0_diag: args.p0,
            theta0: vec![0.0; n],
        })?)),
        Method::UdRls => Some(Box::new(UdRls::new(UdRlsConfig::new(
            args.forgetting,
            args.p0,
            vec![0.0; n],
        ))?)),
    };
    let mut qr = StreamingLs::new(n, args.forgetting)?;
    let (mut count, mut y_sum) = (0usize, 0.0);
    while let Some(row) = rows.next_row()? {
        match est.as_mut() {
            Some(e) => {
                e.update(row.phi, row.y);
            }
            None => qr.push(row.phi, row.y)?,
        }
        count += 1;
        y_sum += row.y;
    }
    if let Some(warning) = &rows.truncated {
        eprintln!("warning: {warning}; identifying from the {count} rows before the damage");
    }
    if rows.skipped > 0 {
        eprintln!(
            "warning: {log}: skipped {} samples with NaN/inf/null values (--skip-bad)",
            rows.skipped
        );
    }
    if count < n {
        bail!(
            "{log}: only {} regression rows for {n} parameters ({}): need at least {n}; \
             the log gave {} samples, of which the first {} of each stretch fill the regressor history{}",
            count,
            spec.labels().join(", "),
            rows.samples_read(),
            rows.history_len() + usize::from(args.arx.y_derivative),
            if rows.skipped > 0 { " (and bad samples were skipped)" } else { "" }
        );
    }
    let (theta, condition) = match est {
        None => {
            let (theta, condition) = qr
                .solve()
                .with_context(|| format!("{log}: batch least squares over {count} rows"))?;
            (theta, Some(condition))
        }
        Some(e) => (e.theta().to_vec(), None),
    };
    // Pass 2: the same rows again, for the one-step-ahead residuals of the final theta.
    let mean = y_sum / count as f64;
    let mut again = ArxRows::open(&args.arx, &spec)?;
    let (mut se, mut sv) = (0.0, 0.0);
    while let Some(row) = again.next_row()? {
        let yhat: f64 = row.phi.iter().zip(&theta).map(|(p, t)| p * t).sum();
        se += (row.y - yhat).powi(2);
        sv += (row.y - mean).powi(2);
    }
    let nrmse = nrmse_from_sums(se, sv);
    let mut out = model_json(&spec, &theta)?;
    out.insert("nrmse".into(), json!(nrmse));
    out.insert("samples".into(), json!(count));
    out.insert("skipped".into(), json!(rows.skipped));
    out.insert("method".into(), json!(args.method.name()));
    out.insert("delay".into(), json!(spec.delay));
    if let Some(c) = condition {
        out.insert("condition".into(), json!(c));
    }
    if let Some(dt) = rows.dt_s() {
        out.insert("dt_s".into(), json!(dt));
    }
    if rows.truncated.is_some() {
        out.insert("truncated".into(), json!(true));
    }
    Ok(Value::Object(out))
}

/// `{"a", "b", "b_u2".., "h", "labels", "theta"}` of a parameter vector.
pub fn model_json(spec: &ArxSpec, theta: &[f64]) -> anyhow::Result<Map<String, Value>> {
    let poly = spec.polynomials(theta)?;
    let mut out = Map::new();
    out.insert("a".into(), json!(poly.a));
    for (k, b) in poly.b.iter().enumerate() {
        let key = if k == 0 {
            "b".to_string()
        } else {
            format!("b_u{}", k + 1)
        };
        out.insert(key, json!(b));
    }
    out.insert("h".into(), json!(poly.h));
    out.insert("labels".into(), json!(spec.labels()));
    out.insert("theta".into(), json!(theta));
    Ok(out)
}

/// estim's one-step-ahead NRMSE: `rms(y - phi^T theta) / rms(y - mean(y))`; 0 for an exact
/// fit of a constant y, infinity for an inexact one.
pub fn nrmse(phis: &[f64], ys: &[f64], theta: &[f64]) -> f64 {
    let n = theta.len();
    let mean = ys.iter().sum::<f64>() / ys.len() as f64;
    let (mut se, mut sv) = (0.0, 0.0);
    for (phi, &y) in phis.chunks_exact(n).zip(ys) {
        let yhat: f64 = phi.iter().zip(theta).map(|(p, t)| p * t).sum();
        se += (y - yhat).powi(2);
        sv += (y - mean).powi(2);
    }
    nrmse_from_sums(se, sv)
}

/// The NRMSE from the residual sum of squares `se` and the sum of squared deviations of y
/// from its mean `sv`.
pub fn nrmse_from_sums(se: f64, sv: f64) -> f64 {
    if sv > 0.0 {
        (se / sv).sqrt()
    } else if se == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}
