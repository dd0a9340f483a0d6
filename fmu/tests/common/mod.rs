//! Drives the exported `fmi2*` functions through the rlib, as a C master would, with a capturing logger.
#![allow(dead_code)]

pub mod fmi3;

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use fmu_tools::package::resource_files;
use FunnelMRAC::ffi::{self, CallbackFunctions, Fmi2Component, Fmi2FmuState, LoggerFn};
use FunnelMRAC::machine::MachineState;
use FunnelMRAC::vars;

pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

pub const H: f64 = 0.005;

/// One call of the logger.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub status: c_int,
    pub category: String,
    pub format: String,
    pub message: String,
}

type Log = Mutex<Vec<Record>>;

/// The logger's non-variadic twin: the FMU always calls it as `(env, name, status, category, "%s", text)`.
/// Defining a variadic function is not stable Rust; on x86-64 System V a variadic call with pointer/integer
/// arguments reaches a callee with the same fixed parameters unchanged, which is all the tests need.
unsafe extern "C" fn capture(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    text: *const c_char,
) {
    let log = &*(env as *const Log);
    let read = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    log.lock().unwrap().push(Record {
        status,
        category: read(category),
        format: read(format),
        message: read(text),
    });
}

type PlainLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, *const c_char);

pub fn logger() -> LoggerFn {
    // SAFETY: see `capture`.
    unsafe { std::mem::transmute::<PlainLogger, LoggerFn>(capture) }
}

/// A resources/ folder as the packager ships it, in a fresh temporary directory whose name needs
/// percent-encoding in a URI.
pub fn resources_dir() -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir()
        .join(format!(
            "funnel mrac fmu test, 100% odd & ü {} {n}",
            std::process::id()
        ))
        .join("resources");
    for (path, bytes) in resource_files() {
        let target = dir.join(path);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::write(target, bytes).unwrap();
    }
    dir
}

pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for b in path.to_str().unwrap().bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

