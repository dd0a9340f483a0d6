//! The FMI 3.0 half of the memcheck driver: the same library's fmi3* functions, loaded with dlopen as an FMI 3.0
//! importer does — life cycles with and without Event Mode (every parameter type, the clock, steps, FMU states,
//! reset) and the illegal-call and corrupt-state cases.
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::Path;

use libloading::Library;

use FunnelMRAC::dialect::{instantiation_token, TICK_VR, TIME_VR};

use super::{expect, vr, ERROR, MEASUREMENT, OK, WARNING};

type C = *mut c_void;
type Vr = u32;
type LogFn = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// Function pointers copied out of one loaded library; valid while `_lib` is loaded (declared last).
pub struct Api3 {
    instantiate: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const Vr,
        usize,
        *mut c_void,
        Option<LogFn>,
        *const c_void,
    ) -> C,
    free_instance: unsafe extern "C" fn(C),
    debug_logging: unsafe extern "C" fn(C, bool, usize, *const *const c_char) -> c_int,
    enter: unsafe extern "C" fn(C, bool, f64, f64, bool, f64) -> c_int,
    exit: unsafe extern "C" fn(C) -> c_int,
    enter_event: unsafe extern "C" fn(C) -> c_int,
    enter_step: unsafe extern "C" fn(C) -> c_int,
    update: unsafe extern "C" fn(C, *mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
    set_clock: unsafe extern "C" fn(C, *const Vr, usize, *const u8) -> c_int,
    terminate: unsafe extern "C" fn(C) -> c_int,
    reset: unsafe extern "C" fn(C) -> c_int,
    set_float64: unsafe extern "C" fn(C, *const Vr, usize, *const f64, usize) -> c_int,
    get_float64: unsafe extern "C" fn(C, *const Vr, usize, *mut f64, usize) -> c_int,
    get_int32: unsafe extern "C" fn(C, *const Vr, usize, *mut i32, usize) -> c_int,
    set_int64: unsafe extern "C" fn(C, *const Vr, usize, *const i64, usize) -> c_int,
    get_int64: unsafe extern "C" fn(C, *const Vr, usize, *mut i64, usize) -> c_int,
    set_boolean: unsafe extern "C" fn(C, *const Vr, usize, *const u8, usize) -> c_int,
    get_boolean: unsafe extern "C" fn(C, *const Vr, usize, *mut u8, usize) -> c_int,
    set_string: unsafe extern "C" fn(C, *const Vr, usize, *const *const c_char, usize) -> c_int,
    get_string: unsafe extern "C" fn(C, *const Vr, usize, *mut *const c_char, usize) -> c_int,
    get_float32: unsafe extern "C" fn(C, *const Vr, usize, *mut f32, usize) -> c_int,
    do_step: unsafe extern "C" fn(C, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
    set_time: unsafe extern "C" fn(C, f64) -> c_int,
    get_state: unsafe extern "C" fn(C, *mut C) -> c_int,
    set_state: unsafe extern "C" fn(C, C) -> c_int,
    free_state: unsafe extern "C" fn(C, *mut C) -> c_int,
    state_size: unsafe extern "C" fn(C, C, *mut usize) -> c_int,
    serialize: unsafe extern "C" fn(C, C, *mut u8, usize) -> c_int,
    deserialize: unsafe extern "C" fn(C, *const u8, usize, *mut C) -> c_int,
    _lib: Library,
}

impl Api3 {
    pub fn load(path: &Path) -> Api3 {
        // SAFETY: the library is this project's FMU; its initialisers have no preconditions.
        let lib = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("dlopen {}: {e}", path.display()));
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the signatures are those of fmi3Functions.h.
                *unsafe { lib.get($name) }
                    .unwrap_or_else(|e| panic!("{}: {e}", String::from_utf8_lossy($name)))
            };
        }
        Api3 {
            instantiate: sym!(b"fmi3InstantiateCoSimulation"),
            free_instance: sym!(b"fmi3FreeInstance"),
            debug_logging: sym!(b"fmi3SetDebugLogging"),
            enter: sym!(b"fmi3EnterInitializationMode"),
            exit: sym!(b"fmi3ExitInitializationMode"),
            enter_event: sym!(b"fmi3EnterEventMode"),
            enter_step: sym!(b"fmi3EnterStepMode"),
            update: sym!(b"fmi3UpdateDiscreteStates"),
            set_clock: sym!(b"fmi3SetClock"),
            terminate: sym!(b"fmi3Terminate"),
            reset: sym!(b"fmi3Reset"),
            set_float64: sym!(b"fmi3SetFloat64"),
            get_float64: sym!(b"fmi3GetFloat64"),
            get_int32: sym!(b"fmi3GetInt32"),
            set_int64: sym!(b"fmi3SetInt64"),
            get_int64: sym!(b"fmi3GetInt64"),
            set_boolean: sym!(b"fmi3SetBoolean"),
            get_boolean: sym!(b"fmi3GetBoolean"),
            set_string: sym!(b"fmi3SetString"),
            get_string: sym!(b"fmi3GetString"),
            get_float32: sym!(b"fmi3GetFloat32"),
            do_step: sym!(b"fmi3DoStep"),
            set_time: sym!(b"fmi3SetTime"),
            get_state: sym!(b"fmi3GetFMUState"),
            set_state: sym!(b"fmi3SetFMUState"),
            free_state: sym!(b"fmi3FreeFMUState"),
            state_size: sym!(b"fmi3SerializedFMUStateSize"),
            serialize: sym!(b"fmi3SerializeFMUState"),
            deserialize: sym!(b"fmi3DeserializeFMUState"),
            _lib: lib,
        }
    }
}

