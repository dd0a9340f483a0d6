//! The exported functions' life cycle, state machine, argument checks, values and logging.
mod common;

use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr::{null, null_mut};

use common::*;
use FunnelMRAC::ffi::{self, CallbackFunctions};
use FunnelMRAC::machine::{Func, MachineState};
use FunnelMRAC::vars;

#[test]
fn a_full_run_then_reset_gives_a_second_identical_run() {
    let mut fmu = Fmu::new();
    // SAFETY: static C strings.
    unsafe {
        assert_eq!(
            CStr::from_ptr(ffi::fmi2GetTypesPlatform()).to_str(),
            Ok("default")
        );
        assert_eq!(CStr::from_ptr(ffi::fmi2GetVersion()).to_str(), Ok("2.0"));
    }
    assert_eq!(fmu.state(), MachineState::Instantiated);
    fmu.initialize(|_| {});
    assert_eq!(fmu.state(), MachineState::StepComplete);
    let before = fmu.outputs();
    let first = fmu.run(0, 100);
    assert_eq!(
        bits(&[before]),
        bits(&first[..1]),
        "the outputs after exitInitializationMode are the first tick evaluated in place"
    );
    assert_eq!(ffi::fmi2Terminate(fmu.c), OK);
    assert_eq!(fmu.state(), MachineState::Terminated);
    assert!(fmu.outputs().iter().all(|x| x.is_finite()));

    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.state(), MachineState::Instantiated);
    fmu.initialize(|_| {});
    let second = fmu.run(0, 100);
    assert_eq!(
        bits(&first),
        bits(&second),
        "a run after fmi2Reset repeats the first"
    );
}

#[test]
fn illegal_calls_fail_with_a_logged_message_and_reset_recovers() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.do_step(H), ERROR, "doStep before initialization");
    assert!(
        fmu.last_error().contains("fmi2DoStep: illegal call sequence"),
        "{:?}",
        fmu.log()
    );
    assert_eq!(fmu.state(), MachineState::Error);
    assert_eq!(
        fmu.enter(),
        ERROR,
        "only Get, FMU state, Reset and Free are legal after an error"
    );
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(fmu.exit(), ERROR, "exitInitializationMode twice");
    assert!(fmu
        .last_error()
        .contains("fmi2ExitInitializationMode: illegal call sequence"));

    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(
        fmu.set_real("funnel.delta1", 0.2),
        ERROR,
        "a fixed parameter after initialization"
    );
    assert!(
        fmu.last_error().contains("`funnel.delta1`")
            && fmu.last_error().contains("before fmi2ExitInitializationMode"),
        "{}",
        fmu.last_error()
    );
    assert_eq!(fmu.reset(), OK);
    assert_eq!(
        fmu.set_real("pos.x", 1.0),
        OK,
        "fmpy sets input start values in instantiated"
    );
    assert_eq!(fmu.get_real_in_init("pos.x"), 1.0);
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(
        fmu.set_real("motor.thrust[1]", 1.0),
        ERROR,
        "outputs are never settable"
    );
    assert!(fmu.last_error().contains("is an output"));
    assert_eq!(fmu.reset(), OK);
    assert_eq!(ffi::fmi2CancelStep(fmu.c), ERROR);
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    fmu.run(0, 5);
    // Every error was logged under logStatusError with the "%s" format.
    let errors: Vec<_> = fmu.log().into_iter().filter(|r| r.status == ERROR).collect();
    assert!(errors.len() >= 6);
    assert!(errors
        .iter()
        .all(|r| r.category == "logStatusError" && r.format == "%s"));
}

#[test]
fn unknown_and_mistyped_value_references_are_errors() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    let (status, _) = fmu.get_reals(&[9999]);
    assert_eq!(status, ERROR);
    assert!(fmu.last_error().contains("unknown value reference 9999"));
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    let vr = vr("controller");
    let mut x = 0.0;
    assert_eq!(ffi::fmi2GetReal(fmu.c, &vr, 1, &mut x), ERROR);
    assert!(
        fmu.last_error().contains("`controller`, a Integer variable"),
        "{}",
        fmu.last_error()
    );
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    let mut b = 0;
    assert_eq!(
        ffi::fmi2GetBoolean(fmu.c, null(), 0, &mut b),
        OK,
        "an empty list is fine"
    );
    let vr0 = 0u32;
    assert_eq!(
        ffi::fmi2GetBoolean(fmu.c, &vr0, 1, &mut b),
        ERROR,
        "there are no Booleans"
    );
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(
        ffi::fmi2GetReal(fmu.c, null(), 3, null_mut()),
        ERROR,
        "NULL arrays with nvr > 0"
    );
    assert!(fmu.last_error().contains("NULL"));
}

