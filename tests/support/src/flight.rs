//! A recorded closed-loop flight: the measurement sequence every controller-step benchmark replays.
//!
//! Timing a step on one frozen measurement would let the adaptive gains and η drift into states a real
//! flight never visits (projection pinned on, η at a bound) and measure the wrong branch mix. So the
//! benchmarks replay what the controller saw while flying the lemniscate on a rigid-body X8 under its own
//! control; the criterion bench and the C-ABI harness both replay it, so both time exactly the same sequence of
//! ticks.

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Measurement, Mission, DEFAULT_MISSION};

use crate::RigidBody;

/// Controller and communication step of the paper's setup, s.
pub const STEP: f64 = 0.005;
/// The lemniscate mission's horizon, s.
pub const HORIZON: f64 = 21.5;

const MASS: f64 = 2.025;
/// Semi-implicit Euler substeps per controller step: enough for a smooth, stable rigid-body flight.
const SUBSTEPS: usize = 5;

/// The reference gains of `kind` with the shipped lemniscate mission.
pub fn reference_controller(kind: ControllerKind) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).expect("the shipped mission parses");
    Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission))
        .expect("the reference gains are valid")
}

/// Ticks of the whole mission.
pub fn mission_ticks() -> usize {
    (HORIZON / STEP).round() as usize
}

/// Flies the lemniscate once under `kind` and returns the measurement seen at each of its ticks.
///
/// Panics if the flight fails: a benchmark of a controller that cannot fly its mission means nothing.
pub fn record(kind: ControllerKind) -> Vec<Measurement> {
    record_ticks(kind, mission_ticks())
}

/// The first `ticks` ticks of the recorded flight (a short replay for smoke tests and instruction counts).
pub fn record_ticks(kind: ControllerKind, ticks: usize) -> Vec<Measurement> {
    let mut controller = reference_controller(kind);
    let mut plant = RigidBody::x8(MASS);
    let mut out = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let m = plant.measurement();
        let step = controller
            .step(&m, &ReferenceInput::Mission, STEP)
            .unwrap_or_else(|e| panic!("{kind:?} refused tick {k} of the recording flight: {e}"));
        out.push(m);
        plant.advance(&step.motor_thrust, STEP, SUBSTEPS);
    }
    let last = out.last().expect("at least one tick");
    assert!(
        last.position.iter().all(|x| x.is_finite() && x.abs() < 50.0),
        "{kind:?}: the recording flight diverged (final position {:?})",
        last.position
    );
    out
}
