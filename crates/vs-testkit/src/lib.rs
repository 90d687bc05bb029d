//! # vs-testkit
//!
//! Test support shared by the workspace: a counting global allocator, so that
//! a test can prove that a per-frame step allocates nothing, and the shared
//! fixtures ([`fixtures`]: the paper's square and poses, N-point targets).
//!
//! Only the allocations of the thread that asked for counting are counted (the
//! test harness's own threads allocate at any time), and only while its
//! [`Tracking`] guard lives.
//!
//! ```
//! // in a test binary (a file under `tests/`):
//! #[global_allocator]
//! static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;
//!
//! # fn main() {
//! let buffer: Vec<f64> = vec![0.0; 16]; // set-up may allocate
//! let tracking = vs_testkit::track();
//! let sum: f64 = buffer.iter().sum(); // the step under test
//! assert_eq!(tracking.count(), 0);
//! # let _ = sum;
//! # }
//! ```

// A global allocator is an unsafe trait; this is the one place in the
// workspace that implements it, and it forwards to the system allocator
// unchanged.
#![allow(unsafe_code)]

pub mod fixtures;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static TRACKING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn record() {
    // `try_with`: the allocator may run while thread-locals are torn down
    if TRACKING.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

/// The system allocator, counting allocations (`alloc`, `alloc_zeroed`,
/// `realloc`) of the tracking thread. Install it with `#[global_allocator]`.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to `System`; counting touches only
// const-initialised thread-locals, which never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Counting of this thread's allocations, from [`track`] until dropped.
#[derive(Debug)]
#[must_use = "counting stops when the guard is dropped"]
pub struct Tracking {
    start: usize,
}

/// Starts counting this thread's allocations. Only meaningful when
/// [`CountingAllocator`] is the binary's global allocator.
pub fn track() -> Tracking {
    TRACKING.with(|t| t.set(true));
    Tracking {
        start: COUNT.with(Cell::get),
    }
}

impl Tracking {
    /// Allocations made by this thread since [`track`].
    pub fn count(&self) -> usize {
        COUNT.with(Cell::get) - self.start
    }
}

impl Drop for Tracking {
    fn drop(&mut self) {
        TRACKING.with(|t| t.set(false));
    }
}
