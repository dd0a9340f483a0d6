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

use crate::logging::{Failure, FmiResult, LogSink, Logger, Status};
use crate::machine::{Func, MachineState};
use crate::model::{Model, Snapshot};
use crate::resources::resources_from_uri;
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
        let category = c_string(category.into());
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
        return Err(Failure::error(format!("{function}: {what} is NULL but {n} elements were announced")));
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
        return Err(Failure::error(format!("{function}: {what} is NULL but {n} elements were announced")));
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

/// An exported function that takes an instance: its name is written once and reaches the guard (and the
/// body, as `$name`) through `stringify!`.
macro_rules! export {
    ($(#[$doc:meta])* fn $f:ident($c:ident $(, $arg:ident: $ty:ty)* $(,)?) as $func:ident,
     |$inst:pat_param, $name:ident| $body:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub extern "C" fn $f($c: Fmi2Component $(, $arg: $ty)*) -> Fmi2Status {
            guarded($c, stringify!($f), Func::$func, |$inst| {
                let $name = stringify!($f);
                $body
            })
        }
    };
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
        _ => return fail(sink, "fmi2Instantiate: instanceName must be a non-empty string".into()),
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
            let path = resources_from_uri(&uri);
            if path.is_none() {
                warnings.push(format!(
                    "fmuResourceLocation \"{uri}\" is not a local file: URI; the built-in default files will be used"
                ));
            }
            path
        }
        Err(_) => None,
    };
    let logger = Logger::new(sink.map(|s| Box::new(s) as Box<dyn LogSink>), logging_on == FMI2_TRUE);
    let model = Model::new(instance_name, resources, logger);
    for w in warnings {
        model.logger.warning(&w);
    }
    Some(Box::new(Instance { magic: INSTANCE_MAGIC, model, string_buffer: Vec::new() }))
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
        instantiate(instance_name, fmu_type, fmu_guid, fmu_resource_location, functions, logging_on)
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

export!(fn fmi2SetDebugLogging(c, logging_on: Fmi2Boolean, n: usize, categories: *const *const c_char)
    as SetDebugLogging, |inst, name| {
    // SAFETY: the master passes `n` category strings, each NUL-terminated.
    let ptrs = unsafe { slice(categories, n, "categories", name) }?;
    let names = ptrs
        .iter()
        .map(|p| unsafe { string_arg(*p, "a category", name) })
        .collect::<FmiResult<Vec<_>>>()?;
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    inst.model.logger.set_debug_logging(logging_on == FMI2_TRUE, &refs)
});

export!(fn fmi2SetupExperiment(c, _tolerance_defined: Fmi2Boolean, _tolerance: f64, start_time: f64,
    stop_time_defined: Fmi2Boolean, stop_time: f64) as SetupExperiment, |inst, _name| {
    let stop = (stop_time_defined == FMI2_TRUE).then_some(stop_time);
    inst.model.setup_experiment(start_time, stop)
});

export!(fn fmi2EnterInitializationMode(c) as EnterInitializationMode,
    |inst, _name| inst.model.enter_initialization_mode());
export!(fn fmi2ExitInitializationMode(c) as ExitInitializationMode,
    |inst, _name| inst.model.exit_initialization_mode());
export!(fn fmi2Terminate(c) as Terminate, |inst, _name| inst.model.terminate());
export!(fn fmi2Reset(c) as Reset, |inst, _name| inst.model.reset());

// -------------------------------------------------------------------------------------------------
// Get / Set

/// fmi2Get{Real,Integer} and fmi2Set{Real,Integer}: two arrays of `nvr` elements and one model call.
macro_rules! values {
    ($f:ident, $func:ident, $ptr:ty, $slice:ident, $method:ident) => {
        export!(fn $f(c, vr: *const Fmi2ValueReference, nvr: usize, value: $ptr) as $func, |inst, name| {
            // SAFETY: the master passes arrays of `nvr` elements.
            let (vrs, values) = unsafe { (slice(vr, nvr, "vr", name)?, $slice(value, nvr, "value", name)?) };
            inst.model.$method(vrs, values)
        });
    };
}
values!(fmi2GetReal, GetValues, *mut f64, slice_mut, get_real);
values!(fmi2GetInteger, GetValues, *mut c_int, slice_mut, get_integer);
values!(fmi2SetReal, SetValues, *const f64, slice, set_real);
values!(fmi2SetInteger, SetValues, *const c_int, slice, set_integer);

