//! An independent Rust importer (fmu-runner 0.4.4 over libfmi's FMI 2.0 bindings) loads
//! `build/FunnelMRAC.fmu`, flies one second of hover and checks what comes out.
//!
//! The FMU is built by `make fmu`; `make rust-test` depends on it. A missing FMU is a failure, not a skip,
//! so a green `cargo test` always means the importer really ran.
//!
//! fmu-runner treats every status but fmi2OK as an error, and the FMU rightly answers fmi2Warning when the
//! funnel constraint is violated. Nothing here closes the loop (the measurement does not respond to the
//! thrust), so the runs use `reference = external` near the origin, where the reference model starts:
//! there the error stays small and every call must return fmi2OK.

use std::collections::HashMap;
use std::io::Read;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use fmu_runner::model_description::{Causality, ScalarVariable, SignalType};
use fmu_runner::{fmi2Type, Fmu, FmuError, FmuInstance, FmuLibrary};
use libfmi::fmi2Status;

const STEP: f64 = 0.005;
/// The controller's mass estimate times gravity: the total thrust a hover needs, N.
const HOVER_THRUST: f64 = 2.025 * 9.80665;
const THRUST_MIN: f64 = 0.6275;
const THRUST_MAX: f64 = 10.625;

/// The 13 measurement inputs in one struct, so a measurement is never a bare array of magic positions.
#[derive(Clone, Copy)]
struct Measurement {
    position: [f64; 3],
    velocity: [f64; 3],
    /// Attitude body FRD → NED, (w, x, y, z).
    quaternion: [f64; 4],
    omega: [f64; 3],
}

impl Measurement {
    /// At rest and level at the origin, where x_ref starts: the error is exactly zero.
    const HOVER: Self = Self {
        position: [0.0; 3],
        velocity: [0.0; 3],
        quaternion: [1.0, 0.0, 0.0, 0.0],
        omega: [0.0; 3],
    };

    /// A deterministic centimetre-scale wobble around the hover at tick `k` (unit quaternion, small rates).
    fn wobble(k: usize) -> Self {
        let t = k as f64 * STEP;
        let half_roll = 0.5 * 0.02 * (2.0 * t).sin();
        Self {
            position: [
                0.01 * t.sin(),
                0.01 * (1.3 * t).cos() - 0.01,
                -0.005 * (0.7 * t).sin(),
            ],
            velocity: [
                0.01 * t.cos(),
                -0.013 * (1.3 * t).sin(),
                -0.0035 * (0.7 * t).cos(),
            ],
            quaternion: [half_roll.cos(), half_roll.sin(), 0.0, 0.0],
            omega: [0.04 * (2.0 * t).cos(), 0.0, 0.0],
        }
    }

