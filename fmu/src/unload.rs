//! Process-global data built lazily and released when the library is unloaded.
//!
//! A master that loads the FMU per run (a campaign worker, a GUI that reloads) calls dlclose each time; a
//! plain `OnceLock` in a cdylib is never dropped, so every load leaked its variable table, GUID and Real
//! slots (issue 11 finding 2: ≈ 23 KB per dlopen/dlclose under memcheck). `make memcheck` proves the release.
use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Instances alive in this process. The globals are released only when none is: at process exit a host may
/// leave instances alive, and other threads of it may still be calling them while the finaliser runs.
pub static LIVE_INSTANCES: AtomicUsize = AtomicUsize::new(0);

/// A `OnceLock` that the library's unload hook empties.
pub(crate) struct Global<T>(UnsafeCell<OnceLock<T>>);

// SAFETY: every access but `release` goes through the `OnceLock`, which is Sync for Send + Sync data;
// `release` runs only at unload (see there).
unsafe impl<T: Send + Sync> Sync for Global<T> {}

impl<T> Global<T> {
    pub const fn new() -> Self {
        Self(UnsafeCell::new(OnceLock::new()))
    }

    pub fn get_or_init(&'static self, init: impl FnOnce() -> T) -> &'static T {
        // SAFETY: a shared reference, used as a OnceLock; only `release` takes a mutable one.
        unsafe { &*self.0.get() }.get_or_init(init)
    }

    /// # Safety
    /// No FMI call may be running or follow, and no reference from `get_or_init` may be used afterwards:
    /// true at dlclose (FMI 2.0 §2.1.5: instances are freed before the library is unloaded) and at process
    /// exit, the two times the ELF finaliser runs.
    unsafe fn release(&'static self) {
        drop((*self.0.get()).take());
    }
}

/// Runs at dlclose (and at exit), after the master's last call.
extern "C" fn release_globals() {
    if LIVE_INSTANCES.load(Ordering::SeqCst) != 0 {
        return; // a leak at exit is harmless; freeing under a live instance is not
    }
    // SAFETY: see `Global::release`.
    unsafe {
        crate::flat::SLOTS.release();
        crate::table::TABLE.release();
        crate::vars::GUID.release();
    }
}

#[used]
#[link_section = ".fini_array"]
static RELEASE_AT_UNLOAD: extern "C" fn() = release_globals;
