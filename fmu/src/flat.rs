//! The flat Real buffers behind fmi2GetReal/fmi2SetReal: each value reference is resolved once per process
//! into a slot, and a tick's Real outputs are copied once into a `[f64; N_REAL_OUTPUTS]` in table order, so
//! a get or set is an array index instead of a dispatch on the variable's role.
use funnel_mrac::controller::StepOutput;

use crate::unload::Global;
use crate::values::N_INPUTS;
use crate::vars::{self, Output, Role, VarType};

/// Number of Real outputs (every output but the Integer `funnel.case`).
pub const N_REAL_OUTPUTS: usize = 52;

/// A tick's Real outputs, in table order.
pub type FlatOutputs = [f64; N_REAL_OUTPUTS];

/// What a value reference stands for in the Real value space (two bytes, so the table stays in cache).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealSlot {
    /// Index into `InputValues`.
    Input(u8),
    /// Index into `Parameters::gains`.
    Gain(u8),
    /// Index into [`FlatOutputs`].
    Output(u8),
    /// Not a Real variable (or no variable): the caller reports why.
    NotReal,
}

pub(crate) struct Layout {
    slots: Vec<RealSlot>,
    /// The Real outputs in flat order, with their table names.
    outputs: Vec<(Output, &'static str)>,
    /// Declared `(min, max)` of each Real input by slot; unbounded where none is declared.
    input_ranges: [(f64, f64); N_INPUTS],
}

/// Built on first use; released at dlclose with the table it borrows its names from (`unload.rs`).
pub(crate) static LAYOUT: Global<Layout> = Global::new();

fn layout() -> &'static Layout {
    LAYOUT.get_or_init(|| {
        let mut outputs = Vec::new();
        let mut input_ranges = [(f64::NEG_INFINITY, f64::INFINITY); N_INPUTS];
        let index = |i: usize| u8::try_from(i).expect("fewer than 256 Real variables of a kind");
        let slots = vars::variables()
            .iter()
            .map(|v| match v.role {
                Role::Input(input) => {
                    input_ranges[input.slot()] = v.range.unwrap_or(input_ranges[input.slot()]);
                    RealSlot::Input(index(input.slot()))
                }
                Role::Gain(g) => RealSlot::Gain(index(g as usize)),
                Role::Output(o) if v.ty == VarType::Real => {
                    outputs.push((o, v.name.as_str()));
                    RealSlot::Output(index(outputs.len() - 1))
                }
                _ => RealSlot::NotReal,
            })
            .collect();
        assert_eq!(outputs.len(), N_REAL_OUTPUTS, "N_REAL_OUTPUTS matches the table");
        Layout {
            slots,
            outputs,
            input_ranges,
        }
    })
}

/// The slot of each value reference, indexed by it.
pub fn real_slots() -> &'static [RealSlot] {
    &layout().slots
}

/// Declared `(min, max)` of the Real input in slot `i`.
pub fn input_range(i: usize) -> (f64, f64) {
    layout().input_ranges[i]
}

/// One tick's Real outputs in table order. The copies follow the table's output rows; [`real_output`]
/// says what each row reads, and debug builds (every test) check the two agree on each tick.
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
        at == N_REAL_OUTPUTS
            && (flat.iter().zip(&layout().outputs))
                .all(|(x, (o, _))| x.to_bits() == real_output(out, *o).to_bits()),
        "flatten follows the table's output rows"
    );
    flat
}

fn real_output(out: &StepOutput, o: Output) -> f64 {
    let d = &out.diagnostics;
    match o {
        Output::MotorThrust(m) => out.motor_thrust[m.0],
        Output::MotorRequested(m) => out.motor_requested[m.0],
        Output::MotorCommand(m) => out.motor_command[m.0],
        Output::Thrust => out.thrust,
        Output::Moment(a) => out.moment[a as usize],
        Output::RefPos(a) => d.x_ref[a as usize],
        Output::RefVel(a) => d.x_ref[3 + a as usize],
        Output::UserPos(a) => d.user.pos[a as usize],
        Output::UserVel(a) => d.user.vel[a as usize],
        Output::UserYaw => d.user.yaw,
        Output::ErrorNorm => d.error_norm,
        Output::UserErrorNorm => d.user_error_norm,
        Output::WeightedError => d.weighted_error,
        Output::Diameter => d.diameter,
        Output::Eta => d.eta,
        Output::Constraint => d.constraint,
        Output::Xi => d.xi,
        Output::LambdaSat => d.lambda_sat,
        Output::NormKx => d.outer_gain_norms.kx,
        Output::NormKr => d.outer_gain_norms.kr,
        Output::NormTheta => d.outer_gain_norms.theta,
        Output::EtaCase => unreachable!("funnel.case is an Integer"),
    }
}

/// The order a tick computes its outputs in: reference, errors, funnel, adaptive gains, control, motors.
fn chain_rank(o: Output) -> u8 {
    use Output::*;
    match o {
        RefPos(_) | RefVel(_) | UserPos(_) | UserVel(_) | UserYaw => 0,
        ErrorNorm | UserErrorNorm => 1,
        WeightedError | Diameter | Eta | Constraint | Xi | LambdaSat | EtaCase => 2,
        NormKx | NormKr | NormTheta => 3,
        Thrust | Moment(_) => 4,
        MotorRequested(_) | MotorThrust(_) | MotorCommand(_) => 5,
    }
}

/// The first non-finite output, in the order the tick computes them, so that the message names the
/// cause rather than what it spread to.
pub fn first_non_finite(flat: &FlatOutputs) -> Option<(&'static str, f64)> {
    // x·0 is NaN exactly for a non-finite x: one branch for the whole buffer on the every-tick path.
    if !flat.iter().map(|x| x * 0.0).sum::<f64>().is_nan() {
        return None;
    }
    let outputs = &layout().outputs;
    (0..=5).find_map(|rank| {
        flat.iter()
            .zip(outputs)
            .find(|(x, (o, _))| chain_rank(*o) == rank && !x.is_finite())
            .map(|(x, (_, name))| (*name, *x))
    })
}
