//! A minimal FMI 2.0 Co-Simulation importer over `libloading`: just the calls one benchmark tick makes.
//!
//! This is the only module of the harness with `unsafe`: every call crosses into the FMU's C ABI. The
//! harness owns the callback struct (boxed, alive until `fmi2FreeInstance`), and every status is checked
//! so that a failing FMU stops the benchmark with the function's name instead of timing error paths.
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::fmt;
use std::path::Path;

type Component = *mut c_void;
type Status = c_int;
const FMI2_OK: Status = 0;
const FMI2_WARNING: Status = 1;
const FMI2_TRUE: c_int = 1;
const FMI2_FALSE: c_int = 0;
const FMI2_CO_SIMULATION: c_int = 1;

/// The FMI 2.0 logger is variadic. Defining a C-variadic function is unstable in Rust, so the harness
/// declares the fixed arguments plus one pointer: on the x86-64 System V and AArch64 Linux ABIs the first
/// variadic argument travels in the next integer register, which is where a `"%s"` call puts its string.
/// Any other format is printed verbatim, without reading arguments.
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, *const c_char);

#[repr(C)]
struct CallbackFunctions {
    logger: Logger,
    allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    free_memory: unsafe extern "C" fn(*mut c_void),
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

extern "C" {
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

unsafe extern "C" fn allocate_memory(count: usize, size: usize) -> *mut c_void {
    // SAFETY: plain libc calloc; the FMU frees through `free_memory`.
    unsafe { calloc(count, size) }
}

unsafe extern "C" fn free_memory(ptr: *mut c_void) {
    // SAFETY: `ptr` came from `allocate_memory` (or is null), as FMI 2.0 requires.
    unsafe { free(ptr) }
}

unsafe extern "C" fn logger(
    _env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    first_arg: *const c_char,
) {
    // SAFETY: FMI 2.0 passes NUL-terminated strings (or null); a "%s" call passes one more string.
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let format = text(message);
    let body = if format == "%s" { text(first_arg) } else { format };
    // Warnings and errors only: the benchmark is run with logging off, so anything that arrives matters.
    if status >= FMI2_WARNING {
        eprintln!(
            "FMU [{}] {} (status {status}): {body}",
            text(instance),
            text(category)
        );
    }
}

#[derive(Debug)]
pub struct FmiError(pub String);

impl fmt::Display for FmiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FmiError {}

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    c_int,
    c_int,
) -> Component;
type SetupExperiment = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status;
type NoArgs = unsafe extern "C" fn(Component) -> Status;
type RealIo = unsafe extern "C" fn(Component, *const c_uint, usize, *mut f64) -> Status;
type RealSet = unsafe extern "C" fn(Component, *const c_uint, usize, *const f64) -> Status;
type IntegerIo = unsafe extern "C" fn(Component, *const c_uint, usize, *mut c_int) -> Status;
type IntegerSet = unsafe extern "C" fn(Component, *const c_uint, usize, *const c_int) -> Status;
type DoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> Status;
type FreeInstance = unsafe extern "C" fn(Component);

/// The loaded library's entry points, resolved once (a symbol lookup per tick would be timed otherwise).
struct Api {
    instantiate: Instantiate,
    setup_experiment: SetupExperiment,
    enter_initialization_mode: NoArgs,
    exit_initialization_mode: NoArgs,
    reset: NoArgs,
    terminate: NoArgs,
    set_real: RealSet,
    get_real: RealIo,
    set_integer: IntegerSet,
    get_integer: IntegerIo,
    do_step: DoStep,
    free_instance: FreeInstance,
}

/// One FMU instance. Dropping it frees the instance, then unloads the library.
pub struct Instance {
    component: Component,
    api: Api,
    _callbacks: Box<CallbackFunctions>,
    _library: libloading::Library,
}

fn symbol<T: Copy>(library: &libloading::Library, name: &str) -> Result<T, FmiError> {
    // SAFETY: each `T` above is the FMI 2.0 header's signature of the symbol named.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| FmiError(format!("the FMU library does not export `{name}`: {e}")))
}

fn check(function: &str, status: Status) -> Result<(), FmiError> {
    if status == FMI2_OK {
        Ok(())
    } else {
        Err(FmiError(format!(
            "{function} returned status {status} (0 = fmi2OK expected)"
        )))
    }
}

impl Instance {
    /// Loads `library` and instantiates it as a Co-Simulation slave with logging off.
    pub fn new(
        library: &Path,
        instance_name: &str,
        guid: &str,
        resource_uri: &str,
    ) -> Result<Self, FmiError> {
        // SAFETY: loading runs the library's initializers; the FMU is ours and has none with side effects.
        let library = unsafe { libloading::Library::new(library) }
            .map_err(|e| FmiError(format!("cannot load {}: {e}; run `make fmu`", library.display())))?;
        let api = Api {
            instantiate: symbol(&library, "fmi2Instantiate")?,
            setup_experiment: symbol(&library, "fmi2SetupExperiment")?,
            enter_initialization_mode: symbol(&library, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: symbol(&library, "fmi2ExitInitializationMode")?,
            reset: symbol(&library, "fmi2Reset")?,
            terminate: symbol(&library, "fmi2Terminate")?,
            set_real: symbol(&library, "fmi2SetReal")?,
            get_real: symbol(&library, "fmi2GetReal")?,
            set_integer: symbol(&library, "fmi2SetInteger")?,
            get_integer: symbol(&library, "fmi2GetInteger")?,
            do_step: symbol(&library, "fmi2DoStep")?,
            free_instance: symbol(&library, "fmi2FreeInstance")?,
        };
        let callbacks = Box::new(CallbackFunctions {
            logger,
            allocate_memory,
            free_memory,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        let c = |s: &str, what: &str| {
            CString::new(s).map_err(|_| FmiError(format!("{what} contains a NUL byte: {s:?}")))
        };
        let (name, guid, uri) = (
            c(instance_name, "instance name")?,
            c(guid, "GUID")?,
            c(resource_uri, "URI")?,
        );
        // SAFETY: all strings are NUL-terminated and outlive the call; `callbacks` outlives the instance.
        let component = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if component.is_null() {
            return Err(FmiError(
                "fmi2Instantiate returned NULL (see the FMU's log lines above)".into(),
            ));
        }
        Ok(Self {
            component,
            api,
            _callbacks: callbacks,
            _library: library,
        })
    }

    pub fn setup_experiment(&mut self, start: f64, stop: f64) -> Result<(), FmiError> {
        // SAFETY: live component; scalar arguments only.
        check("fmi2SetupExperiment", unsafe {
            (self.api.setup_experiment)(self.component, FMI2_FALSE, 0.0, start, FMI2_TRUE, stop)
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        // SAFETY: live component.
        check("fmi2EnterInitializationMode", unsafe {
            (self.api.enter_initialization_mode)(self.component)
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        // SAFETY: live component.
        check("fmi2ExitInitializationMode", unsafe {
            (self.api.exit_initialization_mode)(self.component)
        })
    }

    pub fn reset(&mut self) -> Result<(), FmiError> {
        // SAFETY: live component.
        check("fmi2Reset", unsafe { (self.api.reset)(self.component) })
    }

    pub fn terminate(&mut self) -> Result<(), FmiError> {
        // SAFETY: live component.
        check("fmi2Terminate", unsafe { (self.api.terminate)(self.component) })
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[c_uint], values: &[f64]) -> Result<(), FmiError> {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: both slices hold `vrs.len()` elements and outlive the call.
        check("fmi2SetReal", unsafe {
            (self.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[c_uint], values: &mut [f64]) -> Result<(), FmiError> {
        assert_eq!(vrs.len(), values.len(), "one slot per value reference");
        // SAFETY: both slices hold `vrs.len()` elements; the FMU writes only `values`.
        check("fmi2GetReal", unsafe {
            (self.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        })
    }

    pub fn set_integer(&mut self, vrs: &[c_uint], values: &[c_int]) -> Result<(), FmiError> {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: both slices hold `vrs.len()` elements and outlive the call.
        check("fmi2SetInteger", unsafe {
            (self.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[c_uint], values: &mut [c_int]) -> Result<(), FmiError> {
        assert_eq!(vrs.len(), values.len(), "one slot per value reference");
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices hold `vrs.len()` elements; the FMU writes only `values`.
        check("fmi2GetInteger", unsafe {
            (self.api.get_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        })
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        // SAFETY: live component; scalar arguments only.
        check("fmi2DoStep", unsafe {
            (self.api.do_step)(self.component, t, h, FMI2_TRUE)
        })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed exactly once, before the library is unloaded.
        unsafe { (self.api.free_instance)(self.component) }
    }
}