export!(fn fmi2GetBoolean(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *mut Fmi2Boolean)
    as GetValues, |inst, name| {
    // SAFETY: the master passes an array of `nvr` elements.
    let vrs = unsafe { slice(vr, nvr, "vr", name)? };
    inst.model.check_boolean(name, vrs)
});

export!(fn fmi2SetBoolean(c, vr: *const Fmi2ValueReference, nvr: usize, _value: *const Fmi2Boolean)
    as SetValues, |inst, name| {
    // SAFETY: the master passes an array of `nvr` elements.
    let vrs = unsafe { slice(vr, nvr, "vr", name)? };
    inst.model.check_boolean(name, vrs)
});

export!(fn fmi2GetString(c, vr: *const Fmi2ValueReference, nvr: usize, value: *mut *const c_char)
    as GetValues, |inst, name| {
    // SAFETY: the master passes arrays of `nvr` elements.
    let (vrs, values) = unsafe { (slice(vr, nvr, "vr", name)?, slice_mut(value, nvr, "value", name)?) };
    let strings = inst.model.get_string(vrs)?;
    inst.string_buffer = strings.iter().map(|s| c_string(s)).collect();
    for (out, s) in values.iter_mut().zip(&inst.string_buffer) {
        *out = s.as_ptr();
    }
    Ok(Status::Ok)
});

export!(fn fmi2SetString(c, vr: *const Fmi2ValueReference, nvr: usize, value: *const *const c_char)
    as SetValues, |inst, name| {
    // SAFETY: the master passes arrays of `nvr` elements, each a NUL-terminated string.
    let (vrs, ptrs) = unsafe { (slice(vr, nvr, "vr", name)?, slice(value, nvr, "value", name)?) };
    let values = ptrs
        .iter()
        .zip(vrs)
        .map(|(p, vr)| unsafe { string_arg(*p, &format!("the value for value reference {vr}"), name) })
        .collect::<FmiResult<Vec<_>>>()?;
    inst.model.set_string(vrs, &values)
});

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

fn new_state(snapshot: Snapshot) -> Fmi2FmuState {
    Box::into_raw(Box::new(StateBox { magic: STATE_MAGIC, snapshot })) as Fmi2FmuState
}

export!(fn fmi2GetFMUstate(c, state: *mut Fmi2FmuState) as FmuState, |inst, name| {
    if state.is_null() {
        return Err(Failure::error(format!("{name}: the FMUstate pointer is NULL")));
    }
    let snapshot = inst.model.snapshot();
    // SAFETY: `state` points to the master's fmi2FMUstate variable.
    let existing = unsafe { *state };
    if existing.is_null() {
        // SAFETY: as above.
        unsafe { *state = new_state(snapshot) };
    } else {
        // A non-NULL state is one we returned earlier: FMI says to overwrite it in place.
        // SAFETY: checked by state_ref; exclusive because the master hands it back to us.
        unsafe {
            state_ref(existing, name)?;
            (*(existing as *mut StateBox)).snapshot = snapshot;
        }
    }
    inst.model.logger.event(&format!("FMU state saved at t = {} s", inst.model.time()));
    Ok(Status::Ok)
});

export!(fn fmi2SetFMUstate(c, state: Fmi2FmuState) as FmuState, |inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    inst.model.restore(&saved.snapshot)
});

export!(fn fmi2FreeFMUstate(c, state: *mut Fmi2FmuState) as FmuState, |_inst, name| {
    // SAFETY: a non-NULL `state` points to the master's fmi2FMUstate variable.
    let ptr = if state.is_null() { std::ptr::null_mut() } else { unsafe { *state } };
    if ptr.is_null() {
        return Ok(Status::Ok);
    }
    // SAFETY: checked by state_ref; the box came from Box::into_raw here.
    unsafe {
        state_ref(ptr, name)?;
        let boxed = ptr as *mut StateBox;
        (*boxed).magic = 0;
        drop(Box::from_raw(boxed));
        *state = std::ptr::null_mut();
    }
    Ok(Status::Ok)
});

export!(fn fmi2SerializedFMUstateSize(c, state: Fmi2FmuState, size: *mut usize) as FmuState, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    if size.is_null() {
        return Err(Failure::error(format!("{name}: size is NULL")));
    }
    // SAFETY: `size` points to the master's size_t.
    unsafe { *size = snapshot::encode(&saved.snapshot).len() };
    Ok(Status::Ok)
});

