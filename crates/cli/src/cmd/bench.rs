//! `hydrac bench`: times the algorithms in-process and prints the median and p99 time per
//! operation, as a table or (with `--json`) as one JSON object.
//!
//! Method: for each operation, a warm-up, then `samples` timed batches of `batch`
//! consecutive calls with `std::time::Instant`; a sample is the batch time divided by
//! `batch` (batching keeps the clock's resolution out of sub-microsecond numbers). The
//! median and the 99th percentile are taken over the samples. This is a quick in-process
//! check; the reference numbers come from `cargo bench -p hydrac-control` (divan).
//!
//! JSON shape (all times in nanoseconds per operation):
//!
//! ```json
//! { "gpc_siso_n2_60": {"median_ns": 812.0, "p99_ns": 990.0, "samples": 400, "batch": 50},
//!   "gpc_mimo_n2_27": {...}, "gpc_mimo_n2_17": {...}, "gpc_mimo_n2_17_no_overshoot": {...},
//!   "mvc": {...},
//!   "ud_rls_7": {...}, "ud_rls_19": {...}, "arm_period": {...} }
//! ```

use std::time::Instant;

use hydrac_control::bench_cases::{bench_loop, ud_rls, RegressorStream};
use hydrac_estim::Estimator;
use hydrac_plant::{Arm, ArmConfig, Plant};

/// Arguments of `hydrac bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Few samples (for tests and smoke checks; numbers are noisier).
    #[arg(long)]
    pub quick: bool,
}

/// The timing of one operation.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Timing {
    /// Median time per operation, ns.
    pub median_ns: f64,
    /// 99th percentile of the per-sample times, ns.
    pub p99_ns: f64,
    /// Number of timed samples.
    pub samples: usize,
    /// Operations per sample.
    pub batch: usize,
}

/// Times `op` with `warmup` untimed calls and `samples` batches of `batch` calls.
fn time_op(mut op: impl FnMut(), warmup: usize, samples: usize, batch: usize) -> Timing {
    for _ in 0..warmup {
        op();
    }
    let mut ns: Vec<f64> = Vec::with_capacity(samples);
    for _ in 0..samples {
        let t0 = Instant::now();
        for _ in 0..batch {
            op();
        }
        ns.push(t0.elapsed().as_nanos() as f64 / batch as f64);
    }
    ns.sort_by(f64::total_cmp);
    let pick = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize];
    Timing {
        median_ns: pick(0.5),
        p99_ns: pick(0.99),
        samples,
        batch,
    }
}

/// Times the controller bench loop `name` of `hydrac_control::bench_cases` (the same
/// loop `cargo bench -p hydrac-control` times).
fn time_controller(
    name: &str,
    warmup: usize,
    samples: usize,
    batch: usize,
) -> anyhow::Result<Timing> {
    let mut lp = bench_loop(name).ok_or_else(|| anyhow::anyhow!("no bench case {name}"))?;
    // Past the estimator's start-up, checking that no step holds (a held step skips the
    // design and would make the number meaningless).
    lp.warm_up(warmup as u64).map_err(anyhow::Error::msg)?;
    Ok(time_op(
        || {
            std::hint::black_box(lp.step());
        },
        0,
        samples,
        batch,
    ))
}

fn time_ud_rls(n: usize, warmup: usize, samples: usize, batch: usize) -> Timing {
    let mut est = ud_rls(n);
    let stream = RegressorStream::new(n);
    let mut t = 0usize;
    time_op(
        || {
            let (phi, y) = stream.row(t);
            t += 1;
            std::hint::black_box(est.update(std::hint::black_box(phi), std::hint::black_box(y)));
        },
        warmup,
        samples,
        batch,
    )
}

fn time_arm(warmup: usize, samples: usize, batch: usize) -> anyhow::Result<Timing> {
    let mut arm = Arm::new(ArmConfig::default())?;
    let mut k = 0u64;
    let mut failed = None;
    let t = time_op(
        || {
            k += 1;
            let s = if (k / 500) % 2 == 0 { 5e-4 } else { -5e-4 };
            if let Err(e) = arm.advance(std::hint::black_box(&[-s, s]), 1e-3) {
                failed = Some(e);
            }
        },
        warmup,
        samples,
        batch,
    );
    if let Some(e) = failed {
        anyhow::bail!("arm_period: the arm failed during the timing loop: {e}");
    }
    Ok(t)
}

/// Runs `hydrac bench`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (warm, samples) = if args.quick { (200, 30) } else { (3000, 400) };
    let mut rows: Vec<(&str, Timing)> = vec![
        (
            "gpc_siso_n2_60",
            time_controller("gpc_siso_n2_60", warm, samples, 50)?,
        ),
        (
            "gpc_mimo_n2_27",
            time_controller("gpc_mimo_n2_27", warm, samples, 20)?,
        ),
        (
            "gpc_mimo_n2_17",
            time_controller("gpc_mimo_n2_17", warm, samples, 20)?,
        ),
        (
            "gpc_mimo_n2_17_no_overshoot",
            time_controller("gpc_mimo_n2_17_no_overshoot", warm, samples, 20)?,
        ),
        ("mvc", time_controller("mvc", warm, samples, 200)?),
        ("ud_rls_7", time_ud_rls(7, warm, samples, 200)),
        ("ud_rls_19", time_ud_rls(19, warm, samples, 100)),
    ];
    let arm_samples = if args.quick { 10 } else { samples / 4 };
    rows.push(("arm_period", time_arm(warm / 10, arm_samples, 10)?));
    if args.json {
        let mut obj = serde_json::Map::new();
        for (k, t) in &rows {
            obj.insert((*k).to_string(), serde_json::to_value(t)?);
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::Value::Object(obj))?
        );
    } else {
        println!(
            "{:<28} {:>12} {:>12} {:>8} {:>6}",
            "operation", "median ns", "p99 ns", "samples", "batch"
        );
        for (k, t) in &rows {
            println!(
                "{:<28} {:>12.1} {:>12.1} {:>8} {:>6}",
                k, t.median_ns, t.p99_ns, t.samples, t.batch
            );
        }
    }
    Ok(())
}
