//! The FMU's behaviour contract, asserted once through the exported functions: life cycle, illegal calls,
//! inputs and timing. (It replaced the fmpy suites that asserted it before, since deleted; the Python side now
//! checks only what third-party importers show.)
mod common;

use std::ffi::{c_char, c_int};
use std::path::PathBuf;
use std::ptr::null;

use common::*;
use strum::VariantArray;
use FunnelMRAC::ffi;
use FunnelMRAC::vars::{self, LogCategory, Start, CAPABILITIES};

/// The reference's start point (reference §2.1): the tracking marker at rest, level.
const START_POINT: [f64; 13] = [
    0.0293, 0.0, -0.04925, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];
const ORIGIN: [f64; 13] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
/// Per-motor thrust saturation of the X8 mixer, N (reference §3).
const THRUST_MIN: f64 = 0.6275;
const THRUST_MAX: f64 = 10.625;

fn start_of(name: &str) -> f64 {
    match vars::by_name(name).unwrap().start {
        Some(Start::Real(x)) => x,
        ref other => panic!("{name} has start {other:?}"),
    }
}

fn repo_file(relative: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(relative);
    path.canonicalize().unwrap().to_str().unwrap().to_string()
}

/// fmu_harness.assert_usable_after_reset: fmi2Reset, then a fresh run of 20 finite ticks.
fn assert_usable_after_reset(fmu: &mut Fmu) {
    assert_eq!(fmu.reset(), OK, "fmi2Reset: {}", fmu.last_error());
    fmu.initialize(|_| {});
    assert!(
        fmu.run(0, 20).iter().flatten().all(|x| x.is_finite()),
        "non-finite outputs after fmi2Reset"
    );
}

/// The last error names `what`.
fn assert_logged_error(fmu: &Fmu, what: &str) {
    let errors = fmu.messages(ERROR);
    assert!(
        errors.iter().any(|m| m.contains(what)),
        "no error naming {what:?}: {errors:?}"
    );
}

fn hold(fmu: &Fmu, m: &[f64; 13]) {
    assert_eq!(fmu.set_reals(&MEASUREMENT, m), OK);
}

/// test_fmu_illegal.py: do_step before / in initialization and after terminate, enter/exit twice,
/// setupExperiment after initialization.
#[test]
fn illegal_call_sequences_are_logged_errors_and_reset_recovers() {
    let mut fmu = Fmu::new();
    assert_eq!(fmu.do_step(H), ERROR);
    assert_logged_error(&fmu, "fmi2DoStep");
    assert_usable_after_reset(&mut fmu);

    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    hold(&fmu, &START_POINT);
    assert_eq!(
        ffi::fmi2DoStep(fmu.c, 0.0, H, 0),
        ERROR,
        "doStep in initialization mode"
    );
    assert_logged_error(&fmu, "fmi2DoStep");
    assert_usable_after_reset(&mut fmu);

    fmu.run(20, 3);
    assert_eq!(ffi::fmi2Terminate(fmu.c), OK);
    assert_eq!(fmu.do_step(H), ERROR, "doStep after terminate");
    assert_logged_error(&fmu, "fmi2DoStep");
    assert_usable_after_reset(&mut fmu);

    assert_eq!(fmu.exit(), ERROR, "exitInitializationMode twice");
    assert_logged_error(&fmu, "fmi2ExitInitializationMode");
    assert_usable_after_reset(&mut fmu);

    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter(), OK);
    assert_eq!(fmu.enter(), ERROR, "enterInitializationMode twice");
    assert_logged_error(&fmu, "fmi2EnterInitializationMode");
    assert_usable_after_reset(&mut fmu);

    assert_eq!(
        fmu.setup(0.0, None),
        ERROR,
        "setupExperiment after initialization"
    );
    assert_logged_error(&fmu, "fmi2SetupExperiment");
    assert_usable_after_reset(&mut fmu);
}

/// test_fmu_illegal.py::test_setting_a_fixed_parameter_after_initialization (every parameter type).
#[test]
fn fixed_parameters_are_refused_after_initialization_and_keep_their_value() {
    let mut fmu = Fmu::new();
    for name in ["funnel.eta_max", "vehicle.mass", "controller", "gains_file"] {
        fmu.initialize(|_| {});
        fmu.run(0, 2);
        let status = match vars::by_name(name).unwrap().ty {
            vars::VarType::Real => fmu.set_real(name, 0.5),
            vars::VarType::Enumeration(_) => fmu.set_integer(name, 2),
            _ => fmu.set_string(name, "/tmp/other.json"),
        };
        assert_eq!(status, ERROR, "{name}");
        assert_logged_error(&fmu, name);
        if name != "controller" && name != "gains_file" {
            assert_eq!(
                fmu.get_real(name),
                start_of(name),
                "the rejected write changed {name}"
            );
        }
        assert_usable_after_reset(&mut fmu);
        assert_eq!(fmu.reset(), OK);
    }
}

/// test_fmu_illegal.py: unknown value references, setting an output, outputs readable after an error.
#[test]
fn unknown_references_and_outputs_are_refused_and_outputs_stay_readable() {
    let mut fmu = Fmu::new();
    let bad = vars::variables().len() as u32;
    for kind in ["getReal", "setReal", "getInteger", "getString"] {
        fmu.initialize(|_| {});
        let (mut x, mut i, mut s) = (0.0, 0, null::<std::ffi::c_char>());
        let status = match kind {
            "getReal" => ffi::fmi2GetReal(fmu.c, &bad, 1, &mut x),
            "setReal" => ffi::fmi2SetReal(fmu.c, &bad, 1, &1.0),
            "getInteger" => ffi::fmi2GetInteger(fmu.c, &bad, 1, &mut i),
            _ => ffi::fmi2GetString(fmu.c, &bad, 1, &mut s),
        };
        assert_eq!(status, ERROR, "{kind}");
        assert_logged_error(&fmu, &bad.to_string());
        assert_usable_after_reset(&mut fmu);
        assert_eq!(fmu.reset(), OK);
    }

    fmu.initialize(|_| {});
    assert_eq!(fmu.set_real("motor.thrust[1]", 1.0), ERROR);
    assert_logged_error(&fmu, "motor.thrust[1]");
    assert_usable_after_reset(&mut fmu);

    let before = fmu.run(20, 2).pop().unwrap();
    assert_eq!(
        ffi::fmi2DoStep(fmu.c, fmu.time + 1.0, H, 0),
        ERROR,
        "a wrong communication point"
    );
    assert_eq!(
        bits(&[fmu.outputs()]),
        bits(&[before]),
        "a rejected doStep changed the outputs"
    );
    assert_usable_after_reset(&mut fmu);
}

