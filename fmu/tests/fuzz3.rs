//! Property-based state-machine fuzzing of the exported fmi3* functions: random call sequences with random (often
//! hostile) arguments over every export, checked against a reference model of the FMI 3.0 Co-Simulation state
//! machine with Event Mode (FMI 3.0 §4.2), written here from the standard independently of fmu/src/machine.rs.
//!
//! Properties, after every call: no panic reaches the test; the FMU's state is the reference model's; a call
//! illegal in the current state returns fmi3Error and logs why; every fmi3Error is logged; no message names an
//! FMI 2.0 function or state; a legal call with valid arguments succeeds; a state saved (directly or serialized)
//! and restored continues bit-identically; the sequences reach every exported fmi3* function. `FUZZ_CASES` sets
//! the number of sequences (`make fuzz`), as for fuzz.rs.
mod common;

use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, CString};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use common::fmi3::Fmu3;
use common::{measurement, ERROR, H, MEASUREMENT, WARNING};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use FunnelMRAC::dialect::{self, TICK_VR, TIME_VR};
use FunnelMRAC::fmi3 as f3;
use FunnelMRAC::machine::MachineState;

const STEPS_PER_SEQUENCE: usize = 200;
static CALLS: AtomicUsize = AtomicUsize::new(0);
static BY_FUNCTION: Mutex<BTreeMap<&'static str, usize>> = Mutex::new(BTreeMap::new());
/// Calls made from each reference state, in `S` order, to show coverage.
static IN_STATE: [AtomicUsize; 6] = [const { AtomicUsize::new(0) }; 6];

fn note(function: &'static str) {
    CALLS.fetch_add(1, Ordering::Relaxed);
    *BY_FUNCTION.lock().unwrap().entry(function).or_default() += 1;
}

/// The reference model's states (Fatal is never reached without a panic).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    Step,
    Event,
    Terminated,
    Error,
}

impl S {
    fn of(m: MachineState) -> S {
        match m {
            MachineState::Instantiated => S::Instantiated,
            MachineState::InitializationMode => S::Init,
            MachineState::StepComplete => S::Step,
            MachineState::EventMode => S::Event,
            MachineState::Terminated => S::Terminated,
            MachineState::Error => S::Error,
            MachineState::Fatal => panic!("fatal: a panic inside the FMU"),
        }
    }
}

use S::*;
const LIVE: &[S] = &[Instantiated, Init, Step, Event, Terminated, Error];
const READABLE: &[S] = &[Init, Step, Event, Terminated, Error];
const SETTABLE: &[S] = &[Instantiated, Init, Step, Event];

/// fmi3Functions.h's functions that take an instance and that this FMU refuses whatever the arguments: another
/// interface type's, or an optional capability it does not declare.
const REFUSED: [&str; 25] = [
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3GetOutputDerivatives",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3EvaluateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3ActivateModelPartition",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3GetClock",
    "fmi3SetInt32",
];

fn refused(c: f3::Fmi3Instance, i: usize) -> c_int {
    let (mut n, mut b, mut x) = (0usize, false, 0.0f64);
    let vr = TICK_VR;
    match i {
        0 => f3::fmi3GetNumberOfVariableDependencies(c, 23, &mut n),
        1 => f3::fmi3GetVariableDependencies(c, 23, &mut n, &mut 0, &mut 0, &mut 0, 0),
        2 => f3::fmi3GetDirectionalDerivative(c, &vr, 1, &vr, 1, &x, 1, &mut x, 1),
        3 => f3::fmi3GetAdjointDerivative(c, &vr, 1, &vr, 1, &x, 1, &mut x, 1),
        4 => f3::fmi3GetOutputDerivatives(c, &23, 1, &1, &mut x, 1),
        5 => f3::fmi3EnterConfigurationMode(c),
        6 => f3::fmi3ExitConfigurationMode(c),
        7 => f3::fmi3EvaluateDiscreteStates(c),
        8 => f3::fmi3EnterContinuousTimeMode(c),
        9 => f3::fmi3CompletedIntegratorStep(c, false, &mut b, &mut b),
        10 => f3::fmi3SetTime(c, 1.0),
        11 => f3::fmi3SetContinuousStates(c, &x, 1),
        12 => f3::fmi3GetContinuousStateDerivatives(c, &mut x, 1),
        13 => f3::fmi3GetEventIndicators(c, &mut x, 1),
        14 => f3::fmi3GetContinuousStates(c, &mut x, 1),
        15 => f3::fmi3GetNominalsOfContinuousStates(c, &mut x, 1),
        16 => f3::fmi3GetNumberOfEventIndicators(c, &mut n),
        17 => f3::fmi3GetNumberOfContinuousStates(c, &mut n),
        18 => f3::fmi3ActivateModelPartition(c, TICK_VR, 0.0),
        19 => f3::fmi3SetIntervalDecimal(c, &vr, 1, &0.01),
        20 => f3::fmi3SetIntervalFraction(c, &vr, 1, &1, &100),
        21 => f3::fmi3SetShiftDecimal(c, &vr, 1, &0.0),
        22 => f3::fmi3SetShiftFraction(c, &vr, 1, &0, &1),
        23 => f3::fmi3GetClock(c, &vr, 1, &mut 0u8),
        _ => f3::fmi3SetInt32(c, &72, 1, &1, 1),
    }
}

