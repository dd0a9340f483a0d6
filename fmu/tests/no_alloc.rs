//! The per-tick calls (fmi2SetReal, fmi2DoStep, fmi2GetReal) do not allocate: a counting global allocator
//! watches them. One test in its own binary, so no other test allocates meanwhile.
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use FunnelMRAC::ffi;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_tick_through_the_c_api_does_not_allocate() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    // Past the one-off funnel warning (its message is formatted once per run).
    fmu.run(0, 400);
    let input_vrs: Vec<u32> = MEASUREMENT.iter().map(|n| vr(n)).collect();
    let output_vrs = real_output_vrs();
    let inputs: Vec<[f64; 13]> = (400..500).map(measurement).collect();
    let mut outputs = vec![0.0; output_vrs.len()];
    let mut t = fmu.time;
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for m in &inputs {
        assert_eq!(
            ffi::fmi2SetReal(fmu.c, input_vrs.as_ptr(), input_vrs.len(), m.as_ptr()),
            OK
        );
        assert!(ffi::fmi2DoStep(fmu.c, t, H, 1) <= WARNING);
        assert_eq!(
            ffi::fmi2GetReal(fmu.c, output_vrs.as_ptr(), output_vrs.len(), outputs.as_mut_ptr()),
            OK
        );
        t += H;
    }
    let during = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(during, 0, "{during} allocations in 100 ticks");
    fmu.time = t;
}