/// test_fmu_illegal.py::test_wrong_guid_fails_to_instantiate_with_a_message: a correct GUID in the same
/// process still works afterwards.
#[test]
fn a_wrong_guid_is_refused_and_the_right_one_still_works() {
    let log = Fmu::instantiate("{00000000-0000-0000-0000-000000000000}", true)
        .err()
        .expect("NULL");
    assert!(
        log.iter()
            .any(|r| r.status == ERROR && r.message.contains("GUID")),
        "{log:?}"
    );
    let mut good = Fmu::new();
    good.initialize(|_| {});
    good.run(0, 3);
}

/// test_fmu_timing.py: communication points that do not match, step sizes that are not positive and
/// finite, accumulated round-off, variable step sizes.
#[test]
fn communication_points_and_step_sizes_are_checked() {
    let mut fmu = Fmu::new();
    for offset in [-H, H, 1.0, -1e-3] {
        fmu.initialize(|_| {});
        fmu.run(0, 4);
        hold(&fmu, &START_POINT);
        assert_eq!(
            ffi::fmi2DoStep(fmu.c, fmu.time + offset, H, 0),
            ERROR,
            "offset {offset}"
        );
        assert_logged_error(&fmu, "fmi2DoStep");
        assert_usable_after_reset(&mut fmu);
        assert_eq!(fmu.reset(), OK);
    }
    for h in [0.0, -H, f64::NAN, f64::INFINITY] {
        fmu.initialize(|_| {});
        fmu.run(0, 2);
        assert_eq!(ffi::fmi2DoStep(fmu.c, fmu.time, h, 0), ERROR, "h = {h}");
        assert_logged_error(&fmu, "fmi2DoStep");
        assert_usable_after_reset(&mut fmu);
        assert_eq!(fmu.reset(), OK);
    }
    // Masters that accumulate t += h are a few ulps off k·h.
    fmu.initialize(|_| {});
    let mut t = 0.0;
    for _ in 0..200 {
        hold(&fmu, &START_POINT);
        assert!(ffi::fmi2DoStep(fmu.c, t, H, 0) <= WARNING, "{}", fmu.last_error());
        t += H;
    }
    hold(&fmu, &START_POINT);
    assert!(ffi::fmi2DoStep(fmu.c, t * (1.0 + 1e-14), H * (1.0 - 1e-12), 0) <= WARNING);
    assert!(fmu.outputs().iter().all(|x| x.is_finite()));

    assert!(CAPABILITIES.contains(&("canHandleVariableCommunicationStepSize", true)));
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    let mut t = 0.0;
    for h in [H, 0.0025, 0.01, H, 0.001, 0.02] {
        hold(&fmu, &START_POINT);
        assert!(
            ffi::fmi2DoStep(fmu.c, t, h, 0) <= WARNING,
            "h = {h}: {}",
            fmu.last_error()
        );
        t += h;
        assert!(
            fmu.outputs().iter().all(|x| x.is_finite()),
            "non-finite outputs after a step of {h} s"
        );
    }
    hold(&fmu, &START_POINT);
    assert_eq!(
        ffi::fmi2DoStep(fmu.c, t - 0.02, H, 0),
        ERROR,
        "the FMU tracked the variable steps"
    );
    fmu.time = 0.0;
    assert_usable_after_reset(&mut fmu);
}

/// External command 1 m north, vehicle held at the origin: the Real outputs after 4 s of steps of `h`.
fn fly_to_one_metre(h: f64) -> Vec<f64> {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        hold(f, &ORIGIN);
        assert_eq!(f.set_integer("reference", 2), OK);
        assert_eq!(f.set_real("cmd.pos.x", 1.0), OK);
    });
    for _ in 0..(4.0 / h).round() as usize {
        hold(&fmu, &ORIGIN);
        assert!(fmu.do_step(h) <= WARNING, "doStep(h = {h}): {}", fmu.last_error());
    }
    fmu.outputs()
}

/// test_fmu_timing.py::test_a_long_communication_step_is_integrated_stably_or_refused: a step of n
/// controller periods (inputs held) gives the result of n steps of 5 ms.
#[test]
fn a_long_communication_step_flies_like_its_controller_periods() {
    let expected = fly_to_one_metre(H);
    for h in [0.02, 0.1, 0.5] {
        let got = fly_to_one_metre(h);
        for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert!(
                (g - e).abs() <= 1e-12 + 1e-9 * e.abs(),
                "h = {h}: output {i} {g} vs {e}"
            );
        }
    }
}

/// test_fmu_inputs.py: a non-finite input is refused naming it (also a cmd.* input in external mode).
#[test]
fn non_finite_inputs_are_refused_naming_the_variable() {
    let mut fmu = Fmu::new();
    for (name, value) in [
        ("pos.y", f64::NAN),
        ("vel.z", f64::INFINITY),
        ("quat.w", f64::NEG_INFINITY),
        ("omega.x", f64::NAN),
    ]
    .into_iter()
    .chain([("pos.x", f64::NEG_INFINITY)])
    {
        fmu.initialize(|_| {});
        fmu.run(0, 5);
        hold(&fmu, &START_POINT);
        assert_eq!(fmu.set_real(name, value), ERROR, "{name} = {value}");
        assert_logged_error(&fmu, name);
        assert_usable_after_reset(&mut fmu);
        assert_eq!(fmu.reset(), OK);
    }
    fmu.initialize(|f| assert_eq!(f.set_integer("reference", 2), OK));
    fmu.run(0, 2);
    assert_eq!(fmu.set_real("cmd.pos.x", f64::NAN), ERROR);
    assert_logged_error(&fmu, "cmd.pos.x");
    assert_usable_after_reset(&mut fmu);
}

/// test_fmu_inputs.py::test_invalid_parameter_fails_initialization_naming_it (every case).
#[test]
fn every_invalid_parameter_fails_initialization_naming_it() {
    let s = start_of;
    type Case<'a> = (&'a str, Vec<(&'a str, f64)>, &'a str);
    let cases: Vec<Case> = vec![
        (
            "delta3 equal to delta2",
            vec![("funnel.delta3", s("funnel.delta2"))],
            "funnel.delta3",
        ),
        (
            "delta3 below delta2",
            vec![("funnel.delta3", 0.5 * s("funnel.delta2"))],
            "funnel.delta3",
        ),
        (
            "delta2 not positive",
            vec![("funnel.delta2", 0.0)],
            "funnel.delta2",
        ),
        (
            "eta_max not above delta1 + delta3",
            vec![("funnel.eta_max", s("funnel.delta1") + s("funnel.delta3"))],
            "funnel.eta_max",
        ),
        (
            "delta3 not above e_min",
            vec![("funnel.e_min", s("funnel.delta3") + 0.01)],
            "funnel.e_min",
        ),
        ("nu negative", vec![("funnel.nu", -0.01)], "funnel.nu"),
        (
            "diameter0 outside its bounds",
            vec![("funnel.diameter0", s("funnel.eta_max"))],
            "funnel.diameter0",
        ),
        ("mass not positive", vec![("vehicle.mass", -2.0)], "vehicle.mass"),
        (
            "eta_max NaN",
            vec![("funnel.eta_max", f64::NAN)],
            "funnel.eta_max",
        ),
        (
            "u_max infinite",
            vec![("funnel.u_max", f64::INFINITY)],
            "funnel.u_max",
        ),
    ];
    for (case, values, named) in cases {
        let mut fmu = Fmu::new();
        assert_eq!(fmu.setup(0.0, None), OK);
        // Reported by the setter (non-finite values) or by fmi2ExitInitializationMode.
        let refused_by_setter = values.iter().any(|(n, v)| fmu.set_real(n, *v) == ERROR);
        if !refused_by_setter {
            assert_eq!(fmu.enter(), OK, "{case}");
            hold(&fmu, &START_POINT);
            assert_eq!(fmu.exit(), ERROR, "{case}");
        }
        assert_logged_error(&fmu, named);
        assert_usable_after_reset(&mut fmu);
    }
}

