//! The exported `fmi3*` functions of FMI 3.0 Co-Simulation (with Event Mode), over the same model as the FMI 2.0
//! exports (`ffi.rs`): each checks its instance and the state machine through [`crate::abi::guarded`], converts
//! its pointers and calls the model. What FMI 3.0 adds to the one variable table — `time`, the clock `tick`,
//! the FMI 3.0 types of the rows, the names in messages — is [`crate::dialect`]. The Model Exchange and
//! Scheduled Execution functions are exported too (an importer may bind every symbol) and refuse with a message.
#![allow(non_snake_case)]
// The signatures are fixed by fmi3Functions.h: the pointer arguments are the importer's, checked for NULL here,
// and their validity is the importer's FMI obligation. Rust callers (the tests) use them as C does.
#![allow(clippy::not_unsafe_ptr_arg_deref)]
#![allow(clippy::too_many_arguments)]

use std::ffi::{c_char, c_int, c_void, CString};

use crate::abi::{
    self, c_string, export, named, slice, slice_mut, string_arg, write_out, Instance, Pending, INSTANCE_MAGIC,
};
use crate::dialect::{self, fmi3_text, TICK_INTERVAL, TICK_VR, TIME_VR};
use crate::logging::{bail, fail, FmiResult, LogSink, Logger, Status};
use crate::model::{Interface, Model};
use crate::resources::Resources;
use crate::vars::{self, LogCategory, VarType};

pub type Fmi3Instance = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3Status = c_int;
/// `fmi3Boolean` is C's `bool`; arrays of it are read as bytes (any non-zero byte is true), so that a byte
/// that is not 0 or 1 from a C importer is never a Rust `bool`.
pub type Fmi3Boolean = bool;
pub type Fmi3ValueReference = u32;

/// `fmi3LogMessageCallback`: not variadic, the message is plain text; "C-unwind": the importer may unwind out
/// of it (`crate::abi`, "The logger is called outside the panic barrier").
pub type LogMessageFn = unsafe extern "C-unwind" fn(
    environment: *mut c_void,
    status: Fmi3Status,
    category: *const c_char,
    message: *const c_char,
);

/// fmi3IntervalQualifier.
const INTERVAL_UNCHANGED: c_int = 1;

/// The importer's logger; messages are the model's, in FMI 3.0's names, queued during a call like FMI 2.0's.
pub struct Fmi3LogSink {
    callback: LogMessageFn,
    environment: *mut c_void,
    pending: Pending,
}

// SAFETY: as for `CLogSink`: FMI lets the importer call an instance from any thread (one at a time), and the
// callback with its environment is the importer's, valid for the instance's lifetime.
unsafe impl Send for Fmi3LogSink {}

impl Fmi3LogSink {
    pub fn new(callback: LogMessageFn, environment: *mut c_void) -> Self {
        Self {
            callback,
            environment,
            pending: Pending::default(),
        }
    }
}

impl LogSink for Fmi3LogSink {
    fn log(&self, status: Status, category: LogCategory, message: &str) {
        self.pending.push(status, category, c_string(&fmi3_text(message)));
    }

    fn flush(&self) {
        self.pending.drain(|status, category, message| {
            // SAFETY: the importer's callback, with two NUL-terminated strings valid during the call.
            unsafe { (self.callback)(self.environment, status, category.as_ptr(), message.as_ptr()) }
        });
    }
}

// -------------------------------------------------------------------------------------------------
// The FMI 3.0 types of the interface

/// The FMI 3.0 type of a variable: Real rows are Float64, Integer rows Int32, enumerations Int64.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi3Type {
    Float64,
    Int32,
    Int64,
    Boolean,
    String,
    Clock,
    /// A type no variable has (Float32, Int8, …, Binary): only empty calls succeed.
    Other(&'static str),
}