#[test]
fn every_function_rejects_a_null_instance() {
    let c = null_mut();
    let mut x = 0.0;
    let mut i = 0;
    let mut s: *const c_char = null();
    let mut st = null_mut();
    let mut size = 0usize;
    let statuses = [
        ffi::fmi2SetDebugLogging(c, 1, 0, null()),
        ffi::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
        ffi::fmi2EnterInitializationMode(c),
        ffi::fmi2ExitInitializationMode(c),
        ffi::fmi2Terminate(c),
        ffi::fmi2Reset(c),
        ffi::fmi2GetReal(c, null(), 0, &mut x),
        ffi::fmi2GetInteger(c, null(), 0, &mut i),
        ffi::fmi2GetBoolean(c, null(), 0, &mut i),
        ffi::fmi2GetString(c, null(), 0, &mut s),
        ffi::fmi2SetReal(c, null(), 0, null()),
        ffi::fmi2SetInteger(c, null(), 0, null()),
        ffi::fmi2SetBoolean(c, null(), 0, null()),
        ffi::fmi2SetString(c, null(), 0, null()),
        ffi::fmi2GetFMUstate(c, &mut st),
        ffi::fmi2SetFMUstate(c, st),
        ffi::fmi2FreeFMUstate(c, &mut st),
        ffi::fmi2SerializedFMUstateSize(c, st, &mut size),
        ffi::fmi2SerializeFMUstate(c, st, null_mut(), 0),
        ffi::fmi2DeSerializeFMUstate(c, null(), 0, &mut st),
        ffi::fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()),
        ffi::fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
        ffi::fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
        ffi::fmi2DoStep(c, 0.0, H, 0),
        ffi::fmi2CancelStep(c),
        ffi::fmi2GetStatus(c, 0, &mut i),
        ffi::fmi2GetRealStatus(c, 2, &mut x),
        ffi::fmi2GetIntegerStatus(c, 0, &mut i),
        ffi::fmi2GetBooleanStatus(c, 3, &mut i),
        ffi::fmi2GetStringStatus(c, 1, &mut s),
    ];
    assert!(statuses.iter().all(|s| *s == ERROR), "{statuses:?}");
    ffi::fmi2FreeInstance(c); // must not crash
}

#[test]
fn instantiate_refuses_a_wrong_guid_and_model_exchange() {
    let log = Fmu::instantiate("{00000000-0000-0000-0000-000000000000}", false)
        .err()
        .expect("a wrong GUID gives NULL");
    assert!(
        log.iter()
            .any(|r| r.status == ERROR && r.message.contains("wrong GUID")),
        "{log:?}"
    );
    let log = Fmu::instantiate_with(vars::guid(), 0, true)
        .err()
        .expect("Model Exchange gives NULL");
    assert!(log.iter().any(|r| r.message.contains("Co-Simulation")), "{log:?}");
    // No callbacks at all, and no resource location: still usable, with the built-in defaults.
    let name = CString::new("quiet").unwrap();
    let guid = CString::new(vars::guid()).unwrap();
    let c = ffi::fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0);
    assert!(!c.is_null());
    assert_eq!(ffi::fmi2EnterInitializationMode(c), OK);
    assert!(ffi::fmi2ExitInitializationMode(c) <= WARNING);
    assert!(ffi::fmi2DoStep(c, 0.0, H, 0) <= WARNING);
    ffi::fmi2FreeInstance(c);
    let empty = CString::new("").unwrap();
    let callbacks = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    let c = ffi::fmi2Instantiate(empty.as_ptr(), 1, guid.as_ptr(), null(), &callbacks, 0, 0);
    assert!(c.is_null(), "an empty instance name is refused");
}