/// test_fmu_inputs.py::test_valid_parameter_override_changes_the_controller.
#[test]
fn a_heavier_vehicle_mass_asks_for_more_thrust() {
    let mut nominal = Fmu::new();
    nominal.initialize(|_| {});
    let mut heavy = Fmu::new();
    heavy.initialize(|f| assert_eq!(f.set_real("vehicle.mass", 3.0), OK));
    assert_eq!(heavy.get_real("vehicle.mass"), 3.0);
    let thrust = vars::by_name("u.thrust").unwrap().vr;
    let column = real_output_vrs().iter().position(|v| *v == thrust).unwrap();
    let (a, b) = (nominal.run(0, 20), heavy.run(0, 20));
    assert!(
        b[19][column] > a[19][column] + 5.0,
        "3 kg vs 2.025 kg: {} vs {}",
        b[19][column],
        a[19][column]
    );
}

fn exit_with_file(name: &str, path: &str) -> Fmu {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_string(name, path), OK);
    assert_eq!(ffi::fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmu.enter(), OK);
    hold(&fmu, &START_POINT);
    assert_eq!(fmu.exit(), ERROR, "{name} = {path}");
    fmu
}

/// test_fmu_inputs.py: missing files, broken JSON and a gains file of the wrong shape name the file.
#[test]
fn bad_gains_and_mission_files_are_errors_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("fmu-contract-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{\"funnel\": {\"eta_max\": 0.45,").unwrap();
    let wrong = dir.join("mission-as-gains.json");
    std::fs::copy(repo_file("config/missions/lemniscate.json"), &wrong).unwrap();
    for name in ["gains_file", "mission_file"] {
        for (path, what) in [
            (dir.join("does-not-exist.json"), "does-not-exist.json"),
            (broken.clone(), "broken.json"),
        ] {
            let mut fmu = exit_with_file(name, path.to_str().unwrap());
            assert_logged_error(&fmu, what);
            assert_usable_after_reset(&mut fmu);
        }
    }
    let mut fmu = exit_with_file("gains_file", wrong.to_str().unwrap());
    assert_logged_error(&fmu, "mission-as-gains.json");
    assert_usable_after_reset(&mut fmu);
    let _ = std::fs::remove_dir_all(dir);
}

/// test_fmu_inputs.py::test_explicit_default_files_match_the_built_in_defaults.
#[test]
fn the_shipped_files_given_by_path_fly_like_the_defaults() {
    let mut builtin = Fmu::new();
    builtin.initialize(|_| {});
    let mut explicit = Fmu::new();
    explicit.initialize(|f| {
        assert_eq!(
            f.set_string("gains_file", &repo_file("config/gains/funnel.json")),
            OK
        );
        assert_eq!(
            f.set_string("mission_file", &repo_file("config/missions/lemniscate.json")),
            OK
        );
    });
    assert_eq!(bits(&builtin.run(0, 100)), bits(&explicit.run(0, 100)));
}

/// `gains.source` names the file the gains in force came from, so a master need not repeat the lookup: the
/// default resource, a path as given, nothing before the configuration exists.
#[test]
fn the_gains_source_output_names_the_file_the_gains_came_from() {
    let fmu = Fmu::new();
    let vr = vr("gains.source");
    let mut ptr: *const c_char = std::ptr::null();
    assert_eq!(
        ffi::fmi2GetString(fmu.c, &vr, 1, &mut ptr),
        ERROR,
        "not configured yet"
    );
    assert_logged_error(&fmu, "not allowed in state instantiated");
    let mut default = Fmu::new();
    default.initialize(|f| {
        assert_eq!(f.set_integer("controller", 2), OK);
        // In initialization mode the configuration is built when the output is read.
        let classical = f.resources.join("gains/classical.json");
        assert_eq!(f.get_string("gains.source"), classical.display().to_string());
    });
    let classical = default.resources.join("gains/classical.json");
    assert_eq!(
        default.get_string("gains.source"),
        classical.display().to_string()
    );
    let path = repo_file("config/gains/funnel.json");
    let mut explicit = Fmu::new();
    explicit.initialize(|f| assert_eq!(f.set_string("gains_file", &path), OK));
    assert_eq!(explicit.get_string("gains.source"), path);
    assert_eq!(ffi::fmi2Reset(explicit.c), OK);
    assert_eq!(
        ffi::fmi2GetString(explicit.c, &vr, 1, &mut ptr),
        ERROR,
        "reset forgets it"
    );
}

/// test_fmu_lifecycle.py: full run, thrust band, terminate, reset, second run; reset from step mode;
/// no call worse than Warning and every Warning logged under logStatusWarning.
#[test]
fn runs_repeat_bit_identically_after_reset_within_the_thrust_band() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    let first = fmu.outputs();
    assert!(first.iter().all(|x| x.is_finite()));
    let run1 = fmu.run(0, 200);
    assert!(run1.iter().flatten().all(|x| x.is_finite()));
    let motors: Vec<usize> = (1..=8)
        .map(|m| {
            real_output_vrs()
                .iter()
                .position(|v| *v == vr(&format!("motor.thrust[{m}]")))
                .unwrap()
        })
        .collect();
    for row in &run1 {
        for &m in &motors {
            assert!(
                (THRUST_MIN - 1e-12..=THRUST_MAX + 1e-12).contains(&row[m]),
                "motor thrust {}",
                row[m]
            );
        }
    }
    assert_eq!(ffi::fmi2Terminate(fmu.c), OK);
    assert!(
        fmu.outputs().iter().all(|x| x.is_finite()),
        "outputs stay readable after fmi2Terminate"
    );
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(bits(&[fmu.outputs()]), bits(&[first]));
    assert_eq!(bits(&fmu.run(0, 200)), bits(&run1), "second run after fmi2Reset");
    assert!(fmu.messages(ERROR).is_empty() && fmu.messages(FATAL).is_empty());
    let warned = fmu
        .log()
        .iter()
        .filter(|r| r.status == WARNING)
        .all(|r| r.category == "logStatusWarning");
    assert!(warned, "a warning outside logStatusWarning");
    // Reset in step mode, without fmi2Terminate.
    fmu.run(200, 50);
    assert_eq!(fmu.reset(), OK);
    fmu.initialize(|_| {});
    assert_eq!(
        bits(&fmu.run(0, 50)),
        bits(&run1[..50]),
        "run after a reset in step mode"
    );
}

