//! The 34 exported `fmi2*` functions of FMI 2.0 Co-Simulation and their C types.
//!
//! Every function taking an instance goes through [`guarded`]: instance pointer check, the state-machine
//! guard, `catch_unwind` (a panic becomes fmi2Fatal and never unwinds into the master), logging of every
//! failure, and the Error/Fatal state transitions. Pointer-to-slice conversion is the only other unsafe
//! code; the behaviour lives in [`crate::model`].
#![allow(non_snake_case)]
// The signatures are fixed by fmi2Functions.h: the pointer arguments are the C master's, checked for NULL
// here, and their validity is the master's FMI obligation. Rust callers (the tests) use them as C does.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::machine::{Func, MachineState};
use crate::model::{self, Failure, FmiResult, LogSink, Logger, Model, Snapshot, Status};
use crate::snapshot;
use crate::vars::{self, LogCategory};

pub type Fmi2Component = *mut c_void;
pub type Fmi2FmuState = *mut c_void;
pub type Fmi2Status = c_int;
pub type Fmi2Boolean = c_int;
pub type Fmi2ValueReference = c_uint;

pub const FMI2_TRUE: Fmi2Boolean = 1;
pub const FMI2_COSIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: variadic, `message` is a printf format.
pub type LoggerFn = unsafe extern "C" fn(
    component_environment: *mut c_void,
    instance_name: *const c_char,
    status: Fmi2Status,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi2CallbackFunctions` (layout fixed by fmi2FunctionTypes.h).
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

/// The fmi2StatusKind values this FMU answers (DoStepStatus 0 and PendingStatus 1 only concern
/// asynchronous steps, which it never runs).
const STATUS_KIND_LAST_SUCCESSFUL_TIME: c_int = 2;
const STATUS_KIND_TERMINATED: c_int = 3;

/// The master's logger, copied at fmi2Instantiate (the callback struct is only valid during that call).
struct CLogSink {
    logger: LoggerFn,
    environment: *mut c_void,
    instance_name: CString,
}

// SAFETY: FMI lets the master call an instance from any thread (one at a time), and the logger callback
// with its environment pointer is the master's, valid for the instance's lifetime on every such thread.
unsafe impl Send for CLogSink {}

fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).expect("NUL bytes were replaced")
}

impl LogSink for CLogSink {
    fn log(&self, status: Status, category: LogCategory, message: &str) {
        // `#` starts a value-reference escape in FMI messages; a literal one is written `##`.
        let message = c_string(&message.replace('#', "##"));
        let category = c_string(category.name());
        // SAFETY: the logger is the master's callback; "%s" with one C string argument matches the
        // printf contract, so no `%` in the text is ever interpreted.
        unsafe {
            (self.logger)(
                self.environment,
                self.instance_name.as_ptr(),
                status as Fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

const INSTANCE_MAGIC: u64 = 0x464d_5241_4349_4e53; // "FMRACINS"
const STATE_MAGIC: u64 = 0x464d_5241_4353_5441; // "FMRACSTA"

/// What an `fmi2Component` points to.
pub struct Instance {
    magic: u64,
    pub model: Model,
    /// Strings returned by fmi2GetString stay valid until the next call on this instance.
    string_buffer: Vec<CString>,
}

/// What an `fmi2FMUstate` points to.
struct StateBox {
    magic: u64,
    snapshot: Snapshot,
}

/// Runs one FMI call on an instance: pointer check, guard, panic barrier, logging, state transitions.
///
/// Public (hidden) so that the crate's tests can show that a panicking body becomes fmi2Fatal.
#[doc(hidden)]
pub fn guarded(
    c: Fmi2Component,
    name: &str,
    func: Func,
    body: impl FnOnce(&mut Instance) -> FmiResult,
) -> Fmi2Status {
    let ptr = c as *mut Instance;
    // SAFETY: a non-null component is a pointer returned by fmi2Instantiate and not yet freed (the
    // master's obligation); the magic number catches pointers that never were an instance.
    if ptr.is_null() || unsafe { (*ptr).magic } != INSTANCE_MAGIC {
        return Status::Error as Fmi2Status;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see above; the master does not call one instance from two threads at once.
        let inst = unsafe { &mut *ptr };
        inst.model.guard(func, name)?;
        body(inst)
    }));
    // SAFETY: the instance outlives the call; after a panic its data may be inconsistent, but it is
    // only read to log and to enter the fatal state.
    let inst = unsafe { &mut *ptr };
    let status = match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(failure)) => {
            let category = if failure.status == Status::Fatal {
                LogCategory::StatusFatal
            } else if failure.status == Status::Discard {
                LogCategory::StatusWarning
            } else {
                LogCategory::StatusError
            };
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.model.logger.log(failure.status, category, &failure.message)
            }));
            failure.status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.model.logger.log(
                    Status::Fatal,
                    LogCategory::StatusFatal,
                    &format!("{name}: internal error (panic: {what}); the instance is unusable, free it"),
                )
            }));
            Status::Fatal
        }
    };
    inst.model.after_call(status);
    status as Fmi2Status
}

