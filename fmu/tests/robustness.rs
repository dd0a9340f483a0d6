//! Hostile hosts, moved from tests/python/test_fmu_robustness.py: NULL or odd arguments to fmi2Instantiate,
//! NULL arrays and short buffers, resource locations that need percent-decoding, relative file
//! parameters, read-back, and per-instance resources. (NULL instances: lifecycle.rs.)
mod common;

use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};

use common::*;
use FunnelMRAC::ffi::{self, CallbackFunctions};
use FunnelMRAC::vars;

fn no_callbacks() -> CallbackFunctions {
    CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    }
}

#[test]
fn instantiate_with_null_or_missing_arguments_returns_null_or_a_usable_instance() {
    let name = CString::new("x").unwrap();
    let guid = CString::new(vars::guid()).unwrap();
    let resources = resources_dir();
    let uri = CString::new(file_uri(&resources)).unwrap();
    let callbacks = no_callbacks();
    let instantiate =
        |name: *const c_char, guid: *const c_char, uri: *const c_char, cb: *const CallbackFunctions| {
            ffi::fmi2Instantiate(name, 1, guid, uri, cb, 0, 1)
        };
    assert!(
        instantiate(null(), guid.as_ptr(), uri.as_ptr(), &callbacks).is_null(),
        "NULL instance name"
    );
    assert!(
        instantiate(name.as_ptr(), null(), uri.as_ptr(), &callbacks).is_null(),
        "NULL GUID"
    );
    let usable = [
        (
            "NULL resource location",
            instantiate(name.as_ptr(), guid.as_ptr(), null(), &callbacks),
        ),
        (
            "NULL callbacks",
            instantiate(name.as_ptr(), guid.as_ptr(), uri.as_ptr(), null()),
        ),
        (
            "callbacks without a logger",
            instantiate(name.as_ptr(), guid.as_ptr(), uri.as_ptr(), &callbacks),
        ),
    ];
    for (label, c) in usable {
        assert!(!c.is_null(), "{label}");
        let run = [
            ffi::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            ffi::fmi2EnterInitializationMode(c),
            ffi::fmi2ExitInitializationMode(c),
            ffi::fmi2DoStep(c, 0.0, H, 1),
        ];
        assert!(run.iter().all(|s| *s <= WARNING), "{label}: {run:?}");
        assert_eq!(
            ffi::fmi2DoStep(c, 5.0, H, 1),
            ERROR,
            "{label}: an illegal step, logged to nobody"
        );
        ffi::fmi2FreeInstance(c);
    }
    let _ = std::fs::remove_dir_all(resources.parent().unwrap());
}

#[test]
fn null_arrays_and_short_buffers_are_errors_and_the_instance_stays_usable() {
    let mut fmu = Fmu::new();
    let (vr, svr) = (vr("pos.x"), vr("gains_file"));
    type Call = Box<dyn Fn(&Fmu, ffi::Fmi2FmuState) -> i32>;
    let calls: Vec<(&str, Call)> = vec![
        (
            "fmi2GetReal(vr = NULL, nvr = 5)",
            Box::new(move |f, _| ffi::fmi2GetReal(f.c, null(), 5, &mut 0.0)),
        ),
        (
            "fmi2GetReal(value = NULL)",
            Box::new(move |f, _| ffi::fmi2GetReal(f.c, &vr, 1, null_mut())),
        ),
        (
            "fmi2SetReal(value = NULL)",
            Box::new(move |f, _| ffi::fmi2SetReal(f.c, &vr, 1, null())),
        ),
        (
            "fmi2GetString(value = NULL)",
            Box::new(move |f, _| ffi::fmi2GetString(f.c, &svr, 1, null_mut())),
        ),
        (
            "fmi2GetFMUstate(NULL)",
            Box::new(|f, _| ffi::fmi2GetFMUstate(f.c, null_mut())),
        ),
        (
            "fmi2SetFMUstate(NULL)",
            Box::new(|f, _| ffi::fmi2SetFMUstate(f.c, null_mut())),
        ),
        (
            "fmi2SerializedFMUstateSize(size = NULL)",
            Box::new(|f, s| ffi::fmi2SerializedFMUstateSize(f.c, s, null_mut())),
        ),
        (
            "fmi2SerializeFMUstate(short buffer)",
            Box::new(|f, s| {
                let mut short = vec![0u8; f.serialize(s).len() / 2];
                ffi::fmi2SerializeFMUstate(f.c, s, short.as_mut_ptr(), short.len())
            }),
        ),
        (
            "fmi2DeSerializeFMUstate(bytes = NULL)",
            Box::new(|f, _| ffi::fmi2DeSerializeFMUstate(f.c, null(), 16, &mut null_mut())),
        ),
        (
            "fmi2SetDebugLogging(categories = NULL, n = 2)",
            Box::new(|f, _| ffi::fmi2SetDebugLogging(f.c, 1, 2, null())),
        ),
    ];
    for (label, call) in calls {
        fmu.initialize(|_| {});
        fmu.run(0, 3);
        let state = fmu.get_state();
        assert_eq!(call(&fmu, state), ERROR, "{label}");
        fmu.free_state(state);
        assert_eq!(fmu.reset(), OK);
    }
    fmu.initialize(|_| {});
    assert!(
        fmu.run(0, 3).iter().flatten().all(|x| x.is_finite()),
        "usable afterwards"
    );
}