/// test_fmu_lifecycle.py: reset restores a parameter's start value; free right after instantiate;
/// inputs and parameters read their start values in initialization mode; startTime ≠ 0.
#[test]
fn start_values_reset_and_read_back_in_initialization_mode() {
    let mut fmu = Fmu::new();
    let u_max = start_of("funnel.u_max");
    assert_eq!(fmu.set_real("funnel.u_max", u_max + 5.0), OK);
    fmu.initialize(|_| {});
    assert_eq!(fmu.get_real("funnel.u_max"), u_max + 5.0);
    assert_eq!(fmu.reset(), OK);
    assert_eq!(
        fmu.get_real_in_init("funnel.u_max"),
        u_max,
        "fmi2Reset restores the start value"
    );
    for v in vars::variables() {
        if let (Some(Start::Real(x)), vars::Causality::Input | vars::Causality::Parameter) =
            (&v.start, v.causality)
        {
            assert_eq!(fmu.get_real(&v.name), *x, "{} in initialization mode", v.name);
        }
    }
    fmu.get_integer("funnel.case"); // readable in initialization mode (asserts fmi2OK)

    let quiet = Fmu::new();
    assert!(quiet.messages(ERROR).is_empty(), "{:?}", quiet.log());
    drop(quiet); // fmi2FreeInstance right after fmi2Instantiate

    let mut later = Fmu::new();
    assert_eq!(later.setup(3.0, None), OK);
    assert_eq!(later.enter(), OK);
    hold(&later, &START_POINT);
    assert!(later.exit() <= WARNING);
    for _ in 0..20 {
        hold(&later, &START_POINT);
        assert!(later.do_step(H) <= WARNING);
        assert!(later.outputs().iter().all(|x| x.is_finite()));
    }
    assert!(later.messages(ERROR).is_empty());
}

/// A run at the start point in mission mode (the funnel is violated at ≈ 0.29 s: a warning), then a
/// refused step (an error); the categories logged.
fn categories_logged(fmu: &mut Fmu) -> std::collections::BTreeSet<String> {
    fmu.clear_log();
    fmu.initialize(|f| hold(f, &START_POINT));
    for _ in 0..80 {
        hold(fmu, &START_POINT);
        assert!(fmu.do_step(H) <= WARNING);
    }
    assert_eq!(ffi::fmi2DoStep(fmu.c, 99.0, H, 0), ERROR);
    fmu.log().into_iter().map(|r| r.category).collect()
}

/// test_fmu_lifecycle.py: declared categories, fmi2SetDebugLogging per category and with none, unknown
/// categories, logging off (at instantiation or later) silences everything below Error, logAll logs,
/// and (on, list) / (off, list) select exactly the categories of FMI 2.0.5 §2.1.5.
#[test]
fn debug_logging_selects_exactly_the_categories_of_the_standard() {
    let names: Vec<&str> = LogCategory::VARIANTS.iter().map(|c| c.into()).collect();
    for required in ["logStatusError", "logStatusWarning", "logEvents", "logAll"] {
        assert!(names.contains(&required), "{required} is not declared");
    }
    let fmu = Fmu::new();
    for name in &names {
        let c = std::ffi::CString::new(*name).unwrap();
        assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 1, &c.as_ptr()), OK, "{name}");
    }
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 0, null()), OK);
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 0, 0, null()), OK);
    let nope = std::ffi::CString::new("noSuchCategory").unwrap();
    assert_eq!(ffi::fmi2SetDebugLogging(fmu.c, 1, 1, &nope.as_ptr()), ERROR);
    assert_logged_error(&fmu, "noSuchCategory");

    for off_at_instantiation in [true, false] {
        let mut quiet = Fmu::instantiate(vars::guid(), !off_at_instantiation).unwrap();
        if !off_at_instantiation {
            assert_eq!(ffi::fmi2SetDebugLogging(quiet.c, 0, 0, null()), OK);
        }
        quiet.clear_log();
        quiet.initialize(|_| {});
        quiet.run(0, 20);
        assert_eq!(ffi::fmi2Terminate(quiet.c), OK);
        assert_eq!(quiet.reset(), OK);
        let chatty: Vec<_> = quiet.log().into_iter().filter(|r| r.status < ERROR).collect();
        assert!(chatty.is_empty(), "logging is off, yet the FMU logged {chatty:?}");
    }

    let all = std::ffi::CString::new("logAll").unwrap();
    let mut loud = Fmu::new();
    assert_eq!(ffi::fmi2SetDebugLogging(loud.c, 1, 1, &all.as_ptr()), OK);
    loud.initialize(|_| {});
    loud.run(0, 5);
    assert!(
        !loud.log().is_empty(),
        "with logAll on, a full run logged nothing"
    );

    type Case = (
        bool,
        &'static [&'static str],
        &'static [&'static str],
        &'static [&'static str],
    );
    let cases: [Case; 4] = [
        // The funnel warning is a warning *status*: always logged, like errors (issue 11 finding 3).
        (
            true,
            &["logStatusError"],
            &["logStatusError", "logStatusWarning"],
            &["logStatusError"],
        ),
        (
            true,
            &["logEvents"],
            &["logEvents", "logStatusError", "logStatusWarning"],
            &["logEvents"],
        ),
        (
            true,
            &[],
            &["logEvents", "logStatusWarning", "logStatusError"],
            &["logEvents", "logStatusWarning"],
        ),
        (
            false,
            &["logEvents"],
            &["logStatusWarning", "logStatusError"],
            &["logStatusWarning"],
        ),
    ];
    for (on, categories, allowed, required) in cases {
        let mut fmu = Fmu::new();
        let c: Vec<_> = categories
            .iter()
            .map(|n| std::ffi::CString::new(*n).unwrap())
            .collect();
        let ptrs: Vec<_> = c.iter().map(|c| c.as_ptr()).collect();
        let p = if ptrs.is_empty() { null() } else { ptrs.as_ptr() };
        assert_eq!(
            ffi::fmi2SetDebugLogging(fmu.c, c_int::from(on), ptrs.len(), p),
            OK
        );
        let logged = categories_logged(&mut fmu);
        assert!(
            logged.iter().all(|l| allowed.contains(&l.as_str())),
            "({on}, {categories:?}): {logged:?}"
        );
        assert!(
            required.iter().all(|r| logged.contains(*r)),
            "({on}, {categories:?}): {logged:?}"
        );
    }
}

