//! Counts heap allocations, so a node can prove its step allocates nothing. A binary opts in
//! with [`count_allocations!`](crate::count_allocations); without it the count stays 0 and
//! [`enabled`] says so.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static ENABLED: AtomicBool = AtomicBool::new(false);
static IPC_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // Per thread, so a test's count is not disturbed by its harness's other threads.
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // try_with: the allocator may run while the thread's locals are being torn down.
    let _ = THREAD_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// The system allocator plus a relaxed counter (one uncontended atomic add per allocation).
pub struct CountingAllocator;

// SAFETY: forwards every call to the system allocator unchanged.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        ENABLED.store(true, Ordering::Relaxed);
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as ours.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations so far in this process.
pub fn allocations() -> u64 {
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// Allocations so far on the calling thread.
pub fn thread_allocations() -> u64 {
    THREAD_ALLOCATIONS.with(Cell::get)
}

/// Runs an iceoryx2 call and counts its allocations apart from the task's own. Public for a
/// node that calls iceoryx2 itself rather than through the runtime's ports (the recorder).
pub fn in_ipc<R>(call: impl FnOnce() -> R) -> R {
    let before = thread_allocations();
    let result = call();
    IPC_ALLOCATIONS.fetch_add(thread_allocations() - before, Ordering::Relaxed);
    result
}

/// Allocations so far that happened inside iceoryx2 calls: publishing, receiving, and
/// connecting to a process that joined the run.
pub fn ipc_allocations() -> u64 {
    IPC_ALLOCATIONS.load(Ordering::Relaxed)
}

/// A node loop's allocations: its thread's own (the task, the runtime, the libraries they
/// call) and those inside iceoryx2 calls. One thread per node makes every iceoryx2 call, so
/// the process-wide iceoryx2 count is that thread's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopAllocations {
    pub own: u64,
    pub ipc: u64,
}

impl LoopAllocations {
    /// The counts so far, read on the loop's thread.
    pub fn now() -> Self {
        let ipc = ipc_allocations();
        Self {
            own: thread_allocations().saturating_sub(ipc),
            ipc,
        }
    }

    /// What was allocated between `start` and now.
    pub fn since(start: Self) -> Self {
        let now = Self::now();
        Self {
            own: now.own - start.own,
            ipc: now.ipc - start.ipc,
        }
    }
}

/// Whether the counting allocator is installed (it has seen at least one allocation).
pub fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// Installs [`CountingAllocator`] as the binary's global allocator.
#[macro_export]
macro_rules! count_allocations {
    () => {
        #[global_allocator]
        static KENNEL_ALLOCATOR: $crate::alloc_count::CountingAllocator =
            $crate::alloc_count::CountingAllocator;
    };
}
