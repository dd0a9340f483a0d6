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

impl MachineState {
    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// Every exported function that takes an instance.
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
    CancelStep,
    GetStatus,
}

/// A set of states, as a bit mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct States(u8);

impl States {
    const fn of(states: &[MachineState]) -> Self {
        let mut bits = 0u8;
        let mut i = 0;
        while i < states.len() {
            bits |= 1 << (states[i] as u8);
            i += 1;
        }
        Self(bits)
    }

    pub fn contains(self, state: MachineState) -> bool {
        self.0 & state.bit() != 0
    }
}

use MachineState::*;

/// The allowed-state table (FMI 2.0.5 §4.2.4, restricted to the reachable states).
pub fn allowed(func: Func) -> States {
    match func {
        Func::FreeInstance => States::of(&[
            Instantiated,
            InitializationMode,
            StepComplete,
            Terminated,
            Error,
            Fatal,
        ]),
        Func::SetDebugLogging | Func::Reset | Func::FmuState => {
            States::of(&[Instantiated, InitializationMode, StepComplete, Terminated, Error])
        }
        Func::SetupExperiment | Func::EnterInitializationMode => States::of(&[Instantiated]),
        Func::ExitInitializationMode => States::of(&[InitializationMode]),
        Func::Terminate => States::of(&[StepComplete]),
        Func::GetValues | Func::GetDirectionalDerivative => {
            States::of(&[InitializationMode, StepComplete, Terminated, Error])
        }
        // Per-variable rules (FMI 2.0.5 §4.2.4 notes 1, 3, 6) are checked by the model.
        Func::SetValues | Func::SetRealInputDerivatives => {
            States::of(&[Instantiated, InitializationMode, StepComplete])
        }
        Func::GetRealOutputDerivatives => States::of(&[StepComplete, Terminated, Error]),
        Func::DoStep => States::of(&[StepComplete]),
        // Legal only in stepInProgress, which this FMU never enters.
        Func::CancelStep => States::of(&[]),
        Func::GetStatus => States::of(&[StepComplete, Terminated]),
    }
}
