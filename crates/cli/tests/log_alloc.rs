//! The run log's per-sample recording allocates nothing on the control thread (the
//! writer thread formats and writes, and may allocate inside the mcap crate): counted
//! with a global allocator wrapper that counts per thread.

use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::cell::Cell;

use hydrac::runlog::{McapRecorder, RunLogConfig};
use hydrac::runner::{EstimatorLayout, Layout, Recorder, Sample};

thread_local! {
    // `const` init: no lazy initialisation (which could allocate) inside the allocator.
    static ALLOCS_HERE: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: AllocLayout) -> *mut u8 {
        let _ = ALLOCS_HERE.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: AllocLayout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS_HERE.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: AllocLayout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs_here() -> u64 {
    ALLOCS_HERE.with(|c| c.get())
}

#[test]
fn recording_a_sample_does_not_allocate_on_the_control_thread() {
    let layout = Layout {
        plant_name: "arm".into(),
        signal_names: vec!["theta1", "theta2", "x", "y", "p_s"],
        record_signals: vec![0, 1, 2, 3, 4],
        input_names: vec!["u1", "u2"],
        input_unit: "spool_m",
        loop_signals: vec!["x".into(), "y".into()],
        estimators: vec![EstimatorLayout {
            name: "xy".into(),
            labels: (0..16).map(|i| format!("p{i}")).collect(),
            offset: 0,
        }],
        dt_s: 0.001,
    };
    let dir = tempfile::tempdir().unwrap();
    // A small queue so that the control thread waits for free blocks (the blocking path)
    // already during the warm-up.
    let cfg = RunLogConfig {
        block_samples: 4,
        blocks: 2,
        ..RunLogConfig::default()
    };
    let mut rec = McapRecorder::create_with(&dir.path().join("run.mcap"), &cfg).unwrap();
    rec.start(&layout).unwrap();
    let mut plant = [0.0; 5];
    let mut theta = [0.0; 16];
    let mut record = |rec: &mut McapRecorder, k: u64| {
        let t = k as f64 * 1e-3;
        plant
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = (t * i as f64).sin());
        theta
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = t / (1.0 + i as f64));
        rec.record(&Sample {
            k,
            t_ns: k * 1_000_000,
            plant: &plant,
            loops: &[[t, t, 0.0], [-t, t, -2.0 * t]],
            u: &[t.cos(), t.sin()],
            theta: &theta,
            controller_ns: k % 100,
        })
        .unwrap();
    };
    for k in 0..2000 {
        record(&mut rec, k);
    }
    let before = allocs_here();
    for k in 2000..22_000 {
        record(&mut rec, k);
    }
    let during = allocs_here() - before;
    rec.finish().unwrap();
    assert_eq!(
        during, 0,
        "allocations on the control thread in 20000 samples"
    );
    let stats = rec.offload_stats().expect("a writer thread was used");
    assert_eq!(stats.samples, 22_000);
}