#[test]
fn non_finite_inputs_are_rejected_by_name_and_not_stored() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut fmu = Fmu::new();
        fmu.initialize(|_| {});
        fmu.run(0, 3);
        let before = fmu.get_real("vel.y");
        assert_eq!(fmu.set_reals(&["pos.x", "vel.y"], &[0.5, bad]), ERROR);
        let msg = fmu.last_error();
        assert!(
            msg.contains("`vel.y`") && msg.contains("nothing was stored"),
            "{msg}"
        );
        // The whole call was refused: pos.x kept its value too (readable in the error state).
        assert_eq!(fmu.get_real("vel.y").to_bits(), before.to_bits());
        assert_eq!(fmu.get_real("pos.x").to_bits(), measurement(2)[0].to_bits());
    }
}

#[test]
fn do_step_checks_the_step_size_and_the_communication_point() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    for h in [0.0, -H, f64::NAN] {
        assert_eq!(fmu.do_step(h), ERROR);
        assert!(
            fmu.last_error().contains("communicationStepSize"),
            "{}",
            fmu.last_error()
        );
        assert_eq!(fmu.reset(), OK);
        fmu.initialize(|_| {});
    }
    assert_eq!(ffi::fmi2DoStep(fmu.c, 0.1, H, 0), ERROR, "a gap in time");
    assert!(fmu.last_error().contains("does not match"));
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    // libcosim-style rounding: the communication point is off by far less than the tolerance.
    let mut t = 0.0;
    for k in 0..50 {
        let h = if k % 2 == 0 {
            0.004999999999999999
        } else {
            0.0050000000000001
        };
        assert_eq!(
            ffi::fmi2DoStep(fmu.c, t * (1.0 + 1e-12), h, 0),
            OK,
            "{}",
            fmu.last_error()
        );
        t += h;
    }
    let mut last = 0.0;
    assert_eq!(ffi::fmi2GetRealStatus(fmu.c, 2, &mut last), OK);
    assert!((last - t).abs() < 1e-9);
    // 1e-9 s off at t = 0.25 s is 4e-9 relative, beyond the 1e-9 tolerance.
    assert_eq!(ffi::fmi2DoStep(fmu.c, last + 1e-9, H, 0), ERROR);
    assert!(
        fmu.last_error().contains("does not match"),
        "{}",
        fmu.last_error()
    );
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    let mut terminated = 7;
    assert_eq!(ffi::fmi2GetBooleanStatus(fmu.c, 3, &mut terminated), OK);
    assert_eq!(terminated, 0);
    let mut status = 0;
    assert_eq!(
        ffi::fmi2GetStatus(fmu.c, 0, &mut status),
        DISCARD,
        "no asynchronous steps"
    );
    let why = fmu.log().pop().unwrap();
    assert_eq!(
        (why.status, why.category.as_str()),
        (DISCARD, "logStatusWarning"),
        "{why:?}"
    );
    assert_eq!(
        fmu.state(),
        MachineState::StepComplete,
        "Discard does not change the state"
    );
}

#[test]
fn setup_experiment_and_do_step_refuse_times_that_cannot_be_flown() {
    for (start, stop, needle) in [
        (f64::NAN, None, "startTime must be finite"),
        (1.0, Some(0.5), "stopTime must be finite and >= startTime"),
        (
            0.0,
            Some(f64::INFINITY),
            "stopTime must be finite and >= startTime",
        ),
    ] {
        let mut fmu = Fmu::new();
        assert_eq!(fmu.setup(start, stop), ERROR, "{start} .. {stop:?}");
        assert!(fmu.last_error().contains(needle), "{}", fmu.last_error());
    }
    // A step whose end overflows is refused before anything is flown.
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(1e308, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert!(fmu.exit() <= WARNING);
    assert_eq!(fmu.do_step(1e308), ERROR);
    assert!(
        fmu.last_error().contains("would end at a non-finite time"),
        "{}",
        fmu.last_error()
    );
}

#[test]
fn do_step_refuses_to_pass_the_stop_time() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(0.0, Some(0.01)), OK);
    assert_eq!(fmu.enter(), OK);
    assert!(fmu.exit() <= WARNING);
    assert_eq!(fmu.do_step(H), OK);
    assert_eq!(fmu.do_step(H), OK);
    assert_eq!(fmu.do_step(H), ERROR);
    assert!(fmu.last_error().contains("stopTime"));
    // A step that ends beyond stopTime by rounding only (libcosim's nanoseconds) is flown.
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(0.0, Some(0.01)), OK);
    assert_eq!(fmu.enter(), OK);
    assert!(fmu.exit() <= WARNING);
    assert_eq!(fmu.do_step(H), OK);
    assert_eq!(fmu.do_step(H * (1.0 + 1e-12)), OK, "{}", fmu.last_error());
}