impl Fmi3Type {
    pub fn of(ty: VarType) -> Self {
        match ty {
            VarType::Real => Self::Float64,
            VarType::Integer => Self::Int32,
            VarType::Enumeration(_) => Self::Int64,
            VarType::Boolean => Self::Boolean,
            VarType::String => Self::String,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Float64 => "Float64",
            Self::Int32 => "Int32",
            Self::Int64 => "Int64",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Clock => "Clock",
            Self::Other(name) => name,
        }
    }
}

/// A value reference's name and FMI 3.0 type, if it is one of the interface's.
pub fn variable(vr: u32) -> Option<(&'static str, Fmi3Type)> {
    match vr {
        TIME_VR => Some(("time", Fmi3Type::Float64)),
        TICK_VR => Some(("tick", Fmi3Type::Clock)),
        _ => vars::variables()
            .get(vr as usize)
            .map(|v| (v.name.as_str(), Fmi3Type::of(v.ty))),
    }
}

/// Every value reference of `vrs` must name a variable of type `want`, and `n_values` must count them (every
/// variable is a scalar).
fn check(function: &str, vrs: &[u32], n_values: usize, want: Fmi3Type) -> FmiResult<()> {
    for &vr in vrs {
        let Some((name, ty)) = variable(vr) else {
            bail!(
                "{function}: unknown value reference {vr} (the modelDescription defines 0..{}, {TIME_VR} (time) and \
                 {TICK_VR} (tick))",
                vars::variables().len() - 1
            );
        };
        if ty != want {
            let how = match ty {
                Fmi3Type::Clock => "fmi3SetClock".to_string(),
                other => format!("fmi3Get/Set{}", other.name()),
            };
            bail!(
                "{function}: value reference {vr} is `{name}`, a {} variable; use {how}",
                ty.name()
            );
        }
    }
    if n_values != vrs.len() {
        bail!(
            "{function}: nValues = {n_values}, but the {} value references are all scalars: nValues must be {}",
            vrs.len(),
            vrs.len()
        );
    }
    Ok(())
}

// -------------------------------------------------------------------------------------------------
// Inquiry and life cycle

named!(fn fmi3GetVersion() -> *const c_char, |_name| c"3.0".as_ptr());

fn instantiate(
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    logging_on: bool,
    event_mode_used: bool,
    n_required_intermediate: usize,
    environment: *mut c_void,
    log_message: Option<LogMessageFn>,
    F: &str,
) -> Result<Box<Instance>, Option<Fmi3LogSink>> {
    let sink = log_message.map(|callback| Fmi3LogSink::new(callback, environment));
    // The refusal is queued in the sink, which `abi::instantiated` flushes outside the panic barrier.
    let fail = |sink: Option<Fmi3LogSink>, message: String| {
        Err(sink.inspect(|sink| sink.log(Status::Error, LogCategory::StatusError, &message)))
    };
    // SAFETY: the strings are NUL-terminated or NULL.
    let instance_name = unsafe { string_arg(name, "instanceName", F) }.ok();
    if instance_name.is_none_or(|n| n.is_empty()) {
        return fail(sink, format!("{F}: instanceName must be a non-empty string"));
    }
    // SAFETY: as above.
    match unsafe { string_arg(token, "instantiationToken", F) } {
        Err(f) => return fail(sink, f.message),
        Ok(given) if given != dialect::instantiation_token() => {
            let ours = dialect::instantiation_token();
            let why = format!("{F}: wrong instantiationToken {given}: this binary implements {ours}; the modelDescription.xml does not belong to this library");
            return fail(sink, why);
        }
        Ok(_) => {}
    }
    if n_required_intermediate > 0 {
        let why = format!(
            "{F}: {n_required_intermediate} requiredIntermediateVariables given, but this FMU provides no \
             intermediate update (providesIntermediateUpdate = false)"
        );
        return fail(sink, why);
    }
    // FMI 3.0 passes the resources folder as a native path (ending in a separator), not as a URI.
    // SAFETY: as above.
    let location = unsafe { string_arg(resource_path, "resourcePath", F) }.ok();
    let dir = location
        .as_deref()
        .filter(|p| !p.is_empty())
        .map(std::path::PathBuf::from);
    let logger = Logger::new(sink.map(|s| Box::new(s) as Box<dyn LogSink>), logging_on);
    if dir.is_none() {
        logger.warning(&format!(
            "resourcePath {location:?} names no folder; the built-in default files will be used"
        ));
    }
    let resources = Resources { dir, location };
    Ok(Box::new(Instance {
        magic: INSTANCE_MAGIC,
        model: Model::with_interface(resources, logger, Interface::Fmi3 { event_mode_used }),
        string_buffer: Vec::new(),
    }))
}

