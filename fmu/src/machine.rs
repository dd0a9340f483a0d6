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

/// A set of states as a bit mask.
const fn states(list: &[MachineState]) -> u8 {
    let (mut bits, mut i) = (0, 0);
    while i < list.len() {
        bits |= 1 << list[i] as u8;
        i += 1;
    }
    bits
}

const LIVE: u8 = states(&[Instantiated, InitializationMode, StepComplete, Terminated, Error]);
const READABLE: u8 = states(&[InitializationMode, StepComplete, Terminated, Error]);
const SETTABLE: u8 = states(&[Instantiated, InitializationMode, StepComplete]);
const STEPPED: u8 = states(&[StepComplete, Terminated]);

/// Is `func` legal in `state`? The allowed-state table, one set per function, as bit masks fixed at compile
/// time: the guard of every call is one load.
pub fn allowed(func: Func, state: MachineState) -> bool {
    let legal = match func {
        Func::SetDebugLogging | Func::Reset | Func::FmuState => LIVE,
        Func::FreeInstance => LIVE | const { states(&[Fatal]) },
        Func::SetupExperiment | Func::EnterInitializationMode => const { states(&[Instantiated]) },
        Func::ExitInitializationMode => const { states(&[InitializationMode]) },
        Func::Terminate | Func::DoStep => const { states(&[StepComplete]) },
        Func::GetValues | Func::GetDirectionalDerivative => READABLE,
        Func::SetValues | Func::SetRealInputDerivatives => SETTABLE,
        Func::GetRealOutputDerivatives => STEPPED | const { states(&[Error]) },
        Func::CancelStep => 0,
        Func::GetStatus => STEPPED,
    };
    legal & (1 << state as u8) != 0
}