/// A slice from a C array; NULL is fine only when `n == 0`.
///
/// # Safety
/// A non-null `ptr` must point to `n` valid elements that stay alive and unaliased for `'a`.
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str, function: &str) -> FmiResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::error(format!(
            "{function}: {what} is NULL but {n} elements were announced"
        )));
    }
    Ok(std::slice::from_raw_parts(ptr, n))
}

/// # Safety
/// As for [`slice`], for writing.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str, function: &str) -> FmiResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(Failure::error(format!(
            "{function}: {what} is NULL but {n} elements were announced"
        )));
    }
    Ok(std::slice::from_raw_parts_mut(ptr, n))
}

/// # Safety
/// A non-null `ptr` must be a NUL-terminated string.
unsafe fn string_arg(ptr: *const c_char, what: &str, function: &str) -> FmiResult<String> {
    if ptr.is_null() {
        return Err(Failure::error(format!("{function}: {what} is NULL")));
    }
    CStr::from_ptr(ptr)
        .to_str()
        .map(str::to_string)
        .map_err(|_| Failure::error(format!("{function}: {what} is not valid UTF-8")))
}

// -------------------------------------------------------------------------------------------------
// Inquiry

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

// -------------------------------------------------------------------------------------------------
// Life cycle

fn instantiate(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    logging_on: Fmi2Boolean,
) -> Option<Box<Instance>> {
    // SAFETY: a non-null `functions` points to the master's callback struct, valid during this call;
    // the logger pointer and environment are copied out of it.
    let callbacks = unsafe { functions.as_ref() };
    // SAFETY: the master passes NUL-terminated strings (or NULL).
    let instance_name = unsafe { string_arg(name, "instanceName", "fmi2Instantiate") }.ok();
    let sink = callbacks.and_then(|cb| {
        cb.logger.map(|logger| CLogSink {
            logger,
            environment: cb.component_environment,
            instance_name: c_string(instance_name.as_deref().unwrap_or("?")),
        })
    });
    let fail = |sink: Option<CLogSink>, message: String| {
        if let Some(sink) = sink {
            sink.log(Status::Error, LogCategory::StatusError, &message);
        }
        None
    };
    let instance_name = match instance_name {
        Some(n) if !n.is_empty() => n,
        _ => {
            return fail(
                sink,
                "fmi2Instantiate: instanceName must be a non-empty string".into(),
            )
        }
    };
    if fmu_type != FMI2_COSIMULATION {
        return fail(
            sink,
            format!(
                "fmi2Instantiate: fmuType {fmu_type} requested; this FMU implements Co-Simulation (1) only"
            ),
        );
    }
    // SAFETY: as above.
    let given = match unsafe { string_arg(guid, "fmuGUID", "fmi2Instantiate") } {
        Ok(g) => g,
        Err(f) => return fail(sink, f.message),
    };
    if given != vars::guid() {
        return fail(
            sink,
            format!(
                "fmi2Instantiate: wrong GUID {given}: this binary implements {}; the modelDescription.xml does not belong to this library",
                vars::guid()
            ),
        );
    }
    let mut warnings = Vec::new();
    // SAFETY: as above.
    let resources = match unsafe { string_arg(resource_location, "fmuResourceLocation", "fmi2Instantiate") } {
        Ok(uri) => {
            let path = model::resources_from_uri(&uri);
            if path.is_none() {
                warnings.push(format!(
                    "fmuResourceLocation \"{uri}\" is not a local file: URI; the built-in default files will be used"
                ));
            }
            path
        }
        Err(_) => None,
    };
    let logger = Logger::new(
        sink.map(|s| Box::new(s) as Box<dyn LogSink>),
        logging_on == FMI2_TRUE,
    );
    let model = Model::new(instance_name, resources, logger);
    for w in warnings {
        model.logger.warning(&w);
    }
    Some(Box::new(Instance {
        magic: INSTANCE_MAGIC,
        model,
        string_buffer: Vec::new(),
    }))
}