named!(fn fmi3InstantiateCoSimulation(instance_name: *const c_char, instantiation_token: *const c_char,
    resource_path: *const c_char, _visible: Fmi3Boolean, logging_on: Fmi3Boolean, event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean, _required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize, instance_environment: *mut c_void,
    log_message: Option<LogMessageFn>, _intermediate_update: *const c_void) -> Fmi3Instance, |name| {
    abi::instantiated(|| {
        instantiate(instance_name, instantiation_token, resource_path, logging_on, event_mode_used,
            n_required_intermediate_variables, instance_environment, log_message, name)
    })
});

/// fmi3InstantiateModelExchange / fmi3InstantiateScheduledExecution: NULL, with the reason logged.
fn other_interface(
    function: &str,
    environment: *mut c_void,
    log_message: Option<LogMessageFn>,
) -> Fmi3Instance {
    abi::instantiated(|| {
        let why = format!("{function}: this FMU implements Co-Simulation only (fmi3InstantiateCoSimulation)");
        let sink = log_message.map(|callback| Fmi3LogSink::new(callback, environment));
        Err(sink.inspect(|sink| sink.log(Status::Error, LogCategory::StatusError, &why)))
    })
}

named!(fn fmi3InstantiateModelExchange(_instance_name: *const c_char, _instantiation_token: *const c_char,
    _resource_path: *const c_char, _visible: Fmi3Boolean, _logging_on: Fmi3Boolean,
    instance_environment: *mut c_void, log_message: Option<LogMessageFn>) -> Fmi3Instance,
    |name| other_interface(name, instance_environment, log_message));

named!(fn fmi3InstantiateScheduledExecution(_instance_name: *const c_char, _instantiation_token: *const c_char,
    _resource_path: *const c_char, _visible: Fmi3Boolean, _logging_on: Fmi3Boolean,
    instance_environment: *mut c_void, log_message: Option<LogMessageFn>, _clock_update: *const c_void,
    _lock_preemption: *const c_void, _unlock_preemption: *const c_void) -> Fmi3Instance,
    |name| other_interface(name, instance_environment, log_message));

named!(fn fmi3FreeInstance(c: Fmi3Instance), |name| abi::free_instance(c, name));

export!(fn fmi3SetDebugLogging(c, logging_on: Fmi3Boolean, n: usize, categories: *const *const c_char)
    as SET_DEBUG_LOGGING, |inst, name| {
    // SAFETY: the importer passes `n` category strings, each NUL-terminated.
    let ptrs = unsafe { slice(categories, n, "categories", name) }?;
    let names = ptrs
        .iter()
        .map(|p| unsafe { string_arg(*p, "a category", name) })
        .collect::<FmiResult<Vec<_>>>()?;
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    inst.model.logger.set_debug_logging(logging_on, &refs)
});

export!(fn fmi3EnterInitializationMode(c, _tolerance_defined: Fmi3Boolean, _tolerance: f64, start_time: f64,
    stop_time_defined: Fmi3Boolean, stop_time: f64) as ENTER_INITIALIZATION_MODE, |inst, _name| {
    inst.model.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
    inst.model.enter_initialization_mode()
});

export!(fn fmi3ExitInitializationMode(c) as EXIT_INITIALIZATION_MODE,
    |inst, _name| inst.model.exit_initialization_mode());
export!(fn fmi3EnterEventMode(c) as ENTER_EVENT_MODE, |inst, name| inst.model.enter_event_mode(name));
export!(fn fmi3EnterStepMode(c) as ENTER_STEP_MODE, |inst, _name| inst.model.enter_step_mode());
export!(fn fmi3Terminate(c) as TERMINATE, |inst, _name| inst.model.terminate());
export!(fn fmi3Reset(c) as RESET, |inst, _name| inst.model.reset());

