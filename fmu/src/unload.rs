//! Releases the lazily built globals ([`crate::global::Global`]) when the library is unloaded.
//!
//! A master that loads the FMU per run (a campaign worker, a GUI that reloads) calls dlclose each time; a
//! plain `OnceLock` in a cdylib is never dropped, so every load leaked its variable table, GUID and Real
//! slots (issue 11 finding 2: ≈ 23 KB per dlopen/dlclose under memcheck). `make memcheck` proves the release.
use std::sync::atomic::{AtomicUsize, Ordering};

/// Instances alive in this process. The globals are released only when none is: at process exit a host may
/// leave instances alive, and other threads of it may still be calling them while the finaliser runs.
pub static LIVE_INSTANCES: AtomicUsize = AtomicUsize::new(0);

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
        crate::dialect::TOKEN.release();
    }
}

#[used]
#[link_section = ".fini_array"]
static RELEASE_AT_UNLOAD: extern "C" fn() = release_globals;
