//! The memcheck driver (`make memcheck` runs it under valgrind): loads the released library with dlopen, as a
//! master does, and exercises it through its FMI 2.0 and its FMI 3.0 functions (`fmi3.rs`) — (a) full instance
//! life cycles with every parameter type and the FMU-state functions, (b) load/unload cycles of the library,
//! (c) illegal calls and corrupt states. valgrind, not this
//! program, decides pass or fail (errors and definitely/indirectly lost bytes fail the run); the program only
//! aborts when a call returns a status other than the one FMI prescribes, so a silent misbehaviour is no pass.
//!
//! Usage: memcheck <path to FunnelMRAC.so> [cycles] [loads]
mod fmi3;

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};

use libloading::Library;

use fmu_tools::package::resource_files;
use FunnelMRAC::ffi::{CallbackFunctions, LoggerFn};
use FunnelMRAC::vars;

type C = *mut c_void;
type Vr = u32;

const OK: c_int = 0;
const WARNING: c_int = 1;
const ERROR: c_int = 3;

/// Function pointers copied out of one loaded library; valid while `_lib` is loaded (declared last so it is
/// dropped last).
struct Api {
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const CallbackFunctions,
        c_int,
        c_int,
    ) -> C,
    free_instance: unsafe extern "C" fn(C),
    debug_logging: unsafe extern "C" fn(C, c_int, usize, *const *const c_char) -> c_int,
    setup: unsafe extern "C" fn(C, c_int, f64, f64, c_int, f64) -> c_int,
    enter: unsafe extern "C" fn(C) -> c_int,
    exit: unsafe extern "C" fn(C) -> c_int,
    terminate: unsafe extern "C" fn(C) -> c_int,
    reset: unsafe extern "C" fn(C) -> c_int,
    set_real: unsafe extern "C" fn(C, *const Vr, usize, *const f64) -> c_int,
    get_real: unsafe extern "C" fn(C, *const Vr, usize, *mut f64) -> c_int,
    set_integer: unsafe extern "C" fn(C, *const Vr, usize, *const c_int) -> c_int,
    get_integer: unsafe extern "C" fn(C, *const Vr, usize, *mut c_int) -> c_int,
    set_boolean: unsafe extern "C" fn(C, *const Vr, usize, *const c_int) -> c_int,
    get_boolean: unsafe extern "C" fn(C, *const Vr, usize, *mut c_int) -> c_int,
    set_string: unsafe extern "C" fn(C, *const Vr, usize, *const *const c_char) -> c_int,
    get_string: unsafe extern "C" fn(C, *const Vr, usize, *mut *const c_char) -> c_int,
    do_step: unsafe extern "C" fn(C, f64, f64, c_int) -> c_int,
    get_state: unsafe extern "C" fn(C, *mut C) -> c_int,
    set_state: unsafe extern "C" fn(C, C) -> c_int,
    free_state: unsafe extern "C" fn(C, *mut C) -> c_int,
    state_size: unsafe extern "C" fn(C, C, *mut usize) -> c_int,
    serialize: unsafe extern "C" fn(C, C, *mut u8, usize) -> c_int,
    deserialize: unsafe extern "C" fn(C, *const u8, usize, *mut C) -> c_int,
    _lib: Library,
}

impl Api {
    fn load(path: &Path) -> Api {
        // SAFETY: the library is this project's FMU; its initialisers have no preconditions.
        let lib = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("dlopen {}: {e}", path.display()));
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the signatures are those of fmi2Functions.h.
                *unsafe { lib.get($name) }
                    .unwrap_or_else(|e| panic!("{}: {e}", String::from_utf8_lossy($name)))
            };
        }
        Api {
            instantiate: sym!(b"fmi2Instantiate"),
            free_instance: sym!(b"fmi2FreeInstance"),
            debug_logging: sym!(b"fmi2SetDebugLogging"),
            setup: sym!(b"fmi2SetupExperiment"),
            enter: sym!(b"fmi2EnterInitializationMode"),
            exit: sym!(b"fmi2ExitInitializationMode"),
            terminate: sym!(b"fmi2Terminate"),
            reset: sym!(b"fmi2Reset"),
            set_real: sym!(b"fmi2SetReal"),
            get_real: sym!(b"fmi2GetReal"),
            set_integer: sym!(b"fmi2SetInteger"),
            get_integer: sym!(b"fmi2GetInteger"),
            set_boolean: sym!(b"fmi2SetBoolean"),
            get_boolean: sym!(b"fmi2GetBoolean"),
            set_string: sym!(b"fmi2SetString"),
            get_string: sym!(b"fmi2GetString"),
            do_step: sym!(b"fmi2DoStep"),
            get_state: sym!(b"fmi2GetFMUstate"),
            set_state: sym!(b"fmi2SetFMUstate"),
            free_state: sym!(b"fmi2FreeFMUstate"),
            state_size: sym!(b"fmi2SerializedFMUstateSize"),
            serialize: sym!(b"fmi2SerializeFMUstate"),
            deserialize: sym!(b"fmi2DeSerializeFMUstate"),
            _lib: lib,
        }
    }
}