// -------------------------------------------------------------------------------------------------
// Get / Set

export!(fn fmi3GetFloat64(c, vr: *const Fmi3ValueReference, nvr: usize, values: *mut f64, n_values: usize)
    as GET_VALUES, |inst, name| {
    // SAFETY: the importer passes arrays of `nvr` and `n_values` elements.
    let (vrs, out) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice_mut(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Float64)?;
    if !vrs.contains(&TIME_VR) {
        return inst.model.get_real(vrs, out);
    }
    for (vr, value) in vrs.iter().zip(out.iter_mut()) {
        *value = match *vr {
            TIME_VR => inst.model.data.time,
            _ => {
                let mut one = [0.0];
                inst.model.get_real(std::slice::from_ref(vr), &mut one)?;
                one[0]
            }
        };
    }
    Ok(Status::Ok)
});

export!(fn fmi3SetFloat64(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const f64, n_values: usize)
    as SET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, values) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Float64)?;
    if vrs.contains(&TIME_VR) {
        bail!("{name}: `time` is the independent variable and cannot be set; fmi3DoStep advances it");
    }
    inst.model.set_real(vrs, values)
});

export!(fn fmi3GetInt32(c, vr: *const Fmi3ValueReference, nvr: usize, values: *mut i32, n_values: usize)
    as GET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, out) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice_mut(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Int32)?;
    inst.model.get_integer(vrs, out)
});

export!(fn fmi3SetInt32(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const i32, n_values: usize)
    as SET_VALUES, |_inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
    let _ = unsafe { slice(values, n_values, "values", name)? };
    check(name, vrs, n_values, Fmi3Type::Int32)?;
    // The only Int32 variable is the output funnel.case.
    match vrs.first().and_then(|vr| variable(*vr)) {
        Some((var, _)) => bail!("{name}: `{var}` is an output and cannot be set"),
        None => Ok(Status::Ok),
    }
});

export!(fn fmi3GetInt64(c, vr: *const Fmi3ValueReference, nvr: usize, values: *mut i64, n_values: usize)
    as GET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, out) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice_mut(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Int64)?;
    let mut items = vec![0; vrs.len()];
    inst.model.get_integer(vrs, &mut items)?;
    for (out, item) in out.iter_mut().zip(items) {
        *out = i64::from(item);
    }
    Ok(Status::Ok)
});

export!(fn fmi3SetInt64(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const i64, n_values: usize)
    as SET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, values) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Int64)?;
    // Item values are small; one beyond i32 is no item, refused in the model's words.
    let items: Vec<i32> = values
        .iter()
        .map(|x| i32::try_from(*x).unwrap_or(i32::MIN))
        .collect();
    if let Some((vr, x)) = vrs.iter().zip(values).find(|(_, x)| i32::try_from(**x).is_err()) {
        let var = &vars::variables()[*vr as usize];
        return Err(crate::access::not_an_item(name, var, *x));
    }
    inst.model.set_integer(vrs, &items)
});

export!(fn fmi3GetBoolean(c, vr: *const Fmi3ValueReference, nvr: usize, values: *mut u8, n_values: usize)
    as GET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, out) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice_mut(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Boolean)?;
    let mut flags = vec![0; vrs.len()];
    inst.model.get_boolean(vrs, &mut flags)?;
    for (out, flag) in out.iter_mut().zip(flags) {
        *out = u8::from(flag != 0);
    }
    Ok(Status::Ok)
});

export!(fn fmi3SetBoolean(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const u8, n_values: usize)
    as SET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, values) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::Boolean)?;
    let flags: Vec<i32> = values.iter().map(|b| i32::from(*b != 0)).collect();
    inst.model.set_boolean(vrs, &flags)
});