/// test_fmu_lifecycle.py: unsupported optional functions and the status inquiry.
#[test]
fn unsupported_functions_and_status_kinds_say_why() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    let (out, inp) = (vr("motor.thrust[1]"), vr("pos.x"));
    let (mut x, order) = (0.0, 1);
    let calls: [(&str, c_int); 4] = [
        (
            "fmi2GetDirectionalDerivative",
            ffi::fmi2GetDirectionalDerivative(fmu.c, &out, 1, &inp, 1, &1.0, &mut x),
        ),
        (
            "fmi2SetRealInputDerivatives",
            ffi::fmi2SetRealInputDerivatives(fmu.c, &inp, 1, &order, &0.0),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            ffi::fmi2GetRealOutputDerivatives(fmu.c, &out, 1, &order, &mut x),
        ),
        ("fmi2CancelStep", ffi::fmi2CancelStep(fmu.c)),
    ];
    for (name, status) in calls {
        assert_eq!(status, ERROR, "{name}");
        assert_logged_error(&fmu, name);
    }
    fmu.time = 0.0;
    assert_usable_after_reset(&mut fmu);
    fmu.run(20, 10);
    let mut last = 0.0;
    assert_eq!(ffi::fmi2GetRealStatus(fmu.c, 2, &mut last), OK);
    assert!((last - 30.0 * H).abs() < 1e-12, "{last}");
    let (mut status, mut i, mut s) = (0, 0, null());
    fmu.clear_log();
    assert_eq!(ffi::fmi2GetStatus(fmu.c, 0, &mut status), DISCARD);
    assert_eq!(ffi::fmi2GetStringStatus(fmu.c, 1, &mut s), DISCARD);
    assert_eq!(ffi::fmi2GetIntegerStatus(fmu.c, 0, &mut i), DISCARD);
    assert_eq!(fmu.log().len(), 3, "each Discard says why");
    fmu.run(30, 2);
}

/// The controller's mass estimate times gravity: the hover thrust, N.
const HOVER_THRUST: f64 = 2.025 * 9.80665;

fn command(fmu: &Fmu, position: [f64; 3], yaw: f64) {
    let names = [
        "cmd.pos.x",
        "cmd.pos.y",
        "cmd.pos.z",
        "cmd.vel.x",
        "cmd.vel.y",
        "cmd.vel.z",
    ];
    let values = [position[0], position[1], position[2], 0.0, 0.0, 0.0];
    assert_eq!(fmu.set_reals(&names, &values), OK);
    assert_eq!(
        fmu.set_reals(
            &["cmd.acc.x", "cmd.acc.y", "cmd.acc.z", "cmd.yaw"],
            &[0.0, 0.0, 0.0, yaw]
        ),
        OK
    );
}

/// `n` ticks with the measurement held at `m`; each tick's Real outputs.
fn held(fmu: &mut Fmu, m: &[f64; 13], n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| {
            hold(fmu, m);
            assert!(fmu.do_step(H) <= WARNING, "{}", fmu.last_error());
            fmu.outputs()
        })
        .collect()
}

fn columns(names: &[&str]) -> Vec<usize> {
    let outputs = real_output_vrs();
    names
        .iter()
        .map(|n| outputs.iter().position(|v| *v == vr(n)).unwrap())
        .collect()
}

fn external(fmu: &mut Fmu, m: [f64; 13], position: [f64; 3], yaw: f64) {
    external_with(fmu, m, position, yaw, "smooth");
}

/// `reference = external` with the named `yaw_reference` item.
fn external_with(fmu: &mut Fmu, m: [f64; 13], position: [f64; 3], yaw: f64, yaw_reference: &str) {
    let yaw_reference = vars::YAW_REFERENCE_TYPE.value_of(yaw_reference).unwrap();
    fmu.initialize(|f| {
        assert_eq!(f.set_integer("reference", 2), OK);
        assert_eq!(f.set_integer("yaw_reference", yaw_reference), OK);
        hold(f, &m);
        command(f, position, yaw);
    });
}

/// From test_fmu_simulate.py: measurement, command and x_ref(0) at the origin give e ≡ 0, so the thrust is
/// m̂·g shared equally and the moments vanish.
#[test]
fn an_external_zero_command_at_the_origin_is_a_hover() {
    let mut fmu = Fmu::new();
    external(&mut fmu, ORIGIN, [0.0; 3], 0.0);
    let rows = held(&mut fmu, &ORIGIN, 400);
    let user = columns(&[
        "user.pos.x",
        "user.pos.y",
        "user.pos.z",
        "user.vel.x",
        "user.vel.y",
        "user.vel.z",
        "user.yaw",
    ]);
    let motors: Vec<String> = (1..=8).map(|m| format!("motor.thrust[{m}]")).collect();
    let motors = columns(&motors.iter().map(String::as_str).collect::<Vec<_>>());
    let [error, thrust] = columns(&["error.norm", "u.thrust"])[..] else {
        unreachable!()
    };
    for row in &rows {
        assert!(row.iter().all(|x| x.is_finite()));
        assert!(user.iter().all(|&c| row[c] == 0.0), "user.* must equal cmd.* = 0");
        assert!(row[error].abs() < 1e-12, "x_ref left the origin");
        assert!(
            (row[thrust] / HOVER_THRUST - 1.0).abs() < 1e-6,
            "u.thrust {} N",
            row[thrust]
        );
        assert!(motors
            .iter()
            .all(|&c| (row[c] / (HOVER_THRUST / 8.0) - 1.0).abs() < 1e-3));
        assert!(columns(&["u.moment.x", "u.moment.y", "u.moment.z"])
            .iter()
            .all(|&c| row[c].abs() < 1e-9));
    }
}

