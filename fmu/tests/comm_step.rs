//! Issue 11 finding 5: a communication step longer than the loop tolerates (fmu/README.md, "the
//! communication step") is flown as before but logged once per run under logStatusWarning, naming the
//! step, the bound and what to do; fmi2Reset starts a new run.
mod common;

use common::*;
use FunnelMRAC::clock::{MAX_COMMUNICATION_STEP, MAX_TICKS_PER_STEP};

/// The log records about the communication step.
fn step_warnings(fmu: &Fmu) -> Vec<Record> {
    fmu.log()
        .into_iter()
        .filter(|r| r.message.contains("communicationStepSize"))
        .collect()
}

/// Initialises and makes `n` steps of `h` with the held mission measurements; returns their statuses.
fn fly(fmu: &mut Fmu, h: f64, n: usize) -> Vec<i32> {
    fmu.initialize(|_| {});
    (0..n)
        .map(|k| {
            assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(k)), OK);
            fmu.do_step(h)
        })
        .collect()
}

#[test]
fn a_step_beyond_the_bound_is_logged_once_per_run_and_flown() {
    assert_eq!(
        MAX_COMMUNICATION_STEP, 0.010,
        "the bound measured in fmu/README.md"
    );
    let mut fmu = Fmu::new();
    let statuses = fly(&mut fmu, 2.0 * MAX_COMMUNICATION_STEP, 5);
    assert!(
        statuses.iter().all(|s| *s == OK),
        "the status is unchanged: {statuses:?}"
    );
    let warnings = step_warnings(&fmu);
    assert_eq!(warnings.len(), 1, "once per run: {warnings:?}");
    let w = &warnings[0];
    assert_eq!(
        (w.category.as_str(), w.status),
        ("logStatusWarning", WARNING),
        "{w:?}"
    );
    for needle in ["0.02 s", "0.01 s", "at most 0.01 s"] {
        assert!(w.message.contains(needle), "{needle:?} not in {:?}", w.message);
    }
    // A new run after fmi2Reset is told again.
    assert_eq!(fmu.reset(), OK);
    fmu.clear_log();
    fly(&mut fmu, 2.0 * MAX_COMMUNICATION_STEP, 3);
    assert_eq!(step_warnings(&fmu).len(), 1, "after fmi2Reset: {:?}", fmu.log());
}

#[test]
fn steps_up_to_the_bound_are_not_logged() {
    for h in [H, MAX_COMMUNICATION_STEP] {
        let mut fmu = Fmu::new();
        let statuses = fly(&mut fmu, h, 5);
        assert!(statuses.iter().all(|s| *s == OK), "h = {h}: {statuses:?}");
        assert!(
            step_warnings(&fmu).is_empty(),
            "h = {h}: {:?}",
            step_warnings(&fmu)
        );
    }
}

/// Without a stopTime nothing else bounds a step: one of more than MAX_TICKS_PER_STEP ticks is refused at once,
/// naming the step and the bound, rather than hanging the master; nothing is flown.
#[test]
fn a_step_of_more_ticks_than_the_bound_is_refused_without_flying() {
    assert_eq!(MAX_TICKS_PER_STEP, 1_000_000);
    // The finite case first: without the bound it fails (after flying) instead of never returning.
    for h in [(MAX_TICKS_PER_STEP + 1) as f64 * H, 1e300] {
        let mut fmu = Fmu::new();
        assert_eq!(fmu.setup(0.0, None), OK);
        assert_eq!(fmu.enter(), OK);
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
        assert!(fmu.exit() <= WARNING);
        let before = fmu.outputs();
        assert_eq!(fmu.do_step(h), ERROR, "h = {h}");
        let error = fmu.last_error();
        assert!(
            error.contains(&format!("communicationStepSize {h} s")) && error.contains("at most 1000000"),
            "{error}"
        );
        assert_eq!(
            bits(&[fmu.outputs()]),
            bits(&[before]),
            "h = {h}: nothing was flown"
        );
    }
}
