//! The 34 exported `fmi2*` functions of FMI 2.0 Co-Simulation. Each converts its pointers (with
//! [`crate::abi`]) and calls the model; the behaviour lives in [`crate::model`].
#![allow(non_snake_case)]
// The signatures are fixed by fmi2Functions.h: the pointer arguments are the C master's, checked for NULL
// here, and their validity is the master's FMI obligation. Rust callers (the tests) use them as C does.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::abi::{
    c_string, slice, slice_mut, string_arg, write_out, CLogSink, Instance, StateBox, INSTANCE_MAGIC,
    STATE_MAGIC, STATUS_KIND_LAST_SUCCESSFUL_TIME, STATUS_KIND_TERMINATED,
};
pub use crate::abi::{
    guarded, CallbackFunctions, Fmi2Boolean, Fmi2Component, Fmi2FmuState, Fmi2Status, Fmi2ValueReference,
    LoggerFn, FMI2_COSIMULATION, FMI2_TRUE,
};
use crate::logging::{bail, fail, Failure, FmiResult, LogSink, Logger, Status};
use crate::machine::{Func, MachineState};
use crate::model::{Model, Snapshot};
use crate::resources::Resources;
use crate::snapshot;
use crate::vars::{self, LogCategory};

/// An exported function whose name is written once: the body sees it, through `stringify!`, as `$name`.
macro_rules! named {
    (fn $f:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?, |$name:ident| $body:expr) => {
        // "C-unwind" lets a host's forced unwind out of its logger pass (crate::abi); no panic leaves.
        #[no_mangle]
        pub extern "C-unwind" fn $f($($arg: $ty),*) $(-> $ret)? {
            let $name = stringify!($f);
            $body
        }
    };
}

/// An exported function that takes an instance: its name reaches the guard (and the body, as `$name`).
macro_rules! export {
    (fn $f:ident($c:ident $(, $arg:ident: $ty:ty)* $(,)?) as $func:ident, |$inst:pat_param, $name:ident| $body:expr) => {
        named!(fn $f($c: Fmi2Component $(, $arg: $ty)*) -> Fmi2Status, |$name| {
            guarded($c, $name, Func::$func, |$inst| $body)
        });
    };
}

// -------------------------------------------------------------------------------------------------
// Inquiry

named!(fn fmi2GetTypesPlatform() -> *const c_char, |_name| c"default".as_ptr());
named!(fn fmi2GetVersion() -> *const c_char, |_name| c"2.0".as_ptr());

// -------------------------------------------------------------------------------------------------
// Life cycle

fn instantiate(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    logging_on: Fmi2Boolean,
    F: &str,
) -> Result<Box<Instance>, Option<CLogSink>> {
    // SAFETY: a non-null `functions` points to the master's callback struct, valid during this call;
    // the logger pointer and environment are copied out of it. The strings are NUL-terminated or NULL.
    let (callbacks, instance_name) =
        unsafe { (functions.as_ref(), string_arg(name, "instanceName", F).ok()) };
    let sink = callbacks.and_then(|cb| {
        cb.logger.map(|logger| {
            let name = c_string(instance_name.as_deref().unwrap_or("?"));
            CLogSink::new(logger, cb.component_environment, name)
        })
    });
    // The refusal is queued in the sink, which fmi2Instantiate flushes outside its panic barrier.
    let fail = |sink: Option<CLogSink>, message: String| {
        Err(sink.inspect(|sink| sink.log(Status::Error, LogCategory::StatusError, &message)))
    };
    if instance_name.is_none_or(|n| n.is_empty()) {
        return fail(sink, format!("{F}: instanceName must be a non-empty string"));
    }
    if fmu_type != FMI2_COSIMULATION {
        let why = format!("{F}: fmuType {fmu_type} requested; this FMU implements Co-Simulation (1) only");
        return fail(sink, why);
    }
    // SAFETY: as above.
    match unsafe { string_arg(guid, "fmuGUID", F) } {
        Err(f) => return fail(sink, f.message),
        Ok(given) if given != vars::guid() => {
            let ours = vars::guid();
            let why = format!("{F}: wrong GUID {given}: this binary implements {ours}; the modelDescription.xml does not belong to this library");
            return fail(sink, why);
        }
        Ok(_) => {}
    }
    // SAFETY: as above.
    let uri = unsafe { string_arg(resource_location, "fmuResourceLocation", F) }.ok();
    let dir = uri.as_deref().and_then(crate::uri::file_uri_to_path);
    let logger = Logger::new(
        sink.map(|s| Box::new(s) as Box<dyn LogSink>),
        logging_on == FMI2_TRUE,
    );
    if let (Some(uri), None) = (&uri, &dir) {
        logger.warning(&format!(
            "fmuResourceLocation \"{uri}\" is not a local file: URI; the built-in default files will be used"
        ));
    }
    let resources = Resources { dir, location: uri };
    Ok(Box::new(Instance {
        magic: INSTANCE_MAGIC,
        model: Model::new(resources, logger),
        string_buffer: Vec::new(),
    }))
}

