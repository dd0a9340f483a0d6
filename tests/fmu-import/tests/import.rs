//! An independent Rust importer (fmu-runner 0.4.4 over libfmi's FMI 2.0 bindings) loads
//! `build/FunnelMRAC.fmu`, flies one second of hover and checks what comes out.
//!
//! The FMU is built by `make fmu`; `make rust-test` depends on it. A missing FMU is a failure, not a skip,
//! so a green `cargo test` always means the importer really ran.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use fmu_runner::model_description::ScalarVariable;
use fmu_runner::{fmi2Type, Fmu, FmuError, FmuInstance, FmuLibrary};
use libfmi::fmi2Status;

const STEP: f64 = 0.005;
/// The controller's mass estimate times gravity: the total thrust a hover needs, N.
const HOVER_THRUST: f64 = 2.025 * 9.80665;
const THRUST_MIN: f64 = 0.6275;
const THRUST_MAX: f64 = 10.625;

/// The start measurement: tracking marker at NED (0.0293, 0, −0.04925) m, at rest, level.
const HOVER: [(&str, f64); 13] = [
    ("pos.x", 0.0293),
    ("pos.y", 0.0),
    ("pos.z", -0.04925),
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

fn fmu_path() -> PathBuf {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../build/FunnelMRAC.fmu");
    assert!(
        path.is_file(),
        "{} does not exist: run `make fmu` first (make rust-test does it for you)",
        path.display()
    );
    path
}

fn load() -> FmuLibrary {
    Fmu::unpack(fmu_path())
        .unwrap_or_else(|e| panic!("fmu-runner cannot unpack build/FunnelMRAC.fmu: {e} ({e:?})"))
        .load(fmi2Type::fmi2CoSimulation)
        .unwrap_or_else(|e| panic!("fmu-runner cannot load binaries/linux64/FunnelMRAC.so: {e} ({e:?})"))
}

/// Every log record the FMU sends through libfmi's logger (which forwards to the `log` crate).
#[derive(Default)]
struct Capture(Mutex<Vec<(log::Level, String, String)>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        let entry = (
            record.level(),
            record.target().to_owned(),
            record.args().to_string(),
        );
        self.0.lock().expect("log capture poisoned").push(entry);
    }
    fn flush(&self) {}
}

fn capture() -> &'static Capture {
    static CAPTURE: OnceLock<&'static Capture> = OnceLock::new();
    CAPTURE.get_or_init(|| {
        let capture: &'static Capture = Box::leak(Box::default());
        log::set_logger(capture).expect("a logger was installed before the capture");
        log::set_max_level(log::LevelFilter::Trace);
        capture
    })
}

fn var<'a>(vars: &'a HashMap<String, ScalarVariable>, name: &str) -> &'a ScalarVariable {
    vars.get(name)
        .unwrap_or_else(|| panic!("the modelDescription has no variable {name:?}"))
}

fn set_hover(inst: &FmuInstance<&FmuLibrary>, vars: &HashMap<String, ScalarVariable>) {
    let values: HashMap<&ScalarVariable, f64> = HOVER.iter().map(|&(n, v)| (var(vars, n), v)).collect();
    inst.set_reals(&values)
        .expect("fmi2SetReal of the hover measurement");
}

fn initialized(lib: &FmuLibrary) -> FmuInstance<&FmuLibrary> {
    let inst = FmuInstance::instantiate(lib, true).expect("fmi2Instantiate returned NULL");
    inst.setup_experiment(0.0, Some(21.5), None)
        .expect("fmi2SetupExperiment");
    inst.enter_initialization_mode()
        .expect("fmi2EnterInitializationMode");
    set_hover(&inst, lib.variables());
    inst.exit_initialization_mode()
        .expect("fmi2ExitInitializationMode");
    inst
}