export!(fn fmi3GetString(c, vr: *const Fmi3ValueReference, nvr: usize, values: *mut *const c_char, n_values: usize)
    as GET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64.
    let (vrs, out) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice_mut(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::String)?;
    let strings = inst.model.get_string(vrs)?;
    inst.string_buffer = strings.iter().map(|s| c_string(s)).collect::<Vec<CString>>();
    for (out, s) in out.iter_mut().zip(&inst.string_buffer) {
        *out = s.as_ptr();
    }
    Ok(Status::Ok)
});

export!(fn fmi3SetString(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const *const c_char, n_values: usize)
    as SET_VALUES, |inst, name| {
    // SAFETY: as for fmi3GetFloat64; each string is NUL-terminated.
    let (vrs, ptrs) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice(values, n_values, "values", name)?) };
    check(name, vrs, n_values, Fmi3Type::String)?;
    let values = ptrs
        .iter()
        .zip(vrs)
        .map(|(p, vr)| unsafe { string_arg(*p, &format!("the value for value reference {vr}"), name) })
        .collect::<FmiResult<Vec<_>>>()?;
    inst.model.set_string(vrs, &values)
});

/// Get/set of a type no variable has: an empty call succeeds, any value reference is refused by `check`.
macro_rules! absent_types {
    ($($get:ident, $set:ident: $ty:ty, $name:literal;)*) => {$(
        export!(fn $get(c, vr: *const Fmi3ValueReference, nvr: usize, _values: *mut $ty, n_values: usize)
            as GET_VALUES, |_inst, name| {
            // SAFETY: the importer passes an array of `nvr` value references.
            let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
            check(name, vrs, n_values, Fmi3Type::Other($name)).map(|()| Status::Ok)
        });
        export!(fn $set(c, vr: *const Fmi3ValueReference, nvr: usize, _values: *const $ty, n_values: usize)
            as SET_VALUES, |_inst, name| {
            // SAFETY: as above.
            let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
            check(name, vrs, n_values, Fmi3Type::Other($name)).map(|()| Status::Ok)
        });
    )*};
}
absent_types! {
    fmi3GetFloat32, fmi3SetFloat32: f32, "Float32";
    fmi3GetInt8, fmi3SetInt8: i8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8: u8, "UInt8";
    fmi3GetInt16, fmi3SetInt16: i16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16: u16, "UInt16";
    fmi3GetUInt32, fmi3SetUInt32: u32, "UInt32";
    fmi3GetUInt64, fmi3SetUInt64: u64, "UInt64";
}

export!(fn fmi3GetBinary(c, vr: *const Fmi3ValueReference, nvr: usize, _sizes: *mut usize, _values: *mut *const u8,
    n_values: usize) as GET_VALUES, |_inst, name| {
    // SAFETY: the importer passes an array of `nvr` value references.
    let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
    check(name, vrs, n_values, Fmi3Type::Other("Binary")).map(|()| Status::Ok)
});

export!(fn fmi3SetBinary(c, vr: *const Fmi3ValueReference, nvr: usize, _sizes: *const usize,
    _values: *const *const u8, n_values: usize) as SET_VALUES, |_inst, name| {
    // SAFETY: as above.
    let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
    check(name, vrs, n_values, Fmi3Type::Other("Binary")).map(|()| Status::Ok)
});

// -------------------------------------------------------------------------------------------------
// The clock `tick`

export!(fn fmi3GetClock(c, vr: *const Fmi3ValueReference, nvr: usize, _values: *mut u8) as GET_VALUES,
    |_inst, name| {
    // SAFETY: the importer passes an array of `nvr` value references.
    let vrs = unsafe { slice(vr, nvr, "valueReferences", name)? };
    check(name, vrs, nvr, Fmi3Type::Clock)?;
    if vrs.is_empty() {
        return Ok(Status::Ok);
    }
    bail!("{name}: `tick` is an input clock: the importer activates it with fmi3SetClock; this FMU has no output clock")
});

