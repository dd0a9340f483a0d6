//! Communication time against the controller's tick: the tolerance two times may differ by, how a
//! communication step is split into ticks, and the longest step the closed loop tolerates.
use crate::vars::DEFAULT_STEP_SIZE;

/// Relative communication-time tolerance of fmi2DoStep (libcosim rounds times to integer nanoseconds).
const TIME_RELATIVE_TOLERANCE: f64 = 1e-9;
const TIME_ABSOLUTE_TOLERANCE: f64 = 1e-12;

/// The longest forward-Euler tick the controller takes: its design rate. Longer communication steps are
/// split, because the internal dynamics are only Euler-stable for short ticks (the rate reference model
/// alone needs h < 2/K_P,ωref ≈ 0.044 s, the adaptive laws less).
pub const MAX_TICK: f64 = DEFAULT_STEP_SIZE;

/// Ticks for a communication step h: ⌈h / MAX_TICK⌉, with the time tolerance so that h = 0.005 s off by
/// rounding (libcosim's nanoseconds) stays one tick.
pub(crate) fn sub_ticks(h: f64) -> usize {
    let ratio = h / MAX_TICK;
    let ticks = (ratio * (1.0 - TIME_RELATIVE_TOLERANCE)).ceil();
    (ticks as usize).max(1)
}

/// The longest communication step the loop tolerates (fmu/README.md, "The communication step": on the exudyn
/// X8 every paper run flies to 12.5 ms, one falls at 15 ms); a longer one is flown but logged once per run.
pub const MAX_COMMUNICATION_STEP: f64 = 2.0 * MAX_TICK;

/// The most ticks one fmi2DoStep flies (5,000 s of simulated time, about 2 s of computing): a longer step is
/// refused rather than hanging the master (a step of 1e6 s is 400 s of computing, one of 1e300 s never ends).
pub const MAX_TICKS_PER_STEP: usize = 1_000_000;

pub(crate) fn times_match(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_RELATIVE_TOLERANCE * a.abs().max(b.abs()) + TIME_ABSOLUTE_TOLERANCE
}