/// Get/set of the types no variable has, with one (real) value reference: always refused.
const ABSENT: [&str; 16] = [
    "fmi3GetFloat32",
    "fmi3SetFloat32",
    "fmi3GetInt8",
    "fmi3SetInt8",
    "fmi3GetUInt8",
    "fmi3SetUInt8",
    "fmi3GetInt16",
    "fmi3SetInt16",
    "fmi3GetUInt16",
    "fmi3SetUInt16",
    "fmi3GetUInt32",
    "fmi3SetUInt32",
    "fmi3GetUInt64",
    "fmi3SetUInt64",
    "fmi3GetBinary",
    "fmi3SetBinary",
];

fn absent(c: f3::Fmi3Instance, i: usize, vr: u32) -> c_int {
    macro_rules! pair {
        ($get:ident, $set:ident, $zero:expr) => {
            if i % 2 == 0 {
                f3::$get(c, &vr, 1, &mut $zero, 1)
            } else {
                f3::$set(c, &vr, 1, &$zero, 1)
            }
        };
    }
    match i / 2 {
        0 => pair!(fmi3GetFloat32, fmi3SetFloat32, 0f32),
        1 => pair!(fmi3GetInt8, fmi3SetInt8, 0i8),
        2 => pair!(fmi3GetUInt8, fmi3SetUInt8, 0u8),
        3 => pair!(fmi3GetInt16, fmi3SetInt16, 0i16),
        4 => pair!(fmi3GetUInt16, fmi3SetUInt16, 0u16),
        5 => pair!(fmi3GetUInt32, fmi3SetUInt32, 0u32),
        6 => pair!(fmi3GetUInt64, fmi3SetUInt64, 0u64),
        _ if i.is_multiple_of(2) => f3::fmi3GetBinary(c, &vr, 1, &mut 0, &mut std::ptr::null(), 1),
        _ => f3::fmi3SetBinary(c, &vr, 1, &0, &std::ptr::null(), 1),
    }
}

/// A hostile or ordinary Real.
fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => any::<f64>(),
    ]
}

/// A value reference: mostly real ones, sometimes `time`, `tick` or unknown.
fn vr() -> impl Strategy<Value = u32> {
    let n = FunnelMRAC::vars::variables().len() as u32;
    prop_oneof![8 => 0..n, 1 => Just(TIME_VR), 1 => Just(TICK_VR), 1 => n..n + 5, 1 => any::<u32>()]
}

#[derive(Debug, Clone)]
enum Op {
    Enter {
        valid: bool,
        start: f64,
        stop: Option<f64>,
    },
    Exit,
    EnterEventMode,
    EnterStepMode,
    Update,
    SetTick(bool),
    Step {
        valid: bool,
        t: f64,
        h: f64,
    },
    Terminate,
    Reset,
    SetMeasurement(usize),
    SetFloat64(Vec<(u32, f64)>),
    GetFloat64(Vec<u32>),
    GetInt32(Vec<u32>),
    GetInt64(Vec<u32>),
    SetInt64(u32, i64),
    GetBoolean(Vec<u32>),
    SetBoolean(u32, u8),
    GetString(Vec<u32>),
    SetString(u32, String),
    Interval(u8),
    DebugLogging(bool, Vec<String>),
    Refused(usize),
    Absent(usize, u32),
    /// NULL value arrays with nValueReferences > 0.
    Null(u8),
    /// Save, fly n steps, restore (directly or serialized), fly again: identical.
    SaveRestore {
        n: usize,
        serialized: bool,
    },
    Forged(Vec<u8>),
}

