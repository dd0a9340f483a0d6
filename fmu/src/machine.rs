//! The Co-Simulation state machine of FMI 2.0.5 §4.2.4: one allowed-state set per function, one guard.
//!
//! `stepInProgress`, `stepFailed` and `stepCanceled` are not modelled: this FMU never returns
//! fmi2Pending or fmi2Discard from fmi2DoStep, so those states cannot be entered.
use serde::{Deserialize, Serialize};
use strum::Display;

/// The state of one instance; it displays as the standard's name for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Display)]
#[strum(serialize_all = "camelCase")]
pub enum MachineState {
    #[default]
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// After any fmi2Error: only Get*, the FMU-state functions, Reset and FreeInstance are legal.
    Error,
    /// After fmi2Fatal (a caught panic): only FreeInstance is legal.
    Fatal,
}

/// Every exported function that takes an instance, with the states it is legal in (FMI 2.0.5 §4.2.4,
/// restricted to the reachable states; the per-variable rules of notes 1, 3 and 6 are the model's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetValues,
    SetValues,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    /// Legal only in stepInProgress, which this FMU never enters.
    CancelStep,
    GetStatus,
}

use MachineState::*;

const LIVE: &[MachineState] = &[Instantiated, InitializationMode, StepComplete, Terminated, Error];

/// The allowed-state table, one row per function.
const TABLE: [(Func, &[MachineState]); 16] = [
    (Func::SetDebugLogging, LIVE),
    (
        Func::FreeInstance,
        &[
            Instantiated,
            InitializationMode,
            StepComplete,
            Terminated,
            Error,
            Fatal,
        ],
    ),
    (Func::SetupExperiment, &[Instantiated]),
    (Func::EnterInitializationMode, &[Instantiated]),
    (Func::ExitInitializationMode, &[InitializationMode]),
    (Func::Terminate, &[StepComplete]),
    (Func::Reset, LIVE),
    (
        Func::GetValues,
        &[InitializationMode, StepComplete, Terminated, Error],
    ),
    (Func::SetValues, &[Instantiated, InitializationMode, StepComplete]),
    (Func::FmuState, LIVE),
    (
        Func::GetDirectionalDerivative,
        &[InitializationMode, StepComplete, Terminated, Error],
    ),
    (
        Func::SetRealInputDerivatives,
        &[Instantiated, InitializationMode, StepComplete],
    ),
    (Func::GetRealOutputDerivatives, &[StepComplete, Terminated, Error]),
    (Func::DoStep, &[StepComplete]),
    (Func::CancelStep, &[]),
    (Func::GetStatus, &[StepComplete, Terminated]),
];

/// [`TABLE`] as one bit mask per function, built at compile time: the guard of every call is one load.
const ALLOWED: [u8; 16] = {
    let mut bits = [0u8; 16];
    let mut row = 0;
    while row < TABLE.len() {
        let (func, states) = TABLE[row];
        let mut i = 0;
        while i < states.len() {
            bits[func as usize] |= 1 << states[i] as u8;
            i += 1;
        }
        row += 1;
    }
    bits
};

/// Is `func` legal in `state`?
pub fn allowed(func: Func, state: MachineState) -> bool {
    ALLOWED[func as usize] & (1 << state as u8) != 0
}