/// A parameter set after the outputs were computed in initialization mode rebuilds the controller: the
/// outputs follow it.
#[test]
fn a_parameter_set_after_outputs_were_read_in_initialization_mode_takes_effect() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
    let light = fmu.get_real("u.thrust");
    assert_eq!(fmu.set_real("vehicle.mass", 1.5 * start_real("vehicle.mass")), OK);
    let heavy = fmu.get_real("u.thrust");
    assert!(
        heavy > 1.2 * light,
        "u.thrust {light} N, then {heavy} N with 1.5 times the mass"
    );
}

/// With reference = external a mission file is not read: set, it is ignored with a warning; left empty, the
/// initialization is clean.
#[test]
fn a_mission_file_with_the_external_reference_is_ignored_with_a_warning() {
    for (mission_file, expected) in [("", OK), ("missions/lemniscate.json", WARNING)] {
        let mut fmu = Fmu::new();
        assert_eq!(fmu.set_integer("reference", 2), OK);
        assert_eq!(fmu.set_string("mission_file", mission_file), OK);
        assert_eq!(fmu.setup(0.0, None), OK);
        assert_eq!(fmu.enter(), OK);
        assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
        assert_eq!(fmu.exit(), expected, "mission_file = {mission_file:?}");
        let warned = fmu
            .messages(WARNING)
            .iter()
            .any(|m| m.contains("mission_file") && m.contains("ignored"));
        assert_eq!(warned, expected == WARNING, "{:?}", fmu.log());
    }
}

#[test]
fn invalid_parameters_fail_exit_initialization_naming_the_parameter_and_rule() {
    let cases: [(&str, f64, &str); 4] = [
        ("funnel.delta3", 0.05, "must be > funnel.delta2"),
        ("funnel.eta_max", -1.0, "must be > 0"),
        ("funnel.diameter0", 0.9, "must lie in [delta3"),
        ("vehicle.mass", 0.0, "must be > 0"),
    ];
    for (name, value, rule) in cases {
        let mut fmu = Fmu::new();
        assert_eq!(
            fmu.set_real(name, value),
            OK,
            "parameters are settable in instantiated"
        );
        assert_eq!(fmu.setup(0.0, None), OK);
        assert_eq!(fmu.enter(), OK);
        // Reading a parameter needs no configuration: the invalid value reads back as set until the exit.
        assert_eq!(
            fmu.get_real(name).to_bits(),
            value.to_bits(),
            "{name} in initialization mode"
        );
        assert_eq!(fmu.exit(), ERROR, "{name} = {value}");
        let msg = fmu.last_error();
        assert!(
            msg.contains(&format!("parameter {name} = {value}")) && msg.contains(rule),
            "{name}: {msg}"
        );
        assert_eq!(fmu.state(), MachineState::Error);
        // Reset restores the start values: the same instance initializes cleanly.
        assert_eq!(fmu.reset(), OK);
        fmu.initialize(|_| {});
        assert_eq!(fmu.get_real(name).to_bits(), start_real(name).to_bits());
    }
}

fn start_real(name: &str) -> f64 {
    match vars::by_name(name).unwrap().start {
        Some(vars::Start::Real(x)) => x,
        ref other => panic!("{name} start {other:?}"),
    }
}

