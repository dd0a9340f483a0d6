//! The flat Real output buffer behind fmi2GetReal: a tick's Real outputs are copied once into a
//! `[f64; N_REAL_OUTPUTS]` in table order, so that reading one is an array index ([`Role::Output`]).
use funnel_mrac::controller::StepOutput;

use crate::airframe::MOTORS;
use crate::global::Global;
use crate::vars::{self, Role};

/// Number of Real outputs (every output but the Integer `funnel.case`): three per motor and 28 more.
pub const N_REAL_OUTPUTS: usize = 3 * MOTORS + 28;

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
    /// `Parameters::latency`: read out of line with `NotReal`, as a fifth arm of fmi2GetReal's match made every
    /// value ≈ 1–2 instructions dearer (callgrind: 1 076 instead of 969 for the 52 outputs).
    Latency,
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
        Role::Latency => RealSlot::Latency,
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
    // Every piece has a length known at compile time (the motor groups are the built-in airframe's), so
    // each copy compiles to plain moves; slices of run-time length cost a memcpy call each, every tick.
    let mut flat = [0.0; N_REAL_OUTPUTS];
    let mut at = 0;
    put::<MOTORS>(&mut flat, &mut at, &out.motor_thrust);
    put::<MOTORS>(&mut flat, &mut at, &out.motor_requested);
    put::<MOTORS>(&mut flat, &mut at, &out.motor_command);
    put::<1>(&mut flat, &mut at, &[out.thrust]);
    put::<3>(&mut flat, &mut at, out.moment.as_slice());
    put::<6>(&mut flat, &mut at, d.x_ref.as_slice());
    put::<3>(&mut flat, &mut at, d.user.pos.as_slice());
    put::<3>(&mut flat, &mut at, d.user.vel.as_slice());
    put::<12>(&mut flat, &mut at, &scalars);
    debug_assert!(
        at == N_REAL_OUTPUTS && crate::table::reads_outputs(out, &flat),
        "flatten follows the table's output rows"
    );
    flat
}

/// Copies the first N values of `part` to `flat[at..]`; `part` is shorter only if the airframe in force has
/// fewer motors than the interface, which configuration refuses.
#[inline(always)]
fn put<const N: usize>(flat: &mut FlatOutputs, at: &mut usize, part: &[f64]) {
    flat[*at..*at + N].copy_from_slice(&part[..N]);
    *at += N;
}

/// The first non-finite output, in the order the tick computes them, so that the message names the
/// cause rather than what it spread to.
pub fn first_non_finite(flat: &FlatOutputs) -> Option<(&'static str, f64)> {
    // x·0 is NaN exactly for a non-finite x: one branch for the whole buffer on the every-tick path.
    if !flat.iter().map(|x| x * 0.0).sum::<f64>().is_nan() {
        return None;
    }
    let outputs = vars::variables().iter().filter_map(|v| match v.role {
        Role::Output { flat: i, stage } => Some((stage, v.name.as_str(), flat[i as usize])),
        _ => None,
    });
    outputs
        .filter(|(_, _, x)| !x.is_finite())
        .min_by_key(|(stage, _, _)| *stage)
        .map(|(_, name, x)| (name, x))
}
