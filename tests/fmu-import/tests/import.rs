//! The workspace's Rust importer, the `fmi` crate (the official FMI 2.0 headers through bindgen), loads
//! `build/FunnelMRAC.fmu`, flies one second of hover and checks what comes out.
//!
//! The FMU is built by `make fmu`; `make rust-test` depends on it. A missing FMU is a failure, not a skip,
//! so a green `cargo test` always means the importer really ran.
//!
//! Nothing here closes the loop (the measurement does not respond to the thrust), so the runs use
//! `reference = external` near the origin, where the reference model starts: there the error stays small
//! and every call must return fmi2OK (the FMU rightly answers fmi2Warning when the funnel constraint is
//! violated, which would hide a real regression here).

use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::schema::fmi2::{Causality, ScalarVariable, ScalarVariableElement};
use fmi::traits::{FmiImport, FmiStatus};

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

fn load() -> Fmi2Import {
    fmi::import::from_path(fmu_path())
        .unwrap_or_else(|e| panic!("fmi cannot import build/FunnelMRAC.fmu: {e} ({e:?})"))
}

/// `reference = external`: item 2 of the FMU's `ReferenceSource` enumeration. fmi 0.8's schema drops
/// Enumeration item lists, so the value is written here; the hover test's zero tracking error shows that
/// the FMU really follows the (zero) external command rather than the mission.
const REFERENCE_EXTERNAL: i32 = 2;

/// An fmi2OK status, or a panic naming the call: fmi2Warning is a failure here (see the module comment).
fn ok(what: &str, status: Result<Fmi2Res, Fmi2Error>) {
    match status {
        Ok(Fmi2Res::OK) => {}
        other => panic!("{what} returned {other:?}, expected fmi2OK"),
    }
}

/// Every log record the FMU sends through fmi's logger (a C shim formats the variadic message, then it
/// goes to the `log` crate with the instance name as target).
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

fn var<'a>(import: &'a Fmi2Import, name: &str) -> &'a ScalarVariable {
    import
        .model_description()
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("the modelDescription has no variable {name:?}: {e}"))
}

fn set_measurement(import: &Fmi2Import, inst: &mut InstanceCS, m: &Measurement) {
    let (vrs, values): (Vec<u32>, Vec<f64>) = m
        .named()
        .iter()
        .map(|&(n, v)| (var(import, n).value_reference, v))
        .unzip();
    ok("fmi2SetReal of the measurement", inst.set_real(&vrs, &values));
}

/// Instantiated as `name` (the tests run in parallel and share one logger, so each filters its records by
/// name) and initialized with `reference = external` and the command at the origin (its start value).
fn initialized(import: &Fmi2Import, name: &str) -> InstanceCS {
    let mut inst = import
        .instantiate_cs(name, false, true)
        .unwrap_or_else(|e| panic!("fmi2Instantiate: {e}"));
    let reference = var(import, "reference").value_reference;
    ok(
        "fmi2SetInteger(reference = external)",
        inst.set_integer(&[reference], &[REFERENCE_EXTERNAL]),
    );
    ok(
        "fmi2SetupExperiment",
        Common::setup_experiment(&mut inst, None, 0.0, Some(21.5)),
    );
    ok(
        "fmi2EnterInitializationMode",
        Common::enter_initialization_mode(&mut inst),
    );
    set_measurement(import, &mut inst, &Measurement::HOVER);
    ok(
        "fmi2ExitInitializationMode",
        Common::exit_initialization_mode(&mut inst),
    );
    inst
}

/// Every Real output, sorted by name, after steps `from..from + steps` with `measurement(k)` at tick k.
fn fly(
    import: &Fmi2Import,
    inst: &mut InstanceCS,
    from: usize,
    steps: usize,
    measurement: fn(usize) -> Measurement,
) -> Vec<(String, f64)> {
    let mut outputs: Vec<&ScalarVariable> = import
        .model_description()
        .get_model_variables()
        .filter(|v| v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_)))
        .collect();
    outputs.sort_by(|a, b| a.name.cmp(&b.name));
    for k in from..from + steps {
        set_measurement(import, inst, &measurement(k));
        let t = k as f64 * STEP;
        ok(&format!("fmi2DoStep at t = {t} s"), inst.do_step(t, STEP, true));
    }
    let vrs: Vec<u32> = outputs.iter().map(|v| v.value_reference).collect();
    let mut values = vec![f64::NAN; vrs.len()];
    ok("fmi2GetReal of the outputs", inst.get_real(&vrs, &mut values));
    outputs.iter().map(|v| v.name.clone()).zip(values).collect()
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
    let import = load();
    let identifier = import
        .model_description()
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.as_str());
    assert_eq!(identifier, Some("FunnelMRAC"));
    let mut inst = initialized(&import, "hover");
    assert_eq!(inst.get_types_platform(), "default");
    assert_eq!(Common::get_version(&inst), "2.0");
    let outputs = fly(&import, &mut inst, 0, 200, |_| Measurement::HOVER);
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
fn serialized_state_restores_bit_identically_through_fmi() {
    capture();
    let import = load();
    let cs = import
        .model_description()
        .co_simulation
        .as_ref()
        .expect("a Co-Simulation FMU");
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true), "canGetAndSetFMUstate");
    assert_eq!(cs.can_serialize_fmu_state, Some(true), "canSerializeFMUstate");
    let mut inst = initialized(&import, "restore");
    fly(&import, &mut inst, 0, 60, Measurement::wobble);
    let saved = inst.get_fmu_state().expect("fmi2GetFMUstate");
    let blob = inst.serialize_fmu_state(&saved).expect("fmi2SerializeFMUstate");
    let first = fly(&import, &mut inst, 60, 100, Measurement::wobble);
    assert!(
        value(&first, "error.norm") > 1e-4,
        "the wobble must move the state away from trivial"
    );

    let state = inst
        .deserialize_fmu_state(&blob)
        .expect("fmi2DeSerializeFMUstate");
    ok("fmi2SetFMUstate", inst.set_fmu_state(&state).ok());
    let again = fly(&import, &mut inst, 60, 100, Measurement::wobble);
    for ((name, a), (_, b)) in first.iter().zip(&again) {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}: {a} before, {b} after the restore"
        );
    }
    let truncated = inst.deserialize_fmu_state(&blob[..blob.len() / 2]);
    assert!(truncated.is_err(), "a truncated blob must be refused");
}

#[test]
fn a_step_at_the_wrong_time_is_an_error_with_a_log_message() {
    let capture = capture();
    let import = load();
    let mut inst = initialized(&import, "wrong-time");
    fly(&import, &mut inst, 0, 3, |_| Measurement::HOVER);
    let before = capture.0.lock().expect("log capture poisoned").len();
    let result = inst.do_step(1.0, STEP, true); // the FMU is at t = 0.015 s
    assert!(
        matches!(result, Err(Fmi2Error::Error)),
        "fmi2DoStep at a wrong communication point returned {result:?}, expected fmi2Error"
    );
    let records = capture.0.lock().expect("log capture poisoned");
    let mine: Vec<_> = records[before..]
        .iter()
        .filter(|(_, target, _)| target == "wrong-time")
        .collect();
    assert!(
        mine.iter().any(|(level, _, _)| *level == log::Level::Error),
        "fmi2DoStep returned fmi2Error without logging an error; records: {mine:?}"
    );
}