#[test]
fn parameters_override_the_gains_and_read_back_the_value_in_force() {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        assert_eq!(f.set_real("funnel.delta3", 0.2), OK);
        assert_eq!(f.set_real("funnel.diameter0", 0.3), OK);
    });
    assert_eq!(fmu.get_real("funnel.delta3"), 0.2);
    assert_eq!(fmu.get_real("funnel.diameter0"), 0.3);
    fmu.run(0, 5);
    // A parameter and an input in one fmi2SetReal call (initialization mode): both are stored.
    let mut mixed = Fmu::new();
    mixed.initialize(|f| {
        assert_eq!(f.set_reals(&["pos.z", "vehicle.mass"], &[-0.5, 2.1]), OK);
    });
    assert_eq!(
        (mixed.get_real("pos.z"), mixed.get_real("vehicle.mass")),
        (-0.5, 2.1)
    );
    // η(t0) = √(η_max − diameter0); the funnel outputs show the override from the first tick on.
    let mut plain = Fmu::new();
    plain.initialize(|_| {});
    plain.run(0, 5);
    assert_ne!(fmu.get_real("funnel.eta"), plain.get_real("funnel.eta"));
    assert_eq!(plain.get_real("funnel.diameter0"), start_real("funnel.diameter0"));

    // The classical law from its own file: the funnel outputs are inactive and the file's values read back.
    let mut classical = Fmu::new();
    classical.initialize(|f| {
        assert_eq!(f.set_integer("controller", 2), OK);
    });
    assert_eq!(classical.get_integer("controller"), 2);
    classical.run(0, 20);
    assert_eq!(classical.get_real("funnel.H"), 1.0);
    assert_eq!(classical.get_integer("funnel.case"), 0);

    // A funnel parameter with the classical law is accepted, ignored and warned about.
    let mut ignored = Fmu::new();
    assert_eq!(ignored.set_integer("controller", 3), OK);
    assert_eq!(ignored.set_real("funnel.nu", 0.001), OK);
    assert_eq!(ignored.setup(0.0, None), OK);
    assert_eq!(ignored.enter(), OK);
    assert_eq!(ignored.exit(), WARNING);
    assert!(ignored
        .messages(WARNING)
        .iter()
        .any(|m| m.contains("funnel.nu") && m.contains("ignored")));

    let bad_enum = Fmu::new();
    assert_eq!(bad_enum.set_integer("controller", 4), ERROR);
    assert!(bad_enum
        .last_error()
        .contains("1 = funnel, 2 = classical, 3 = baseline"));
}

#[test]
fn gains_and_mission_files_are_resolved_and_checked() {
    let mut fmu = Fmu::new();
    // Relative to resources/: the classical file with the funnel law would lack the funnel section.
    assert_eq!(fmu.set_string("gains_file", "gains/classical.json"), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.get_string("gains_file"), "gains/classical.json");
    assert!(fmu.exit() <= WARNING, "{}", fmu.last_error());
    assert_eq!(
        fmu.get_integer("controller"),
        2,
        "the file's controller is in force"
    );

    let mut missing = Fmu::new();
    assert_eq!(missing.set_string("mission_file", "/no/such/mission.json"), OK);
    assert_eq!(missing.setup(0.0, None), OK);
    assert_eq!(missing.enter(), OK);
    assert_eq!(missing.exit(), ERROR);
    assert!(
        missing.last_error().contains("mission_file"),
        "{}",
        missing.last_error()
    );

    // A corrupt gains file: the error names the file and the JSON position.
    let mut corrupt = Fmu::new();
    let path = corrupt.resources.join("broken.json");
    std::fs::write(&path, "{ \"controller\": \"funnel\", ").unwrap();
    assert_eq!(corrupt.set_string("gains_file", path.to_str().unwrap()), OK);
    assert_eq!(corrupt.setup(0.0, None), OK);
    assert_eq!(corrupt.enter(), OK);
    assert_eq!(corrupt.exit(), ERROR);
    let msg = corrupt.last_error();
    assert!(msg.contains("broken.json") && msg.contains("line"), "{msg}");

    // The resource location carried percent-encoded spaces; the default files were found there.
    assert!(fmu.resources.to_str().unwrap().contains(' '));
    assert!(fmu
        .messages(OK)
        .iter()
        .any(|m| m.contains(fmu.resources.join("gains/classical.json").to_str().unwrap())));
}