export!(fn fmi2SerializeFMUstate(c, state: Fmi2FmuState, bytes: *mut u8, size: usize) as FmuState, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    let blob = snapshot::encode(&saved.snapshot);
    if size != blob.len() {
        return Err(Failure::error(format!(
            "{name}: the buffer has {size} bytes, the state needs exactly {} (ask fmi2SerializedFMUstateSize)",
            blob.len()
        )));
    }
    // SAFETY: the master passes a buffer of `size` bytes.
    let out = unsafe { slice_mut(bytes, size, "serializedState", name) }?;
    out.copy_from_slice(&blob);
    Ok(Status::Ok)
});

export!(fn fmi2DeSerializeFMUstate(c, bytes: *const u8, size: usize, state: *mut Fmi2FmuState) as FmuState, |inst, name| {
    if state.is_null() {
        return Err(Failure::error(format!("{name}: the FMUstate pointer is NULL")));
    }
    // SAFETY: the master passes a buffer of `size` bytes.
    let blob = unsafe { slice(bytes, size, "serializedState", name) }?;
    let snapshot = snapshot::decode(blob)
        .map_err(|e| Failure::error(format!("{name}: the {size}-byte state was rejected: {}", e.0)))?;
    // A fresh state every time: the incoming value may be uninitialized.
    // SAFETY: `state` points to the master's fmi2FMUstate variable.
    unsafe { *state = new_state(snapshot) };
    inst.model.logger.event("FMU state deserialized");
    Ok(Status::Ok)
});

// -------------------------------------------------------------------------------------------------
// Unsupported optional functions and status inquiry

fn unsupported(function: &str, why: &str) -> FmiResult {
    Err(Failure::error(format!("{function} is not supported by this FMU ({why})")))
}

export!(fn fmi2GetDirectionalDerivative(c, _v_unknown: *const Fmi2ValueReference, _n_unknown: usize,
    _v_known: *const Fmi2ValueReference, _n_known: usize, _dv_known: *const f64, _dv_unknown: *mut f64)
    as GetDirectionalDerivative, |_, name| unsupported(name, "providesDirectionalDerivative = false"));

export!(fn fmi2SetRealInputDerivatives(c, _vr: *const Fmi2ValueReference, _nvr: usize, _order: *const c_int,
    _value: *const f64) as SetRealInputDerivatives, |_, name| unsupported(name, "canInterpolateInputs = false"));

export!(fn fmi2GetRealOutputDerivatives(c, _vr: *const Fmi2ValueReference, _nvr: usize, _order: *const c_int,
    _value: *mut f64) as GetRealOutputDerivatives, |_, name| unsupported(name, "maxOutputDerivativeOrder = 0"));

export!(fn fmi2DoStep(c, current_communication_point: f64, communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean) as DoStep,
    |inst, _name| inst.model.do_step(current_communication_point, communication_step_size));

export!(fn fmi2CancelStep(c) as CancelStep, |_, name| unsupported(name, "steps are never asynchronous"));

fn discard(function: &str, kind: c_int) -> FmiResult {
    Err(Failure {
        status: Status::Discard,
        message: format!(
            "{function}: status kind {kind} is not available (this FMU answers fmi2LastSuccessfulTime via fmi2GetRealStatus and fmi2Terminated via fmi2GetBooleanStatus)"
        ),
    })
}

export!(fn fmi2GetStatus(c, kind: c_int, _value: *mut Fmi2Status) as GetStatus, |_, name| discard(name, kind));
export!(fn fmi2GetIntegerStatus(c, kind: c_int, _value: *mut c_int) as GetStatus, |_, name| discard(name, kind));
export!(fn fmi2GetStringStatus(c, kind: c_int, _value: *mut *const c_char) as GetStatus,
    |_, name| discard(name, kind));

export!(fn fmi2GetRealStatus(c, kind: c_int, value: *mut f64) as GetStatus, |inst, name| {
    if kind != STATUS_KIND_LAST_SUCCESSFUL_TIME {
        return discard(name, kind);
    }
    if value.is_null() {
        return Err(Failure::error(format!("{name}: value is NULL")));
    }
    // SAFETY: `value` points to the master's fmi2Real.
    unsafe { *value = inst.model.time() };
    Ok(Status::Ok)
});

export!(fn fmi2GetBooleanStatus(c, kind: c_int, value: *mut Fmi2Boolean) as GetStatus, |_, name| {
    if kind != STATUS_KIND_TERMINATED {
        return discard(name, kind);
    }
    if value.is_null() {
        return Err(Failure::error(format!("{name}: value is NULL")));
    }
    // The slave never ends the simulation on its own.
    // SAFETY: `value` points to the master's fmi2Boolean.
    unsafe { *value = 0 };
    Ok(Status::Ok)
});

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
