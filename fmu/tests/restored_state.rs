//! Issue 11 finding 6, the controller's own invariants: a state whose checksum is valid but whose content
//! breaks what the controller relies on (η within its bounds, adaptive gains inside their projection sets,
//! finite values, a consistent time) is refused by fmi2SetFMUstate with fmi2Error naming the quantity and
//! the rule. (The experiment of 150 forged blobs is in fuzz.rs, release only.)
mod common;

use common::*;
use FunnelMRAC::ffi;
use FunnelMRAC::model::{ModelData, Snapshot};
use FunnelMRAC::snapshot::{decode, encode};

/// A funnel instance 40 ticks into the mission with a stop time, its state decoded, and the outputs of
/// the 5 ticks that follow the save.
fn saved() -> (Fmu, ffi::Fmi2FmuState, Snapshot, f64, Vec<Vec<u64>>) {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(0.0, Some(10.0)), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
    assert_eq!(fmu.exit(), OK);
    fmu.run(0, 40);
    let state = fmu.get_state();
    let snapshot = decode(&fmu.serialize(state)).expect("a state of this FMU decodes");
    let t = fmu.time;
    let expected = bits(&fmu.run(40, 5));
    (fmu, state, snapshot, t, expected)
}

type Forge = fn(&mut ModelData);

/// Each forgery is refused naming `quantity` and `rule`; the good state restores afterwards and continues
/// bit-identically.
fn assert_each_refused(forgeries: &[(&str, Forge, &str, &str)]) {
    let (mut fmu, state, good, t, expected) = saved();
    for (label, forge, quantity, rule) in forgeries {
        let mut forged = good.clone();
        forge(&mut forged);
        fmu.clear_log();
        let (status, st) = fmu.deserialize(&encode(&forged));
        assert_eq!(status, OK, "{label}: the checksum is valid, the blob decodes");
        assert_eq!(ffi::fmi2SetFMUstate(fmu.c, st), ERROR, "{label} was restored");
        fmu.free_state(st);
        let errors = fmu.messages(ERROR);
        assert!(
            errors.iter().any(|m| m.contains(quantity) && m.contains(rule)),
            "{label}: no error naming {quantity:?} with {rule:?}: {errors:?}"
        );
        assert_eq!(
            ffi::fmi2SetFMUstate(fmu.c, state),
            OK,
            "{label}: the good state restores"
        );
        fmu.time = t;
        assert_eq!(
            bits(&fmu.run(40, 5)),
            expected,
            "{label}: continues bit-identically"
        );
    }
    fmu.free_state(state);
}

#[test]
fn controller_invariants_are_checked_on_restore() {
    assert_each_refused(&[
        (
            "η above √(η_max − δ3)",
            |d| d.controller_state.as_mut().unwrap().eta = Some(0.6),
            "`eta`",
            "must lie in [√delta1, √(eta_max − delta3)]",
        ),
        (
            "η = 1e200",
            |d| d.controller_state.as_mut().unwrap().eta = Some(1e200),
            "`eta`",
            "must lie in",
        ),
        (
            "η below √δ1",
            |d| d.controller_state.as_mut().unwrap().eta = Some(0.1),
            "`eta`",
            "must lie in",
        ),
        (
            "η missing for the funnel",
            |d| d.controller_state.as_mut().unwrap().eta = None,
            "`eta`",
            "is missing",
        ),
        (
            "K̂x outside its projection set",
            |d| d.controller_state.as_mut().unwrap().outer.gains.kx[(0, 0)] = 1e6,
            "`outer.gains.kx`",
            "projection set",
        ),
        (
            "Θ̂ of the inner loop outside its projection set",
            |d| d.controller_state.as_mut().unwrap().inner.gains.theta[(5, 2)] = -1e6,
            "`inner.gains.theta`",
            "projection set",
        ),
        (
            "a NaN gain",
            |d| d.controller_state.as_mut().unwrap().outer.gains.kr[(1, 1)] = f64::NAN,
            "`outer.gains.kr`",
            "must be finite",
        ),
        (
            "x_ref infinite",
            |d| d.controller_state.as_mut().unwrap().outer.x_ref[2] = f64::INFINITY,
            "`outer.x_ref`",
            "must be finite",
        ),
        (
            "a NaN differentiator state",
            |d| d.controller_state.as_mut().unwrap().roll_ref_differentiator.x1 = f64::NAN,
            "`roll_ref_differentiator.x1`",
            "must be finite",
        ),
        (
            "a negative controller time",
            |d| d.controller_state.as_mut().unwrap().time = -1.0,
            "controller time -1 s",
            "must equal the communication time minus startTime",
        ),
        (
            "the controller time disagrees with the communication time",
            |d| d.controller_state.as_mut().unwrap().time += 1.0,
            "controller time",
            "must equal the communication time minus startTime",
        ),
        (
            // 5e-6 of the time, beyond the 1e-6 relative drift the tick sums are allowed.
            "the controller time off by 1e-6 s at t = 0.2 s",
            |d| d.controller_state.as_mut().unwrap().time += 1e-6,
            "controller time",
            "must equal the communication time minus startTime",
        ),
        (
            "a communication time before startTime",
            |d| d.time = d.start_time - 1.0,
            "time -1 s",
            "is before its startTime 0 s",
        ),
        (
            "a communication time beyond stopTime",
            |d| d.time = d.stop_time.unwrap() + 1.0,
            "time 11 s",
            "is beyond its stopTime 10 s",
        ),
    ]);
}

/// The controller sums its ticks while the instance adopts the master's clock: a drift far below 1e-6 of the
/// time, as rounding makes it, restores.
#[test]
fn a_controller_time_within_rounding_of_the_communication_time_restores() {
    let (fmu, state, mut snapshot, _, _) = saved();
    snapshot.controller_state.as_mut().unwrap().time += 1e-12;
    let (status, st) = fmu.deserialize(&encode(&snapshot));
    assert_eq!(status, OK);
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, st), OK, "{}", fmu.last_error());
    fmu.free_state(st);
    fmu.free_state(state);
}