#[no_mangle]
pub extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        instantiate(
            instance_name,
            fmu_type,
            fmu_guid,
            fmu_resource_location,
            functions,
            logging_on,
        )
    }));
    match made {
        Ok(Some(instance)) => Box::into_raw(instance) as Fmi2Component,
        _ => std::ptr::null_mut(),
    }
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let status = guarded(c, "fmi2FreeInstance", Func::FreeInstance, |inst| {
        inst.model.logger.event("freeing the instance");
        Ok(Status::Ok)
    });
    if status <= Status::Warning as Fmi2Status || status == Status::Fatal as Fmi2Status {
        let ptr = c as *mut Instance;
        // SAFETY: `guarded` verified the pointer; it came from Box::into_raw in fmi2Instantiate.
        // Clearing the magic first makes a second free of the same pointer fail the check (best effort).
        let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
            (*ptr).magic = 0;
            drop(Box::from_raw(ptr));
        }));
    }
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    guarded(c, "fmi2SetDebugLogging", Func::SetDebugLogging, |inst| {
        // SAFETY: the master passes `n_categories` category strings.
        let ptrs = unsafe { slice(categories, n_categories, "categories", "fmi2SetDebugLogging") }?;
        let names = ptrs
            .iter()
            // SAFETY: each entry is a NUL-terminated string.
            .map(|p| unsafe { string_arg(*p, "a category", "fmi2SetDebugLogging") })
            .collect::<FmiResult<Vec<_>>>()?;
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        inst.model
            .logger
            .set_debug_logging(logging_on == FMI2_TRUE, &refs)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    guarded(c, "fmi2SetupExperiment", Func::SetupExperiment, |inst| {
        let stop = (stop_time_defined == FMI2_TRUE).then_some(stop_time);
        inst.model.setup_experiment(start_time, stop)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    guarded(
        c,
        "fmi2EnterInitializationMode",
        Func::EnterInitializationMode,
        |inst| inst.model.enter_initialization_mode(),
    )
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    guarded(
        c,
        "fmi2ExitInitializationMode",
        Func::ExitInitializationMode,
        |inst| inst.model.exit_initialization_mode(),
    )
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    guarded(c, "fmi2Terminate", Func::Terminate, |inst| inst.model.terminate())
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    guarded(c, "fmi2Reset", Func::Reset, |inst| inst.model.reset())
}

// -------------------------------------------------------------------------------------------------
// Get / Set

#[no_mangle]
pub extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    guarded(c, "fmi2GetReal", Func::GetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements.
        let (vrs, values) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2GetReal")?,
                slice_mut(value, nvr, "value", "fmi2GetReal")?,
            )
        };
        inst.model.get_real(vrs, values)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut c_int,
) -> Fmi2Status {
    guarded(c, "fmi2GetInteger", Func::GetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements.
        let (vrs, values) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2GetInteger")?,
                slice_mut(value, nvr, "value", "fmi2GetInteger")?,
            )
        };
        inst.model.get_integer(vrs, values)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2Boolean,
) -> Fmi2Status {
    guarded(c, "fmi2GetBoolean", Func::GetValues, |inst| {
        // SAFETY: the master passes an array of `nvr` elements.
        let vrs = unsafe { slice(vr, nvr, "vr", "fmi2GetBoolean")? };
        inst.model.check_boolean("fmi2GetBoolean", vrs)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut *const c_char,
) -> Fmi2Status {
    guarded(c, "fmi2GetString", Func::GetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements.
        let (vrs, values) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2GetString")?,
                slice_mut(value, nvr, "value", "fmi2GetString")?,
            )
        };
        let strings = inst.model.get_string(vrs)?;
        inst.string_buffer = strings.iter().map(|s| c_string(s)).collect();
        for (out, s) in values.iter_mut().zip(&inst.string_buffer) {
            *out = s.as_ptr();
        }
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    guarded(c, "fmi2SetReal", Func::SetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements.
        let (vrs, values) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2SetReal")?,
                slice(value, nvr, "value", "fmi2SetReal")?,
            )
        };
        inst.model.set_real(vrs, values)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const c_int,
) -> Fmi2Status {
    guarded(c, "fmi2SetInteger", Func::SetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements.
        let (vrs, values) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2SetInteger")?,
                slice(value, nvr, "value", "fmi2SetInteger")?,
            )
        };
        inst.model.set_integer(vrs, values)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2Status {
    guarded(c, "fmi2SetBoolean", Func::SetValues, |inst| {
        // SAFETY: the master passes an array of `nvr` elements.
        let vrs = unsafe { slice(vr, nvr, "vr", "fmi2SetBoolean")? };
        inst.model.check_boolean("fmi2SetBoolean", vrs)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const *const c_char,
) -> Fmi2Status {
    guarded(c, "fmi2SetString", Func::SetValues, |inst| {
        // SAFETY: the master passes arrays of `nvr` elements, each a NUL-terminated string.
        let (vrs, ptrs) = unsafe {
            (
                slice(vr, nvr, "vr", "fmi2SetString")?,
                slice(value, nvr, "value", "fmi2SetString")?,
            )
        };
        let values = ptrs
            .iter()
            .zip(vrs)
            .map(|(p, vr)| {
                let what = format!("the value for value reference {vr}");
                // SAFETY: as above.
                unsafe { string_arg(*p, &what, "fmi2SetString") }
            })
            .collect::<FmiResult<Vec<_>>>()?;
        inst.model.set_string(vrs, &values)
    })
}

// -------------------------------------------------------------------------------------------------
// FMU state

/// # Safety
/// `state` must be NULL or a pointer returned by fmi2GetFMUstate/fmi2DeSerializeFMUstate and not freed.
unsafe fn state_ref<'a>(state: Fmi2FmuState, function: &str) -> FmiResult<&'a StateBox> {
    let ptr = state as *const StateBox;
    if ptr.is_null() || (*ptr).magic != STATE_MAGIC {
        return Err(Failure::error(format!(
            "{function}: FMUstate is not a state of this FMU (NULL or freed)"
        )));
    }
    Ok(&*ptr)
}

#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    guarded(c, "fmi2GetFMUstate", Func::FmuState, |inst| {
        if state.is_null() {
            return Err(Failure::error("fmi2GetFMUstate: the FMUstate pointer is NULL"));
        }
        let snapshot = inst.model.snapshot();
        // SAFETY: `state` points to the master's fmi2FMUstate variable.
        let existing = unsafe { *state } as *mut StateBox;
        if existing.is_null() {
            let boxed = Box::new(StateBox {
                magic: STATE_MAGIC,
                snapshot,
            });
            // SAFETY: as above.
            unsafe { *state = Box::into_raw(boxed) as Fmi2FmuState };
        } else {
            // A non-NULL state is one we returned earlier: FMI says to overwrite it in place.
            // SAFETY: checked by state_ref; exclusive because the master hands it back to us.
            unsafe {
                state_ref(existing as Fmi2FmuState, "fmi2GetFMUstate")?;
                (*existing).snapshot = snapshot;
            }
        }
        inst.model
            .logger
            .event(&format!("FMU state saved at t = {} s", inst.model.time()));
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    guarded(c, "fmi2SetFMUstate", Func::FmuState, |inst| {
        // SAFETY: the master passes a state it got from this FMU.
        let saved = unsafe { state_ref(state, "fmi2SetFMUstate") }?;
        inst.model.restore(&saved.snapshot)
    })
}

#[no_mangle]
pub extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    guarded(c, "fmi2FreeFMUstate", Func::FmuState, |_inst| {
        if state.is_null() {
            return Ok(Status::Ok);
        }
        // SAFETY: `state` points to the master's fmi2FMUstate variable.
        let ptr = unsafe { *state };
        if ptr.is_null() {
            return Ok(Status::Ok);
        }
        // SAFETY: checked by state_ref; the box came from Box::into_raw here.
        unsafe {
            state_ref(ptr, "fmi2FreeFMUstate")?;
            let boxed = ptr as *mut StateBox;
            (*boxed).magic = 0;
            drop(Box::from_raw(boxed));
            *state = std::ptr::null_mut();
        }
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    guarded(c, "fmi2SerializedFMUstateSize", Func::FmuState, |_inst| {
        // SAFETY: the master passes a state it got from this FMU.
        let saved = unsafe { state_ref(state, "fmi2SerializedFMUstateSize") }?;
        if size.is_null() {
            return Err(Failure::error("fmi2SerializedFMUstateSize: size is NULL"));
        }
        let n = snapshot::encode(&saved.snapshot).len();
        // SAFETY: `size` points to the master's size_t.
        unsafe { *size = n };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut u8,
    size: usize,
) -> Fmi2Status {
    guarded(c, "fmi2SerializeFMUstate", Func::FmuState, |_inst| {
        // SAFETY: the master passes a state it got from this FMU.
        let saved = unsafe { state_ref(state, "fmi2SerializeFMUstate") }?;
        let blob = snapshot::encode(&saved.snapshot);
        if size != blob.len() {
            return Err(Failure::error(format!(
                "fmi2SerializeFMUstate: the buffer has {size} bytes, the state needs exactly {} (ask fmi2SerializedFMUstateSize)",
                blob.len()
            )));
        }
        // SAFETY: the master passes a buffer of `size` bytes.
        let out = unsafe { slice_mut(bytes, size, "serializedState", "fmi2SerializeFMUstate") }?;
        out.copy_from_slice(&blob);
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const u8,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    guarded(c, "fmi2DeSerializeFMUstate", Func::FmuState, |inst| {
        if state.is_null() {
            return Err(Failure::error(
                "fmi2DeSerializeFMUstate: the FMUstate pointer is NULL",
            ));
        }
        // SAFETY: the master passes a buffer of `size` bytes.
        let blob = unsafe { slice(bytes, size, "serializedState", "fmi2DeSerializeFMUstate") }?;
        let snapshot = snapshot::decode(blob).map_err(|e| {
            Failure::error(format!(
                "fmi2DeSerializeFMUstate: the {size}-byte state was rejected: {}",
                e.0
            ))
        })?;
        // A fresh state every time: the incoming value may be uninitialized.
        let boxed = Box::new(StateBox {
            magic: STATE_MAGIC,
            snapshot,
        });
        // SAFETY: `state` points to the master's fmi2FMUstate variable.
        unsafe { *state = Box::into_raw(boxed) as Fmi2FmuState };
        inst.model.logger.event("FMU state deserialized");
        Ok(Status::Ok)
    })
}

// -------------------------------------------------------------------------------------------------
// Unsupported optional functions

fn unsupported(function: &str, why: &str) -> FmiResult {
    Err(Failure::error(format!(
        "{function} is not supported by this FMU ({why})"
    )))
}

#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _v_unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    guarded(
        c,
        "fmi2GetDirectionalDerivative",
        Func::GetDirectionalDerivative,
        |_| {
            unsupported(
                "fmi2GetDirectionalDerivative",
                "providesDirectionalDerivative = false",
            )
        },
    )
}

#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    guarded(
        c,
        "fmi2SetRealInputDerivatives",
        Func::SetRealInputDerivatives,
        |_| unsupported("fmi2SetRealInputDerivatives", "canInterpolateInputs = false"),
    )
}

#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    guarded(
        c,
        "fmi2GetRealOutputDerivatives",
        Func::GetRealOutputDerivatives,
        |_| unsupported("fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder = 0"),
    )
}

