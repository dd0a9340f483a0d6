//! The Co-Simulation state machine of FMI 2.0.5 §4.2.4, and of FMI 3.0 §4.2 with its Event Mode: one
//! allowed-state set per function, one guard. FMI 3.0's Step Mode is `StepComplete`; an FMI 2.0 instance never
//! enters `EventMode`, so the sets that include it answer exactly as before for FMI 2.0.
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
    /// FMI 3.0 Event Mode (after fmi3ExitInitializationMode or fmi3EnterEventMode with eventModeUsed): the
    /// importer sets the measurements, activates the tick and reads the thrusts of that tick.
    EventMode,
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

/// The states an exported function is legal in (FMI 2.0.5 §4.2.4, restricted to the reachable states; the
/// per-variable rules of notes 1, 3 and 6 are the model's): one set per function, a bit mask fixed at
/// compile time, so that the guard of every call is one load.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Func(u8);

const LIVE: u8 = states(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    EventMode,
]);
const READABLE: u8 = states(&[InitializationMode, StepComplete, Terminated, Error, EventMode]);
const SETTABLE: u8 = states(&[Instantiated, InitializationMode, StepComplete, EventMode]);
const STEPPED: u8 = states(&[StepComplete, Terminated]);

impl Func {
    pub const SET_DEBUG_LOGGING: Self = Self(LIVE);
    pub const FREE_INSTANCE: Self = Self(LIVE | states(&[Fatal]));
    pub const SETUP_EXPERIMENT: Self = Self(states(&[Instantiated]));
    pub const ENTER_INITIALIZATION_MODE: Self = Self(states(&[Instantiated]));
    pub const EXIT_INITIALIZATION_MODE: Self = Self(states(&[InitializationMode]));
    pub const TERMINATE: Self = Self(states(&[StepComplete, EventMode]));
    pub const RESET: Self = Self(LIVE);
    pub const GET_VALUES: Self = Self(READABLE);
    pub const SET_VALUES: Self = Self(SETTABLE);
    pub const FMU_STATE: Self = Self(LIVE);
    pub const GET_DIRECTIONAL_DERIVATIVE: Self = Self(READABLE);
    pub const SET_REAL_INPUT_DERIVATIVES: Self = Self(SETTABLE);
    pub const GET_REAL_OUTPUT_DERIVATIVES: Self = Self(STEPPED | states(&[Error]));
    pub const DO_STEP: Self = Self(states(&[StepComplete]));
    /// Legal only in stepInProgress, which this FMU never enters.
    pub const CANCEL_STEP: Self = Self(0);
    pub const GET_STATUS: Self = Self(STEPPED);
    // FMI 3.0 only.
    pub const ENTER_EVENT_MODE: Self = Self(states(&[StepComplete]));
    pub const ENTER_STEP_MODE: Self = Self(states(&[EventMode]));
    pub const UPDATE_DISCRETE_STATES: Self = Self(states(&[EventMode]));
    pub const SET_CLOCK: Self = Self(states(&[EventMode]));
    /// The functions of another interface type (Model Exchange, Scheduled Execution) and the unsupported
    /// optional ones: callable in every live state, where they answer why they are refused.
    pub const ANY_LIVE: Self = Self(LIVE);
}

/// Is `func` legal in `state`?
pub fn allowed(func: Func, state: MachineState) -> bool {
    func.0 & (1 << state as u8) != 0
}
