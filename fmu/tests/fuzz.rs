//! Property-based state-machine fuzzing of the exported C ABI: random call sequences over the fmi2*
//! functions with random (often hostile) arguments, checked against a reference model of the FMI 2.0
//! Co-Simulation state machine written here from the standard (FMI 2.0.5 §4.2.4), independently of
//! fmu/src/machine.rs.
//!
//! Properties, after every call: no panic reaches the test (a crash or abort kills it); the FMU's state is
//! the reference model's; a call illegal in the current state returns fmi2Error and logs why; every
//! fmi2Error is logged; a legal call with valid arguments succeeds; a state saved (directly or serialized)
//! and restored continues bit-identically; the sequences reach all 34 functions of FMI 2.0 CS. `FUZZ_CASES`
//! sets the number of sequences (`make fuzz`). Beside it, issue 11's experiment of 150 forged states (payload
//! altered, CRC recomputed): none may make a step return success with a non-finite output.
mod common;

use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, CString};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use FunnelMRAC::ffi;
use FunnelMRAC::machine::MachineState;

const STEPS_PER_SEQUENCE: usize = 200;
static CALLS: AtomicUsize = AtomicUsize::new(0);
/// Calls made in each reference state (Instantiated, Init, StepComplete, Terminated, Error), to show coverage.
static IN_STATE: [AtomicUsize; 5] = [const { AtomicUsize::new(0) }; 5];
/// Calls per exported function, to show (and check) that the sequences reach all 34 of FMI 2.0 CS.
static BY_FUNCTION: Mutex<BTreeMap<&'static str, usize>> = Mutex::new(BTreeMap::new());

/// The 34 functions of the FMI 2.0 Co-Simulation API (fmi2Functions.h), listed once for both test suites.
const FMI2_CS_FUNCTIONS_FILE: &str = include_str!("../../tests/fmi2-cs-functions.txt");

fn fmi2_cs_functions() -> Vec<&'static str> {
    let names: Vec<&str> = FMI2_CS_FUNCTIONS_FILE
        .lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    assert_eq!(
        names.len(),
        34,
        "tests/fmi2-cs-functions.txt must list FMI 2.0 CS's 34 functions"
    );
    names
}

fn note(function: &'static str) {
    *BY_FUNCTION.lock().unwrap().entry(function).or_default() += 1;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
}

impl S {
    fn of(m: MachineState) -> Option<S> {
        Some(match m {
            MachineState::Instantiated => S::Instantiated,
            MachineState::InitializationMode => S::Init,
            MachineState::StepComplete => S::StepComplete,
            MachineState::Terminated => S::Terminated,
            MachineState::Error => S::Error,
            // An FMI 2.0 instance never enters FMI 3.0's Event Mode: the reference model has no such state.
            MachineState::Fatal | MachineState::EventMode => return None,
        })
    }
}

/// A hostile or ordinary Real.
fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-0.0),
        1 => any::<f64>(),
    ]
}

/// A value reference: mostly real ones, sometimes unknown.
fn vr() -> impl Strategy<Value = u32> {
    let n = FunnelMRAC::vars::variables().len() as u32;
    prop_oneof![8 => 0..n, 1 => n..n + 5, 1 => any::<u32>()]
}

#[derive(Debug, Clone)]
enum Op {
    Setup(f64, Option<f64>),
    Enter,
    Exit,
    Terminate,
    Reset,
    /// A step from the model's time with h = 5 ms (`valid`), or from an arbitrary point with an arbitrary h.
    Step {
        valid: bool,
        t: f64,
        h: f64,
    },
    SetMeasurement(usize),
    SetReal(Vec<(u32, f64)>),
    GetReal(Vec<u32>),
    SetInteger(u32, i32),
    GetInteger(Vec<u32>),
    SetBoolean(u32, i32),
    GetBoolean(Vec<u32>),
    SetString(u32, String),
    GetString(Vec<u32>),
    NullValues(u8),
    DebugLogging(bool, Vec<String>),
    /// Save, step n, restore (directly or through a byte blob), step n again: identical outputs.
    SaveRestore {
        n: usize,
        serialized: bool,
    },
    Forged {
        at: usize,
        xor: u8,
        cut: Option<usize>,
    },
    /// fmi2GetTypesPlatform / fmi2GetVersion: constant strings, no instance needed.
    Inquiry,
    /// fmi2FreeInstance, then fmi2Instantiate with random arguments (a NULL or empty name, a wrong or NULL
    /// GUID, another fmuType, any resource location, NULL included).
    Reinstantiate {
        name: Option<String>,
        guid: Option<bool>,
        fmu_type: c_int,
        logging_on: bool,
        location: Option<String>,
    },
    /// The fmi2Get*Status family (`f`) with a random status kind; `null`: a NULL value pointer.
    StatusQuery {
        f: u8,
        kind: c_int,
        null: bool,
    },
    /// The functions this FMU does not support (fmi2CancelStep, directional derivatives, input/output
    /// derivatives), with arrays of `n` entries (NULL ones if `null`): always fmi2Error, logged.
    Unsupported {
        f: u8,
        n: usize,
        null: bool,
    },
    /// fmi2GetReal/Integer/Boolean/String or fmi2SetReal (`f`) over `n` value references of the right type
    /// (n = 0 … 10⁶) with real buffers, or NULL ones (where the FMU must check).
    Bulk {
        f: u8,
        n: usize,
        null: bool,
    },
}