fn op() -> impl Strategy<Value = Op> {
    let vrs = || prop::collection::vec(vr(), 0..4);
    prop_oneof![
        8 => (prop::bool::weighted(0.8), 0.0..1.0f64, prop::option::of(1.0..30.0f64))
            .prop_map(|(valid, start, stop)| if valid {
                Op::Enter { valid, start: 0.0, stop: Some(21.5) }
            } else {
                Op::Enter { valid, start: if start > 0.9 { f64::NAN } else { start }, stop: stop.map(|s| if s > 29.0 { -1.0 } else { s }) }
            }),
        8 => Just(Op::Exit),
        6 => Just(Op::EnterEventMode),
        6 => Just(Op::EnterStepMode),
        4 => Just(Op::Update),
        5 => prop::bool::weighted(0.8).prop_map(Op::SetTick),
        16 => (prop::bool::weighted(0.85), real(), real()).prop_map(|(valid, t, h)| Op::Step { valid, t, h }),
        1 => Just(Op::Terminate),
        2 => Just(Op::Reset),
        8 => (0..400usize).prop_map(Op::SetMeasurement),
        2 => prop::collection::vec((vr(), real()), 0..4).prop_map(Op::SetFloat64),
        3 => vrs().prop_map(Op::GetFloat64),
        1 => vrs().prop_map(Op::GetInt32),
        1 => vrs().prop_map(Op::GetInt64),
        1 => (vr(), prop_oneof![0..5i64, any::<i64>()]).prop_map(|(v, x)| Op::SetInt64(v, x)),
        1 => vrs().prop_map(Op::GetBoolean),
        1 => (vr(), any::<u8>()).prop_map(|(v, x)| Op::SetBoolean(v, x)),
        1 => vrs().prop_map(Op::GetString),
        1 => (vr(), "[a-z/ ]{0,12}").prop_map(|(v, s)| Op::SetString(v, s)),
        2 => (0..4u8).prop_map(Op::Interval),
        1 => (any::<bool>(), prop::collection::vec(prop_oneof![Just("logEvents".to_string()), Just("logAll".to_string()), "[a-zA-Z]{0,10}"], 0..3)).prop_map(|(on, c)| Op::DebugLogging(on, c)),
        2 => (0..REFUSED.len()).prop_map(Op::Refused),
        2 => (0..ABSENT.len(), vr()).prop_map(|(i, v)| Op::Absent(i, v)),
        1 => (0..4u8).prop_map(Op::Null),
        4 => (1..6usize, any::<bool>()).prop_map(|(n, serialized)| Op::SaveRestore { n, serialized }),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(Op::Forged),
    ]
}

struct Run {
    fmu: Fmu3,
    event_mode_used: bool,
    model: S,
    k: usize,
    /// A random value was stored since the last reset: configuration and steps may then fail.
    tainted: bool,
    in_error: usize,
    recoveries: usize,
}

impl Run {
    fn expect(
        &mut self,
        op: &Op,
        status: c_int,
        legal: &[S],
        valid: bool,
        next: S,
    ) -> Result<(), TestCaseError> {
        let was = self.model;
        IN_STATE[was as usize].fetch_add(1, Ordering::Relaxed);
        let is_legal = legal.contains(&was);
        let log = self.fmu.log();
        self.fmu.clear_log();
        for r in &log {
            prop_assert!(
                !r.message.contains("fmi2") && !r.message.contains("stepComplete"),
                "{op:?} logged FMI 2.0 words: {}",
                r.message
            );
        }
        if status == ERROR {
            prop_assert!(
                log.iter().any(|r| r.status == ERROR),
                "{op:?} returned fmi3Error without logging why"
            );
        }
        if !is_legal {
            prop_assert_eq!(
                status,
                ERROR,
                "{:?} is illegal in {:?} but returned {}",
                op,
                was,
                status
            );
            self.model = Error;
        } else if status == ERROR {
            prop_assert!(!valid, "{op:?} is legal and valid in {was:?} but failed: {log:?}");
            self.model = Error;
        } else {
            prop_assert!(status <= WARNING, "{op:?} returned {status}");
            self.model = next;
        }
        prop_assert_eq!(
            S::of(self.fmu.state()),
            self.model,
            "after {:?} from {:?}",
            op,
            was
        );
        Ok(())
    }

