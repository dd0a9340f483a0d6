//! The C side of the FMI boundary, shared by the FMI 2.0 (`ffi.rs`) and FMI 3.0 (`fmi3.rs`) exports: the fmi2
//! types, the master's logger, what the opaque pointers point to, the call guard, the export macros, the
//! pointer-to-slice conversions, and the bodies of the functions both interfaces share (freeing an instance,
//! the FMU-state functions).
//!
//! Every function taking an instance goes through [`guarded`]: instance pointer check, the state-machine
//! guard, `catch_unwind` (a panic becomes fmi2Fatal and never unwinds into the master), logging of every
//! failure, and the Error/Fatal state transitions.
//!
//! **The logger is called outside the panic barrier.** A host may end a thread from inside its logger
//! callback: CPython does (`pthread_exit`) when a daemon thread calls back into an interpreter that is
//! finalising. That forced unwind has to pass through the FMU to the thread's start. Inside `catch_unwind`
//! it was caught as a foreign exception and the process aborted ("FATAL: exception not rethrown", found for
//! issue 25 by tests/python/test_fmu_exit.py). So a call's messages are queued while it runs and handed to
//! the logger when it returns ([`Pending`]; FMI 2.0's [`CLogSink`] and FMI 3.0's `fmi3::Fmi3LogSink` both
//! queue there), from the exports, which are `extern "C-unwind"` for that reason alone (`named!`, the one
//! macro every export of both interfaces is written with): no panic leaves them (they catch every one), only
//! the host's own unwinding passes.
use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::logging::{bail, fail, FmiResult, LogSink, Status};
use crate::machine::Func;
use crate::model::{Model, Snapshot};
use crate::snapshot;
use crate::vars::LogCategory;

pub type Fmi2Component = *mut c_void;
pub type Fmi2FmuState = *mut c_void;
pub type Fmi2Status = c_int;
pub type Fmi2Boolean = c_int;
pub type Fmi2ValueReference = c_uint;

pub const FMI2_TRUE: Fmi2Boolean = 1;
pub const FMI2_COSIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: variadic, `message` is a printf format; "C-unwind": the host may unwind out of it
/// (module docs).
pub type LoggerFn = unsafe extern "C-unwind" fn(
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
pub const STATUS_KIND_LAST_SUCCESSFUL_TIME: c_int = 2;
pub const STATUS_KIND_TERMINATED: c_int = 3;

/// The messages of the call in progress (status, category, text), queued by a sink's `log` and handed to the
/// importer's logger by its `flush`, after the panic barrier (module docs).
#[derive(Default)]
pub struct Pending(RefCell<Vec<(c_int, CString, CString)>>);

impl Pending {
    pub fn push(&self, status: Status, category: LogCategory, message: CString) {
        if let Ok(mut pending) = self.0.try_borrow_mut() {
            pending.push((status as c_int, c_string(category.into()), message));
        }
    }

    /// Hands each queued message to `deliver`, in order, and empties the queue; nothing here panics. The
    /// queue is released before the first delivery, so a host that unwinds out of `deliver` leaves it usable.
    pub fn drain(&self, mut deliver: impl FnMut(c_int, &CStr, &CStr)) {
        let Ok(mut pending) = self.0.try_borrow_mut() else {
            return;
        };
        let batch = std::mem::take(&mut *pending);
        drop(pending);
        for (status, category, message) in &batch {
            deliver(*status, category, message);
        }
    }
}

/// The master's logger, copied at fmi2Instantiate (the callback struct is only valid during that call).
pub struct CLogSink {
    logger: LoggerFn,
    environment: *mut c_void,
    instance_name: CString,
    pending: Pending,
}

// SAFETY: FMI lets the master call an instance from any thread (one at a time), and the logger callback
// with its environment pointer is the master's, valid for the instance's lifetime on every such thread.
unsafe impl Send for CLogSink {}

pub fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).expect("NUL bytes were replaced")
}

impl CLogSink {
    pub fn new(logger: LoggerFn, environment: *mut c_void, instance_name: CString) -> Self {
        Self {
            logger,
            environment,
            instance_name,
            pending: Pending::default(),
        }
    }
}

impl LogSink for CLogSink {
    fn log(&self, status: Status, category: LogCategory, message: &str) {
        // `#` starts a value-reference escape in FMI messages; a literal one is written `##`.
        self.pending
            .push(status, category, c_string(&message.replace('#', "##")));
    }

