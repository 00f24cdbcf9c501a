//! Asserts that 1000 steps of each controller (unconstrained path) allocate nothing, with
//! a counting global allocator that counts only on the thread that asks.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use hydrac_control::bench_cases::{gpc_mimo, gpc_siso_n2_60, mvc, BenchLoop};
use hydrac_control::{Controller, GpcConfig, GpcSiso, ModelConfig, Pid, PidConfig};

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in_1000_steps(c: Box<dyn Controller>) -> u64 {
    let mut lp = BenchLoop::open(c);
    ALLOCS.store(0, Ordering::Relaxed);
    COUNTING.with(|f| f.set(true));
    for t in 0..1000u64 {
        lp.step();
        if t % 100 == 0 {
            lp.controller_mut().set_estimation_enabled(t % 200 == 0);
        }
    }
    COUNTING.with(|f| f.set(false));
    ALLOCS.load(Ordering::Relaxed)
}

#[test]
fn controllers_allocate_nothing_per_step() {
    // The counter itself works: a Vec allocation is seen.
    COUNTING.with(|f| f.set(true));
    ALLOCS.store(0, Ordering::Relaxed);
    let v: Vec<u8> = Vec::with_capacity(std::hint::black_box(16));
    COUNTING.with(|f| f.set(false));
    drop(v);
    assert_eq!(ALLOCS.load(Ordering::Relaxed), 1);

    let nu3 = GpcSiso::new(GpcConfig {
        nu: 3,
        t_filter: vec![-0.8],
        model: ModelConfig {
            estimator: hydrac_control::EstimatorKind::Rls,
            ..ModelConfig::default()
        },
        ..GpcConfig::default()
    })
    .unwrap();
    let cases: Vec<(&str, Box<dyn Controller>)> = vec![
        ("gpc_siso_n2_60", Box::new(gpc_siso_n2_60())),
        ("gpc_siso_nu3_tfilter_rls", Box::new(nu3)),
        ("gpc_mimo_n2_27", Box::new(gpc_mimo(27))),
        ("mvc", Box::new(mvc())),
        (
            "mvc_force",
            Box::new(hydrac_control::Mvc::new(hydrac_control::MvcConfig::thesis_force()).unwrap()),
        ),
        ("pid", Box::new(Pid::new(PidConfig::default()).unwrap())),
    ];
    for (name, c) in cases {
        assert_eq!(allocations_in_1000_steps(c), 0, "{name} allocated");
    }
}