/// Array lengths: empty, small, and huge (up to 10⁶, with buffers that large).
fn length() -> impl Strategy<Value = usize> {
    prop_oneof![6 => Just(0usize), 8 => 1..64usize, 1 => Just(100_000usize), 1 => Just(1_000_000usize)]
}

fn op() -> impl Strategy<Value = Op> {
    let name = prop_oneof![
        Just("logAll".to_string()),
        Just("logEvents".to_string()),
        Just("logStatusError".to_string()),
        ".{0,12}",
    ];
    prop_oneof![
        2 => (real(), proptest::option::of(real())).prop_map(|(s, e)| Op::Setup(s, e)),
        3 => Just(Op::Enter),
        3 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        3 => Just(Op::Reset),
        8 => (prop::bool::weighted(0.8), real(), real()).prop_map(|(valid, t, h)| Op::Step { valid, t, h }),
        4 => (0..400usize).prop_map(Op::SetMeasurement),
        2 => prop::collection::vec((vr(), real()), 0..4).prop_map(Op::SetReal),
        2 => prop::collection::vec(vr(), 0..6).prop_map(Op::GetReal),
        1 => (vr(), -2..5i32).prop_map(|(v, x)| Op::SetInteger(v, x)),
        1 => prop::collection::vec(vr(), 0..3).prop_map(Op::GetInteger),
        1 => (vr(), -1..3i32).prop_map(|(v, x)| Op::SetBoolean(v, x)),
        1 => prop::collection::vec(vr(), 0..3).prop_map(Op::GetBoolean),
        1 => (vr(), prop_oneof![Just(String::new()), "[ -~]{0,24}", "file:///[a-z/]{0,12}", "http://x/y"])
            .prop_map(|(v, s)| Op::SetString(v, s)),
        1 => prop::collection::vec(vr(), 0..3).prop_map(Op::GetString),
        1 => any::<u8>().prop_map(Op::NullValues),
        1 => (any::<bool>(), prop::collection::vec(name, 0..3)).prop_map(|(on, c)| Op::DebugLogging(on, c)),
        2 => (1..4usize, any::<bool>()).prop_map(|(n, serialized)| Op::SaveRestore { n, serialized }),
        1 => (any::<usize>(), 1..=255u8, proptest::option::of(any::<usize>()))
            .prop_map(|(at, xor, cut)| Op::Forged { at, xor, cut }),
        1 => Just(Op::Inquiry),
        1 => (
            proptest::option::weighted(0.9, prop_oneof![3 => Just("fuzz".to_string()), 1 => ".{0,8}"]),
            proptest::option::weighted(0.9, prop::bool::weighted(0.85)),
            prop_oneof![6 => Just(1 as c_int), 1 => Just(0 as c_int), 1 => any::<c_int>()],
            any::<bool>(),
            proptest::option::of(prop_oneof![
                Just(String::new()),
                Just("http://example.com/resources".to_string()),
                "file:///[a-z %/]{0,16}",
                "[ -~]{0,16}",
            ]),
        )
            .prop_map(|(name, guid, fmu_type, logging_on, location)| Op::Reinstantiate {
                name,
                guid,
                fmu_type,
                logging_on,
                location,
            }),
        2 => (0..5u8, -1..5 as c_int, prop::bool::weighted(0.2))
            .prop_map(|(f, kind, null)| Op::StatusQuery { f, kind, null }),
        1 => (0..4u8, length(), any::<bool>()).prop_map(|(f, n, null)| Op::Unsupported { f, n, null }),
        2 => (0..5u8, length(), prop::bool::weighted(0.3)).prop_map(|(f, n, null)| Op::Bulk { f, n, null }),
    ]
}

struct Run {
    fmu: Fmu,
    model: Option<S>,
    k: usize,
    recoveries: usize,
    /// A random value was accepted since the last reset (a gains file name, a quaternion that is not a unit,
    /// …): initialisation may then fail for a reason the master caused, so it no longer must succeed.
    tainted: bool,
}

fn errors_logged(fmu: &Fmu, before: usize) -> bool {
    fmu.log()[before..].iter().any(|r| r.status >= ERROR)
}

