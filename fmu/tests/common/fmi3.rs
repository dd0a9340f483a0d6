//! Drives the exported `fmi3*` functions through the rlib, as a C importer would, with a capturing logger.
#![allow(dead_code)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use FunnelMRAC::dialect::{self, TICK_VR};
use FunnelMRAC::fmi3::{self as f3, Fmi3FmuState, Fmi3Instance};
use FunnelMRAC::machine::MachineState;

use super::{measurement, real_output_vrs, resources_dir, vr, Record, MEASUREMENT, OK, WARNING};

pub type Log = Mutex<Vec<Record>>;

/// The importer's logger: appends each message to the `Log` its environment points to.
pub unsafe extern "C-unwind" fn capture(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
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
        format: String::new(),
        message: read(message),
    });
}

/// What fmi3DoStep reported besides its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    pub status: c_int,
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

pub struct Fmu3 {
    pub c: Fmi3Instance,
    log: Box<Log>,
    pub resources: PathBuf,
    pub time: f64,
}

// SAFETY: as for `Fmu`.
unsafe impl Send for Fmu3 {}

impl Fmu3 {
    pub fn new(event_mode_used: bool) -> Self {
        Self::instantiate(Some(dialect::instantiation_token()), event_mode_used, true)
            .expect("instantiation succeeds")
    }

    /// `Err(log)` when fmi3InstantiateCoSimulation returns NULL.
    pub fn instantiate(
        token: Option<&str>,
        event_mode_used: bool,
        logging_on: bool,
    ) -> Result<Self, Vec<Record>> {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let resources = resources_dir();
        let name = CString::new("test instance").unwrap();
        let token = token.map(|t| CString::new(t).unwrap());
        // FMI 3.0: a native path with a trailing separator.
        let path = CString::new(format!("{}/", resources.display())).unwrap();
        let c = f3::fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ref().map_or(std::ptr::null(), |t| t.as_ptr()),
            path.as_ptr(),
            false,
            logging_on,
            event_mode_used,
            false,
            std::ptr::null(),
            0,
            &*log as *const Log as *mut c_void,
            Some(capture),
            std::ptr::null(),
        );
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

    pub fn last_error(&self) -> String {
        self.log()
            .into_iter()
            .filter(|r| r.status == super::ERROR)
            .map(|r| r.message)
            .next_back()
            .unwrap_or_default()
    }

    pub fn state(&self) -> MachineState {
        FunnelMRAC::ffi::machine_state(self.c).expect("a live instance")
    }

    pub fn enter(&mut self, start: f64, stop: Option<f64>) -> c_int {
        self.time = start;
        f3::fmi3EnterInitializationMode(self.c, false, 0.0, start, stop.is_some(), stop.unwrap_or(0.0))
    }

    pub fn exit(&self) -> c_int {
        f3::fmi3ExitInitializationMode(self.c)
    }

    /// enter(0, 21.5) → measurement(0) → exit, asserted OK.
    pub fn initialize(&mut self) {
        assert_eq!(self.enter(0.0, Some(21.5)), OK, "{}", self.last_error());
        assert_eq!(self.set_reals(&MEASUREMENT, &measurement(0)), OK);
        assert!(
            self.exit() <= WARNING,
            "fmi3ExitInitializationMode: {}",
            self.last_error()
        );
    }

    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> c_int {
        f3::fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
    }

    pub fn set_reals(&self, names: &[&str], values: &[f64]) -> c_int {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        self.set_float64(&vrs, values)
    }

    pub fn get_float64(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        let status = f3::fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len());
        (status, values)
    }

    pub fn outputs(&self) -> Vec<f64> {
        let (status, v) = self.get_float64(&real_output_vrs());
        assert_eq!(status, OK, "fmi3GetFloat64(outputs): {}", self.last_error());
        v
    }

    pub fn set_tick(&self) -> c_int {
        f3::fmi3SetClock(self.c, &TICK_VR, 1, &1u8)
    }

    /// fmi3UpdateDiscreteStates: (status, discreteStatesNeedUpdate, nextEventTimeDefined).
    pub fn update_discrete_states(&self) -> (c_int, bool, bool) {
        let (mut need, mut terminate, mut nominals, mut values, mut defined, mut next) =
            (true, true, true, true, true, -1.0);
        let status = f3::fmi3UpdateDiscreteStates(
            self.c,
            &mut need,
            &mut terminate,
            &mut nominals,
            &mut values,
            &mut defined,
            &mut next,
        );
        (status, need, defined)
    }

    pub fn do_step(&mut self, h: f64) -> StepReport {
        let (mut event, mut terminate, mut early, mut last) = (false, true, true, f64::NAN);
        let status = f3::fmi3DoStep(
            self.c,
            self.time,
            h,
            false,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        );
        if status <= WARNING {
            self.time += h;
        }
        StepReport {
            status,
            event_handling_needed: event,
            terminate,
            early_return: early,
            last_successful_time: last,
        }
    }

    pub fn get_state(&self) -> Fmi3FmuState {
        let mut state: Fmi3FmuState = std::ptr::null_mut();
        assert_eq!(
            f3::fmi3GetFMUState(self.c, &mut state),
            OK,
            "{}",
            self.last_error()
        );
        state
    }

    pub fn serialize(&self, state: Fmi3FmuState) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(f3::fmi3SerializedFMUStateSize(self.c, state, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            f3::fmi3SerializeFMUState(self.c, state, bytes.as_mut_ptr(), size),
            OK,
            "{}",
            self.last_error()
        );
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, Fmi3FmuState) {
        let mut state: Fmi3FmuState = std::ptr::null_mut();
        let status = f3::fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut state);
        (status, state)
    }

    pub fn free_state(&self, mut state: Fmi3FmuState) {
        assert_eq!(f3::fmi3FreeFMUState(self.c, &mut state), OK);
        assert!(state.is_null(), "fmi3FreeFMUState must clear the pointer");
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        f3::fmi3FreeInstance(self.c);
        if let Some(dir) = self.resources.parent() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}