#[test]
fn external_reference_follows_the_cmd_inputs() {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        assert_eq!(f.set_integer("reference", 2), OK);
        assert_eq!(
            f.set_reals(
                &["cmd.pos.x", "cmd.pos.z", "cmd.vel.y", "cmd.yaw"],
                &[0.3, -1.0, 0.2, 0.1]
            ),
            OK
        );
    });
    assert_eq!(fmu.set_reals(&["cmd.acc.z", "cmd.yaw"], &[-0.25, 0.1]), OK);
    fmu.run(0, 10);
    assert_eq!(
        fmu.get_real("cmd.acc.z"),
        -0.25,
        "every input keeps its own value"
    );
    assert_eq!(fmu.get_real("user.pos.x"), 0.3);
    assert_eq!(fmu.get_real("user.pos.z"), -1.0);
    assert_eq!(fmu.get_real("user.vel.y"), 0.2);
    assert_eq!(fmu.get_integer("reference"), 2, "the reference source reads back");
    // The default smooth yaw reference leaves the measured yaw (0) at rest and has not reached cmd.yaw yet.
    let yaw = fmu.get_real("user.yaw");
    assert!(yaw > 0.0 && yaw < 0.1, "user.yaw = {yaw} after 10 ticks");
    assert_eq!(fmu.get_integer("yaw_reference"), 1, "smooth is the default");
}

#[test]
fn tangent_step_passes_cmd_yaw_through_as_it_is() {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        assert_eq!(f.set_integer("reference", 2), OK);
        assert_eq!(f.set_integer("yaw_reference", 2), OK);
        assert_eq!(f.set_reals(&["cmd.yaw"], &[0.1]), OK);
    });
    fmu.run(0, 2);
    assert_eq!(fmu.get_real("user.yaw"), 0.1);
    assert_eq!(fmu.get_integer("yaw_reference"), 2);
}

#[test]
fn outputs_in_initialization_mode_follow_the_inputs() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.set_reals(&MEASUREMENT, &measurement(0)), OK);
    let a = fmu.outputs();
    assert_eq!(fmu.set_real("pos.z", -0.5), OK);
    let b = fmu.outputs();
    assert_ne!(a, b, "initial unknowns are recomputed from the inputs");
    assert!(fmu.exit() <= WARNING);
    assert_eq!(bits(&[fmu.outputs()]), bits(&[b]));
}

#[test]
fn a_bad_quaternion_is_reported_by_input_name() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    assert_eq!(fmu.set_reals(&["quat.w", "quat.x"], &[0.5, 0.0]), OK);
    assert_eq!(fmu.do_step(H), ERROR);
    assert!(fmu.last_error().contains("quat.w/x/y/z"), "{}", fmu.last_error());
}

#[test]
fn debug_logging_categories_are_honoured() {
    let mut fmu = Fmu::instantiate(vars::guid(), false).unwrap();
    fmu.initialize(|_| {});
    // The open-loop run violates the funnel: logging is off, yet the warning status says why (FMI 2.0.5
    // §2.1.3, issue 11 finding 3) and nothing else is logged.
    fmu.run(0, 400);
    let log = fmu.log();
    assert!(
        log.len() == 1 && log[0].status == WARNING && log[0].message.contains("H = "),
        "{log:?}"
    );
    fmu.clear_log();
    let cat = CString::new("logStatusWarning").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 1, cats.as_ptr()), OK);
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    let rows = fmu.run(0, 400);
    let warnings = fmu.log();
    assert_eq!(
        warnings.len(),
        1,
        "one warning per run, nothing else: {warnings:?}"
    );
    assert_eq!(warnings[0].category, "logStatusWarning");
    assert!(warnings[0].message.contains("H = "));
    let h_col = real_output_vrs()
        .iter()
        .position(|v| *v == vr("funnel.H"))
        .unwrap();
    assert!(
        rows.iter().filter(|r| r[h_col] <= 0.0).count() > 1,
        "H stayed <= 0 for many steps"
    );

    let unknown = CString::new("logNoSuchThing").unwrap();
    let cats = [unknown.as_ptr()];
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 1, cats.as_ptr()), ERROR);
    assert!(
        fmu.last_error().contains("logNoSuchThing"),
        "errors are logged even with logging off"
    );
    // n = 0 switches every category.
    assert_eq!(fmu.reset(), OK);
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 0, null()), OK);
    fmu.clear_log();
    fmu.initialize(|_| {});
    assert!(fmu.log().iter().any(|r| r.category == "logEvents"));
}

