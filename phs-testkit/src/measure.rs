//! What the benchmarks, the measuring examples and the allocation tests share: a global
//! allocator that counts heap bytes, one that counts one thread's allocations, and a switch that
//! keeps freed memory in the process.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting the bytes live and the most live at once since
/// [`reset_peak`]. A program counts with it by declaring it its global allocator:
///
/// ```ignore
/// #[global_allocator]
/// static A: phs_testkit::measure::CountingAllocator = phs_testkit::measure::CountingAllocator;
/// ```
pub struct CountingAllocator;

// SAFETY: every call is passed on to the system allocator unchanged; the counters are atomics.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on
        unsafe { System.alloc(l) }
    }

    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        // SAFETY: `p` came from `alloc` above with layout `l`
        unsafe { System.dealloc(p, l) }
    }
}

/// The system allocator, counting the allocations (and reallocations) the thread inside
/// [`allocations_in`] makes: the test harness's other threads may allocate at any moment and
/// never disturb the count (a count of the whole process once made a test fail one run in
/// three on a loaded machine). A test binary declares it its global allocator:
///
/// ```ignore
/// #[global_allocator]
/// static A: phs_testkit::measure::ThreadCountingAllocator = phs_testkit::measure::ThreadCountingAllocator;
/// ```
pub struct ThreadCountingAllocator;

thread_local! {
    // `const` thread locals without destructors never allocate when first touched
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: a thread being torn down has no locals left; it is not the counting thread
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is passed on to the system allocator unchanged; the counters are the
// calling thread's own.
unsafe impl GlobalAlloc for ThreadCountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract for `alloc` is passed on
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` or `realloc` above with layout `layout`
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract for `realloc` is passed on
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` and counts the allocations this thread made in it (0 unless
/// [`ThreadCountingAllocator`] is the global allocator).
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, usize) {
    ALLOCS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, ALLOCS.with(Cell::get))
}

/// Heap bytes live now (0 unless [`CountingAllocator`] is the global allocator).
pub fn live() -> usize {
    LIVE.load(Ordering::Relaxed)
}

/// The most heap bytes live at once since the last [`reset_peak`].
pub fn peak() -> usize {
    PEAK.load(Ordering::Relaxed)
}

/// Starts a new peak from the bytes live now, and returns them.
pub fn reset_peak() -> usize {
    let live = live();
    PEAK.store(live, Ordering::Relaxed);
    live
}

/// Keeps freed memory in the process (glibc: no `mmap` for large blocks, no trimming of the
/// heap), so that a benchmark's iterations reuse the pages of the last instead of having the
/// kernel zero fresh ones. Call it before any large allocation; elsewhere it does nothing.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        const M_TRIM_THRESHOLD: i32 = -1;
        const M_MMAP_MAX: i32 = -4;
        // SAFETY: mallopt only sets allocator parameters
        let ok = unsafe { mallopt(M_MMAP_MAX, 0) == 1 && mallopt(M_TRIM_THRESHOLD, -1) == 1 };
        assert!(ok, "mallopt refused the parameters");
    }
}