/// Counts the logger's calls.
static mut LOGGED: usize = 0;

unsafe extern "C" fn count(_: *mut c_void, status: c_int, _: *const c_char, text: *const c_char) {
    // SAFETY: the driver is single-threaded; the FMU passes a NUL-terminated message.
    unsafe {
        LOGGED += 1;
        if std::env::var_os("MEMCHECK_VERBOSE").is_some() {
            eprintln!(
                "[fmi3 {status}] {}",
                std::ffi::CStr::from_ptr(text).to_string_lossy()
            );
        }
    }
}

fn logged() -> usize {
    // SAFETY: the driver is single-threaded.
    unsafe { LOGGED }
}

pub struct Setup3 {
    pub path: CString,
    pub name: CString,
    pub token: CString,
}

impl Setup3 {
    pub fn new(resources: &Path) -> Self {
        Self {
            path: CString::new(format!("{}/", resources.display())).expect("no NUL in the path"),
            name: CString::new("memcheck3").expect("no NUL"),
            token: CString::new(instantiation_token()).expect("no NUL"),
        }
    }

    /// # Safety
    /// `api` is loaded.
    unsafe fn instantiate(&self, api: &Api3, event_mode: bool) -> C {
        let c = (api.instantiate)(
            self.name.as_ptr(),
            self.token.as_ptr(),
            self.path.as_ptr(),
            false,
            false,
            event_mode,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(count),
            std::ptr::null(),
        );
        assert!(!c.is_null(), "fmi3InstantiateCoSimulation returned NULL");
        c
    }
}

/// One tick's step: (status, eventHandlingNeeded).
unsafe fn step(api: &Api3, c: C, t: f64) -> (c_int, bool) {
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    let status = (api.do_step)(
        c,
        t,
        0.005,
        false,
        &mut event,
        &mut terminate,
        &mut early,
        &mut last,
    );
    (status, event)
}

unsafe fn serialized(api: &Api3, c: C, state: C) -> Vec<u8> {
    let mut size = 0;
    expect(
        "fmi3SerializedFMUStateSize",
        (api.state_size)(c, state, &mut size),
        &[OK],
    );
    let mut blob = vec![0u8; size];
    expect(
        "fmi3SerializeFMUState",
        (api.serialize)(c, state, blob.as_mut_ptr(), size),
        &[OK],
    );
    blob
}