#[test]
fn messages_escape_hash_and_keep_percent_literal() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.set_string("gains_file", "/tmp/100%#weird.json"), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.exit(), ERROR);
    let rec = fmu.log().into_iter().rfind(|r| r.status == ERROR).unwrap();
    assert_eq!(rec.format, "%s");
    assert!(rec.message.contains("/tmp/100%##weird.json"), "{}", rec.message);
}

#[test]
fn a_panic_becomes_fatal_and_never_unwinds_into_the_master() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    let status = ffi::guarded(fmu.c, "fmi2Test", Func::GET_VALUES, |_| panic!("injected"));
    assert_eq!(status, FATAL);
    assert_eq!(fmu.state(), MachineState::Fatal);
    let fatal = fmu.log().into_iter().find(|r| r.status == FATAL).unwrap();
    assert_eq!(fatal.category, "logStatusFatal");
    assert!(fatal.message.contains("injected"));
    assert_eq!(fmu.do_step(H), FATAL, "nothing but fmi2FreeInstance after fatal");
    let why = fmu.log().pop().unwrap();
    assert_eq!(
        (why.status, why.category.as_str()),
        (FATAL, "logStatusFatal"),
        "{why:?}"
    );
    assert_eq!(fmu.reset(), FATAL);
    // Drop frees the instance, which stays legal.
}

#[test]
fn get_string_pointers_survive_until_the_next_call() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.set_string("mission_file", "a.json"), OK);
    assert_eq!(fmu.set_string("gains_file", "b.json"), OK);
    let vrs = [vr("mission_file"), vr("gains_file")];
    let mut ptrs: [*const c_char; 2] = [null(); 2];
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(ffi::fmi2GetString(fmu.c, vrs.as_ptr(), 2, ptrs.as_mut_ptr()), OK);
    // SAFETY: valid until the next call on the instance.
    let got: Vec<_> = ptrs
        .iter()
        .map(|p| unsafe { CStr::from_ptr(*p) }.to_str().unwrap().to_string())
        .collect();
    assert_eq!(got, ["a.json", "b.json"]);
}