/// The instance's resources/ sits in a directory named with spaces, `,`, `%`, `&` and `ü` (see
/// `common::resources_dir`): the FMU percent-decodes the URI and flies its shipped defaults exactly like
/// the copy built into the library (an instance without a resource location).
#[test]
fn resources_in_an_oddly_named_directory_are_found() {
    let mut odd = Fmu::new();
    assert!(odd.resources.to_str().unwrap().contains("100% odd & ü"));
    odd.initialize(|_| {});
    assert!(odd.messages(WARNING).is_empty(), "{:?}", odd.messages(WARNING));
    let name = CString::new("builtin").unwrap();
    let guid = CString::new(vars::guid()).unwrap();
    let builtin = ffi::fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), null(), 0, 0);
    assert_eq!(ffi::fmi2SetupExperiment(builtin, 0, 0.0, 0.0, 1, 21.5), OK);
    assert_eq!(ffi::fmi2EnterInitializationMode(builtin), OK);
    let inputs: Vec<u32> = MEASUREMENT.iter().map(|n| vr(n)).collect();
    assert_eq!(
        ffi::fmi2SetReal(builtin, inputs.as_ptr(), 13, measurement(0).as_ptr()),
        OK
    );
    assert!(ffi::fmi2ExitInitializationMode(builtin) <= WARNING);
    let outputs = real_output_vrs();
    let mut row = vec![0.0; outputs.len()];
    for (k, expected) in odd.run(0, 20).into_iter().enumerate() {
        assert_eq!(
            ffi::fmi2SetReal(builtin, inputs.as_ptr(), 13, measurement(k).as_ptr()),
            OK
        );
        assert!(ffi::fmi2DoStep(builtin, k as f64 * H, H, 0) <= WARNING);
        assert_eq!(
            ffi::fmi2GetReal(builtin, outputs.as_ptr(), outputs.len(), row.as_mut_ptr()),
            OK
        );
        assert_eq!(bits(&[row.clone()]), bits(&[expected]), "tick {k}");
    }
    ffi::fmi2FreeInstance(builtin);
}

#[test]
fn a_relative_gains_file_is_found_in_resources_and_parameters_read_back_as_set() {
    let mut explicit = Fmu::new();
    let absolute = explicit
        .resources
        .join("gains/classical.json")
        .to_str()
        .unwrap()
        .to_string();
    explicit.initialize(|f| {
        assert_eq!(f.set_integer("controller", 2), OK);
        assert_eq!(f.set_string("gains_file", &absolute), OK);
        assert_eq!(f.set_real("funnel.u_max", 44.0), OK);
    });
    let mut relative = Fmu::new();
    relative.initialize(|f| {
        assert_eq!(f.set_integer("controller", 2), OK);
        assert_eq!(f.set_string("gains_file", "gains/classical.json"), OK);
    });
    assert_eq!(bits(&explicit.run(0, 50)), bits(&relative.run(0, 50)));
    assert_eq!(explicit.get_string("gains_file"), absolute);
    assert_eq!(explicit.get_integer("controller"), 2);
    assert_eq!(explicit.get_real("funnel.u_max"), 44.0);
    assert_eq!(explicit.get_string("mission_file"), "");
}

/// Nothing is cached per process: one instance whose resources/gains/funnel.json asks for 3 kg, between
/// two with the shipped 2.025 kg.
#[test]
fn each_instance_reads_the_defaults_from_its_own_resources() {
    let mut nominal = Fmu::new();
    let mut heavy = Fmu::new();
    let mut nominal_again = Fmu::new();
    let path = heavy.resources.join("gains/funnel.json");
    let mut gains: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    gains["vehicle"]["mass"] = 3.0.into();
    std::fs::write(&path, gains.to_string()).unwrap();
    let column = real_output_vrs()
        .iter()
        .position(|v| *v == vr("u.thrust"))
        .unwrap();
    let mut thrust = Vec::new();
    for fmu in [&mut nominal, &mut heavy, &mut nominal_again] {
        fmu.initialize(|_| {});
        thrust.push((fmu.get_real("vehicle.mass"), fmu.run(0, 5)[4][column]));
    }
    assert_eq!([thrust[0].0, thrust[1].0, thrust[2].0], [2.025, 3.0, 2.025]);
    assert!(
        thrust[1].1 > thrust[0].1 + 5.0 && thrust[2].1 == thrust[0].1,
        "u.thrust per instance: {thrust:?}"
    );
}