/// One full life cycle; with Event Mode on odd `k`.
///
/// # Safety
/// `api` is loaded; the calls follow FMI 3.0.
pub unsafe fn life_cycle(api: &Api3, setup: &Setup3, k: usize) {
    let event_mode = k % 2 == 1;
    let c = setup.instantiate(api, event_mode);
    let on = [c"logEvents".as_ptr()];
    expect(
        "fmi3SetDebugLogging",
        (api.debug_logging)(c, true, 1, on.as_ptr()),
        &[OK],
    );
    // Every parameter type, in instantiated mode.
    let enums = [vr("controller"), vr("reference")];
    expect(
        "fmi3SetInt64",
        (api.set_int64)(c, enums.as_ptr(), 2, [1 + (k % 2) as i64, 1].as_ptr(), 2),
        &[OK],
    );
    let warn = vr("funnel.warn_on_violation");
    expect("fmi3SetBoolean", (api.set_boolean)(c, &warn, 1, &1u8, 1), &[OK]);
    let gains = vr("gains_file");
    let empty = c"".as_ptr();
    expect("fmi3SetString", (api.set_string)(c, &gains, 1, &empty, 1), &[OK]);
    let mass = vr("vehicle.mass");
    expect("fmi3SetFloat64", (api.set_float64)(c, &mass, 1, &2.025, 1), &[OK]);
    expect(
        "fmi3EnterInitializationMode",
        (api.enter)(c, false, 0.0, 0.0, true, 21.5),
        &[OK],
    );
    let inputs: Vec<Vr> = MEASUREMENT.iter().map(|n| vr(n)).collect();
    let hover = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    expect(
        "fmi3SetFloat64",
        (api.set_float64)(c, inputs.as_ptr(), inputs.len(), hover.as_ptr(), 7),
        &[OK],
    );
    expect("fmi3ExitInitializationMode", (api.exit)(c), &[OK, WARNING]);
    let outputs = [vr("motor.thrust[1]"), vr("u.thrust"), TIME_VR];
    let mut values = [0.0; 3];
    let (mut state, mut t) = (std::ptr::null_mut(), 0.0);
    for i in 0..20 {
        if event_mode {
            expect("fmi3SetClock", (api.set_clock)(c, &TICK_VR, 1, &1u8), &[OK]);
            let (mut a, mut b, mut d, mut e, mut f, mut next) = (false, false, false, false, false, 0.0);
            expect(
                "fmi3UpdateDiscreteStates",
                (api.update)(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut next),
                &[OK],
            );
            expect("fmi3EnterStepMode", (api.enter_step)(c), &[OK]);
        }
        let (status, event) = step(api, c, t);
        expect("fmi3DoStep", status, &[OK, WARNING]);
        assert_eq!(event, event_mode, "eventHandlingNeeded at a tick");
        t += 0.005;
        expect(
            "fmi3GetFloat64",
            (api.get_float64)(c, outputs.as_ptr(), 3, values.as_mut_ptr(), 3),
            &[OK],
        );
        let mut case = 0;
        let case_vr = vr("funnel.case");
        expect(
            "fmi3GetInt32",
            (api.get_int32)(c, &case_vr, 1, &mut case, 1),
            &[OK],
        );
        if i == 10 {
            expect("fmi3GetFMUState", (api.get_state)(c, &mut state), &[OK]);
        }
        if event_mode {
            expect("fmi3EnterEventMode", (api.enter_event)(c), &[OK]);
        }
    }
    let mut items = [0i64; 2];
    expect(
        "fmi3GetInt64",
        (api.get_int64)(c, enums.as_ptr(), 2, items.as_mut_ptr(), 2),
        &[OK],
    );
    let mut flag = 0u8;
    expect(
        "fmi3GetBoolean",
        (api.get_boolean)(c, &warn, 1, &mut flag, 1),
        &[OK],
    );
    let mut text: *const c_char = std::ptr::null();
    expect(
        "fmi3GetString",
        (api.get_string)(c, &gains, 1, &mut text, 1),
        &[OK],
    );
    // The state saved at step 10: restore it directly, then through its serialized form.
    let blob = serialized(api, c, state);
    expect("fmi3SetFMUState", (api.set_state)(c, state), &[OK]);
    let mut decoded = std::ptr::null_mut();
    expect(
        "fmi3DeserializeFMUState",
        (api.deserialize)(c, blob.as_ptr(), blob.len(), &mut decoded),
        &[OK],
    );
    expect("fmi3SetFMUState", (api.set_state)(c, decoded), &[OK]);
    // Overwrite the state in place (a non-NULL pointer is reused), then free both.
    expect("fmi3GetFMUState", (api.get_state)(c, &mut state), &[OK]);
    expect("fmi3FreeFMUState", (api.free_state)(c, &mut state), &[OK]);
    expect("fmi3FreeFMUState", (api.free_state)(c, &mut decoded), &[OK]);
    if k.is_multiple_of(3) {
        expect("fmi3Terminate", (api.terminate)(c), &[OK]);
    }
    expect("fmi3Reset", (api.reset)(c), &[OK]);
    (api.free_instance)(c);
}

