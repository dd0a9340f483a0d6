//! The 34 exported `fmi2*` functions of FMI 2.0 Co-Simulation. Each converts its pointers (with
//! [`crate::abi`]) and calls the model; the behaviour lives in [`crate::model`].
#![allow(non_snake_case)]
// The signatures are fixed by fmi2Functions.h: the pointer arguments are the C master's, checked for NULL
// here, and their validity is the master's FMI obligation. Rust callers (the tests) use them as C does.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::{c_char, c_int};

use crate::abi::{
    self, c_string, export, named, slice, slice_mut, string_arg, write_out, CLogSink, Instance,
    INSTANCE_MAGIC, STATUS_KIND_LAST_SUCCESSFUL_TIME, STATUS_KIND_TERMINATED,
};
pub use crate::abi::{
    guarded, CallbackFunctions, Fmi2Boolean, Fmi2Component, Fmi2FmuState, Fmi2Status, Fmi2ValueReference,
    LoggerFn, FMI2_COSIMULATION, FMI2_TRUE,
};
use crate::logging::{fail, Failure, FmiResult, LogSink, Logger, Status};
use crate::machine::MachineState;
use crate::model::Model;
use crate::resources::Resources;
use crate::vars::{self, LogCategory};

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
    // The refusal is queued in the sink, which `abi::instantiated` flushes outside the panic barrier.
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
    abi::instantiated(|| {
        instantiate(instance_name, fmu_type, fmu_guid, fmu_resource_location, functions, logging_on, name)
    })
});

named!(fn fmi2FreeInstance(c: Fmi2Component), |name| abi::free_instance(c, name));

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

export!(fn fmi2GetFMUstate(c, state: *mut Fmi2FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the master passes a pointer to its fmi2FMUstate variable.
    unsafe { abi::get_fmu_state(inst, state, name) }
});

export!(fn fmi2SetFMUstate(c, state: Fmi2FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the master passes a state it got from this FMU.
    unsafe { abi::set_fmu_state(inst, state, name) }
});

export!(fn fmi2FreeFMUstate(c, state: *mut Fmi2FmuState) as FMU_STATE, |_inst, name| {
    // SAFETY: a non-NULL `state` points to the master's fmi2FMUstate variable.
    unsafe { abi::free_fmu_state(state, name) }
});

export!(fn fmi2SerializedFMUstateSize(c, state: Fmi2FmuState, size: *mut usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU and a pointer to its size_t.
    unsafe { abi::serialized_state_size(state, size, name) }
});

export!(fn fmi2SerializeFMUstate(c, state: Fmi2FmuState, bytes: *mut u8, size: usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the master passes a state it got from this FMU and a buffer of `size` bytes.
    unsafe { abi::serialize_state(state, bytes, size, name) }
});

export!(fn fmi2DeSerializeFMUstate(c, bytes: *const u8, size: usize, state: *mut Fmi2FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the master passes a buffer of `size` bytes and a pointer to its fmi2FMUstate variable.
    unsafe { abi::deserialize_state(inst, bytes, size, state, name) }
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
