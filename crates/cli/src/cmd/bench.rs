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
//!   "ud_rls_7": {...}, "ud_rls_19": {...}, "arm_period": {...},
//!   "daq_exchange_rtu_pty": {...}, "daq_exchange_tcp": {...} }
//! ```
//!
//! The two `daq_exchange_*` rows time one Modbus exchange of the DAQ path (the master reads
//! the sensors' input registers, as every sample does) against the emulator of `hydrac rig
//! serve` on another thread: RTU over a pseudo-terminal through `serialport`, and Modbus
//! TCP over the loopback. They measure hydrac's side, the kernel's and the emulator's, not
//! a DAQ's conversion or a real line's baud rate (an RTU answer of 15 bytes, 150 bits on
//! the line, takes 15.6 ms at 9600 baud and 1.3 ms at 115200, which a pseudo-terminal
//! does not impose). Batch 1: an exchange takes microseconds to tens of microseconds
//! (BENCHMARKS.md), well above the clock's resolution.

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

/// Where [`time_daq`] reaches the emulator.
#[derive(Debug, Clone, Copy)]
enum DaqTransport {
    /// Modbus RTU on a pseudo-terminal (the serial code path).
    Pty,
    /// Modbus TCP on the loopback.
    Tcp,
}

/// Times one sensor read (one Modbus exchange) of the DAQ path against an emulator served
/// on a thread (module doc).
fn time_daq(transport: DaqTransport, warmup: usize, samples: usize) -> anyhow::Result<Timing> {
    use hydrac_io::daq::modbus::Request;
    use hydrac_io::daq::serve::{serve_pty, serve_tcp, Emulator, ServeEvent};
    use hydrac_io::daq::{Link, Master, RegisterMap, SerialLink, TcpLink};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::Duration;

    fn time_master<L: Link>(
        m: &mut Master<L>,
        req: &Request,
        warmup: usize,
        samples: usize,
    ) -> anyhow::Result<Timing> {
        let mut regs = [0u16; 125];
        let mut failed = None;
        let t = time_op(
            || {
                if failed.is_none() {
                    if let Err(e) = m.transact("the bench read", req, &mut regs) {
                        failed = Some(e);
                    }
                }
            },
            warmup,
            samples,
            1,
        );
        match failed {
            Some(e) => Err(anyhow::anyhow!("{e}")),
            None => Ok(t),
        }
    }

    let map = RegisterMap::parse(
        "scripts/daq/rig-map.toml",
        include_str!("../../../../scripts/daq/rig-map.toml"),
    )?;
    let (start, count) = map.input_span();
    let req = Request::ReadInput { start, count };
    let emu = Emulator::new(hydrac_plant::preset("rig")?, map.clone())?;
    let stop = Arc::new(AtomicBool::new(false));
    let timeout = Duration::from_secs(2);
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let s = stop.clone();
    let server = match transport {
        DaqTransport::Pty => std::thread::spawn(move || {
            let mut on = |e: ServeEvent| {
                if let ServeEvent::Ready { path } = e {
                    let _ = tx.send(path.display().to_string());
                }
            };
            serve_pty(emu, None, &s, &mut on).map(|_| ())
        }),
        DaqTransport::Tcp => {
            let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
            let _ = tx.send(listener.local_addr()?.to_string());
            std::thread::spawn(move || serve_tcp(emu, listener, &s, &mut |_| {}).map(|_| ()))
        }
    };
    let at = rx
        .recv_timeout(Duration::from_secs(10))
        .map_err(|_| anyhow::anyhow!("the DAQ emulator did not start"))?;
    let timing = match transport {
        DaqTransport::Pty => {
            let mut m = Master::new(SerialLink::open(&at, map.baud)?, map.slave_id, timeout);
            time_master(&mut m, &req, warmup, samples)
        }
        DaqTransport::Tcp => {
            let mut m = Master::new(TcpLink::connect(&at, timeout)?, map.slave_id, timeout);
            time_master(&mut m, &req, warmup, samples)
        }
    };
    stop.store(true, Ordering::Relaxed);
    server
        .join()
        .map_err(|_| anyhow::anyhow!("the DAQ emulator panicked"))??;
    timing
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
    let (daq_warm, daq_samples) = if args.quick { (20, 30) } else { (200, 2000) };
    rows.push((
        "daq_exchange_rtu_pty",
        time_daq(DaqTransport::Pty, daq_warm, daq_samples)?,
    ));
    rows.push((
        "daq_exchange_tcp",
        time_daq(DaqTransport::Tcp, daq_warm, daq_samples)?,
    ));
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