impl Run {
    /// The legal states of a lifecycle or value call (FMI 2.0.5 Table 2 for Co-Simulation).
    fn legal(op: &Op) -> &'static [S] {
        use S::*;
        match op {
            Op::Setup(..) | Op::Enter => &[Instantiated],
            Op::Exit => &[Init],
            Op::Terminate | Op::Step { .. } => &[StepComplete],
            Op::Reset | Op::DebugLogging(..) => &[Instantiated, Init, StepComplete, Terminated, Error],
            Op::SetMeasurement(_)
            | Op::SetReal(_)
            | Op::SetInteger(..)
            | Op::SetBoolean(..)
            | Op::SetString(..) => &[Instantiated, Init, StepComplete],
            Op::GetReal(_) | Op::GetInteger(_) | Op::GetBoolean(_) | Op::GetString(_) => {
                &[Init, StepComplete, Terminated, Error]
            }
            Op::NullValues(_) | Op::Unsupported { .. } => &[],
            Op::SaveRestore { .. } | Op::Forged { .. } => &[StepComplete],
            Op::Inquiry | Op::Reinstantiate { .. } => &[Instantiated, Init, StepComplete, Terminated, Error],
            Op::StatusQuery { .. } => &[StepComplete, Terminated],
            Op::Bulk { f: 4, .. } => &[Instantiated, Init, StepComplete],
            Op::Bulk { .. } => &[Init, StepComplete, Terminated, Error],
        }
    }

    /// The function a simple op calls (the others note theirs where they call them).
    fn functions(op: &Op) -> &'static [&'static str] {
        match op {
            Op::Setup(..) => &["fmi2SetupExperiment"],
            Op::Enter => &["fmi2EnterInitializationMode"],
            Op::Exit => &["fmi2ExitInitializationMode"],
            Op::Terminate => &["fmi2Terminate"],
            Op::Reset => &["fmi2Reset"],
            Op::Step { .. } => &["fmi2DoStep"],
            Op::SetMeasurement(_) | Op::SetReal(_) => &["fmi2SetReal"],
            Op::GetReal(_) => &["fmi2GetReal"],
            Op::SetInteger(..) => &["fmi2SetInteger"],
            Op::GetInteger(_) => &["fmi2GetInteger"],
            Op::SetBoolean(..) => &["fmi2SetBoolean"],
            Op::GetBoolean(_) => &["fmi2GetBoolean"],
            Op::SetString(..) => &["fmi2SetString"],
            Op::GetString(_) => &["fmi2GetString"],
            Op::DebugLogging(..) => &["fmi2SetDebugLogging"],
            _ => &[],
        }
    }

    /// fmi2FreeInstance, then fmi2Instantiate with the op's arguments: NULL exactly when the standard says
    /// so (no instance name, a GUID that is not this FMU's, another fmuType), with an error logged; a new
    /// instance otherwise, in state instantiated.
    fn reinstantiate(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let Op::Reinstantiate {
            name,
            guid,
            fmu_type,
            logging_on,
            location,
        } = op
        else {
            unreachable!()
        };
        note("fmi2FreeInstance");
        note("fmi2Instantiate");
        CALLS.fetch_add(2, Ordering::Relaxed);
        let guid_text = match guid {
            Some(true) => Some(FunnelMRAC::vars::guid().to_string()),
            Some(false) => Some("{00000000-0000-0000-0000-000000000000}".to_string()),
            None => None,
        };
        let name = name.as_ref().map(|n| n.replace('\0', ""));
        let location = location.as_ref().map(|l| l.replace('\0', ""));
        let should_succeed = name.as_ref().is_some_and(|n| !n.is_empty())
            && *guid == Some(true)
            && *fmu_type == ffi::FMI2_COSIMULATION;
        let made = Fmu::instantiate_raw(
            name.as_deref(),
            guid_text.as_deref(),
            *fmu_type,
            *logging_on,
            Some(location.as_deref()),
        );
        match made {
            Ok(fmu) => {
                prop_assert!(should_succeed, "fmi2Instantiate accepted {op:?}");
                self.fmu = fmu; // drops (frees) the previous instance
                self.model = Some(S::Instantiated);
                prop_assert_eq!(S::of(self.fmu.state()), self.model);
            }
            Err(log) => {
                prop_assert!(
                    !should_succeed,
                    "fmi2Instantiate returned NULL for {op:?}: {log:?}"
                );
                prop_assert!(
                    log.iter().any(|r| r.status == ERROR),
                    "fmi2Instantiate returned NULL without logging why: {op:?}"
                );
                self.fmu = Fmu::new();
                self.model = Some(S::Instantiated);
            }
        }
        self.fmu.time = 0.0;
        self.k = 0;
        self.tainted = false;
        Ok(())
    }

    /// fmi2Get{Real,Integer,Boolean,String} or fmi2SetReal (f = 4) over n value references of the type, with
    /// buffers of n entries or NULL ones. Valid: real buffers, and for Get a state with outputs to read.
    fn bulk(&mut self, f: u8, n: usize, null: bool) -> (c_int, bool) {
        let c = self.fmu.c;
        let of_type = |base: FunnelMRAC::vars::VarType| -> Vec<u32> {
            FunnelMRAC::vars::variables()
                .iter()
                .filter(|v| v.ty.base() == base)
                .map(|v| v.vr)
                .collect()
        };
        use FunnelMRAC::vars::VarType;
        let base = [
            VarType::Real,
            VarType::Integer,
            VarType::Boolean,
            VarType::String,
            VarType::Real,
        ][f as usize % 5];
        let pool = if f == 4 {
            MEASUREMENT.iter().map(|name| common::vr(name)).collect()
        } else {
            of_type(base)
        };
        let vrs: Vec<u32> = pool.iter().copied().cycle().take(n).collect();
        let vr_p = if null { std::ptr::null() } else { vrs.as_ptr() };
        let status = match f {
            0 => {
                note("fmi2GetReal");
                let mut out = vec![0.0; if null { 0 } else { n }];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                ffi::fmi2GetReal(c, vr_p, n, p)
            }
            1 => {
                note("fmi2GetInteger");
                let mut out = vec![0; if null { 0 } else { n }];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                ffi::fmi2GetInteger(c, vr_p, n, p)
            }
            2 => {
                note("fmi2GetBoolean");
                let mut out = vec![0; if null { 0 } else { n }];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                ffi::fmi2GetBoolean(c, vr_p, n, p)
            }
            3 => {
                note("fmi2GetString");
                let mut out: Vec<*const c_char> = vec![std::ptr::null(); if null { 0 } else { n }];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                ffi::fmi2GetString(c, vr_p, n, p)
            }
            _ => {
                note("fmi2SetReal");
                let m = measurement(self.k);
                let values: Vec<f64> = (0..n).map(|i| m[i % m.len()]).collect();
                let p = if null { std::ptr::null() } else { values.as_ptr() };
                ffi::fmi2SetReal(c, vr_p, n, p)
            }
        };
        let state = self.model.expect("checked by call");
        let readable =
            matches!(state, S::StepComplete | S::Terminated) || (state == S::Init && !self.tainted);
        (status, (n == 0 || !null) && (f == 4 || readable))
    }

    /// The exact status the standard (or this FMU's documented choice) prescribes for a legal call, where
    /// there is one.
    fn prescribed(op: &Op) -> Option<c_int> {
        match *op {
            // fmi2LastSuccessfulTime (2) via fmi2GetRealStatus, fmi2Terminated (3) via fmi2GetBooleanStatus;
            // every other kind is not available: fmi2Discard (FMI 2.0.5 §4.2.3).
            Op::StatusQuery { f: 1, kind: 2, null } | Op::StatusQuery { f: 2, kind: 3, null } => {
                Some(if null { ERROR } else { OK })
            }
            Op::StatusQuery { .. } => Some(DISCARD),
            Op::Unsupported { .. } => Some(ERROR),
            Op::Bulk { n, null: true, .. } if n > 0 => Some(ERROR),
            _ => None,
        }
    }

    fn call(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let Some(state) = self.model else {
            return Ok(()); // fatal: only fmi2FreeInstance is left, which Drop does
        };
        let legal = Self::legal(op).contains(&state);
        IN_STATE[state as usize].fetch_add(1, Ordering::Relaxed);
        if matches!(op, Op::SaveRestore { .. } | Op::Forged { .. }) {
            if legal {
                self.state_property(op)?;
            }
            return Ok(());
        }
        if let Op::Inquiry = op {
            note("fmi2GetTypesPlatform");
            note("fmi2GetVersion");
            // SAFETY: both return pointers to static NUL-terminated strings.
            let (platform, version) = unsafe {
                (
                    std::ffi::CStr::from_ptr(ffi::fmi2GetTypesPlatform()),
                    std::ffi::CStr::from_ptr(ffi::fmi2GetVersion()),
                )
            };
            CALLS.fetch_add(2, Ordering::Relaxed);
            prop_assert_eq!(platform.to_bytes(), b"default");
            prop_assert_eq!(version.to_bytes(), b"2.0");
            return Ok(());
        }
        if let Op::Reinstantiate { .. } = op {
            return self.reinstantiate(op);
        }
        for f in Self::functions(op) {
            note(f);
        }
        let before = self.fmu.log().len();
        let (status, valid) = self.invoke(op);
        CALLS.fetch_add(1, Ordering::Relaxed);
        if status >= ERROR {
            prop_assert!(
                errors_logged(&self.fmu, before),
                "{op:?} returned {status} without logging why"
            );
        }
        if let Some(expected) = Self::prescribed(op).filter(|_| legal || matches!(op, Op::Unsupported { .. }))
        {
            prop_assert_eq!(
                status,
                expected,
                "{:?} in {:?}: {}",
                op,
                state,
                self.fmu.last_error()
            );
        }
        if !legal && !matches!(op, Op::NullValues(_)) {
            prop_assert_eq!(
                status,
                ERROR,
                "{:?} is illegal in {:?} and must return fmi2Error",
                op,
                state
            );
        }
        if legal && valid {
            prop_assert!(
                status <= WARNING,
                "{op:?} is legal in {state:?} but returned {status}: {}",
                self.fmu.last_error()
            );
        }
        self.model = match status {
            FATAL => None,
            ERROR => Some(S::Error),
            WARNING | OK => Some(match (op, state) {
                (Op::Enter, _) => S::Init,
                (Op::Exit, _) => S::StepComplete,
                (Op::Terminate, _) => S::Terminated,
                (Op::Reset, _) => S::Instantiated,
                _ => state,
            }),
            _ => Some(state), // fmi2Discard changes nothing
        };
        if matches!(op, Op::Reset) && status <= WARNING {
            self.fmu.time = 0.0;
            self.tainted = false;
        }
        if status <= WARNING
            && matches!(
                op,
                Op::SetReal(_) | Op::SetInteger(..) | Op::SetBoolean(..) | Op::SetString(..)
            )
        {
            self.tainted = true;
        }
        if matches!(op, Op::Setup(..)) && status <= WARNING {
            if let Op::Setup(start, _) = op {
                self.fmu.time = *start;
            }
        }
        let actual = S::of(self.fmu.state());
        prop_assert_eq!(actual, self.model, "after {:?} (status {})", op, status);
        if self.model == Some(S::Error) {
            self.recover()?;
        }
        Ok(())
    }

    /// After an error: fmi2Reset and, most of the time, back to stepComplete, so that the sequence keeps
    /// exploring the states where stepping happens. Every call here is legal with valid arguments.
    fn recover(&mut self) -> Result<(), TestCaseError> {
        self.recoveries += 1;
        type Call = fn(&mut Fmu) -> c_int;
        let calls: &[(&str, Call)] = &[
            ("fmi2Reset", |f| f.reset()),
            ("fmi2SetupExperiment", |f| f.setup(0.0, None)),
            ("fmi2EnterInitializationMode", |f| f.enter()),
            ("fmi2SetReal", |f| f.set_reals(&MEASUREMENT, &measurement(0))),
            ("fmi2ExitInitializationMode", |f| f.exit()),
        ];
        let depth = [1, 3, 5, 5][self.recoveries % 4];
        for (name, call) in &calls[..depth] {
            let status = call(&mut self.fmu);
            CALLS.fetch_add(1, Ordering::Relaxed);
            prop_assert!(
                status <= WARNING,
                "{name} while recovering returned {status}: {}",
                self.fmu.last_error()
            );
        }
        self.model = Some(
            [
                S::Instantiated,
                S::Instantiated,
                S::Init,
                S::Init,
                S::StepComplete,
            ][depth - 1],
        );
        self.k = 0;
        prop_assert_eq!(S::of(self.fmu.state()), self.model, "after recovering");
        Ok(())
    }

    /// Calls the function; returns its status and whether the arguments were valid (a legal call with valid
    /// arguments must succeed).
    fn invoke(&mut self, op: &Op) -> (c_int, bool) {
        let c = self.fmu.c;
        let finite = |x: f64| x.is_finite();
        match op {
            Op::Setup(start, stop) => {
                let valid = finite(*start) && stop.is_none_or(|e| finite(e) && e > *start);
                let status = ffi::fmi2SetupExperiment(
                    c,
                    0,
                    0.0,
                    *start,
                    c_int::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                );
                (status, valid)
            }
            Op::Enter => (self.fmu.enter(), !self.tainted),
            Op::Exit => (self.fmu.exit(), !self.tainted),
            Op::Terminate => (ffi::fmi2Terminate(c), true),
            Op::Reset => (ffi::fmi2Reset(c), true),
            Op::Step { valid: true, .. } => {
                let t = self.fmu.time;
                let status = ffi::fmi2DoStep(c, t, H, 0);
                if status <= WARNING {
                    self.fmu.time = t + H;
                }
                // A step may be refused for a non-finite tick after absurd (in-range) inputs: not "invalid".
                (status, false)
            }
            Op::Step { t, h, .. } => (ffi::fmi2DoStep(c, *t, *h, 0), false),
            Op::SetMeasurement(k) => {
                self.k = *k;
                (self.fmu.set_reals(&MEASUREMENT, &measurement(*k)), true)
            }
            Op::SetReal(pairs) => {
                let (vrs, values): (Vec<u32>, Vec<f64>) = pairs.iter().copied().unzip();
                (
                    ffi::fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                    false,
                )
            }
            Op::GetReal(vrs) => {
                let mut out = vec![0.0; vrs.len()];
                (
                    ffi::fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                    false,
                )
            }
            Op::SetInteger(vr, x) => (ffi::fmi2SetInteger(c, vr, 1, x), false),
            Op::GetInteger(vrs) => {
                let mut out = vec![0; vrs.len()];
                (
                    ffi::fmi2GetInteger(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                    false,
                )
            }
            Op::SetBoolean(vr, x) => (ffi::fmi2SetBoolean(c, vr, 1, x), false),
            Op::GetBoolean(vrs) => {
                let mut out = vec![0; vrs.len()];
                (
                    ffi::fmi2GetBoolean(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                    false,
                )
            }
            Op::SetString(vr, s) => {
                let s = CString::new(s.replace('\0', "")).expect("no NUL");
                let p = s.as_ptr();
                (ffi::fmi2SetString(c, vr, 1, &p), false)
            }
            Op::GetString(vrs) => {
                let mut out: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
                (
                    ffi::fmi2GetString(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                    false,
                )
            }
            Op::NullValues(which) => {
                let v = 0u32;
                note(
                    [
                        "fmi2SetReal",
                        "fmi2GetReal",
                        "fmi2SetInteger",
                        "fmi2GetBoolean",
                        "fmi2SetString",
                        "fmi2GetFMUstate",
                        "fmi2SetFMUstate",
                        "fmi2SerializedFMUstateSize",
                    ][*which as usize % 8],
                );
                let status = match which % 8 {
                    0 => ffi::fmi2SetReal(c, &v, 1, std::ptr::null()),
                    1 => ffi::fmi2GetReal(c, std::ptr::null(), 2, std::ptr::null_mut()),
                    2 => ffi::fmi2SetInteger(c, std::ptr::null(), 1, &0),
                    3 => ffi::fmi2GetBoolean(c, &v, 1, std::ptr::null_mut()),
                    4 => ffi::fmi2SetString(c, &v, 1, [std::ptr::null()].as_ptr()),
                    5 => ffi::fmi2GetFMUstate(c, std::ptr::null_mut()),
                    6 => ffi::fmi2SetFMUstate(c, std::ptr::null_mut()),
                    _ => ffi::fmi2SerializedFMUstateSize(c, std::ptr::null_mut(), std::ptr::null_mut()),
                };
                (status, false)
            }
            Op::DebugLogging(on, names) => {
                let names: Vec<CString> = names
                    .iter()
                    .map(|n| CString::new(n.replace('\0', "")).unwrap())
                    .collect();
                let ptrs: Vec<*const c_char> = names.iter().map(|n| n.as_ptr()).collect();
                let status = ffi::fmi2SetDebugLogging(c, c_int::from(*on), ptrs.len(), ptrs.as_ptr());
                (status, false)
            }
            Op::StatusQuery { f, kind, null } => {
                let (kind, null) = (*kind, *null);
                let status = match f {
                    0 => {
                        note("fmi2GetStatus");
                        let mut v = 0;
                        ffi::fmi2GetStatus(c, kind, if null { std::ptr::null_mut() } else { &mut v })
                    }
                    1 => {
                        note("fmi2GetRealStatus");
                        let mut v = f64::NAN;
                        let status =
                            ffi::fmi2GetRealStatus(c, kind, if null { std::ptr::null_mut() } else { &mut v });
                        if status == OK {
                            assert_eq!(v, self.fmu.time, "fmi2LastSuccessfulTime is the FMU's time");
                        }
                        status
                    }
                    2 => {
                        note("fmi2GetBooleanStatus");
                        let mut v = 7;
                        let status = ffi::fmi2GetBooleanStatus(
                            c,
                            kind,
                            if null { std::ptr::null_mut() } else { &mut v },
                        );
                        if status == OK {
                            assert_eq!(v, 0, "fmi2Terminated: the slave never ends the run itself");
                        }
                        status
                    }
                    3 => {
                        note("fmi2GetIntegerStatus");
                        let mut v = 0;
                        ffi::fmi2GetIntegerStatus(c, kind, if null { std::ptr::null_mut() } else { &mut v })
                    }
                    _ => {
                        note("fmi2GetStringStatus");
                        let mut p: *const c_char = std::ptr::null();
                        ffi::fmi2GetStringStatus(c, kind, if null { std::ptr::null_mut() } else { &mut p })
                    }
                };
                (status, false)
            }
            Op::Unsupported { f, n, null } => {
                let (n, null) = (*n, *null);
                let vrs: Vec<u32> = (0..n as u32).collect();
                let orders = vec![1 as c_int; n];
                let mut values = vec![0.0; n];
                let (vr_p, order_p, value_p) = if null {
                    (std::ptr::null(), std::ptr::null(), std::ptr::null_mut())
                } else {
                    (vrs.as_ptr(), orders.as_ptr(), values.as_mut_ptr())
                };
                let status = match f {
                    0 => {
                        note("fmi2CancelStep");
                        ffi::fmi2CancelStep(c)
                    }
                    1 => {
                        note("fmi2GetDirectionalDerivative");
                        let seed = vec![1.0; n];
                        let seed_p = if null { std::ptr::null() } else { seed.as_ptr() };
                        ffi::fmi2GetDirectionalDerivative(c, vr_p, n, vr_p, n, seed_p, value_p)
                    }
                    2 => {
                        note("fmi2SetRealInputDerivatives");
                        ffi::fmi2SetRealInputDerivatives(c, vr_p, n, order_p, value_p)
                    }
                    _ => {
                        note("fmi2GetRealOutputDerivatives");
                        ffi::fmi2GetRealOutputDerivatives(c, vr_p, n, order_p, value_p)
                    }
                };
                (status, false)
            }
            Op::Bulk { f, n, null } => self.bulk(*f, *n, *null),
            Op::Inquiry | Op::Reinstantiate { .. } => unreachable!("handled in call"),
            Op::SaveRestore { .. } | Op::Forged { .. } => unreachable!("handled in call"),
        }
    }

    /// Steps n ticks with the measurement sequence from `k`; `None` if a step was refused.
    fn fly(&mut self, k: usize, n: usize) -> Option<Vec<Vec<u64>>> {
        let mut rows = Vec::new();
        for j in k..k + n {
            if self.fmu.set_reals(&MEASUREMENT, &measurement(j)) != OK || self.fmu.do_step(H) > WARNING {
                return None;
            }
            rows.push(self.fmu.outputs());
            CALLS.fetch_add(3, Ordering::Relaxed);
        }
        Some(bits(&rows))
    }

    fn state_property(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let saved = self.fmu.get_state();
        let blob = self.fmu.serialize(saved);
        for f in [
            "fmi2GetFMUstate",
            "fmi2SerializedFMUstateSize",
            "fmi2SerializeFMUstate",
        ] {
            note(f);
        }
        CALLS.fetch_add(3, Ordering::Relaxed);
        match *op {
            Op::SaveRestore { n, serialized } => {
                let t0 = self.fmu.time;
                let Some(first) = self.fly(self.k, n) else {
                    self.fmu.free_state(saved);
                    self.model = S::of(self.fmu.state());
                    return Ok(());
                };
                note("fmi2SetFMUstate");
                let restored = if serialized {
                    note("fmi2DeSerializeFMUstate");
                    let (status, s) = self.fmu.deserialize(&blob);
                    prop_assert_eq!(status, OK, "a serialized state must deserialize");
                    s
                } else {
                    saved
                };
                let status = ffi::fmi2SetFMUstate(self.fmu.c, restored);
                prop_assert_eq!(status, OK, "restoring a saved state: {}", self.fmu.last_error());
                self.fmu.time = t0;
                let second = self.fly(self.k, n);
                prop_assert_eq!(
                    second,
                    Some(first),
                    "a restored state must continue bit-identically"
                );
                if serialized {
                    self.fmu.free_state(restored);
                }
                CALLS.fetch_add(2, Ordering::Relaxed);
            }
            Op::Forged { at, xor, cut } => {
                let mut bad = blob.clone();
                let i = at % bad.len();
                bad[i] ^= xor;
                if let Some(cut) = cut {
                    bad.truncate(cut % bad.len());
                }
                let before = self.fmu.log().len();
                note("fmi2DeSerializeFMUstate");
                let (status, s) = self.fmu.deserialize(&bad);
                CALLS.fetch_add(1, Ordering::Relaxed);
                // The CRC covers every byte: a single changed byte or a truncation is always detected.
                prop_assert_eq!(
                    status,
                    ERROR,
                    "a forged state (byte {} ^ {:#x}, cut {:?}) was accepted",
                    i,
                    xor,
                    cut
                );
                prop_assert!(s.is_null() && errors_logged(&self.fmu, before));
                self.model = Some(S::Error);
                prop_assert_eq!(S::of(self.fmu.state()), self.model);
                self.fmu.free_state(saved);
                return self.recover();
            }
            _ => unreachable!(),
        }
        self.fmu.free_state(saved);
        note("fmi2FreeFMUstate");
        Ok(())
    }
}

/// Release only (`make fuzz-smoke`, in `make test`, and `make fuzz`): a debug build configures the controller
/// too slowly for 10,000 calls in seconds.
#[test]
#[cfg_attr(debug_assertions, ignore = "run in release: make fuzz-smoke")]
fn random_call_sequences_keep_the_fmi_contract() {
    let fuzz = std::env::var("FUZZ_CASES").ok();
    let cases: u32 = fuzz
        .as_deref()
        .map_or(60, |v| v.parse().expect("FUZZ_CASES: a number"));
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    // `make test` replays the same sequences (reproducible); `make fuzz` draws new ones each run.
    let mut runner = match fuzz {
        Some(_) => TestRunner::new(config),
        None => TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha)),
    };
    let start = Instant::now();
    let result = runner.run(&prop::collection::vec(op(), STEPS_PER_SEQUENCE), |ops| {
        let mut run = Run {
            fmu: Fmu::new(),
            model: Some(S::Instantiated),
            k: 0,
            recoveries: 0,
            tainted: false,
        };
        CALLS.fetch_add(2, Ordering::Relaxed); // fmi2Instantiate here, fmi2FreeInstance at the end
        note("fmi2Instantiate");
        note("fmi2FreeInstance");
        for op in &ops {
            run.call(op)?;
        }
        Ok(())
    });
    let calls = CALLS.load(Ordering::Relaxed);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "fuzz: {cases} sequences, {calls} FMI calls in {secs:.1} s = {:.0} calls/s",
        calls as f64 / secs
    );
    let per_state: Vec<usize> = IN_STATE.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    println!("fuzz: calls per state (instantiated, initializationMode, stepComplete, terminated, error): {per_state:?}");
    let by_function = BY_FUNCTION.lock().unwrap().clone();
    println!("fuzz: calls per function: {by_function:?}");
    if let Err(e) = result {
        panic!("{e}");
    }
    let missed: Vec<&str> = fmi2_cs_functions()
        .into_iter()
        .filter(|f| !by_function.contains_key(f))
        .collect();
    assert!(cases < 60 || missed.is_empty(), "never called: {missed:?}");
    assert!(cases < 60 || calls >= 10_000, "only {calls} calls were made");
}