named!(fn fmi2Instantiate(instance_name: *const c_char, fmu_type: c_int, fmu_guid: *const c_char,
    fmu_resource_location: *const c_char, functions: *const CallbackFunctions, _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean) -> Fmi2Component, |name| {
    let made = catch_unwind(AssertUnwindSafe(|| {
        instantiate(instance_name, fmu_type, fmu_guid, fmu_resource_location, functions, logging_on, name)
    }));
    match made {
        Ok(Ok(instance)) => {
            instance.model.logger.flush();
            crate::unload::LIVE_INSTANCES.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            Box::into_raw(instance) as Fmi2Component
        }
        Ok(Err(sink)) => {
            if let Some(sink) = sink {
                sink.flush();
            }
            std::ptr::null_mut()
        }
        Err(_) => std::ptr::null_mut(),
    }
});

named!(fn fmi2FreeInstance(c: Fmi2Component), |name| {
    let status = guarded(c, name, Func::FREE_INSTANCE, |inst| {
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
        crate::unload::LIVE_INSTANCES.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
    }
});

export!(fn fmi2SetDebugLogging(c, logging_on: Fmi2Boolean, n: usize, categories: *const *const c_char)
    as SET_DEBUG_LOGGING, |inst, name| {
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
    stop_time_defined: Fmi2Boolean, stop_time: f64) as SETUP_EXPERIMENT, |inst, _name| {
    let stop = (stop_time_defined == FMI2_TRUE).then_some(stop_time);
    inst.model.setup_experiment(start_time, stop)
});

export!(fn fmi2EnterInitializationMode(c) as ENTER_INITIALIZATION_MODE,
    |inst, _name| inst.model.enter_initialization_mode());
export!(fn fmi2ExitInitializationMode(c) as EXIT_INITIALIZATION_MODE,
    |inst, _name| inst.model.exit_initialization_mode());
export!(fn fmi2Terminate(c) as TERMINATE, |inst, _name| inst.model.terminate());
export!(fn fmi2Reset(c) as RESET, |inst, _name| inst.model.reset());

// -------------------------------------------------------------------------------------------------
// Get / Set

/// fmi2Get/Set of Real, Integer and Boolean: two arrays of `nvr` elements and one model call.
macro_rules! values {
    ($($f:ident: $func:ident, $ptr:ty, $slice:ident, $method:ident;)*) => {$(
        export!(fn $f(c, vr: *const Fmi2ValueReference, nvr: usize, value: $ptr) as $func, |inst, name| {
            // SAFETY: the master passes arrays of `nvr` elements.
            let (vrs, values) = unsafe { (slice(vr, nvr, "vr", name)?, $slice(value, nvr, "value", name)?) };
            inst.model.$method(vrs, values)
        });
    )*};
}
values! {
    fmi2GetReal: GET_VALUES, *mut f64, slice_mut, get_real;
    fmi2GetInteger: GET_VALUES, *mut c_int, slice_mut, get_integer;
    fmi2GetBoolean: GET_VALUES, *mut Fmi2Boolean, slice_mut, get_boolean;
    fmi2SetReal: SET_VALUES, *const f64, slice, set_real;
    fmi2SetInteger: SET_VALUES, *const c_int, slice, set_integer;
    fmi2SetBoolean: SET_VALUES, *const Fmi2Boolean, slice, set_boolean;
}

export!(fn fmi2GetString(c, vr: *const Fmi2ValueReference, nvr: usize, value: *mut *const c_char)
    as GET_VALUES, |inst, name| {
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
    as SET_VALUES, |inst, name| {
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
        bail!("{function}: FMUstate is not a state of this FMU (NULL or freed)");
    }
    Ok(&*ptr)
}

fn new_state(snapshot: Snapshot) -> Fmi2FmuState {
    Box::into_raw(Box::new(StateBox {
        magic: STATE_MAGIC,
        snapshot,
    })) as Fmi2FmuState
}

export!(fn fmi2GetFMUstate(c, state: *mut Fmi2FmuState) as FMU_STATE, |inst, name| {
    if state.is_null() {
        bail!("{name}: the FMUstate pointer is NULL");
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
    inst.model.logger.event(&format!("FMU state saved at t = {} s", inst.model.data.time));
    Ok(Status::Ok)
});

export!(fn fmi2SetFMUstate(c, state: Fmi2FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    inst.model.restore(&saved.snapshot)
});

export!(fn fmi2FreeFMUstate(c, state: *mut Fmi2FmuState) as FMU_STATE, |_inst, name| {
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

export!(fn fmi2SerializedFMUstateSize(c, state: Fmi2FmuState, size: *mut usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    // SAFETY: a non-null `size` points to the master's size_t.
    unsafe { write_out(size, snapshot::encode(&saved.snapshot).len(), "size", name) }
});

export!(fn fmi2SerializeFMUstate(c, state: Fmi2FmuState, bytes: *mut u8, size: usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    let saved = unsafe { state_ref(state, name) }?;
    let blob = snapshot::encode(&saved.snapshot);
    if size != blob.len() {
        bail!(
            "{name}: the buffer has {size} bytes, the state needs exactly {} (ask fmi2SerializedFMUstateSize)",
            blob.len()
        );
    }
    // SAFETY: the master passes a buffer of `size` bytes.
    let out = unsafe { slice_mut(bytes, size, "serializedState", name) }?;
    out.copy_from_slice(&blob);
    Ok(Status::Ok)
});

export!(fn fmi2DeSerializeFMUstate(c, bytes: *const u8, size: usize, state: *mut Fmi2FmuState) as FMU_STATE, |inst, name| {
    if state.is_null() {
        bail!("{name}: the FMUstate pointer is NULL");
    }
    // SAFETY: the master passes a buffer of `size` bytes.
    let blob = unsafe { slice(bytes, size, "serializedState", name) }?;
    let snapshot = snapshot::decode(blob)
        .map_err(|e| fail!("{name}: the {size}-byte state was rejected: {}", e.0))?;
    // A fresh state every time: the incoming value may be uninitialized.
    // SAFETY: `state` points to the master's fmi2FMUstate variable.
    unsafe { *state = new_state(snapshot) };
    inst.model.logger.event("FMU state deserialized");
    Ok(Status::Ok)
});

// -------------------------------------------------------------------------------------------------
// Unsupported optional functions and status inquiry

fn unsupported(function: &str, why: &str) -> FmiResult {
    Err(fail!("{function} is not supported by this FMU ({why})"))
}

export!(fn fmi2GetDirectionalDerivative(c, _v_unknown: *const Fmi2ValueReference, _n_unknown: usize,
    _v_known: *const Fmi2ValueReference, _n_known: usize, _dv_known: *const f64, _dv_unknown: *mut f64)
    as GET_DIRECTIONAL_DERIVATIVE, |_, name| unsupported(name, "providesDirectionalDerivative = false"));

export!(fn fmi2SetRealInputDerivatives(c, _vr: *const Fmi2ValueReference, _nvr: usize, _order: *const c_int,
    _value: *const f64) as SET_REAL_INPUT_DERIVATIVES, |_, name| unsupported(name, "canInterpolateInputs = false"));

export!(fn fmi2GetRealOutputDerivatives(c, _vr: *const Fmi2ValueReference, _nvr: usize, _order: *const c_int,
    _value: *mut f64) as GET_REAL_OUTPUT_DERIVATIVES, |_, name| unsupported(name, "maxOutputDerivativeOrder = 0"));

export!(fn fmi2DoStep(c, current_communication_point: f64, communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean) as DO_STEP,
    |inst, _name| inst.model.do_step(current_communication_point, communication_step_size));

export!(fn fmi2CancelStep(c) as CANCEL_STEP, |_, name| unsupported(name, "steps are never asynchronous"));

fn discard(function: &str, kind: c_int) -> FmiResult {
    let message = format!(
        "{function}: status kind {kind} is not available (this FMU answers \
        fmi2LastSuccessfulTime via fmi2GetRealStatus and fmi2Terminated via fmi2GetBooleanStatus)"
    );
    Err(Failure {
        status: Status::Discard,
        message,
    })
}

export!(fn fmi2GetStatus(c, kind: c_int, _value: *mut Fmi2Status) as GET_STATUS, |_, name| discard(name, kind));
export!(fn fmi2GetIntegerStatus(c, kind: c_int, _value: *mut c_int) as GET_STATUS, |_, name| discard(name, kind));
export!(fn fmi2GetStringStatus(c, kind: c_int, _value: *mut *const c_char) as GET_STATUS,
    |_, name| discard(name, kind));

export!(fn fmi2GetRealStatus(c, kind: c_int, value: *mut f64) as GET_STATUS, |inst, name| {
    if kind != STATUS_KIND_LAST_SUCCESSFUL_TIME {
        return discard(name, kind);
    }
    // SAFETY: a non-null `value` points to the master's fmi2Real.
    unsafe { write_out(value, inst.model.data.time, "value", name) }
});

export!(fn fmi2GetBooleanStatus(c, kind: c_int, value: *mut Fmi2Boolean) as GET_STATUS, |_, name| {
    if kind != STATUS_KIND_TERMINATED {
        return discard(name, kind);
    }
    // The slave never ends the simulation on its own.
    // SAFETY: a non-null `value` points to the master's fmi2Boolean.
    unsafe { write_out(value, 0, "value", name) }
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
    Some(unsafe { (*ptr).model.data.machine })
}