    fn named(&self) -> [(&'static str, f64); 13] {
        let [px, py, pz] = self.position;
        let [vx, vy, vz] = self.velocity;
        let [qw, qx, qy, qz] = self.quaternion;
        let [wx, wy, wz] = self.omega;
        [
            ("pos.x", px),
            ("pos.y", py),
            ("pos.z", pz),
            ("vel.x", vx),
            ("vel.y", vy),
            ("vel.z", vz),
            ("quat.w", qw),
            ("quat.x", qx),
            ("quat.y", qy),
            ("quat.z", qz),
            ("omega.x", wx),
            ("omega.y", wy),
            ("omega.z", wz),
        ]
    }
}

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

/// The value of Enumeration item `item` of variable `variable`, read from the packaged modelDescription
/// (fmu-runner parses Enumeration variables but not their item lists).
fn enumeration_value(variable: &str, item: &str) -> i32 {
    let file = std::fs::File::open(fmu_path()).expect("open build/FunnelMRAC.fmu");
    let mut archive = zip::ZipArchive::new(file).expect("build/FunnelMRAC.fmu is a zip archive");
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .expect("modelDescription.xml at the archive root")
        .read_to_string(&mut xml)
        .expect("modelDescription.xml is UTF-8");
    let doc = roxmltree::Document::parse(&xml).expect("modelDescription.xml is well-formed XML");
    let declared = doc
        .descendants()
        .find(|n| n.has_tag_name("ScalarVariable") && n.attribute("name") == Some(variable))
        .and_then(|v| v.children().find(|c| c.has_tag_name("Enumeration")))
        .and_then(|e| e.attribute("declaredType"))
        .unwrap_or_else(|| panic!("{variable} is not an Enumeration with a declaredType"));
    let value = doc
        .descendants()
        .find(|n| n.has_tag_name("SimpleType") && n.attribute("name") == Some(declared))
        .and_then(|t| {
            t.descendants()
                .find(|i| i.has_tag_name("Item") && i.attribute("name") == Some(item))
        })
        .and_then(|i| i.attribute("value"))
        .unwrap_or_else(|| panic!("type {declared} has no item {item:?}"));
    value
        .parse()
        .unwrap_or_else(|e| panic!("item {item} value {value:?}: {e}"))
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

fn set_measurement(inst: &FmuInstance<&FmuLibrary>, m: &Measurement) {
    let vars = inst.lib.variables();
    let values: HashMap<&ScalarVariable, f64> = m.named().iter().map(|&(n, v)| (var(vars, n), v)).collect();
    inst.set_reals(&values).expect("fmi2SetReal of the measurement");
}

/// Instantiated and initialized with `reference = external` and the command at the origin (its start value).
fn initialized(lib: &FmuLibrary) -> FmuInstance<&FmuLibrary> {
    let inst = FmuInstance::instantiate(lib, true).expect("fmi2Instantiate returned NULL");
    let reference = var(lib.variables(), "reference");
    let external = enumeration_value("reference", "external");
    inst.set_integers(&HashMap::from([(reference, external)]))
        .expect("fmi2SetInteger(reference = external)");
    inst.setup_experiment(0.0, Some(21.5), None)
        .expect("fmi2SetupExperiment");
    inst.enter_initialization_mode()
        .expect("fmi2EnterInitializationMode");
    set_measurement(&inst, &Measurement::HOVER);
    inst.exit_initialization_mode()
        .expect("fmi2ExitInitializationMode");
    inst
}

/// Every Real output, sorted by name, after steps `from..from + steps` with `measurement(k)` at tick k.
fn fly(
    inst: &FmuInstance<&FmuLibrary>,
    from: usize,
    steps: usize,
    measurement: fn(usize) -> Measurement,
) -> Vec<(String, f64)> {
    let vars = inst.lib.variables();
    let mut outputs: Vec<&ScalarVariable> = vars
        .values()
        .filter(|v| matches!(v.causality, Causality::Output) && matches!(v.signal_type, SignalType::Real(_)))
        .collect();
    outputs.sort_by(|a, b| a.name.cmp(&b.name));
    for k in from..from + steps {
        set_measurement(inst, &measurement(k));
        let t = k as f64 * STEP;
        inst.do_step(t, STEP, true)
            .unwrap_or_else(|e| panic!("fmi2DoStep at t = {t} s: {e:?}"));
    }
    let values = inst.get_reals(&outputs).expect("fmi2GetReal of the outputs");
    outputs.iter().map(|v| (v.name.clone(), values[v])).collect()
}

fn value(outputs: &[(String, f64)], name: &str) -> f64 {
    outputs
        .iter()
        .find(|(n, _)| n == name)
        .map(|&(_, v)| v)
        .unwrap_or_else(|| panic!("no output {name}"))
}

#[test]
fn one_second_of_hover_gives_finite_outputs_and_the_weight_in_thrust() {
    capture();
    let lib = load();
    let identifier = lib
        .model_description
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.as_str());
    assert_eq!(identifier, Some("FunnelMRAC"));
    let inst = initialized(&lib);
    assert_eq!(inst.get_types_platform(), "default");
    let outputs = fly(&inst, 0, 200, |_| Measurement::HOVER);
    // 24 motor + 4 u + 6 ref + 7 user + 2 error + 6 funnel + 3 adapt: the Real outputs of issue 3.
    assert_eq!(
        outputs.len(),
        52,
        "Real outputs: {:?}",
        outputs.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    let bad: Vec<_> = outputs.iter().filter(|(_, v)| !v.is_finite()).collect();
    assert!(bad.is_empty(), "non-finite outputs after 1 s: {bad:?}");

    let thrusts: Vec<f64> = (1..=8)
        .map(|i| value(&outputs, &format!("motor.thrust[{i}]")))
        .collect();
    for (i, t) in thrusts.iter().enumerate() {
        assert!(
            (THRUST_MIN..=THRUST_MAX).contains(t),
            "motor.thrust[{}] = {t} N leaves the band",
            i + 1
        );
        let share = HOVER_THRUST / 8.0;
        assert!(
            (t - share).abs() < 1e-3 * share,
            "motor.thrust[{}] = {t} N, hover share {share:.4} N",
            i + 1
        );
    }
    let total: f64 = thrusts.iter().sum();
    assert!(
        (total - HOVER_THRUST).abs() < 1e-6 * HOVER_THRUST,
        "total thrust {total:.6} N in a perfect hover; m̂·g = {HOVER_THRUST:.6} N"
    );
    let u = value(&outputs, "u.thrust");
    let requested: f64 = (1..=8)
        .map(|i| value(&outputs, &format!("motor.requested[{i}]")))
        .sum();
    assert!(
        (requested - u).abs() < 1e-9 * u,
        "Σ motor.requested {requested} ≠ u.thrust {u}"
    );
    assert!(
        value(&outputs, "error.norm") < 1e-12,
        "x_ref left the origin in a perfect hover"
    );
}

#[test]
fn serialized_state_restores_bit_identically_through_fmu_runner() {
    capture();
    let lib = load();
    let inst = initialized(&lib);
    fly(&inst, 0, 60, Measurement::wobble);
    let getset = inst
        .get_set_state_capability()
        .expect("canGetAndSetFMUstate is false");
    let ser = inst
        .serialize_state_capability()
        .expect("canSerializeFMUstate is false");
    let saved = getset.get_state().expect("fmi2GetFMUstate");
    let blob = ser.serialize_state(&saved).expect("fmi2SerializeFMUstate");
    drop(saved);
    let first = fly(&inst, 60, 100, Measurement::wobble);
    assert!(
        value(&first, "error.norm") > 1e-4,
        "the wobble must move the state away from trivial"
    );

    let state = ser.deserialize_state(&blob).expect("fmi2DeSerializeFMUstate");
    getset.set_state(state).expect("fmi2SetFMUstate");
    let again = fly(&inst, 60, 100, Measurement::wobble);
    for ((name, a), (_, b)) in first.iter().zip(&again) {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}: {a} before, {b} after the restore"
        );
    }
    let truncated = ser.deserialize_state(&blob[..blob.len() / 2]);
    assert!(truncated.is_err(), "a truncated blob must be refused");
}

#[test]
fn a_step_at_the_wrong_time_is_an_error_with_a_log_message() {
    let capture = capture();
    let lib = load();
    let inst = initialized(&lib);
    fly(&inst, 0, 3, |_| Measurement::HOVER);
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