/// From test_fmu_simulate.py: held at the start point and commanded to stay there, x_ref converges onto
/// the command, the thrust settles near m̂·g and the mixer keeps the total.
#[test]
fn an_external_constant_command_is_approached() {
    let start = [START_POINT[0], START_POINT[1], START_POINT[2]];
    let mut fmu = Fmu::new();
    external(&mut fmu, START_POINT, start, 0.0);
    let rows = held(&mut fmu, &START_POINT, 800);
    let user = columns(&[
        "user.pos.x",
        "user.pos.y",
        "user.pos.z",
        "user.vel.x",
        "user.vel.y",
        "user.vel.z",
        "user.yaw",
    ]);
    let want = [start[0], start[1], start[2], 0.0, 0.0, 0.0, 0.0];
    let requested: Vec<String> = (1..=8).map(|m| format!("motor.requested[{m}]")).collect();
    let requested = columns(&requested.iter().map(String::as_str).collect::<Vec<_>>());
    let thrust = columns(&["u.thrust"])[0];
    for row in &rows {
        assert!(row.iter().all(|x| x.is_finite()));
        assert_eq!(
            user.iter().map(|&c| row[c]).collect::<Vec<_>>(),
            want,
            "user.* must equal cmd.*"
        );
        let total: f64 = requested.iter().map(|&c| row[c]).sum();
        assert!(
            (total - row[thrust]).abs() <= 1e-9 + 1e-9 * row[thrust].abs(),
            "Σ motor.requested ≠ u.thrust"
        );
    }
    let last = rows.last().unwrap();
    assert!(
        (last[thrust] - HOVER_THRUST).abs() < 0.1 * HOVER_THRUST,
        "u.thrust {} N after 4 s",
        last[thrust]
    );
    let reference = columns(&["ref.pos.x", "ref.pos.y", "ref.pos.z"]);
    let gap = reference
        .iter()
        .zip(start)
        .map(|(&c, s)| (last[c] - s).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm = start.iter().map(|s| s * s).sum::<f64>().sqrt();
    assert!(
        gap < 0.5 * norm,
        "x_ref did not converge toward the command: gap {gap} m"
    );
}

/// From test_fmu_simulate.py: the command is followed as given, a new one at the next step; with
/// reference = mission the cmd.* inputs have no effect.
#[test]
fn external_commands_are_followed_and_ignored_in_mission_mode() {
    let mut fmu = Fmu::new();
    // tangent_step passes cmd.yaw through as it is (the default smooth reference turns to it, below).
    external_with(&mut fmu, START_POINT, [0.2, -0.1, -0.5], 0.3, "tangent_step");
    let user = columns(&["user.pos.x", "user.pos.y", "user.pos.z", "user.yaw"]);
    for row in held(&mut fmu, &START_POINT, 100) {
        assert_eq!(
            user.iter().map(|&c| row[c]).collect::<Vec<_>>(),
            [0.2, -0.1, -0.5, 0.3]
        );
    }
    command(&fmu, [0.0, 0.0, -1.0], -0.2);
    let row = held(&mut fmu, &START_POINT, 1).pop().unwrap();
    assert_eq!(
        user.iter().map(|&c| row[c]).collect::<Vec<_>>(),
        [0.0, 0.0, -1.0, -0.2]
    );

    let mut plain = Fmu::new();
    plain.initialize(|_| {});
    let mut noisy = Fmu::new();
    noisy.initialize(|f| command(f, [5.0, 5.0, -5.0], 1.0));
    assert_eq!(bits(&plain.run(0, 50)), bits(&noisy.run(0, 50)));
}

/// Issue 12: with the default smooth yaw reference a stepped cmd.yaw is turned to without a step: the
/// reference starts at the measured yaw (0) and settles on the command.
#[test]
fn smooth_yaw_reference_turns_to_a_stepped_cmd_yaw_without_a_step() {
    let mut fmu = Fmu::new();
    external(&mut fmu, ORIGIN, [0.0, 0.0, -1.0], 0.3);
    assert_eq!(fmu.get_integer("yaw_reference"), 1, "smooth is the default");
    let yaw_col = columns(&["user.yaw"])[0];
    let yaw: Vec<f64> = held(&mut fmu, &ORIGIN, 400).iter().map(|r| r[yaw_col]).collect();
    let largest = yaw.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    // A 0.3-rad step through the triple pole at 10 rad/s peaks at 0.27·10·0.3 = 0.81 rad/s: 0.0041 rad per tick.
    assert!(largest < 0.0045, "largest change {largest} rad per tick");
    assert!(
        yaw[0].abs() < 1e-6,
        "starts at {} rad, not at the measured yaw 0",
        yaw[0]
    );
    let last = yaw[yaw.len() - 1];
    assert!((last - 0.3).abs() < 1e-3, "settled at {last} rad, cmd.yaw = 0.3");
}

/// Issue 11 finding 3: FMI 2.0.5 §2.1.3 — a call returning fmi2Warning has called the logger, so a
/// warning status is logged whatever loggingOn and fmi2SetDebugLogging say (as errors are).
#[test]
fn a_warning_status_is_logged_even_with_logging_off() {
    let mut fmu = Fmu::instantiate(vars::guid(), false).unwrap();
    fmu.initialize(|f| hold(f, &START_POINT));
    held(&mut fmu, &START_POINT, 80);
    let warnings = fmu.messages(WARNING);
    assert!(
        warnings.iter().any(|m| m.contains("funnel constraint violated")),
        "the open-loop run violates the funnel; the fmi2Warning came with no message: {:?}",
        fmu.log()
    );
    let mut ignored = Fmu::instantiate(vars::guid(), false).unwrap();
    assert_eq!(ignored.set_integer("controller", 2), OK);
    assert_eq!(ignored.set_real("funnel.nu", 0.1), OK);
    assert_eq!(ignored.setup(0.0, None), OK);
    assert_eq!(ignored.enter(), OK);
    assert_eq!(ignored.exit(), WARNING);
    assert!(
        ignored.messages(WARNING).iter().any(|m| m.contains("funnel.nu")),
        "{:?}",
        ignored.log()
    );
}

/// Issue 11 finding 6: a measurement far outside any flight (pos.x = 1e155, finite) is refused by
/// fmi2SetReal naming the variable and its declared range, and nothing is stored.
#[test]
fn measurements_outside_the_declared_range_are_refused_naming_the_variable() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, 3);
    let before = fmu.get_real("pos.x");
    assert_eq!(fmu.set_real("pos.x", 1e155), ERROR);
    let msg = fmu.last_error();
    assert!(
        msg.contains("`pos.x`") && msg.contains("1e5") && msg.contains("nothing was stored"),
        "{msg}"
    );
    assert_eq!(fmu.get_real("pos.x").to_bits(), before.to_bits());
    for (name, v) in [
        ("vel.y", 2e3),
        ("omega.z", -2e3),
        ("cmd.pos.x", 1e6),
        ("cmd.acc.z", 1e5),
    ] {
        assert!(vars::by_name(name)
            .unwrap()
            .range
            .is_some_and(|(lo, hi)| !(lo..=hi).contains(&v)));
    }
    assert_usable_after_reset(&mut fmu);
}