#[test]
fn instances_in_threads_match_a_single_instance() {
    let mut single = Fmu::new();
    single.initialize(|_| {});
    let expected = bits(&single.run(0, 300));
    let handles: Vec<_> = (0..4)
        .map(|_| {
            std::thread::spawn(|| {
                let mut fmu = Fmu::new();
                fmu.initialize(|_| {});
                bits(&fmu.run(0, 300))
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), expected);
    }
}

#[test]
fn unsupported_optional_functions_report_why() {
    type Call = fn(&Fmu) -> c_int;
    let calls: [(Call, &str); 3] = [
        (
            |f| ffi::fmi2GetDirectionalDerivative(f.c, null(), 0, null(), 0, null(), null_mut()),
            "providesDirectionalDerivative = false",
        ),
        (
            |f| ffi::fmi2SetRealInputDerivatives(f.c, null(), 0, null(), null()),
            "canInterpolateInputs = false",
        ),
        (
            |f| ffi::fmi2GetRealOutputDerivatives(f.c, null(), 0, null(), null_mut()),
            "maxOutputDerivativeOrder = 0",
        ),
    ];
    // In stepComplete, where each is legal: the error says it is not supported, and why.
    for (call, why) in calls {
        let mut fmu = Fmu::new();
        fmu.initialize(|_| {});
        assert_eq!(call(&fmu), ERROR);
        let error = fmu.last_error();
        assert!(
            error.contains("is not supported") && error.contains(why),
            "{error}"
        );
    }
}

/// fmi2FreeInstance is legal in every state, the fatal one included: it logs no error.
#[test]
fn an_instance_frees_without_error_in_every_state() {
    type Reach = fn(&mut Fmu);
    let states: [(&str, Reach); 6] = [
        ("instantiated", |_| {}),
        ("initializationMode", |f| {
            assert_eq!(f.setup(0.0, None), OK);
            assert_eq!(f.enter(), OK);
        }),
        ("stepComplete", |f| f.initialize(|_| {})),
        ("terminated", |f| {
            f.initialize(|_| {});
            assert_eq!(ffi::fmi2Terminate(f.c), OK);
        }),
        ("error", |f| assert_eq!(f.do_step(-1.0), ERROR)),
        ("fatal", |f| {
            let status = ffi::guarded(f.c, "fmi2Test", Func::RESET, |_| panic!("injected"));
            assert_eq!(status, FATAL);
        }),
    ];
    for (state, reach) in states {
        let mut fmu = Fmu::new();
        reach(&mut fmu);
        fmu.clear_log();
        let log = fmu.free();
        assert!(log.iter().all(|r| r.status < ERROR), "{state}: {log:?}");
        assert!(
            log.iter().any(|r| r.message.contains("freeing the instance")),
            "{state}: {log:?}"
        );
    }
}

#[test]
fn a_non_zero_start_time_starts_the_mission_at_its_beginning() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.setup(10.0, Some(11.0)), OK);
    assert_eq!(fmu.enter(), OK);
    assert!(fmu.exit() <= WARNING);
    assert_eq!(
        ffi::fmi2DoStep(fmu.c, 0.0, H, 0),
        ERROR,
        "the first step starts at startTime"
    );
    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.setup(10.0, Some(11.0)), OK);
    assert_eq!(fmu.enter(), OK);
    assert!(fmu.exit() <= WARNING);
    let rows = fmu.run(0, 2);
    let user_z = real_output_vrs()
        .iter()
        .position(|v| *v == vr("user.pos.z"))
        .unwrap();
    // Mission time 0 is the first waypoint (the origin), whatever the FMU's start time.
    assert_eq!(rows[0][user_z], 0.0);
    let mut t = 0.0;
    assert_eq!(ffi::fmi2GetRealStatus(fmu.c, 2, &mut t), OK);
    assert!((t - (10.0 + 2.0 * H)).abs() < 1e-12);
}

#[test]
fn parameters_read_back_the_values_of_a_custom_gains_file() {
    let mut fmu = Fmu::new();
    let text = funnel_mrac::config::DEFAULT_FUNNEL_GAINS.replace("\"delta1\": 0.1", "\"delta1\": 0.12");
    assert_ne!(text, funnel_mrac::config::DEFAULT_FUNNEL_GAINS);
    let path = fmu.resources.join("custom.json");
    std::fs::write(&path, text).unwrap();
    assert_eq!(fmu.set_string("gains_file", path.to_str().unwrap()), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    fmu.outputs(); // configures the controller on demand
    assert_eq!(
        fmu.get_real("funnel.delta1"),
        0.1,
        "in initialization mode a parameter reads its set or start value"
    );
    assert!(fmu.exit() <= WARNING);
    assert_eq!(fmu.get_real("funnel.delta1"), 0.12);
}

#[test]
fn a_long_communication_step_is_split_into_controller_ticks() {
    let hold = measurement(0);
    let mut fine = Fmu::new();
    fine.initialize(|_| {});
    for _ in 0..10 {
        assert_eq!(fine.do_step(H), OK);
    }
    let mut coarse = Fmu::new();
    coarse.initialize(|f| assert_eq!(f.set_reals(&MEASUREMENT, &hold), OK));
    assert_eq!(coarse.do_step(10.0 * H), OK);
    for (a, b) in fine.outputs().iter().zip(coarse.outputs()) {
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{a} vs {b}");
    }
    // A step a hundred times the design rate stays bounded (one Euler step of 0.5 s would diverge).
    let mut long = Fmu::new();
    long.initialize(|_| {});
    for _ in 0..4 {
        assert!(long.do_step(0.5) <= WARNING);
    }
    assert!(long.outputs().iter().all(|x| x.is_finite()));
    assert!(long.get_real("ref.pos.x").abs() < 10.0);
}