export!(fn fmi3SetClock(c, vr: *const Fmi3ValueReference, nvr: usize, values: *const u8) as SET_CLOCK,
    |inst, name| {
    // SAFETY: the importer passes arrays of `nvr` elements.
    let (vrs, values) = unsafe { (slice(vr, nvr, "valueReferences", name)?, slice(values, nvr, "values", name)?) };
    check(name, vrs, nvr, Fmi3Type::Clock)?;
    let mut status = Status::Ok;
    for active in values {
        status = status.max(inst.model.set_tick(*active != 0)?);
    }
    Ok(status)
});

/// The tick's interval and shift are constants of the modelDescription; these functions report them.
fn tick_only(function: &str, vr: *const Fmi3ValueReference, nvr: usize) -> FmiResult<usize> {
    // SAFETY: the importer passes an array of `nvr` value references.
    let vrs = unsafe { slice(vr, nvr, "valueReferences", function)? };
    check(function, vrs, nvr, Fmi3Type::Clock)?;
    Ok(vrs.len())
}

export!(fn fmi3GetIntervalDecimal(c, vr: *const Fmi3ValueReference, nvr: usize, intervals: *mut f64,
    qualifiers: *mut c_int) as GET_VALUES, |_inst, name| {
    let n = tick_only(name, vr, nvr)?;
    // SAFETY: the importer passes arrays of `nvr` elements.
    let (intervals, qualifiers) =
        unsafe { (slice_mut(intervals, n, "intervals", name)?, slice_mut(qualifiers, n, "qualifiers", name)?) };
    intervals.fill(TICK_INTERVAL);
    qualifiers.fill(INTERVAL_UNCHANGED);
    Ok(Status::Ok)
});

export!(fn fmi3GetShiftDecimal(c, vr: *const Fmi3ValueReference, nvr: usize, shifts: *mut f64) as GET_VALUES,
    |_inst, name| {
    let n = tick_only(name, vr, nvr)?;
    // SAFETY: the importer passes an array of `nvr` elements.
    unsafe { slice_mut(shifts, n, "shifts", name)? }.fill(0.0);
    Ok(Status::Ok)
});

// The tick is 1/200 s: as a fraction, counter 1 of resolution 1/interval.
export!(fn fmi3GetIntervalFraction(c, vr: *const Fmi3ValueReference, nvr: usize, counters: *mut u64,
    resolutions: *mut u64, qualifiers: *mut c_int) as GET_VALUES, |_inst, name| {
    let n = tick_only(name, vr, nvr)?;
    // SAFETY: the importer passes arrays of `nvr` elements.
    let (counters, resolutions, qualifiers) = unsafe {
        (slice_mut(counters, n, "counters", name)?, slice_mut(resolutions, n, "resolutions", name)?,
            slice_mut(qualifiers, n, "qualifiers", name)?)
    };
    counters.fill(1);
    resolutions.fill((1.0 / TICK_INTERVAL).round() as u64);
    qualifiers.fill(INTERVAL_UNCHANGED);
    Ok(Status::Ok)
});

export!(fn fmi3GetShiftFraction(c, vr: *const Fmi3ValueReference, nvr: usize, counters: *mut u64,
    resolutions: *mut u64) as GET_VALUES, |_inst, name| {
    let n = tick_only(name, vr, nvr)?;
    // SAFETY: the importer passes arrays of `nvr` elements.
    let (counters, resolutions) =
        unsafe { (slice_mut(counters, n, "counters", name)?, slice_mut(resolutions, n, "resolutions", name)?) };
    counters.fill(0);
    resolutions.fill(1);
    Ok(Status::Ok)
});

fn constant_clock(function: &str) -> FmiResult {
    Err(fail!(
        "{function}: the interval and shift of `tick` are constant (intervalVariability = \"constant\")"
    ))
}

export!(fn fmi3SetIntervalDecimal(c, _vr: *const Fmi3ValueReference, _nvr: usize, _intervals: *const f64)
    as ANY_LIVE, |_, name| constant_clock(name));
export!(fn fmi3SetIntervalFraction(c, _vr: *const Fmi3ValueReference, _nvr: usize, _counters: *const u64,
    _resolutions: *const u64) as ANY_LIVE, |_, name| constant_clock(name));