/// Each measurement input reaches the core field it names: with every component of a general attitude and
/// motion non-zero, the first tick's Real outputs are the core controller's, bit for bit, and changing any one
/// input changes them.
#[test]
fn every_measurement_input_reaches_the_core_field_it_names() {
    use nalgebra::{Quaternion, UnitQuaternion};
    let q = UnitQuaternion::from_quaternion(Quaternion::new(0.9, 0.1, -0.2, 0.3));
    let m: [f64; 13] = [
        0.03, -0.02, -0.05, 0.2, -0.1, 0.05, q.w, q.i, q.j, q.k, 0.02, -0.03, 0.04,
    ];
    let fmu_outputs = |m: &[f64; 13]| {
        let mut fmu = Fmu::new();
        fmu.initialize(|f| assert_eq!(f.set_reals(&MEASUREMENT, m), OK));
        fmu.outputs()
    };
    let expected = FunnelMRAC::flat::flatten(&core_first_tick(&m)).to_vec();
    let outputs = bits(&[fmu_outputs(&m)]);
    assert_eq!(outputs, bits(&[expected]), "the FMU's first tick is the core's");
    for (i, name) in MEASUREMENT.iter().enumerate() {
        let mut other = m;
        other[i] *= 1.01;
        if (6..10).contains(&i) {
            let n = other[6..10].iter().map(|x| x * x).sum::<f64>().sqrt();
            other[6..10].iter_mut().for_each(|x| *x /= n);
        }
        assert_ne!(bits(&[fmu_outputs(&other)]), outputs, "{name} changes nothing");
    }
}

/// A core refusal of a non-finite measurement or reference names the FMU inputs that feed the field. (The
/// FMU refuses such inputs when they are set or restored, so no flight reaches it: the table is checked here.)
#[test]
fn a_core_non_finite_field_is_reported_as_the_inputs_that_feed_it() {
    use funnel_mrac::StepError;
    use FunnelMRAC::resources::step_failure;
    for (field, inputs) in [
        ("position", "pos.*"),
        ("quaternion", "quat.*"),
        ("omega", "omega.*"),
        ("reference.acceleration", "cmd.acc.*"),
        ("reference.yaw", "cmd.yaw"),
    ] {
        let failure = step_failure(
            "fmi2DoStep",
            &StepError::NonFinite {
                field,
                value: f64::NAN,
            },
        );
        let expected = format!("fmi2DoStep: input {inputs} is not finite (NaN)");
        assert_eq!(failure.message, expected, "{field}");
    }
}

/// The refusal names the cause: of several non-finite outputs, the one of the earliest stage of the tick,
/// though the motors (the last stage, where a NaN reference spreads to) come first in the table.
#[test]
fn the_non_finite_output_named_is_of_the_earliest_stage() {
    use FunnelMRAC::flat::{first_non_finite, N_REAL_OUTPUTS};
    let mut flat = [0.0; N_REAL_OUTPUTS];
    assert_eq!(first_non_finite(&flat), None);
    for (name, value) in [
        ("motor.thrust[1]", f64::NAN),
        ("u.thrust", f64::INFINITY),
        ("adapt.norm.Kx", f64::NAN),
        ("funnel.eta", f64::NEG_INFINITY),
        ("error.norm", f64::NAN),
        ("user.yaw", f64::NAN),
        ("ref.pos.y", f64::NAN),
    ] {
        flat[flat_slot(name)] = value;
        let named = first_non_finite(&flat).map(|(n, _)| n);
        assert_eq!(named, Some(name), "after {name} = {value} became non-finite");
    }
}

/// Issue 11 finding 6: a forged state (valid checksum) whose reference-model state is absurd but finite
/// (no invariant bounds it) makes the next tick compute non-finite outputs: the step is refused with
/// fmi2Error naming the first non-finite quantity, and the outputs keep their last finite values — never a
/// NaN motor command with a success status. (An absurd η is refused on restore: restored_state.rs.)
#[test]
fn a_tick_with_non_finite_outputs_is_an_error_and_the_outputs_stay_finite() {
    let mut fmu = restored_forgery(|d| d.controller_state.as_mut().unwrap().outer.x_ref[0] = 1e200);
    let last = fmu.outputs();
    for k in 3..8 {
        hold(&fmu, &measurement(k));
        let before = fmu.get_state();
        let state_before = fmu.serialize(before);
        fmu.free_state(before);
        let status = fmu.do_step(H);
        let outputs = fmu.outputs();
        if status == ERROR {
            let msg = fmu.last_error();
            assert!(msg.contains("non-finite `"), "{msg}");
            assert_eq!(
                bits(&[outputs]),
                bits(&[last]),
                "the outputs keep their last finite values"
            );
            // The instance is in the error state now; everything else is as before the refused step.
            let after = fmu.get_state();
            let mut refused = FunnelMRAC::snapshot::decode(&fmu.serialize(after)).unwrap();
            fmu.free_state(after);
            let before = FunnelMRAC::snapshot::decode(&state_before).unwrap();
            refused.machine = before.machine;
            assert_eq!(
                format!("{refused:?}"),
                format!("{before:?}"),
                "the refused tick's state is not adopted"
            );
            return;
        }
        assert!(
            outputs.iter().all(|x| x.is_finite()),
            "tick {k} returned {status} with non-finite outputs"
        );
    }
    panic!("x_ref = 1e200 flew on: the forgery needs a stronger defect");
}

/// An instance 3 ticks into the mission, restored from a state forged by `forge` (valid checksum).
fn restored_forgery(forge: fn(&mut FunnelMRAC::model::ModelData)) -> Fmu {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, 3);
    let state = fmu.get_state();
    let mut snapshot = FunnelMRAC::snapshot::decode(&fmu.serialize(state)).unwrap();
    fmu.free_state(state);
    forge(&mut snapshot);
    let (status, forged) = fmu.deserialize(&FunnelMRAC::snapshot::encode(&snapshot));
    assert_eq!(status, OK, "the checksum is valid");
    assert_eq!(ffi::fmi2SetFMUstate(fmu.c, forged), OK, "{}", fmu.last_error());
    fmu.free_state(forged);
    fmu
}

/// A step of several ticks refused at a later one leaves no trace either: the ticks before it are rolled back
/// (state, outputs), and the message names the refused tick's time. The forgery, a yaw-shaper acceleration of
/// 1e200 rad/s² (finite, so restored), overflows the moments only after a few ticks.
#[test]
fn a_step_of_several_ticks_refused_at_a_later_tick_is_rolled_back() {
    let mut fmu = restored_forgery(|d| d.controller_state.as_mut().unwrap().yaw_shaper.offset[2] = 1e200);
    let (tc, h) = (fmu.time, 20.0 * H);
    hold(&fmu, &measurement(3));
    let last = fmu.outputs();
    let before = fmu.get_state();
    let state_before = FunnelMRAC::snapshot::decode(&fmu.serialize(before)).unwrap();
    fmu.free_state(before);
    assert_eq!(fmu.do_step(h), ERROR);
    let msg = fmu.last_error();
    let t: f64 = msg
        .split_once("the tick at t = ")
        .and_then(|(_, rest)| rest.split_once(" s")?.0.parse().ok())
        .unwrap_or_else(|| panic!("no tick time in {msg}"));
    assert!(
        t > tc + 0.5 * H && t < tc + h,
        "refused at t = {t}, not a later tick of [{tc}, {tc} + {h}]"
    );
    assert_eq!(
        bits(&[fmu.outputs()]),
        bits(&[last]),
        "the outputs are the last step's"
    );
    let after = fmu.get_state();
    let mut refused = FunnelMRAC::snapshot::decode(&fmu.serialize(after)).unwrap();
    fmu.free_state(after);
    refused.machine = state_before.machine;
    assert_eq!(
        format!("{refused:?}"),
        format!("{state_before:?}"),
        "the earlier ticks are rolled back"
    );
}

