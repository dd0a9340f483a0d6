//! Process-global data built lazily and released when the library is unloaded (the unload hook, in
//! `unload.rs`, releases each one).
use std::cell::UnsafeCell;
use std::sync::OnceLock;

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
    pub(crate) unsafe fn release(&'static self) {
        drop((*self.0.get()).take());
    }
}
