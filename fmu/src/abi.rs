//! The C side of the FMI boundary: the fmi2 types, the master's logger, what the opaque pointers point
//! to, the call guard and the pointer-to-slice conversions.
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
//! the logger when it returns ([`CLogSink::flush`]), from the exports, which are `extern "C-unwind"` for
//! that reason alone: no panic leaves them (they catch every one), only the host's own unwinding passes.
use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::logging::{bail, fail, FmiResult, LogSink, Status};
use crate::machine::Func;
use crate::model::{Model, Snapshot};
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

/// The master's logger, copied at fmi2Instantiate (the callback struct is only valid during that call).
pub struct CLogSink {
    logger: LoggerFn,
    environment: *mut c_void,
    instance_name: CString,
    /// The messages of the call in progress (status, category, text), for [`CLogSink::flush`].
    pending: RefCell<Vec<(Fmi2Status, CString, CString)>>,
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
            pending: RefCell::new(Vec::new()),
        }
    }
}

impl LogSink for CLogSink {
    fn log(&self, status: Status, category: LogCategory, message: &str) {
        // `#` starts a value-reference escape in FMI messages; a literal one is written `##`.
        let message = c_string(&message.replace('#', "##"));
        let category = c_string(category.into());
        if let Ok(mut pending) = self.pending.try_borrow_mut() {
            pending.push((status as Fmi2Status, category, message));
        }
    }

    /// Hands the queued messages to the master's logger, in order. Called by the exports after their
    /// panic barrier (module docs); nothing here panics.
    fn flush(&self) {
        let Ok(mut pending) = self.pending.try_borrow_mut() else {
            return;
        };
        let batch = std::mem::take(&mut *pending);
        drop(pending);
        for (status, category, message) in batch {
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
        }
    }
}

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
