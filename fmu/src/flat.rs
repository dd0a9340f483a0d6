//! The flat Real buffers behind fmi2GetReal/fmi2SetReal: each value reference is resolved once per process
//! into a slot, and a tick's Real outputs are copied once into a `[f64; N_REAL_OUTPUTS]` in table order, so
//! a get or set is an array index instead of a dispatch on the variable's role.
use std::sync::OnceLock;

use funnel_mrac::controller::StepOutput;

use crate::vars::{self, Output, Role, VarType};

/// Number of Real outputs (every output but the Integer `funnel.case`).
pub const N_REAL_OUTPUTS: usize = 52;

/// A tick's Real outputs, in table order.
pub type FlatOutputs = [f64; N_REAL_OUTPUTS];

/// What a value reference stands for in the Real value space.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealSlot {
    /// Index into `InputValues`.
    Input(usize),
    /// Index into `Parameters::gains`.
    Gain(usize),
    /// Index into [`FlatOutputs`].
    Output(usize),
    /// Not a Real variable (or no variable): the caller reports why.
    NotReal,
}

struct Layout {
    slots: Vec<RealSlot>,
    /// The Real outputs in flat order, with their table names.
    outputs: Vec<(Output, &'static str)>,
}

fn layout() -> &'static Layout {
    static LAYOUT: OnceLock<Layout> = OnceLock::new();
    LAYOUT.get_or_init(|| {
        let mut outputs = Vec::new();
        let slots = vars::variables()
            .iter()
            .map(|v| match v.role {
                Role::Input(input) => RealSlot::Input(input.slot()),
                Role::Gain(g) => RealSlot::Gain(g as usize),
                Role::Output(o) if v.ty == VarType::Real => {
                    outputs.push((o, v.name.as_str()));
                    RealSlot::Output(outputs.len() - 1)
                }
                _ => RealSlot::NotReal,
            })
            .collect();
        assert_eq!(outputs.len(), N_REAL_OUTPUTS, "N_REAL_OUTPUTS matches the table");
        Layout { slots, outputs }
    })
}

/// The slot of each value reference, indexed by it.
pub fn real_slots() -> &'static [RealSlot] {
    &layout().slots
}

/// One tick's Real outputs in table order (no allocation: it runs every tick).
pub fn flatten(out: &StepOutput) -> FlatOutputs {
    let mut flat = [0.0; N_REAL_OUTPUTS];
    for (x, (o, _)) in flat.iter_mut().zip(&layout().outputs) {
        *x = real_output(out, *o);
    }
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
    if flat.iter().all(|x| x.is_finite()) {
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