fn first_violation_status(warn_on_violation: Option<bool>) -> (Vec<c_int>, Fmu) {
    let mut fmu = Fmu::new();
    fmu.initialize(|f| {
        hold(f, &START_POINT);
        if let Some(on) = warn_on_violation {
            let vr = vr("funnel.warn_on_violation");
            assert_eq!(ffi::fmi2SetBoolean(f.c, &vr, 1, &c_int::from(on)), OK);
        }
    });
    let statuses = (0..80)
        .map(|_| {
            hold(&fmu, &START_POINT);
            fmu.do_step(H)
        })
        .collect();
    (statuses, fmu)
}

/// Issue 11 finding 4: `funnel.warn_on_violation = false` reports the violation as a logged event and
/// returns fmi2OK (for masters that stop at the first fmi2Warning); the default keeps fmi2Warning.
#[test]
fn warn_on_violation_false_turns_the_funnel_warning_into_an_event() {
    let (default, fmu) = first_violation_status(None);
    assert_eq!(
        default.iter().filter(|s| **s == WARNING).count(),
        1,
        "{default:?}"
    );
    let vr = vr("funnel.warn_on_violation");
    let mut on = 7;
    assert_eq!(ffi::fmi2GetBoolean(fmu.c, &vr, 1, &mut on), OK);
    assert_eq!(on, 1, "the default is true");

    let (quiet, fmu) = first_violation_status(Some(false));
    assert!(quiet.iter().all(|s| *s == OK), "{quiet:?}");
    let events: Vec<_> = fmu
        .log()
        .into_iter()
        .filter(|r| r.message.contains("funnel constraint violated"))
        .collect();
    assert!(
        events.len() == 1 && events[0].category == "logEvents" && events[0].status == OK,
        "{events:?}"
    );
    assert_eq!(ffi::fmi2GetBoolean(fmu.c, &vr, 1, &mut on), OK);
    assert_eq!(on, 0);
    assert_eq!(
        ffi::fmi2SetBoolean(fmu.c, &vr, 1, &1),
        ERROR,
        "a fixed parameter after initialization"
    );
}

/// Issue 11 finding 6: a forged state (valid checksum) is validated like an input on fmi2SetFMUstate:
/// absurd or non-finite inputs and a non-finite time are refused with fmi2Error (never a panic) naming what
/// is wrong, and the instance restores a good state afterwards. (Unknown enumeration values: the next test.)
#[test]
fn forged_states_are_validated_like_inputs() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, 3);
    let state = fmu.get_state();
    let good = FunnelMRAC::snapshot::decode(&fmu.serialize(state)).unwrap();
    let t = fmu.time;
    let expected = fmu.run(3, 5);
    type Forge = fn(&mut FunnelMRAC::model::ModelData);
    let forgeries: [(&str, Forge, &str); 6] = [
        ("pos.x = 1e155", |d| d.inputs.0[0] = 1e155, "`pos.x`"),
        ("vel.y = NaN", |d| d.inputs.0[4] = f64::NAN, "`vel.y`"),
        ("time = NaN", |d| d.time = f64::NAN, "time"),
        (
            "stopTime = inf",
            |d| d.stop_time = Some(f64::INFINITY),
            "its stopTime is inf",
        ),
        (
            "stopTime before startTime",
            |d| d.stop_time = Some(-1.0),
            "its stopTime is -1",
        ),
        (
            "an infinite thrust output",
            |d| d.output.as_mut().unwrap().thrust = f64::INFINITY,
            "`u.thrust`",
        ),
    ];
    for (label, forge, named) in forgeries {
        let mut forged = good.clone();
        forge(&mut forged);
        let (status, st) = fmu.deserialize(&FunnelMRAC::snapshot::encode(&forged));
        assert_eq!(status, OK, "{label}: the checksum is valid");
        assert_eq!(ffi::fmi2SetFMUstate(fmu.c, st), ERROR, "{label} was restored");
        assert_logged_error(&fmu, named);
        fmu.free_state(st);
        assert_eq!(
            ffi::fmi2SetFMUstate(fmu.c, state),
            OK,
            "{label}: the good state restores afterwards"
        );
        fmu.time = t;
        assert_eq!(bits(&fmu.run(3, 5)), bits(&expected), "{label}");
    }
    fmu.free_state(state);
}

/// The enumeration parameters are stored as the core's types, so a state cannot hold a value that is no item:
/// one is forged in the bytes (the byte where `reference = mission` and `= external` differ, set to 7, the
/// checksum resealed) and fmi2DeSerializeFMUstate refuses it with fmi2Error; a good state restores afterwards.
#[test]
fn a_state_with_an_unknown_enumeration_value_does_not_decode() {
    use FunnelMRAC::snapshot::{decode, encode};
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, 3);
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    let t = fmu.time;
    let expected = fmu.run(3, 5);
    let mut external = decode(&blob).unwrap();
    external.parameters.reference = FunnelMRAC::vars::ReferenceSource::External;
    let other = encode(&external);
    let payload_at = state_header_len();
    let differing: Vec<usize> = (payload_at..blob.len())
        .filter(|&i| blob[i] != other[i])
        .collect();
    assert_eq!(
        differing.len(),
        1,
        "the reference is one byte of the payload: {differing:?}"
    );
    let mut forged = blob.clone();
    forged[differing[0]] = 7;
    let crc = crc32fast::hash(&forged[payload_at..]);
    forged[payload_at - 4..payload_at].copy_from_slice(&crc.to_le_bytes());
    let (status, st) = fmu.deserialize(&forged);
    assert_eq!(status, ERROR, "a state with reference = 7 was accepted");
    assert!(st.is_null());
    assert!(
        fmu.last_error().contains("does not decode"),
        "{}",
        fmu.last_error()
    );
    assert_eq!(
        ffi::fmi2SetFMUstate(fmu.c, state),
        OK,
        "the good state restores afterwards"
    );
    fmu.time = t;
    assert_eq!(bits(&fmu.run(3, 5)), bits(&expected));
    fmu.free_state(state);
}