export!(fn fmi3SetShiftDecimal(c, _vr: *const Fmi3ValueReference, _nvr: usize, _shifts: *const f64)
    as ANY_LIVE, |_, name| constant_clock(name));
export!(fn fmi3SetShiftFraction(c, _vr: *const Fmi3ValueReference, _nvr: usize, _counters: *const u64,
    _resolutions: *const u64) as ANY_LIVE, |_, name| constant_clock(name));

export!(fn fmi3UpdateDiscreteStates(c, discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean, nominals_changed: *mut Fmi3Boolean, values_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean, next_event_time: *mut f64) as UPDATE_DISCRETE_STATES, |inst, name| {
    let flags = [
        (discrete_states_need_update, "discreteStatesNeedUpdate"),
        (terminate_simulation, "terminateSimulation"),
        (nominals_changed, "nominalsOfContinuousStatesChanged"),
        (values_changed, "valuesOfContinuousStatesChanged"),
        (next_event_time_defined, "nextEventTimeDefined"),
    ];
    if let Some((_, what)) = flags.iter().find(|(p, _)| p.is_null()) {
        bail!("{name}: {what} is NULL");
    }
    if next_event_time.is_null() {
        bail!("{name}: nextEventTime is NULL");
    }
    let status = inst.model.update_discrete_states(name)?;
    // The tick is an input clock: the importer schedules it from intervalDecimal, so the FMU announces no time
    // event of its own (fmi3DoStep flags the tick times with eventHandlingNeeded).
    for (p, what) in flags {
        // SAFETY: checked non-NULL above; the importer's fmi3Boolean.
        unsafe { write_out(p, false, what, name)? };
    }
    // SAFETY: as above.
    unsafe { write_out(next_event_time, 0.0, "nextEventTime", name)? };
    Ok(status)
});

// -------------------------------------------------------------------------------------------------
// Stepping

export!(fn fmi3DoStep(c, current_communication_point: f64, communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi3Boolean, event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean, early_return: *mut Fmi3Boolean, last_successful_time: *mut f64)
    as DO_STEP, |inst, name| {
    let flags = [
        (event_handling_needed, "eventHandlingNeeded"),
        (terminate_simulation, "terminateSimulation"),
        (early_return, "earlyReturn"),
    ];
    if let Some((_, what)) = flags.iter().find(|(p, _)| p.is_null()) {
        bail!("{name}: {what} is NULL");
    }
    if last_successful_time.is_null() {
        bail!("{name}: lastSuccessfulTime is NULL");
    }
    let result = inst.model.do_step(current_communication_point, communication_step_size);
    let data = &inst.model.data;
    let event = inst.model.interface == (Interface::Fmi3 { event_mode_used: true })
        && result.is_ok()
        && dialect::is_tick_time(data.time - data.start_time);
    // SAFETY: checked non-NULL above; the importer's variables.
    unsafe {
        write_out(event_handling_needed, event, "eventHandlingNeeded", name)?;
        write_out(terminate_simulation, false, "terminateSimulation", name)?;
        write_out(early_return, false, "earlyReturn", name)?;
        write_out(last_successful_time, data.time, "lastSuccessfulTime", name)?;
    }
    result
});

// -------------------------------------------------------------------------------------------------
// FMU state (the same states and checks as FMI 2.0's)

export!(fn fmi3GetFMUState(c, state: *mut Fmi3FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the importer passes a pointer to its fmi3FMUState variable.
    unsafe { abi::get_fmu_state(inst, state, name) }
});

export!(fn fmi3SetFMUState(c, state: Fmi3FmuState) as FMU_STATE, |inst, name| {
    // SAFETY: the importer passes a state it got from this FMU.
    unsafe { abi::set_fmu_state(inst, state, name) }
});

export!(fn fmi3FreeFMUState(c, state: *mut Fmi3FmuState) as FMU_STATE, |_inst, name| {
    // SAFETY: a non-NULL `state` points to the importer's fmi3FMUState variable.
    unsafe { abi::free_fmu_state(state, name) }
});

