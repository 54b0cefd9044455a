//! The `torsion` binary's global allocator: the system allocator with a count of the heap
//! bytes in use, read by the script runner's memory limit (`torsion run --max-memory`,
//! [`torsion_script::set_memory_probe`]). Each thread sums its allocations and frees in a
//! thread-local counter and moves the sum to the shared one when it reaches [`BATCH`]
//! bytes either way, so the study's worker threads do not contend for one cache line on
//! every allocation, and [`in_use`] (read after every rhai operation) is one atomic load,
//! exact to within `BATCH` bytes per thread.
#![allow(unsafe_code)] // a GlobalAlloc is an unsafe trait; each block carries a `// SAFETY:` comment

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicIsize, Ordering};

/// Bytes a thread may count locally before it updates the shared counter: 64 KiB.
pub const BATCH: isize = 1 << 16;

/// Bytes allocated minus bytes freed, flushed by the threads.
static SHARED: AtomicIsize = AtomicIsize::new(0);

thread_local! {
    /// This thread's not yet flushed bytes. Const-initialized and without a destructor,
    /// so using it never allocates.
    static PENDING: Cell<isize> = const { Cell::new(0) };
}

/// Count `bytes` (negative: freed) for the calling thread.
fn count(bytes: isize) {
    let flushed = PENDING.try_with(|p| {
        let v = p.get() + bytes;
        if v.abs() >= BATCH {
            p.set(0);
            SHARED.fetch_add(v, Ordering::Relaxed);
        } else {
            p.set(v);
        }
    });
    if flushed.is_err() {
        // the thread's locals are gone (thread exit): count directly
        SHARED.fetch_add(bytes, Ordering::Relaxed);
    }
}

/// The counting allocator (every call forwarded to [`System`]).
pub struct Counting;

// SAFETY: every call is forwarded unchanged to `System`, which upholds the `GlobalAlloc`
// contract; the counter only records sizes and never touches the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's `layout` (non-zero size) is passed on unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller guarantees `ptr` came from this allocator (hence from `System`) with `layout`.
        unsafe { System.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller guarantees `ptr`/`layout` came from this allocator and `new_size` is valid.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// Heap bytes currently allocated through [`Counting`], to within [`BATCH`] bytes per thread.
pub fn in_use() -> usize {
    SHARED.load(Ordering::Relaxed).max(0) as usize
}