/// Counts the logger's calls, so that the illegal-call cases can check that each failure was explained.
static mut LOGGED: usize = 0;

/// The logger's non-variadic twin (the FMU calls it as `(env, name, status, category, "%s", text)`; on
/// x86-64 System V such a variadic call reaches a callee with the same fixed parameters unchanged).
unsafe extern "C" fn count(
    _: *mut c_void,
    _: *const c_char,
    status: c_int,
    _: *const c_char,
    _: *const c_char,
    text: *const c_char,
) {
    // SAFETY: the driver is single-threaded; the FMU passes a NUL-terminated message.
    unsafe {
        LOGGED += 1;
        if std::env::var_os("MEMCHECK_VERBOSE").is_some() {
            eprintln!("[{status}] {}", std::ffi::CStr::from_ptr(text).to_string_lossy());
        }
    }
}

fn logged() -> usize {
    // SAFETY: the driver is single-threaded.
    unsafe { LOGGED }
}

type PlainLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, *const c_char);

fn callbacks() -> CallbackFunctions {
    CallbackFunctions {
        // SAFETY: see `count`.
        logger: Some(unsafe { std::mem::transmute::<PlainLogger, LoggerFn>(count) }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn vr(name: &str) -> Vr {
    vars::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

#[track_caller]
fn expect(what: &str, status: c_int, allowed: &[c_int]) {
    assert!(
        allowed.contains(&status),
        "{what} returned {status}, expected one of {allowed:?}"
    );
}

struct Setup {
    uri: CString,
    name: CString,
    guid: CString,
    callbacks: CallbackFunctions,
}

impl Setup {
    fn instantiate(&self, api: &Api) -> C {
        // SAFETY: valid NUL-terminated strings and a valid callback struct.
        let c = unsafe {
            (api.instantiate)(
                self.name.as_ptr(),
                1,
                self.guid.as_ptr(),
                self.uri.as_ptr(),
                &self.callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        c
    }
}

const MEASUREMENT: [&str; 7] = ["pos.x", "pos.y", "pos.z", "quat.w", "quat.x", "quat.y", "quat.z"];

/// (a) One full life cycle.
///
/// # Safety
/// `api` is loaded; the calls follow FMI 2.0.
unsafe fn life_cycle(api: &Api, setup: &Setup, k: usize) {
    let c = setup.instantiate(api);
    let on = [c"logEvents".as_ptr()];
    expect(
        "fmi2SetDebugLogging",
        (api.debug_logging)(c, 1, 1, on.as_ptr()),
        &[OK],
    );
    // Every parameter type, in instantiated mode.
    let controller = [vr("controller"), vr("reference")];
    expect(
        "fmi2SetInteger",
        (api.set_integer)(c, controller.as_ptr(), 2, [1 + (k % 2) as c_int, 1].as_ptr()),
        &[OK],
    );
    let warn = vr("funnel.warn_on_violation");
    expect(
        "fmi2SetBoolean",
        (api.set_boolean)(c, &warn, 1, &(k as c_int % 2)),
        &[OK],
    );
    let files = [vr("gains_file"), vr("mission_file")];
    let names = [c"".as_ptr(), c"".as_ptr()];
    expect(
        "fmi2SetString",
        (api.set_string)(c, files.as_ptr(), 2, names.as_ptr()),
        &[OK],
    );
    let (gains, starts): (Vec<Vr>, Vec<f64>) = vars::variables()
        .iter()
        .filter_map(|v| match (v.causality, &v.start) {
            (vars::Causality::Parameter, Some(vars::Start::Real(x))) => Some((v.vr, *x)),
            _ => None,
        })
        .unzip();
    assert!(!gains.is_empty(), "the FMU has Real parameters");
    expect(
        "fmi2SetReal(parameters)",
        (api.set_real)(c, gains.as_ptr(), gains.len(), starts.as_ptr()),
        &[OK],
    );
    expect("fmi2SetupExperiment", (api.setup)(c, 0, 0.0, 0.0, 1, 10.0), &[OK]);
    expect("fmi2EnterInitializationMode", (api.enter)(c), &[OK]);
    let vrs: Vec<Vr> = MEASUREMENT.iter().map(|n| vr(n)).collect();
    let values = [0.03, -0.02, -0.05, 1.0, 0.0, 0.0, 0.0];
    expect(
        "fmi2SetReal",
        (api.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
        &[OK],
    );
    expect("fmi2ExitInitializationMode", (api.exit)(c), &[OK, WARNING]);
    let outputs: Vec<Vr> = vars::variables()
        .iter()
        .filter(|v| v.causality == vars::Causality::Output && v.ty == vars::VarType::Real)
        .map(|v| v.vr)
        .collect();
    let mut out = vec![0.0; outputs.len()];
    let mut t = 0.0;
    let mut step = |n: usize, t: &mut f64| {
        for _ in 0..n {
            expect("fmi2DoStep", (api.do_step)(c, *t, 0.005, 1), &[OK, WARNING]);
            *t += 0.005;
            expect(
                "fmi2GetReal",
                (api.get_real)(c, outputs.as_ptr(), outputs.len(), out.as_mut_ptr()),
                &[OK],
            );
        }
    };
    step(3, &mut t);
    let (mut ints, mut bools) = ([0; 2], [0; 1]);
    expect(
        "fmi2GetInteger",
        (api.get_integer)(c, controller.as_ptr(), 2, ints.as_mut_ptr()),
        &[OK],
    );
    expect(
        "fmi2GetBoolean",
        (api.get_boolean)(c, &warn, 1, bools.as_mut_ptr()),
        &[OK],
    );
    let mut strings = [std::ptr::null(); 2];
    expect(
        "fmi2GetString",
        (api.get_string)(c, files.as_ptr(), 2, strings.as_mut_ptr()),
        &[OK],
    );
    // FMU state: get, serialise, deserialise, set, free.
    let mut state: C = std::ptr::null_mut();
    expect("fmi2GetFMUstate", (api.get_state)(c, &mut state), &[OK]);
    step(2, &mut t);
    expect("fmi2GetFMUstate (update)", (api.get_state)(c, &mut state), &[OK]);
    let bytes = serialized(api, c, state);
    let size = bytes.len();
    let mut restored: C = std::ptr::null_mut();
    expect(
        "fmi2DeSerializeFMUstate",
        (api.deserialize)(c, bytes.as_ptr(), size, &mut restored),
        &[OK],
    );
    expect("fmi2SetFMUstate", (api.set_state)(c, restored), &[OK]);
    step(2, &mut t);
    expect("fmi2FreeFMUstate", (api.free_state)(c, &mut state), &[OK]);
    expect("fmi2FreeFMUstate", (api.free_state)(c, &mut restored), &[OK]);
    expect("fmi2Terminate", (api.terminate)(c), &[OK]);
    expect("fmi2Reset", (api.reset)(c), &[OK]);
    // After a reset the instance is usable again (the parameters are back at their start values).
    expect(
        "fmi2SetupExperiment after reset",
        (api.setup)(c, 0, 0.0, 0.0, 0, 0.0),
        &[OK],
    );
    (api.free_instance)(c);
}

/// How far [`fresh`] brings a new instance.
#[derive(Clone, Copy)]
enum Mode {
    Instantiated,
    Initialization,
    Stepping,
}

/// A new instance in `mode` (an error puts an instance into the error state, so each illegal case gets one).
///
/// # Safety
/// `api` is loaded.
/// The serialized bytes of an FMU state (fmi2SerializedFMUstateSize, then fmi2SerializeFMUstate).
unsafe fn serialized(api: &Api, c: C, state: C) -> Vec<u8> {
    let mut size = 0;
    expect(
        "fmi2SerializedFMUstateSize",
        (api.state_size)(c, state, &mut size),
        &[OK],
    );
    let mut bytes = vec![0u8; size];
    expect(
        "fmi2SerializeFMUstate",
        (api.serialize)(c, state, bytes.as_mut_ptr(), size),
        &[OK],
    );
    bytes
}

unsafe fn fresh(api: &Api, setup: &Setup, mode: Mode) -> C {
    let c = setup.instantiate(api);
    if matches!(mode, Mode::Initialization | Mode::Stepping) {
        expect("fmi2SetupExperiment", (api.setup)(c, 0, 0.0, 0.0, 0, 0.0), &[OK]);
        expect("fmi2EnterInitializationMode", (api.enter)(c), &[OK]);
    }
    if matches!(mode, Mode::Stepping) {
        expect("fmi2ExitInitializationMode", (api.exit)(c), &[OK, WARNING]);
    }
    c
}

/// (c) Illegal calls and corrupt states: each must fail with fmi2Error and be logged.
///
/// # Safety
/// `api` is loaded.
unsafe fn illegal(api: &Api, setup: &Setup) {
    let refused = |what: &str, mode: Mode, call: &dyn Fn(C) -> c_int| {
        let c = fresh(api, setup, mode);
        let before = logged();
        expect(what, call(c), &[ERROR]);
        assert!(logged() > before, "{what} failed without a log message");
        (api.free_instance)(c);
    };
    let before = logged();
    let wrong = c"{not-the-guid}";
    let c = (api.instantiate)(
        setup.name.as_ptr(),
        1,
        wrong.as_ptr(),
        setup.uri.as_ptr(),
        &setup.callbacks,
        0,
        0,
    );
    assert!(
        c.is_null() && logged() > before,
        "a wrong GUID must be refused and logged"
    );
    let c = (api.instantiate)(
        std::ptr::null(),
        1,
        setup.guid.as_ptr(),
        std::ptr::null(),
        &setup.callbacks,
        0,
        0,
    );
    assert!(c.is_null(), "a NULL instance name must be refused");

    use Mode::*;
    refused("fmi2DoStep in instantiated", Instantiated, &|c| {
        (api.do_step)(c, 0.0, 0.005, 1)
    });
    refused("fmi2DoStep in initialization mode", Initialization, &|c| {
        (api.do_step)(c, 0.0, 0.005, 1)
    });
    refused("fmi2GetReal in instantiated", Instantiated, &|c| {
        (api.get_real)(c, &0, 1, &mut 0.0)
    });
    refused("fmi2GetReal of an unknown value reference", Stepping, &|c| {
        (api.get_real)(c, &999_999, 1, &mut 0.0)
    });
    refused("fmi2SetReal with NULL values", Stepping, &|c| {
        (api.set_real)(c, &vr("pos.x"), 1, std::ptr::null())
    });
    refused("fmi2SetReal(NaN)", Stepping, &|c| {
        (api.set_real)(c, &vr("pos.x"), 1, &f64::NAN)
    });
    refused("fmi2SetReal(1e155)", Stepping, &|c| {
        (api.set_real)(c, &vr("pos.x"), 1, &1e155)
    });
    refused("fmi2SetInteger with a non-item", Instantiated, &|c| {
        (api.set_integer)(c, &vr("controller"), 1, &77)
    });
    refused("fmi2SetString(NULL string)", Instantiated, &|c| {
        (api.set_string)(c, &vr("gains_file"), 1, [std::ptr::null()].as_ptr())
    });
    refused("initialisation with a missing gains file", Instantiated, &|c| {
        let missing = [c"/nonexistent/gains.json".as_ptr()];
        expect(
            "fmi2SetString",
            (api.set_string)(c, &vr("gains_file"), 1, missing.as_ptr()),
            &[OK],
        );
        expect("fmi2SetupExperiment", (api.setup)(c, 0, 0.0, 0.0, 0, 0.0), &[OK]);
        match (api.enter)(c) {
            OK => (api.exit)(c),
            refused => refused,
        }
    });
    refused("fmi2DoStep at the wrong communication point", Stepping, &|c| {
        (api.do_step)(c, 1.0, 0.005, 1)
    });
    refused("fmi2DoStep with a negative step", Stepping, &|c| {
        (api.do_step)(c, 0.0, -0.005, 1)
    });
    refused("fmi2SetFMUstate(NULL)", Stepping, &|c| {
        (api.set_state)(c, std::ptr::null_mut())
    });

    // Corrupt blobs: truncated at several lengths, and bytes flipped throughout.
    let c = fresh(api, setup, Stepping);
    expect("fmi2DoStep", (api.do_step)(c, 0.0, 0.005, 1), &[OK, WARNING]);
    let mut state: C = std::ptr::null_mut();
    expect("fmi2GetFMUstate", (api.get_state)(c, &mut state), &[OK]);
    let bytes = serialized(api, c, state);
    let size = bytes.len();
    expect("fmi2FreeFMUstate", (api.free_state)(c, &mut state), &[OK]);
    let mut null_state: C = std::ptr::null_mut();
    expect(
        "fmi2FreeFMUstate(NULL)",
        (api.free_state)(c, &mut null_state),
        &[OK],
    );
    (api.free_instance)(c);
    let short = bytes.clone();
    refused("fmi2SerializeFMUstate into a short buffer", Stepping, &|c| {
        let mut state: C = std::ptr::null_mut();
        expect("fmi2GetFMUstate", (api.get_state)(c, &mut state), &[OK]);
        let mut out = short.clone();
        let status = (api.serialize)(c, state, out.as_mut_ptr(), out.len() / 2);
        expect("fmi2FreeFMUstate", (api.free_state)(c, &mut state), &[OK]);
        status
    });
    let mut corrupt: Vec<Vec<u8>> = [0, 1, 7, 16, size / 2, size - 1]
        .iter()
        .map(|&n| bytes[..n].to_vec())
        .collect();
    for at in (0..size).step_by((size / 32).max(1)) {
        let mut bad = bytes.clone();
        bad[at] ^= 0x5a;
        corrupt.push(bad);
    }
    for bad in &corrupt {
        refused("fmi2DeSerializeFMUstate of a corrupt state", Instantiated, &|c| {
            let mut forged: C = std::ptr::null_mut();
            let status = (api.deserialize)(c, bad.as_ptr(), bad.len(), &mut forged);
            assert!(forged.is_null(), "a refused state must not be returned");
            status
        });
    }
}

fn resources() -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("funnel-mrac-memcheck-{}", std::process::id()))
        .join("resources");
    for (path, bytes) in resource_files() {
        let target = dir.join(path);
        std::fs::create_dir_all(target.parent().expect("a resource has a folder")).expect("temporary folder");
        std::fs::write(target, bytes).expect("resource written");
    }
    dir
}

fn main() {
    let mut args = std::env::args().skip(1);
    let library = PathBuf::from(
        args.next()
            .expect("usage: memcheck <FunnelMRAC.so> [cycles] [loads]"),
    );
    let cycles: usize = args
        .next()
        .map_or(200, |a| a.parse().expect("cycles: a whole number"));
    let loads: usize = args
        .next()
        .map_or(20, |a| a.parse().expect("loads: a whole number"));
    let dir = resources();
    let setup = Setup {
        uri: CString::new(format!("file://{}", dir.display())).expect("no NUL in the path"),
        name: CString::new("memcheck").expect("no NUL"),
        guid: CString::new(vars::guid()).expect("no NUL"),
        callbacks: callbacks(),
    };
    let setup3 = fmi3::Setup3::new(&dir);
    {
        let api = Api::load(&library);
        let api3 = fmi3::Api3::load(&library);
        for k in 0..cycles {
            // SAFETY: the library is loaded for the whole loop.
            unsafe {
                life_cycle(&api, &setup, k);
                fmi3::life_cycle(&api3, &setup3, k);
            }
        }
        // SAFETY: as above.
        unsafe {
            illegal(&api, &setup);
            fmi3::illegal(&api3, &setup3);
        }
    }
    // (b) Every load runs one life cycle (the first also the illegal-call cases), then unloads: a process-global allocation
    // inside the library that nothing releases shows up as lost bytes per load.
    for k in 0..loads {
        let api = Api::load(&library);
        let api3 = fmi3::Api3::load(&library);
        // SAFETY: `api` and `api3` keep the library loaded for these calls.
        unsafe {
            life_cycle(&api, &setup, k);
            fmi3::life_cycle(&api3, &setup3, k);
            if k == 0 {
                illegal(&api, &setup);
                fmi3::illegal(&api3, &setup3);
            }
        }
        // To find where a leak per load comes from: unloaded code has no symbols in valgrind's report.
        if std::env::var_os("MEMCHECK_KEEP_LOADED").is_some() {
            std::mem::forget(api);
            std::mem::forget(api3);
        }
    }
    let _ = std::fs::remove_dir_all(dir.parent().expect("a temporary folder"));
    println!("memcheck driver: {cycles} life cycles and {loads} load/unload cycles, each through FMI 2.0 and FMI 3.0, with the illegal-call and corrupt-state cases, completed");
}
