//! The `fmi` crate's FMI 3.0 importer (its `fmi3` feature: the official FMI 3.0 headers through bindgen, the
//! modelDescription through its FMI 3.0 schema types) loads `build/FunnelMRAC-fmi3.fmu` and flies one second of
//! hover, once in Step Mode only and once with Event Mode and the clock `tick`.
//!
//! The FMU is built by `make fmu3`; `make rust-test` depends on it. A missing FMU is a failure, not a skip. As in
//! `import.rs`, `reference = external` at the origin keeps the error zero, so every call must return fmi3OK.

use std::path::PathBuf;

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::{CoSimulation, Common, Fmi3Error, Fmi3Model, Fmi3Res, GetSet};
use fmi::traits::FmiImport;
use fmi::EventFlags;

const STEP: f64 = 0.005;
/// The controller's mass estimate times gravity: the total thrust a hover needs, N.
const HOVER_THRUST: f64 = 2.025 * 9.80665;
/// `reference = external`, item 2 of `ReferenceSource` (set with fmi3SetInt64).
const REFERENCE_EXTERNAL: i64 = 2;

fn load() -> Fmi3Import {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../build/FunnelMRAC-fmi3.fmu");
    assert!(
        path.is_file(),
        "{} does not exist: run `make fmu3` first (make rust-test does it for you)",
        path.display()
    );
    fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("fmi cannot import {}: {e} ({e:?})", path.display()))
}

fn vr(import: &Fmi3Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variables
        .find_by_name(name)
        .unwrap_or_else(|| panic!("the modelDescription has no variable {name:?}"))
        .value_reference()
}

/// The value reference of an Enumeration variable, read from the modelDescription text: fmi 0.8's FMI 3.0
/// schema has no `<Enumeration>` variables (it skips them), so `vr` cannot find one.
fn enumeration_vr(import: &Fmi3Import, name: &str) -> u32 {
    let path = import.archive_path().join("modelDescription.xml");
    let xml = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        import
            .model_description()
            .model_variables
            .find_by_name(name)
            .is_none(),
        "fmi's schema now reads Enumeration variables: use `vr` for {name}"
    );
    let head = format!("<Enumeration name=\"{name}\" valueReference=\"");
    let at = xml.find(&head).unwrap_or_else(|| panic!("no Enumeration {name}")) + head.len();
    xml[at..xml[at..].find('"').expect("a quoted value") + at]
        .parse()
        .expect("a value reference")
}

fn ok(what: &str, status: Result<Fmi3Res, Fmi3Error>) {
    match status {
        Ok(Fmi3Res::OK) => {}
        other => panic!("{what} returned {other:?}, expected fmi3OK"),
    }
}

const MEASUREMENT: [(&str, f64); 13] = [
    ("pos.x", 0.0),
    ("pos.y", 0.0),
    ("pos.z", 0.0),
    ("vel.x", 0.0),
    ("vel.y", 0.0),
    ("vel.z", 0.0),
    ("quat.w", 1.0),
    ("quat.x", 0.0),
    ("quat.y", 0.0),
    ("quat.z", 0.0),
    ("omega.x", 0.0),
    ("omega.y", 0.0),
    ("omega.z", 0.0),
];

fn set_hover(import: &Fmi3Import, inst: &mut InstanceCS) {
    let (vrs, values): (Vec<u32>, Vec<f64>) = MEASUREMENT.iter().map(|&(n, v)| (vr(import, n), v)).unzip();
    ok(
        "fmi3SetFloat64 of the measurement",
        inst.set_float64(&vrs, &values),
    );
}

fn thrusts(import: &Fmi3Import, inst: &mut InstanceCS) -> Vec<f64> {
    let vrs: Vec<u32> = (1..=8)
        .map(|i| vr(import, &format!("motor.thrust[{i}]")))
        .collect();
    let mut values = vec![f64::NAN; vrs.len()];
    ok(
        "fmi3GetFloat64 of the thrusts",
        inst.get_float64(&vrs, &mut values),
    );
    values
}

fn initialized(import: &Fmi3Import, name: &str, event_mode: bool) -> InstanceCS {
    let mut inst = import
        .instantiate_cs(name, false, true, event_mode, false, &[])
        .unwrap_or_else(|e| panic!("fmi3InstantiateCoSimulation: {e}"));
    ok(
        "fmi3SetInt64(reference = external)",
        inst.set_int64(&[enumeration_vr(import, "reference")], &[REFERENCE_EXTERNAL]),
    );
    ok(
        "fmi3EnterInitializationMode",
        inst.enter_initialization_mode(None, 0.0, Some(21.5)),
    );
    set_hover(import, &mut inst);
    ok("fmi3ExitInitializationMode", inst.exit_initialization_mode());
    inst
}

fn assert_hover(thrusts: &[f64]) {
    let total: f64 = thrusts.iter().sum();
    assert!(
        (total - HOVER_THRUST).abs() < 1e-6 * HOVER_THRUST,
        "total thrust {total:.6} N in a perfect hover; m̂·g = {HOVER_THRUST:.6} N"
    );
}

#[test]
fn the_schema_reads_the_interface_and_its_capabilities() {
    let import = load();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "3.0");
    let cs = md.co_simulation.as_ref().expect("a Co-Simulation FMU");
    assert_eq!(cs.model_identifier, "FunnelMRAC");
    assert_eq!(cs.has_event_mode, Some(true), "hasEventMode");
    assert_eq!(cs.can_serialize_fmu_state, Some(true), "canSerializeFMUState");
    assert_eq!(vr(&import, "motor.thrust[1]"), 23);
    assert_eq!(vr(&import, "time"), 1_000_000);
}

#[test]
fn one_second_of_hover_in_step_mode() {
    let import = load();
    let mut inst = initialized(&import, "step-mode", false);
    assert_eq!(inst.get_version(), "3.0");
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    for k in 0..200 {
        set_hover(&import, &mut inst);
        let t = k as f64 * STEP;
        ok(
            &format!("fmi3DoStep at t = {t} s"),
            inst.do_step(t, STEP, true, &mut event, &mut terminate, &mut early, &mut last),
        );
        assert!(!event && !terminate && !early, "no event mode, no events");
        assert_eq!(last, t + STEP);
    }
    assert_hover(&thrusts(&import, &mut inst));
}

#[test]
fn one_second_of_hover_with_event_mode_reads_each_tick_in_its_event() {
    let import = load();
    let mut inst = initialized(&import, "event-mode", true);
    let tick = vr(&import, "tick");
    let mut flags = EventFlags::default();
    let (mut event, mut terminate, mut early, mut last) = (false, true, true, f64::NAN);
    for k in 0..200 {
        set_hover(&import, &mut inst);
        ok("fmi3SetClock(tick)", inst.set_clock(&[tick], &[true]));
        let in_event = thrusts(&import, &mut inst);
        ok(
            "fmi3UpdateDiscreteStates",
            inst.update_discrete_states(&mut flags),
        );
        assert!(!flags.discrete_states_need_update && !flags.terminate_simulation);
        ok("fmi3EnterStepMode", inst.enter_step_mode());
        let t = k as f64 * STEP;
        ok(
            &format!("fmi3DoStep at t = {t} s"),
            inst.do_step(t, STEP, true, &mut event, &mut terminate, &mut early, &mut last),
        );
        assert!(event, "the step to the next tick asks for event handling");
        let after = thrusts(&import, &mut inst);
        assert_eq!(in_event, after, "the step flies the tick read in the event");
        ok("fmi3EnterEventMode", inst.enter_event_mode());
    }
    assert_hover(&thrusts(&import, &mut inst));
}