/// An illegal call: what it is, and the call.
type Case<'a> = (&'static str, Box<dyn Fn() -> c_int + 'a>);

/// (c) The illegal-call and corrupt-state cases: each returns fmi3Error and logs why, and leaks nothing.
///
/// # Safety
/// `api` is loaded.
pub unsafe fn illegal(api: &Api3, setup: &Setup3) {
    let c = setup.instantiate(api, true);
    expect(
        "fmi3EnterInitializationMode",
        (api.enter)(c, false, 0.0, 0.0, false, 0.0),
        &[OK],
    );
    expect("fmi3ExitInitializationMode", (api.exit)(c), &[OK, WARNING]);
    let cases: [Case; 5] = [
        ("fmi3DoStep in Event Mode", Box::new(|| step(api, c, 0.0).0)),
        (
            "fmi3GetFloat32 of a Float64",
            Box::new(|| (api.get_float32)(c, &0, 1, &mut 0.0, 1)),
        ),
        (
            "fmi3GetFloat64 of an unknown vr",
            Box::new(|| (api.get_float64)(c, &999, 1, &mut 0.0, 1)),
        ),
        (
            "fmi3SetTime (Model Exchange)",
            Box::new(|| (api.set_time)(c, 1.0)),
        ),
        (
            "fmi3DeserializeFMUState of garbage",
            Box::new(|| {
                let mut state = std::ptr::null_mut();
                (api.deserialize)(c, [7u8; 40].as_ptr(), 40, &mut state)
            }),
        ),
    ];
    for (what, call) in cases {
        expect("fmi3Reset", (api.reset)(c), &[OK]);
        expect(
            "fmi3EnterInitializationMode",
            (api.enter)(c, false, 0.0, 0.0, false, 0.0),
            &[OK],
        );
        expect("fmi3ExitInitializationMode", (api.exit)(c), &[OK, WARNING]);
        let before = logged();
        expect(what, call(), &[ERROR]);
        assert!(logged() > before, "{what}: fmi3Error without a log message");
    }
    (api.free_instance)(c);
    // A wrong token: NULL, logged.
    let before = logged();
    let bad = (api.instantiate)(
        setup.name.as_ptr(),
        c"{0}".as_ptr(),
        setup.path.as_ptr(),
        false,
        false,
        false,
        false,
        std::ptr::null(),
        0,
        std::ptr::null_mut(),
        Some(count),
        std::ptr::null(),
    );
    assert!(
        bad.is_null() && logged() > before,
        "a wrong instantiationToken is refused and logged"
    );
}