/// Every Real output, sorted by name, after `steps` hover steps starting at tick `from`.
fn fly(inst: &FmuInstance<&FmuLibrary>, from: usize, steps: usize) -> Vec<(String, f64)> {
    let vars = inst.lib.variables();
    let mut outputs: Vec<&ScalarVariable> = vars
        .values()
        .filter(|v| {
            matches!(v.causality, fmu_runner::model_description::Causality::Output)
                && matches!(v.signal_type, fmu_runner::model_description::SignalType::Real(_))
        })
        .collect();
    outputs.sort_by(|a, b| a.name.cmp(&b.name));
    for k in from..from + steps {
        set_hover(inst, vars);
        inst.do_step(k as f64 * STEP, STEP, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep at t = {} s: {e:?}", k as f64 * STEP));
    }
    let values = inst.get_reals(&outputs).expect("fmi2GetReal of the outputs");
    outputs.iter().map(|v| (v.name.clone(), values[v])).collect()
}

#[test]
fn one_second_of_hover_gives_finite_outputs_and_about_the_weight_in_thrust() {
    capture();
    let lib = load();
    assert_eq!(
        lib.model_description
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.as_str()),
        Some("FunnelMRAC")
    );
    let inst = initialized(&lib);
    assert_eq!(inst.get_types_platform(), "default");
    let outputs = fly(&inst, 0, 200);
    assert!(outputs.len() >= 60, "only {} Real outputs", outputs.len());
    let bad: Vec<_> = outputs.iter().filter(|(_, v)| !v.is_finite()).collect();
    assert!(bad.is_empty(), "non-finite outputs after 1 s: {bad:?}");

    let value = |name: &str| {
        outputs
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, v)| v)
            .expect(name)
    };
    let thrusts: Vec<f64> = (1..=8).map(|i| value(&format!("motor.thrust[{i}]"))).collect();
    for (i, t) in thrusts.iter().enumerate() {
        assert!(
            (THRUST_MIN..=THRUST_MAX).contains(t),
            "motor.thrust[{}] = {t} N leaves the band",
            i + 1
        );
    }
    let total: f64 = thrusts.iter().sum();
    assert!(
        (0.7 * HOVER_THRUST..1.3 * HOVER_THRUST).contains(&total),
        "total thrust {total:.3} N after 1 s near the start point; hover needs {HOVER_THRUST:.3} N"
    );
    let requested: f64 = (1..=8).map(|i| value(&format!("motor.requested[{i}]"))).sum();
    let u = value("u.thrust");
    assert!(
        (requested - u).abs() < 1e-9 * u.abs().max(1.0),
        "Σ motor.requested {requested} ≠ u.thrust {u}"
    );
}

#[test]
fn serialized_state_restores_bit_identically_through_fmu_runner() {
    capture();
    let lib = load();
    let inst = initialized(&lib);
    fly(&inst, 0, 60);
    let getset = inst
        .get_set_state_capability()
        .expect("canGetAndSetFMUstate is false");
    let ser = inst
        .serialize_state_capability()
        .expect("canSerializeFMUstate is false");
    let blob = ser
        .serialize_state(&getset.get_state().expect("fmi2GetFMUstate"))
        .expect("fmi2SerializeFMUstate");
    let first = fly(&inst, 60, 100);
    let state = ser.deserialize_state(&blob).expect("fmi2DeSerializeFMUstate");
    getset.set_state(state).expect("fmi2SetFMUstate");
    let again = fly(&inst, 60, 100);
    for ((name, a), (_, b)) in first.iter().zip(&again) {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}: {a} before, {b} after the restore"
        );
    }
    assert!(
        ser.deserialize_state(&blob[..blob.len() / 2]).is_err(),
        "a truncated blob must be refused"
    );
}

#[test]
fn a_step_at_the_wrong_time_is_an_error_with_a_log_message() {
    let capture = capture();
    let lib = load();
    let inst = initialized(&lib);
    fly(&inst, 0, 3);
    let before = capture.0.lock().expect("log capture poisoned").len();
    let result = inst.do_step(1.0, STEP, true); // the FMU is at t = 0.015 s
    assert!(
        matches!(result, Err(FmuError::BadFunctionCall(fmi2Status::fmi2Error))),
        "fmi2DoStep at a wrong communication point returned {result:?}, expected fmi2Error"
    );
    let records = capture.0.lock().expect("log capture poisoned");
    assert!(
        records[before..]
            .iter()
            .any(|(level, _, _)| *level == log::Level::Error),
        "fmi2DoStep returned fmi2Error without logging an error; records: {:?}",
        &records[before..]
    );
}