export!(fn fmi3SerializedFMUStateSize(c, state: Fmi3FmuState, size: *mut usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the importer passes a state it got from this FMU and a pointer to its size_t.
    unsafe { abi::serialized_state_size(state, size, name) }
});

export!(fn fmi3SerializeFMUState(c, state: Fmi3FmuState, bytes: *mut u8, size: usize) as FMU_STATE, |_inst, name| {
    // SAFETY: the importer passes a state it got from this FMU and a buffer of `size` bytes.
    unsafe { abi::serialize_state(state, bytes, size, name) }
});

export!(fn fmi3DeserializeFMUState(c, bytes: *const u8, size: usize, state: *mut Fmi3FmuState) as FMU_STATE,
    |inst, name| {
    // SAFETY: the importer passes a buffer of `size` bytes and a pointer to its fmi3FMUState variable.
    unsafe { abi::deserialize_state(inst, bytes, size, state, name) }
});

// -------------------------------------------------------------------------------------------------
// Unsupported optional functions, and the functions of the other interface types

fn unsupported(function: &str, why: &str) -> FmiResult {
    Err(fail!("{function} is not supported by this FMU ({why})"))
}

/// Functions of the other interface types, or optional ones this FMU does not provide: `$why` says which.
macro_rules! refused {
    ($($f:ident($($arg:ident: $ty:ty),*) => $why:literal;)*) => {$(
        export!(fn $f(c $(, $arg: $ty)*) as ANY_LIVE, |_, name| unsupported(name, $why));
    )*};
}
refused! {
    fmi3GetNumberOfVariableDependencies(_vr: Fmi3ValueReference, _n: *mut usize) =>
        "providesPerElementDependencies = false: the dependencies are in the modelDescription";
    fmi3GetVariableDependencies(_dependent: Fmi3ValueReference, _element_indices_of_dependent: *mut usize,
        _independents: *mut Fmi3ValueReference, _element_indices_of_independents: *mut usize,
        _dependency_kinds: *mut c_int, _n: usize) =>
        "providesPerElementDependencies = false: the dependencies are in the modelDescription";
    fmi3GetDirectionalDerivative(_unknowns: *const Fmi3ValueReference, _n_unknowns: usize,
        _knowns: *const Fmi3ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize) => "providesDirectionalDerivatives = false";
    fmi3GetAdjointDerivative(_unknowns: *const Fmi3ValueReference, _n_unknowns: usize,
        _knowns: *const Fmi3ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize) => "providesAdjointDerivatives = false";
    fmi3GetOutputDerivatives(_vr: *const Fmi3ValueReference, _nvr: usize, _orders: *const i32, _values: *mut f64,
        _n_values: usize) => "maxOutputDerivativeOrder = 0";
    fmi3EnterConfigurationMode() => "the FMU has no structural parameters";
    fmi3ExitConfigurationMode() => "the FMU has no structural parameters";
    fmi3EvaluateDiscreteStates() => "providesEvaluateDiscreteStates = false";
    fmi3EnterContinuousTimeMode() => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3CompletedIntegratorStep(_no_set_fmu_state_prior: Fmi3Boolean, _enter_event_mode: *mut Fmi3Boolean,
        _terminate_simulation: *mut Fmi3Boolean) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3SetTime(_time: f64) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3SetContinuousStates(_x: *const f64, _n: usize) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetContinuousStateDerivatives(_dx: *mut f64, _n: usize) =>
        "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetEventIndicators(_indicators: *mut f64, _n: usize) =>
        "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetContinuousStates(_x: *mut f64, _n: usize) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetNominalsOfContinuousStates(_nominals: *mut f64, _n: usize) =>
        "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetNumberOfEventIndicators(_n: *mut usize) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3GetNumberOfContinuousStates(_n: *mut usize) => "a Model Exchange function; this FMU is Co-Simulation only";
    fmi3ActivateModelPartition(_clock: Fmi3ValueReference, _activation_time: f64) =>
        "a Scheduled Execution function; this FMU is Co-Simulation only";
}