    fn flush(&self) {
        self.pending.drain(|status, category, message| {
            // SAFETY: the logger is the master's callback; "%s" with one C string argument matches the
            // printf contract, so no `%` in the text is ever interpreted.
            unsafe {
                (self.logger)(
                    self.environment,
                    self.instance_name.as_ptr(),
                    status,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            }
        });
    }
}

/// An exported function whose name is written once: the body sees it, through `stringify!`, as `$name`.
macro_rules! named {
    (fn $f:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?, |$name:ident| $body:expr) => {
        // "C-unwind" lets a host's forced unwind out of its logger pass (module docs); no panic leaves.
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
        $crate::abi::named!(fn $f($c: $crate::abi::Fmi2Component $(, $arg: $ty)*) -> $crate::abi::Fmi2Status, |$name| {
            $crate::abi::guarded($c, $name, $crate::machine::Func::$func, |$inst| $body)
        });
    };
}

pub(crate) use {export, named};

pub const INSTANCE_MAGIC: u64 = 0x464d_5241_4349_4e53; // "FMRACINS"
pub const STATE_MAGIC: u64 = 0x464d_5241_4353_5441; // "FMRACSTA"

/// What an `fmi2Component` points to.
pub struct Instance {
    pub magic: u64,
    pub model: Model,
    /// Strings returned by fmi2GetString stay valid until the next call on this instance.
    pub string_buffer: Vec<CString>,
}

/// What an `fmi2FMUstate` points to.
pub struct StateBox {
    pub magic: u64,
    pub snapshot: Snapshot,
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
            let category = match failure.status {
                Status::Fatal => LogCategory::StatusFatal,
                Status::Discard => LogCategory::StatusWarning,
                _ => LogCategory::StatusError,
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
    inst.model.logger.flush(); // outside the panic barrier (module docs)
    status as Fmi2Status
}

/// A slice from a C array; NULL is fine only when `n == 0`.
///
/// # Safety
/// A non-null `ptr` must point to `n` valid elements that stay alive and unaliased for `'a`.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str, function: &str) -> FmiResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        bail!("{function}: {what} is NULL but {n} elements were announced");
    }
    Ok(std::slice::from_raw_parts(ptr, n))
}

/// # Safety
/// As for [`slice`], for writing.
pub unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str, function: &str) -> FmiResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        bail!("{function}: {what} is NULL but {n} elements were announced");
    }
    Ok(std::slice::from_raw_parts_mut(ptr, n))
}

/// # Safety
/// A non-null `ptr` must be a NUL-terminated string.
pub unsafe fn string_arg(ptr: *const c_char, what: &str, function: &str) -> FmiResult<String> {
    if ptr.is_null() {
        bail!("{function}: {what} is NULL");
    }
    CStr::from_ptr(ptr)
        .to_str()
        .map(str::to_string)
        .map_err(|_| fail!("{function}: {what} is not valid UTF-8"))
}

/// Writes `value` through one of the master's out-pointers.
///
/// # Safety
/// A non-null `ptr` must point to a writable `T`.
pub unsafe fn write_out<T>(ptr: *mut T, value: T, what: &str, function: &str) -> FmiResult {
    if ptr.is_null() {
        bail!("{function}: {what} is NULL");
    }
    *ptr = value;
    Ok(Status::Ok)
}

/// fmi2Instantiate / fmi3InstantiateCoSimulation (and the FMI 3.0 interfaces it refuses): runs `make` inside
/// the panic barrier; outside it, delivers the messages `make` queued (the new instance's, or the refusal's in
/// its sink) and then hands the instance to the master, counted as live (see `unload.rs`).
pub fn instantiated<S: LogSink>(make: impl FnOnce() -> Result<Box<Instance>, Option<S>>) -> Fmi2Component {
    match catch_unwind(AssertUnwindSafe(make)) {
        Ok(Ok(instance)) => {
            instance.model.logger.flush();
            crate::unload::LIVE_INSTANCES.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            Box::into_raw(instance) as Fmi2Component
        }
        Ok(Err(refusal)) => {
            if let Some(sink) = refusal {
                sink.flush();
            }
            std::ptr::null_mut()
        }
        Err(_) => std::ptr::null_mut(),
    }
}

/// fmi2FreeInstance / fmi3FreeInstance.
pub fn free_instance(c: Fmi2Component, name: &str) {
    let status = guarded(c, name, Func::FREE_INSTANCE, |inst| {
        inst.model.logger.event("freeing the instance");
        Ok(Status::Ok)
    });
    if status <= Status::Warning as Fmi2Status || status == Status::Fatal as Fmi2Status {
        let ptr = c as *mut Instance;
        // SAFETY: `guarded` verified the pointer; it came from Box::into_raw in `instantiated`.
        // Clearing the magic first makes a second free of the same pointer fail the check (best effort).
        let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
            (*ptr).magic = 0;
            drop(Box::from_raw(ptr));
        }));
        crate::unload::LIVE_INSTANCES.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
    }
}

