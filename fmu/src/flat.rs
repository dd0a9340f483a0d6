//! The flat Real output buffer behind fmi2GetReal: a tick's Real outputs are copied once into a
//! `[f64; N_REAL_OUTPUTS]` in table order, so that reading one is an array index ([`Role::Output`]).
use funnel_mrac::controller::StepOutput;

use crate::unload::Global;
use crate::vars::{self, Role};

/// Number of Real outputs (every output but the Integer `funnel.case`): three per motor and 28 more.
pub const N_REAL_OUTPUTS: usize = 3 * crate::airframe::MOTORS + 28;

/// A tick's Real outputs, in table order.
pub type FlatOutputs = [f64; N_REAL_OUTPUTS];

/// What a value reference is in the Real value space: [`Role`] cut down to two bytes a row, so that
/// fmi2GetReal's loop is ≈ 17 instructions a value (a match on the full role costs ≈ 4 more).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealSlot {
    /// Index into `InputValues`.
    Input(u8),
    /// Index into `Parameters::gains`.
    Gain(u8),
    /// Index into [`FlatOutputs`].
    Output(u8),
    /// Not a Real variable: the caller reports why.
    NotReal,
}

/// Built on first use from the table; released at dlclose (`unload.rs`).
pub(crate) static SLOTS: Global<Vec<RealSlot>> = Global::new();

/// The slot of each value reference, indexed by it.
pub fn real_slots() -> &'static [RealSlot] {
    let slot = |v: &vars::Var| match v.role {
        Role::Input(i) => RealSlot::Input(i),
        Role::Gain(g) => RealSlot::Gain(g as u8),
        Role::Output { flat, .. } => RealSlot::Output(flat),
        _ => RealSlot::NotReal,
    };
    SLOTS.get_or_init(|| vars::variables().iter().map(slot).collect())
}

/// One tick's Real outputs in table order. The copies follow the table's output rows, which say what each
/// row reads; debug builds (every test) check the two agree on each tick.
pub fn flatten(out: &StepOutput) -> FlatOutputs {
    let d = &out.diagnostics;
    let n = &d.outer_gain_norms;
    let scalars = [
        d.user.yaw,
        d.error_norm,
        d.user_error_norm,
        d.weighted_error,
        d.diameter,
        d.eta,
        d.constraint,
        d.xi,
        d.lambda_sat,
        n.kx,
        n.kr,
        n.theta,
    ];
    let parts: [&[f64]; 9] = [
        &out.motor_thrust,
        &out.motor_requested,
        &out.motor_command,
        &[out.thrust],
        out.moment.as_slice(),
        d.x_ref.as_slice(),
        d.user.pos.as_slice(),
        d.user.vel.as_slice(),
        &scalars,
    ];
    let mut flat = [0.0; N_REAL_OUTPUTS];
    let mut at = 0;
    for part in parts {
        flat[at..at + part.len()].copy_from_slice(part);
        at += part.len();
    }
    debug_assert!(
        at == N_REAL_OUTPUTS && crate::table::reads_outputs(out, &flat),
        "flatten follows the table's output rows"
    );
    flat
}

/// The first non-finite output, in the order the tick computes them, so that the message names the
/// cause rather than what it spread to.
pub fn first_non_finite(flat: &FlatOutputs) -> Option<(&'static str, f64)> {
    // x·0 is NaN exactly for a non-finite x: one branch for the whole buffer on the every-tick path.
    if !flat.iter().map(|x| x * 0.0).sum::<f64>().is_nan() {
        return None;
    }
    let outputs = vars::variables().iter().filter_map(|v| match v.role {
        Role::Output { flat: i, rank } => Some((rank, v.name.as_str(), flat[i as usize])),
        _ => None,
    });
    (0..=5).find_map(|stage| {
        outputs
            .clone()
            .find(|(rank, _, x)| *rank == stage && !x.is_finite())
            .map(|(_, name, x)| (name, x))
    })
}