    /// After a few calls in the error state (where every call is checked too), fmi3Reset brings the sequence
    /// back, so that it spends its calls in every state.
    fn call(&mut self, op: &Op) -> Result<(), TestCaseError> {
        if self.model == Error {
            self.in_error += 1;
            if self.in_error > 3 {
                // Back to Step or Event Mode through the legal sequence (each call checked), or to
                // instantiated one time in four.
                self.in_error = 0;
                self.one(&Op::Reset)?;
                self.recoveries += 1;
                if !self.recoveries.is_multiple_of(4) {
                    let enter = Op::Enter {
                        valid: true,
                        start: 0.0,
                        stop: Some(21.5),
                    };
                    self.one(&enter)?;
                    self.one(&Op::SetMeasurement(self.k))?;
                    self.one(&Op::Exit)?;
                }
            }
        }
        self.one(op)
    }

    fn one(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let c = self.fmu.c;
        let s = self.model;
        match op {
            Op::Enter { valid, start, stop } => {
                note("fmi3EnterInitializationMode");
                let status = self.fmu.enter(*start, *stop);
                self.fmu.time = if start.is_finite() { *start } else { 0.0 };
                self.expect(op, status, &[Instantiated], *valid, Init)
            }
            Op::Exit => {
                note("fmi3ExitInitializationMode");
                let status = self.fmu.exit();
                let next = if self.event_mode_used { Event } else { Step };
                self.expect(op, status, &[Init], !self.tainted, next)
            }
            Op::EnterEventMode => {
                note("fmi3EnterEventMode");
                let status = f3::fmi3EnterEventMode(c);
                self.expect(op, status, &[Step], self.event_mode_used, Event)
            }
            Op::EnterStepMode => {
                note("fmi3EnterStepMode");
                let status = f3::fmi3EnterStepMode(c);
                self.expect(op, status, &[Event], true, Step)
            }
            Op::Update => {
                note("fmi3UpdateDiscreteStates");
                let (status, need, defined) = self.fmu.update_discrete_states();
                if status <= WARNING {
                    prop_assert!(!need && !defined);
                }
                self.expect(op, status, &[Event], !self.tainted, Event)
            }
            Op::SetTick(active) => {
                note("fmi3SetClock");
                let status = f3::fmi3SetClock(c, &TICK_VR, 1, &u8::from(*active));
                self.expect(op, status, &[Event], true, Event)
            }
            Op::Step { valid, t, h } => {
                note("fmi3DoStep");
                let (t, h) = if *valid { (self.fmu.time, H) } else { (*t, *h) };
                let saved = self.fmu.time;
                self.fmu.time = t;
                let report = self.fmu.do_step(h);
                if report.status > WARNING {
                    self.fmu.time = saved;
                } else {
                    prop_assert!(!report.early_return && !report.terminate);
                    prop_assert_eq!(report.last_successful_time, self.fmu.time);
                    self.k += 1;
                }
                let valid = *valid && !self.tainted && self.fmu.time + H <= 21.5;
                self.expect(op, report.status, &[Step], valid, Step)
            }
            Op::Terminate => {
                note("fmi3Terminate");
                let status = f3::fmi3Terminate(c);
                self.expect(op, status, &[Step, Event], true, Terminated)
            }
            Op::Reset => {
                note("fmi3Reset");
                let status = f3::fmi3Reset(c);
                self.fmu.time = 0.0;
                self.k = 0;
                self.tainted = false;
                self.expect(op, status, LIVE, true, Instantiated)
            }
            Op::SetMeasurement(k) => {
                note("fmi3SetFloat64");
                let status = self.fmu.set_reals(&MEASUREMENT, &measurement(*k));
                self.expect(op, status, SETTABLE, true, s)
            }
            Op::SetFloat64(pairs) => {
                note("fmi3SetFloat64");
                let (vrs, values): (Vec<u32>, Vec<f64>) = pairs.iter().copied().unzip();
                let status = self.fmu.set_float64(&vrs, &values);
                if status <= WARNING && !vrs.is_empty() {
                    self.tainted = true;
                }
                self.expect(op, status, SETTABLE, vrs.is_empty(), s)
            }
            Op::GetFloat64(vrs) => {
                note("fmi3GetFloat64");
                let (status, _) = self.fmu.get_float64(vrs);
                self.expect(op, status, READABLE, vrs.is_empty(), s)
            }
            Op::GetInt32(vrs) => {
                note("fmi3GetInt32");
                let mut out = vec![0i32; vrs.len()];
                let status = f3::fmi3GetInt32(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                self.expect(op, status, READABLE, vrs.is_empty(), s)
            }
            Op::GetInt64(vrs) => {
                note("fmi3GetInt64");
                let mut out = vec![0i64; vrs.len()];
                let status = f3::fmi3GetInt64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                self.expect(op, status, READABLE, vrs.is_empty(), s)
            }
            Op::SetInt64(vr, x) => {
                note("fmi3SetInt64");
                let status = f3::fmi3SetInt64(c, vr, 1, x, 1);
                if status <= WARNING {
                    self.tainted = true;
                }
                self.expect(op, status, SETTABLE, false, s)
            }
            Op::GetBoolean(vrs) => {
                note("fmi3GetBoolean");
                let mut out = vec![0u8; vrs.len()];
                let status = f3::fmi3GetBoolean(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                self.expect(op, status, READABLE, vrs.is_empty(), s)
            }
            Op::SetBoolean(vr, x) => {
                note("fmi3SetBoolean");
                let status = f3::fmi3SetBoolean(c, vr, 1, x, 1);
                self.expect(op, status, SETTABLE, false, s)
            }
            Op::GetString(vrs) => {
                note("fmi3GetString");
                let mut out: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
                let status = f3::fmi3GetString(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
                self.expect(op, status, READABLE, vrs.is_empty(), s)
            }
            Op::SetString(vr, text) => {
                note("fmi3SetString");
                let value = CString::new(text.as_str()).unwrap();
                let status = f3::fmi3SetString(c, vr, 1, &value.as_ptr(), 1);
                if status <= WARNING {
                    self.tainted = true;
                }
                self.expect(op, status, SETTABLE, false, s)
            }
            Op::Interval(i) => {
                let (mut x, mut q, mut a, mut b) = (0.0, 0, 0u64, 0u64);
                let status = match i {
                    0 => {
                        note("fmi3GetIntervalDecimal");
                        f3::fmi3GetIntervalDecimal(c, &TICK_VR, 1, &mut x, &mut q)
                    }
                    1 => {
                        note("fmi3GetShiftDecimal");
                        f3::fmi3GetShiftDecimal(c, &TICK_VR, 1, &mut x)
                    }
                    2 => {
                        note("fmi3GetIntervalFraction");
                        f3::fmi3GetIntervalFraction(c, &TICK_VR, 1, &mut a, &mut b, &mut q)
                    }
                    _ => {
                        note("fmi3GetShiftFraction");
                        f3::fmi3GetShiftFraction(c, &TICK_VR, 1, &mut a, &mut b)
                    }
                };
                self.expect(op, status, READABLE, true, s)
            }
            Op::DebugLogging(on, categories) => {
                note("fmi3SetDebugLogging");
                let names: Vec<CString> = categories
                    .iter()
                    .map(|n| CString::new(n.as_str()).unwrap())
                    .collect();
                let ptrs: Vec<*const c_char> = names.iter().map(|n| n.as_ptr()).collect();
                let status = f3::fmi3SetDebugLogging(c, *on, ptrs.len(), ptrs.as_ptr());
                let declared = categories.iter().all(|n| n == "logEvents" || n == "logAll");
                self.expect(op, status, LIVE, declared, s)
            }
            Op::Refused(i) => {
                note(REFUSED[*i]);
                let status = refused(c, *i);
                prop_assert_eq!(status, ERROR, "{} must refuse", REFUSED[*i]);
                let legal = if *i == 23 {
                    READABLE
                } else if *i == 24 {
                    SETTABLE
                } else {
                    LIVE
                };
                self.expect(op, status, legal, false, s)
            }
            Op::Absent(i, vr) => {
                note(ABSENT[*i]);
                let status = absent(c, *i, *vr);
                let legal = if i % 2 == 0 { READABLE } else { SETTABLE };
                self.expect(op, status, legal, false, s)
            }
            Op::Null(i) => {
                let status = match i {
                    0 => {
                        note("fmi3GetFloat64");
                        f3::fmi3GetFloat64(c, std::ptr::null(), 3, std::ptr::null_mut(), 3)
                    }
                    1 => {
                        note("fmi3SetFloat64");
                        f3::fmi3SetFloat64(c, std::ptr::null(), 3, std::ptr::null(), 3)
                    }
                    2 => {
                        note("fmi3GetFMUState");
                        f3::fmi3GetFMUState(c, std::ptr::null_mut())
                    }
                    _ => {
                        note("fmi3DoStep");
                        f3::fmi3DoStep(
                            c,
                            0.0,
                            H,
                            false,
                            std::ptr::null_mut(),
                            std::ptr::null_mut(),
                            std::ptr::null_mut(),
                            std::ptr::null_mut(),
                        )
                    }
                };
                prop_assert_eq!(status, ERROR);
                let legal = [READABLE, SETTABLE, LIVE, &[Step][..]][*i as usize];
                self.expect(op, status, legal, false, s)
            }
            Op::SaveRestore { n, serialized } => self.save_restore(*n, *serialized),
            Op::Forged(bytes) => {
                note("fmi3DeserializeFMUState");
                let (status, state) = self.fmu.deserialize(bytes);
                prop_assert_eq!(status, ERROR, "a forged blob must not decode");
                prop_assert!(state.is_null());
                self.expect(op, status, LIVE, false, s)
            }
        }
    }

    /// In Step Mode with valid inputs: save, fly n ticks, restore, fly them again; the outputs are identical.
    fn save_restore(&mut self, n: usize, serialized: bool) -> Result<(), TestCaseError> {
        if self.model != Step || self.tainted || self.fmu.time + (n as f64 + 1.0) * H > 21.5 {
            return Ok(());
        }
        note("fmi3GetFMUState");
        let state = self.fmu.get_state();
        let t = self.fmu.time;
        let fly = |fmu: &mut Fmu3, k0: usize| -> Vec<Vec<u64>> {
            (k0..k0 + n)
                .map(|k| {
                    assert!(fmu.set_reals(&MEASUREMENT, &measurement(k)) <= WARNING);
                    assert!(fmu.do_step(H).status <= WARNING, "{}", fmu.last_error());
                    fmu.outputs().iter().map(|x| x.to_bits()).collect()
                })
                .collect()
        };
        let first = fly(&mut self.fmu, self.k);
        let restored = if serialized {
            note("fmi3SerializedFMUStateSize");
            note("fmi3SerializeFMUState");
            note("fmi3DeserializeFMUState");
            let blob = self.fmu.serialize(state);
            let (status, decoded) = self.fmu.deserialize(&blob);
            prop_assert_eq!(status, 0);
            Some(decoded)
        } else {
            None
        };
        note("fmi3SetFMUState");
        prop_assert_eq!(
            f3::fmi3SetFMUState(self.fmu.c, restored.unwrap_or(state)),
            0,
            "{}",
            self.fmu.last_error()
        );
        self.fmu.time = t;
        let again = fly(&mut self.fmu, self.k);
        prop_assert_eq!(first, again, "a restored state must continue bit-identically");
        for s in [Some(state), restored].into_iter().flatten() {
            note("fmi3FreeFMUState");
            self.fmu.free_state(s);
        }
        self.k += n;
        self.fmu.clear_log();
        Ok(())
    }
}

/// Release only (`make fuzz-smoke`, in `make test`, and `make fuzz`), as fuzz.rs.
#[test]
#[cfg_attr(debug_assertions, ignore = "run in release: make fuzz-smoke")]
fn random_fmi3_call_sequences_keep_the_fmi3_contract() {
    let fuzz = std::env::var("FUZZ_CASES").ok();
    let cases: u32 = fuzz
        .as_deref()
        .map_or(60, |v| v.parse().expect("FUZZ_CASES: a number"));
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = match fuzz {
        Some(_) => TestRunner::new(config),
        None => TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha)),
    };
    let start = Instant::now();
    let result = runner.run(
        &(any::<bool>(), prop::collection::vec(op(), STEPS_PER_SEQUENCE)),
        |(event_mode_used, ops)| {
            note("fmi3InstantiateCoSimulation");
            note("fmi3FreeInstance");
            let mut run = Run {
                fmu: Fmu3::new(event_mode_used),
                event_mode_used,
                model: Instantiated,
                k: 0,
                tainted: false,
                in_error: 0,
                recoveries: 0,
            };
            for op in &ops {
                run.call(op)?;
            }
            Ok(())
        },
    );
    // The functions that take no instance, once.
    note("fmi3GetVersion");
    // SAFETY: a static NUL-terminated string.
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(f3::fmi3GetVersion()) }.to_str(),
        Ok("3.0")
    );
    let token = CString::new(dialect::instantiation_token()).unwrap();
    note("fmi3InstantiateModelExchange");
    let me = f3::fmi3InstantiateModelExchange(
        token.as_ptr(),
        token.as_ptr(),
        token.as_ptr(),
        false,
        false,
        std::ptr::null_mut(),
        None,
    );
    note("fmi3InstantiateScheduledExecution");
    let se = f3::fmi3InstantiateScheduledExecution(
        token.as_ptr(),
        token.as_ptr(),
        token.as_ptr(),
        false,
        false,
        std::ptr::null_mut(),
        None,
        std::ptr::null(),
        std::ptr::null(),
        std::ptr::null(),
    );
    assert!(me.is_null() && se.is_null(), "Co-Simulation only");
    let calls = CALLS.load(Ordering::Relaxed);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "fuzz3: {cases} sequences, {calls} FMI calls in {secs:.1} s = {:.0} calls/s",
        calls as f64 / secs
    );
    let per_state: Vec<usize> = IN_STATE.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    println!("fuzz3: calls per state (instantiated, initializationMode, stepMode, eventMode, terminated, error): {per_state:?}");
    let by_function = BY_FUNCTION.lock().unwrap().clone();
    println!("fuzz3: calls per function: {by_function:?}");
    if let Err(e) = result {
        panic!("{e}");
    }
    // Every fmi3 symbol the library exports was called.
    let exported = exported_fmi3_functions();
    let missed: Vec<&String> = exported
        .iter()
        .filter(|f| !by_function.contains_key(f.as_str()))
        .collect();
    assert!(
        exported.len() >= 70,
        "read {} fmi3 exports from fmi3.rs",
        exported.len()
    );
    assert!(cases < 60 || missed.is_empty(), "never called: {missed:?}");
    assert!(cases < 60 || calls >= 10_000, "only {calls} calls were made");
}

/// The fmi3* functions fmu/src/fmi3.rs exports, read from its source: every `fmi3…(` there is an export (the
/// macros write each name once, followed by its arguments), and the absent-type pairs are listed as
/// `fmi3GetFloat32, fmi3SetFloat32: f32, …`.
fn exported_fmi3_functions() -> Vec<String> {
    let source = include_str!("../src/fmi3.rs");
    let word = |at: usize| -> String {
        source[at..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect()
    };
    let mut names: Vec<String> = source
        .match_indices("fmi3")
        .map(|(at, _)| (at, word(at)))
        .filter(|(at, name)| name.len() > 4 && source[at + name.len()..].starts_with('('))
        .map(|(_, name)| name)
        .collect();
    for line in source
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("fmi3Get") && l.contains(", fmi3Set"))
    {
        names.extend(line.split([',', ':']).take(2).map(|n| n.trim().to_string()));
    }
    names.sort();
    names.dedup();
    names
}
