//! A counting global allocator for the allocation tests of every crate (included with
//! `#[path = ".../tests/support/counting_alloc.rs"] mod counting_alloc;` and registered with
//! `#[global_allocator] static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;`).
//!
//! It forwards every call to the system allocator unchanged and keeps two counts:
//! - allocations (and reallocations) made by the calling thread, [`allocs_here`], so a test
//!   measures its own thread even while the harness runs other tests in parallel;
//! - live heap bytes of the whole process and their peak since [`reset_peak`], for tests of
//!   memory that must not grow (such a binary should hold a single test).

#![allow(dead_code)] // each test binary uses the counters it needs

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

thread_local! {
    // `const` init: no lazy initialisation (which could allocate) inside the allocator.
    static ALLOCS_HERE: Cell<u64> = const { Cell::new(0) };
}
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The counting allocator.
pub struct Counting;

fn count_here() {
    // `try_with`: the thread-local may already be gone while a thread exits.
    let _ = ALLOCS_HERE.try_with(|c| c.set(c.get() + 1));
}

fn grow(bytes: usize) {
    let live = LIVE.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to the system allocator; only counters change.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count_here();
            grow(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count_here();
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            grow(new_size);
        }
        p
    }
}

/// Allocations and reallocations made so far by the calling thread.
pub fn allocs_here() -> u64 {
    ALLOCS_HERE.with(|c| c.get())
}

/// Live heap bytes of the process now.
pub fn live_bytes() -> usize {
    LIVE.load(Ordering::Relaxed)
}

/// Restarts the peak at the current live bytes.
pub fn reset_peak() {
    PEAK.store(live_bytes(), Ordering::Relaxed);
}

/// The highest live heap bytes since the last [`reset_peak`].
pub fn peak_bytes() -> usize {
    PEAK.load(Ordering::Relaxed)
}