pub fn vr(name: &str) -> u32 {
    vars::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// The Real outputs, in table order.
pub fn real_output_vrs() -> Vec<u32> {
    vars::variables()
        .iter()
        .filter(|v| v.causality == vars::Causality::Output && v.ty == vars::VarType::Real)
        .map(|v| v.vr)
        .collect()
}

pub const MEASUREMENT: [&str; 13] = [
    "pos.x", "pos.y", "pos.z", "vel.x", "vel.y", "vel.z", "quat.w", "quat.x", "quat.y", "quat.z", "omega.x",
    "omega.y", "omega.z",
];

/// A deterministic, varying measurement for tick k (a slow wobble around the start point).
pub fn measurement(k: usize) -> [f64; 13] {
    let t = k as f64 * H;
    let (s, c) = (0.3 * t).sin_cos();
    let half = 0.02 * s;
    [
        0.0293 + 0.05 * s,
        0.02 * c - 0.02,
        -0.049 - 0.1 * t.min(1.0),
        0.015 * c,
        -0.006 * s,
        -0.1,
        half.cos(),
        half.sin(),
        0.0,
        0.0,
        0.01 * c,
        -0.01 * s,
        0.0,
    ]
}

pub struct Fmu {
    pub c: Fmi2Component,
    log: Box<Log>,
    pub resources: PathBuf,
    pub time: f64,
}

// SAFETY: the instance and its log are used from one thread at a time (the tests move whole `Fmu`s).
unsafe impl Send for Fmu {}

impl Fmu {
    pub fn new() -> Self {
        Self::instantiate(vars::guid(), true).expect("instantiation succeeds")
    }

    /// `None` when fmi2Instantiate returns NULL; the log is returned for inspection.
    pub fn instantiate(guid: &str, logging_on: bool) -> Result<Self, Vec<Record>> {
        Self::instantiate_with(guid, ffi::FMI2_COSIMULATION, logging_on)
    }

    pub fn instantiate_with(guid: &str, fmu_type: c_int, logging_on: bool) -> Result<Self, Vec<Record>> {
        Self::instantiate_at(guid, fmu_type, logging_on, None)
    }

    /// With `location` as fmuResourceLocation instead of the file: URI of a fresh resources/ folder.
    pub fn instantiate_with_location(location: &str) -> Result<Self, Vec<Record>> {
        Self::instantiate_at(vars::guid(), ffi::FMI2_COSIMULATION, true, Some(Some(location)))
    }

    /// With fmuResourceLocation = NULL.
    pub fn instantiate_with_null_location() -> Result<Self, Vec<Record>> {
        Self::instantiate_at(vars::guid(), ffi::FMI2_COSIMULATION, true, Some(None))
    }

    fn instantiate_at(
        guid: &str,
        fmu_type: c_int,
        logging_on: bool,
        location: Option<Option<&str>>,
    ) -> Result<Self, Vec<Record>> {
        Self::instantiate_raw(Some("test instance"), Some(guid), fmu_type, logging_on, location)
    }

    /// Every argument of fmi2Instantiate as a master may pass it (`None` name or GUID: NULL).
    pub fn instantiate_raw(
        name: Option<&str>,
        guid: Option<&str>,
        fmu_type: c_int,
        logging_on: bool,
        // None: a fresh resources/ folder; Some(None): NULL; Some(Some(uri)): that string.
        location: Option<Option<&str>>,
    ) -> Result<Self, Vec<Record>> {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let resources = resources_dir();
        let callbacks = CallbackFunctions {
            logger: Some(logger()),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const Log as *mut c_void,
        };
        let name = name.map(|n| CString::new(n).unwrap());
        let guid = guid.map(|g| CString::new(g).unwrap());
        let uri = location
            .unwrap_or(Some(&file_uri(&resources)))
            .map(|u| CString::new(u).unwrap());
        let c = ffi::fmi2Instantiate(
            name.as_ref().map_or(std::ptr::null(), |n| n.as_ptr()),
            fmu_type,
            guid.as_ref().map_or(std::ptr::null(), |g| g.as_ptr()),
            uri.as_ref().map_or(std::ptr::null(), |u| u.as_ptr()),
            &callbacks,
            0,
            c_int::from(logging_on),
        );
        // The callback struct, name, GUID and URI die at the end of this function: the FMU must have
        // copied what it needs.
        if c.is_null() {
            let _ = std::fs::remove_dir_all(resources.parent().unwrap());
            return Err(log.lock().unwrap().clone());
        }
        Ok(Self {
            c,
            log,
            resources,
            time: 0.0,
        })
    }

    pub fn log(&self) -> Vec<Record> {
        self.log.lock().unwrap().clone()
    }

    pub fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }

    /// The messages logged with `status`.
    pub fn messages(&self, status: c_int) -> Vec<String> {
        self.log()
            .into_iter()
            .filter(|r| r.status == status)
            .map(|r| r.message)
            .collect()
    }

    pub fn last_error(&self) -> String {
        self.messages(ERROR).pop().unwrap_or_default()
    }

    pub fn state(&self) -> MachineState {
        ffi::machine_state(self.c).expect("a live instance")
    }

    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> c_int {
        self.time = start;
        ffi::fmi2SetupExperiment(
            self.c,
            0,
            0.0,
            start,
            c_int::from(stop.is_some()),
            stop.unwrap_or(0.0),
        )
    }

    pub fn enter(&self) -> c_int {
        ffi::fmi2EnterInitializationMode(self.c)
    }

    pub fn exit(&self) -> c_int {
        ffi::fmi2ExitInitializationMode(self.c)
    }

    pub fn set_reals(&self, names: &[&str], values: &[f64]) -> c_int {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        ffi::fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
    }

    pub fn set_real(&self, name: &str, value: f64) -> c_int {
        self.set_reals(&[name], &[value])
    }

    pub fn set_integer(&self, name: &str, value: c_int) -> c_int {
        let vr = vr(name);
        ffi::fmi2SetInteger(self.c, &vr, 1, &value)
    }

    pub fn set_string(&self, name: &str, value: &str) -> c_int {
        let vr = vr(name);
        let value = CString::new(value).unwrap();
        let ptr = value.as_ptr();
        ffi::fmi2SetString(self.c, &vr, 1, &ptr)
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        let status = ffi::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr());
        (status, values)
    }

    pub fn get_real(&self, name: &str) -> f64 {
        let (status, v) = self.get_reals(&[vr(name)]);
        assert_eq!(status, OK, "fmi2GetReal({name}): {}", self.last_error());
        v[0]
    }

    /// Enters initialization mode (Get is not legal in instantiated) and reads one Real.
    pub fn get_real_in_init(&mut self, name: &str) -> f64 {
        assert_eq!(self.setup(0.0, None), OK);
        assert_eq!(self.enter(), OK);
        self.get_real(name)
    }

    pub fn get_integer(&self, name: &str) -> c_int {
        let vr = vr(name);
        let mut value = -1;
        let status = ffi::fmi2GetInteger(self.c, &vr, 1, &mut value);
        assert_eq!(status, OK, "fmi2GetInteger({name}): {}", self.last_error());
        value
    }

    pub fn get_string(&self, name: &str) -> String {
        let vr = vr(name);
        let mut ptr: *const c_char = std::ptr::null();
        let status = ffi::fmi2GetString(self.c, &vr, 1, &mut ptr);
        assert_eq!(status, OK, "fmi2GetString({name}): {}", self.last_error());
        // SAFETY: the FMU keeps the string alive until the next call.
        unsafe { CStr::from_ptr(ptr) }.to_str().unwrap().to_string()
    }

    pub fn outputs(&self) -> Vec<f64> {
        let (status, v) = self.get_reals(&real_output_vrs());
        assert_eq!(status, OK, "fmi2GetReal(outputs): {}", self.last_error());
        v
    }

    /// setup(0, stop) → enter → measurement(0) → `in_init` → exit, all asserted OK (or Warning).
    pub fn initialize(&mut self, in_init: impl FnOnce(&Fmu)) {
        assert_eq!(self.setup(0.0, Some(21.5)), OK);
        assert_eq!(self.enter(), OK);
        assert_eq!(self.set_reals(&MEASUREMENT, &measurement(0)), OK);
        in_init(self);
        let status = self.exit();
        assert!(
            status <= WARNING,
            "fmi2ExitInitializationMode: {}",
            self.last_error()
        );
    }

    pub fn do_step(&mut self, h: f64) -> c_int {
        let status = ffi::fmi2DoStep(self.c, self.time, h, 0);
        if status <= WARNING {
            self.time += h;
        }
        status
    }

    /// n ticks k0..k0+n with the varying measurement; returns every tick's Real outputs.
    pub fn run(&mut self, k0: usize, n: usize) -> Vec<Vec<f64>> {
        (k0..k0 + n)
            .map(|k| {
                assert_eq!(self.set_reals(&MEASUREMENT, &measurement(k)), OK);
                let status = self.do_step(H);
                assert!(status <= WARNING, "fmi2DoStep at tick {k}: {}", self.last_error());
                self.outputs()
            })
            .collect()
    }

    pub fn get_state(&self) -> Fmi2FmuState {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(
            ffi::fmi2GetFMUstate(self.c, &mut state),
            OK,
            "{}",
            self.last_error()
        );
        state
    }

    pub fn serialize(&self, state: Fmi2FmuState) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(ffi::fmi2SerializedFMUstateSize(self.c, state, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            ffi::fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr(), size),
            OK,
            "{}",
            self.last_error()
        );
        bytes
    }

    /// (status, state) of fmi2DeSerializeFMUstate.
    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, Fmi2FmuState) {
        let mut state: Fmi2FmuState = std::ptr::null_mut();
        let status = ffi::fmi2DeSerializeFMUstate(self.c, bytes.as_ptr(), bytes.len(), &mut state);
        (status, state)
    }

    pub fn free_state(&self, mut state: Fmi2FmuState) {
        assert_eq!(ffi::fmi2FreeFMUstate(self.c, &mut state), OK);
        assert!(state.is_null(), "fmi2FreeFMUstate must clear the pointer");
    }

    /// Frees the instance (fmi2FreeInstance) and returns what it logged.
    pub fn free(mut self) -> Vec<Record> {
        ffi::fmi2FreeInstance(self.c);
        self.c = std::ptr::null_mut();
        self.log()
    }

    pub fn reset(&mut self) -> c_int {
        self.time = 0.0;
        ffi::fmi2Reset(self.c)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        ffi::fmi2FreeInstance(self.c);
        if let Some(dir) = self.resources.parent() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// The first tick of the core controller in the FMU's default configuration (the shipped funnel gains, the
/// built-in airframe and mission) for a measurement in [`MEASUREMENT`] order: what the FMU must output.
pub fn core_first_tick(m: &[f64; 13]) -> funnel_mrac::controller::StepOutput {
    use funnel_mrac::controller::Measurement;
    use funnel_mrac::{Controller, ControllerKind, Mission, ReferenceInput};
    let gains = FunnelMRAC::airframe::default_gains(ControllerKind::Funnel);
    let airframe = FunnelMRAC::airframe::embedded().unwrap();
    let mission = Mission::from_json_str(funnel_mrac::DEFAULT_MISSION).unwrap();
    let core = Controller::new(&gains, &airframe, Some(&mission)).unwrap();
    let v = |i: usize| nalgebra::Vector3::new(m[i], m[i + 1], m[i + 2]);
    let measurement = Measurement {
        position: v(0),
        velocity: v(3),
        quaternion: [m[6], m[7], m[8], m[9]],
        omega: v(10),
    };
    core.evaluate(&measurement, &ReferenceInput::Mission, H)
        .unwrap()
        .0
}

/// A Real output's index into the flat output buffer.
pub fn flat_slot(name: &str) -> usize {
    match vars::by_name(name).unwrap().role {
        vars::Role::Output { flat, .. } => flat as usize,
        other => panic!("{name} is {other:?}, not a Real output"),
    }
}

/// Bytes before the payload of a serialized state: magic, format version, GUID length and GUID, payload
/// length, CRC-32 (fmu/src/snapshot.rs).
pub fn state_header_len() -> usize {
    FunnelMRAC::snapshot::MAGIC.len() + 4 + 2 + vars::guid().len() + 8 + 4
}

/// Bit patterns, for exact comparisons that also distinguish ±0 and NaN payloads.
pub fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}
