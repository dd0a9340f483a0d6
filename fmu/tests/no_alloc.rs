//! The per-tick calls (fmi2SetReal, fmi2DoStep, fmi2GetReal) do not allocate, counted with the same
//! `allocation-counter` the core's tests use, without and with latency compensation (its command history is a
//! fixed-capacity array in the controller state). One test in its own binary, so no other test allocates
//! meanwhile.
mod common;

use common::*;
use FunnelMRAC::ffi;

#[test]
fn a_tick_through_the_c_api_does_not_allocate() {
    for latency in [0.0, 0.0075] {
        let mut fmu = Fmu::new();
        fmu.initialize(|f| assert_eq!(f.set_real("latency", latency), OK));
        // Past the one-off funnel warning (its message is formatted once per run).
        fmu.run(0, 400);
        let input_vrs: Vec<u32> = MEASUREMENT.iter().map(|n| vr(n)).collect();
        let output_vrs = real_output_vrs();
        let inputs: Vec<[f64; 13]> = (400..500).map(measurement).collect();
        let mut outputs = vec![0.0; output_vrs.len()];
        let mut t = fmu.time;
        let counted = allocation_counter::measure(|| {
            for m in &inputs {
                assert_eq!(
                    ffi::fmi2SetReal(fmu.c, input_vrs.as_ptr(), input_vrs.len(), m.as_ptr()),
                    OK
                );
                assert!(ffi::fmi2DoStep(fmu.c, t, H, 1) <= WARNING);
                let n = output_vrs.len();
                assert_eq!(
                    ffi::fmi2GetReal(fmu.c, output_vrs.as_ptr(), n, outputs.as_mut_ptr()),
                    OK
                );
                t += H;
            }
        });
        assert_eq!(
            counted.count_total, 0,
            "latency {latency}: {} allocations in 100 ticks",
            counted.count_total
        );
        fmu.time = t;
    }
}