/// # Safety
/// `state` must be NULL or a pointer returned by fmi2GetFMUstate/fmi2DeSerializeFMUstate and not freed.
pub unsafe fn state_ref<'a>(state: Fmi2FmuState, function: &str) -> FmiResult<&'a StateBox> {
    let ptr = state as *const StateBox;
    if ptr.is_null() || (*ptr).magic != STATE_MAGIC {
        bail!("{function}: FMUstate is not a state of this FMU (NULL or freed)");
    }
    Ok(&*ptr)
}

pub fn new_state(snapshot: Snapshot) -> Fmi2FmuState {
    Box::into_raw(Box::new(StateBox {
        magic: STATE_MAGIC,
        snapshot,
    })) as Fmi2FmuState
}

/// Get FMU state: a new state, or the master's earlier one overwritten in place.
///
/// # Safety
/// A non-null `state` points to the master's FMU-state variable.
pub unsafe fn get_fmu_state(inst: &mut Instance, state: *mut Fmi2FmuState, name: &str) -> FmiResult {
    if state.is_null() {
        bail!("{name}: the FMUstate pointer is NULL");
    }
    let snapshot = inst.model.snapshot();
    let existing = *state;
    if existing.is_null() {
        *state = new_state(snapshot);
    } else {
        // A non-NULL state is one we returned earlier: FMI says to overwrite it in place.
        // Checked by state_ref; exclusive because the master hands it back to us.
        state_ref(existing, name)?;
        (*(existing as *mut StateBox)).snapshot = snapshot;
    }
    inst.model
        .logger
        .event(&format!("FMU state saved at t = {} s", inst.model.data.time));
    Ok(Status::Ok)
}

/// # Safety
/// As for [`state_ref`].
pub unsafe fn set_fmu_state(inst: &mut Instance, state: Fmi2FmuState, name: &str) -> FmiResult {
    let saved = state_ref(state, name)?;
    inst.model.restore(&saved.snapshot)
}

/// # Safety
/// A non-null `state` points to the master's FMU-state variable, which holds NULL or one of our states.
pub unsafe fn free_fmu_state(state: *mut Fmi2FmuState, name: &str) -> FmiResult {
    let ptr = if state.is_null() {
        std::ptr::null_mut()
    } else {
        *state
    };
    if ptr.is_null() {
        return Ok(Status::Ok);
    }
    // Checked by state_ref; the box came from Box::into_raw in new_state.
    state_ref(ptr, name)?;
    let boxed = ptr as *mut StateBox;
    (*boxed).magic = 0;
    drop(Box::from_raw(boxed));
    *state = std::ptr::null_mut();
    Ok(Status::Ok)
}

/// # Safety
/// As for [`state_ref`]; a non-null `size` points to the master's size_t.
pub unsafe fn serialized_state_size(state: Fmi2FmuState, size: *mut usize, name: &str) -> FmiResult {
    let saved = state_ref(state, name)?;
    write_out(size, snapshot::encode(&saved.snapshot).len(), "size", name)
}

/// # Safety
/// As for [`state_ref`]; a non-null `bytes` points to `size` writable bytes.
pub unsafe fn serialize_state(state: Fmi2FmuState, bytes: *mut u8, size: usize, name: &str) -> FmiResult {
    let saved = state_ref(state, name)?;
    let blob = snapshot::encode(&saved.snapshot);
    if size != blob.len() {
        bail!(
            "{name}: the buffer has {size} bytes, the state needs exactly {} (ask fmi2SerializedFMUstateSize)",
            blob.len()
        );
    }
    let out = slice_mut(bytes, size, "serializedState", name)?;
    out.copy_from_slice(&blob);
    Ok(Status::Ok)
}

/// # Safety
/// A non-null `bytes` points to `size` bytes; a non-null `state` to the master's FMU-state variable.
pub unsafe fn deserialize_state(
    inst: &mut Instance,
    bytes: *const u8,
    size: usize,
    state: *mut Fmi2FmuState,
    name: &str,
) -> FmiResult {
    if state.is_null() {
        bail!("{name}: the FMUstate pointer is NULL");
    }
    let blob = slice(bytes, size, "serializedState", name)?;
    let snapshot =
        snapshot::decode(blob).map_err(|e| fail!("{name}: the {size}-byte state was rejected: {}", e.0))?;
    // A fresh state every time: the incoming value may be uninitialized.
    *state = new_state(snapshot);
    inst.model.logger.event("FMU state deserialized");
    Ok(Status::Ok)
}
