//! The fuzz run's memory limit: a global allocator that counts live bytes and refuses any
//! allocation that would take one input past the limit.
//!
//! `kiln-fuzz` installs it. Before each input the driver marks the live total (`begin_input`);
//! an allocation that would put more than the limit above that mark returns null, so Rust's
//! allocation-error handler aborts the process with the request's size, and the run fails with
//! the input kept (`driver`). Loaders are meant to refuse such a file first, with a message
//! (`crate::limits`); reaching this limit is a finding.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static LIVE: AtomicU64 = AtomicU64::new(0);
static MARK: AtomicU64 = AtomicU64::new(0);
static LIMIT: AtomicU64 = AtomicU64::new(u64::MAX);
/// The limit holds from the first input on; setting up (reading the seeds) is not an input.
static ARMED: AtomicBool = AtomicBool::new(false);

pub struct LimitedAllocator;

/// Sets how many bytes one input may hold live above the mark.
pub fn set_limit(bytes: u64) {
    LIMIT.store(bytes, Ordering::Relaxed);
}

/// Marks the live total before an input runs.
pub fn begin_input() {
    MARK.store(LIVE.load(Ordering::Relaxed), Ordering::Relaxed);
    ARMED.store(true, Ordering::Relaxed);
}

fn admit(size: u64) -> bool {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    if ARMED.load(Ordering::Relaxed)
        && live.saturating_sub(MARK.load(Ordering::Relaxed)) > LIMIT.load(Ordering::Relaxed)
    {
        LIVE.fetch_sub(size, Ordering::Relaxed);
        // No allocation here: a fixed message to unbuffered stderr.
        let _ = std::io::stderr().write_all(b"kiln-fuzz: an input made Kiln allocate past the fuzz memory limit\n");
        return false;
    }
    true
}

// SAFETY: every call is forwarded to `System` with the same layout; the counters only observe.
unsafe impl GlobalAlloc for LimitedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size() as u64) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            LIVE.fetch_sub(layout.size() as u64, Ordering::Relaxed);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size() as u64) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            LIVE.fetch_sub(layout.size() as u64, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as u64, Ordering::Relaxed);
        // SAFETY: forwarded as received.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let (old, new) = (layout.size() as u64, new_size as u64);
        if new > old && !admit(new - old) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as received.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            if new > old {
                LIVE.fetch_sub(new - old, Ordering::Relaxed);
            }
        } else if new < old {
            LIVE.fetch_sub(old - new, Ordering::Relaxed);
        }
        p
    }
}