// -------------------------------------------------------------------------------------------------
// Co-Simulation stepping and status

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Fmi2Status {
    guarded(c, "fmi2DoStep", Func::DoStep, |inst| {
        inst.model
            .do_step(current_communication_point, communication_step_size)
    })
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    guarded(c, "fmi2CancelStep", Func::CancelStep, |_| {
        unsupported("fmi2CancelStep", "steps are never asynchronous")
    })
}

fn discard(function: &str, kind: c_int) -> FmiResult {
    Err(Failure {
        status: Status::Discard,
        message: format!(
            "{function}: status kind {kind} is not available (this FMU answers fmi2LastSuccessfulTime via fmi2GetRealStatus and fmi2Terminated via fmi2GetBooleanStatus)"
        ),
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetStatus(c: Fmi2Component, kind: c_int, _value: *mut Fmi2Status) -> Fmi2Status {
    guarded(c, "fmi2GetStatus", Func::GetStatus, |_| {
        discard("fmi2GetStatus", kind)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(c: Fmi2Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    guarded(c, "fmi2GetRealStatus", Func::GetStatus, |inst| {
        if kind != STATUS_KIND_LAST_SUCCESSFUL_TIME {
            return discard("fmi2GetRealStatus", kind);
        }
        if value.is_null() {
            return Err(Failure::error("fmi2GetRealStatus: value is NULL"));
        }
        // SAFETY: `value` points to the master's fmi2Real.
        unsafe { *value = inst.model.time() };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(c: Fmi2Component, kind: c_int, _value: *mut c_int) -> Fmi2Status {
    guarded(c, "fmi2GetIntegerStatus", Func::GetStatus, |_| {
        discard("fmi2GetIntegerStatus", kind)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetBooleanStatus(c: Fmi2Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
    guarded(c, "fmi2GetBooleanStatus", Func::GetStatus, |_| {
        if kind != STATUS_KIND_TERMINATED {
            return discard("fmi2GetBooleanStatus", kind);
        }
        if value.is_null() {
            return Err(Failure::error("fmi2GetBooleanStatus: value is NULL"));
        }
        // The slave never ends the simulation on its own.
        // SAFETY: `value` points to the master's fmi2Boolean.
        unsafe { *value = 0 };
        Ok(Status::Ok)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    guarded(c, "fmi2GetStringStatus", Func::GetStatus, |_| {
        discard("fmi2GetStringStatus", kind)
    })
}

/// The state of an instance, for tests.
#[doc(hidden)]
pub fn machine_state(c: Fmi2Component) -> Option<MachineState> {
    let ptr = c as *const Instance;
    // SAFETY: as in `guarded`.
    if ptr.is_null() || unsafe { (*ptr).magic } != INSTANCE_MAGIC {
        return None;
    }
    // SAFETY: as above.
    Some(unsafe { (*ptr).model.machine() })
}