/// The experiment, as a test: 150 blobs whose payload bytes were altered and whose CRC-32 was
/// recomputed (so the integrity check passes). Each is refused, or restores and flies on; no restored
/// state may make a step return a non-error status with a non-finite output.
/// Release only, like the fuzzer: in a debug build the controller rebuilds of forged configurations take
/// 25 s.
#[test]
#[cfg_attr(debug_assertions, ignore = "run in release: make fuzz-smoke")]
fn no_forged_state_emits_a_non_finite_output_with_a_success_status() {
    let mut fmu = Fmu::new();
    fmu.initialize(|_| {});
    fmu.run(0, 40);
    let state = fmu.get_state();
    let blob = fmu.serialize(state);
    let t = fmu.time;
    let payload_at = FunnelMRAC::snapshot::MAGIC.len() + 4 + 2 + FunnelMRAC::vars::guid().len() + 12;
    let payload_len = blob.len() - payload_at;
    let mut x = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let (mut refused_decode, mut refused_restore, mut restored, mut steps_refused) = (0, 0, 0, 0);
    for case in 0..150 {
        let mut forged = blob.clone();
        for _ in 0..1 + next() % 3 {
            let at = payload_at + (next() as usize % payload_len);
            forged[at] ^= 1 + (next() % 255) as u8;
        }
        let crc = crc32fast::hash(&forged[payload_at..]);
        forged[payload_at - 4..payload_at].copy_from_slice(&crc.to_le_bytes());
        let (status, st) = fmu.deserialize(&forged);
        if status != OK {
            refused_decode += 1;
            assert!(
                st.is_null() && !fmu.messages(ERROR).is_empty(),
                "case {case}: refused without a message"
            );
            // fmi2SetFMUstate of the good state below recovers the instance (and keeps its controller).
            fmu.clear_log();
            assert_eq!(
                ffi::fmi2SetFMUstate(fmu.c, state),
                OK,
                "case {case}: the good state restores"
            );
            continue;
        }
        let status = ffi::fmi2SetFMUstate(fmu.c, st);
        fmu.free_state(st);
        if status != OK {
            refused_restore += 1;
            assert_eq!(status, ERROR, "case {case}");
            assert!(
                !fmu.messages(ERROR).is_empty(),
                "case {case}: refused without a message"
            );
        } else {
            restored += 1;
            // A forged machine state may be one where stepping is illegal: those calls are refused.
            let mut now = 0.0;
            if ffi::fmi2GetRealStatus(fmu.c, 2, &mut now) == OK {
                fmu.time = now;
            }
            for k in 0..5 {
                let set = fmu.set_reals(&MEASUREMENT, &measurement(40 + k));
                let status = fmu.do_step(H);
                if set != OK || status >= ERROR {
                    steps_refused += 1;
                    break;
                }
                let (got, outputs) = fmu.get_reals(&real_output_vrs());
                assert_eq!(got, OK, "case {case}");
                assert!(
                    outputs.iter().all(|v| v.is_finite()),
                    "case {case}: step {k} returned {status} with non-finite outputs {outputs:?}"
                );
            }
        }
        fmu.clear_log();
        assert_eq!(
            ffi::fmi2SetFMUstate(fmu.c, state),
            OK,
            "case {case}: the good state restores"
        );
        fmu.time = t;
    }
    eprintln!(
        "150 forged states: {refused_decode} do not decode, {refused_restore} refused by fmi2SetFMUstate, \
         {restored} restored ({steps_refused} of them then refused a step with fmi2Error)"
    );
    assert_eq!(refused_decode + refused_restore + restored, 150);
    fmu.free_state(state);
}
