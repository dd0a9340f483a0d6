//! The variable table as data: one row per group of variables, expanded in order into [`Var`]s whose
//! value references are their row numbers.

use funnel_mrac::controller::StepOutput;
use funnel_mrac::ControllerKind;

use crate::global::Global;
use funnel_mrac::latency::MAX_LATENCY;
use strum::{EnumMessage, VariantArray};

use crate::vocabulary::Unit::*;
use crate::vocabulary::{
    Causality, FileParameter, GainParameter, Initial, Role, Stage, Start, Unit, Var, VarType, Variability,
    CONTROLLER_KIND_TYPE, REFERENCE_SOURCE_TYPE, YAW_REFERENCE_TYPE,
};

/// The members of a group: `name.x` … for a component list, `name[1]` … `name[n]` for an array, or the
/// gain parameters, each named by itself.
#[derive(Clone, Copy)]
enum Members {
    One,
    Dot(&'static [&'static str]),
    Indexed(usize),
    Gains,
}

/// What a group's variables are. Inputs and Real outputs are numbered in table order as they expand.
#[derive(Clone, Copy)]
enum Kind {
    Input,
    /// A Real output: the tick stage that computes it and member `i` of a tick.
    Output(Stage, fn(&StepOutput, usize) -> f64),
    /// A gain parameter: its unit and start (the shipped funnel gains) come from the parameter.
    Gain,
    Fixed(Role),
}

/// One group of the table. `{}` in the description stands for the member; `start` is empty (outputs), one
/// value for every member, or one per member.
struct Group {
    name: &'static str,
    members: Members,
    ty: VarType,
    kind: Kind,
    unit: Option<Unit>,
    start: &'static [Start],
    description: &'static str,
    /// `(min, max)` of a Real input (values far outside any flight are refused naming the variable) or of the
    /// `latency` parameter (what the prediction is declared for).
    range: Option<(f64, f64)>,
}

const fn g(
    name: &'static str,
    members: Members,
    ty: VarType,
    kind: Kind,
    unit: Option<Unit>,
    start: &'static [Start],
    description: &'static str,
) -> Group {
    Group {
        name,
        members,
        ty,
        kind,
        unit,
        start,
        description,
        range: None,
    }
}

impl Group {
    const fn within(self, bound: f64) -> Group {
        self.between(-bound, bound)
    }

    const fn between(self, min: f64, max: f64) -> Group {
        Group {
            range: Some((min, max)),
            ..self
        }
    }
}

use Kind::{Fixed, Input as In, Output as Out};
use Members::*;
use Stage::*;
use VarType::{Integer, Real};
const XYZ: Members = Dot(&["x", "y", "z"]);
/// The motors of the airframe the FMU is built for.
const MOTORS: Members = Indexed(crate::airframe::MOTORS);
const ZERO: &[Start] = &[Start::Real(0.0)];
const UNIT_QUATERNION: &[Start] = &[
    Start::Real(1.0),
    Start::Real(0.0),
    Start::Real(0.0),
    Start::Real(0.0),
];
const NONE: &[Start] = &[];

#[rustfmt::skip]
static GROUPS: &[Group] = &[
    g("pos", XYZ, Real, In, Some(Metre), ZERO, "measured position of the tracking point, NED {}").within(1e5),
    g("vel", XYZ, Real, In, Some(MetrePerSecond), ZERO, "measured velocity of the tracking point, NED {}").within(1e3),
    g("quat", Dot(&["w", "x", "y", "z"]), Real, In, None, UNIT_QUATERNION, "attitude quaternion body FRD → NED, component {} (unit norm within 1e-3)"),
    g("omega", XYZ, Real, In, Some(RadianPerSecond), ZERO, "measured body rate, FRD {}").within(1e3),
    g("cmd.pos", XYZ, Real, In, Some(Metre), ZERO, "external reference position, NED {} (used only when reference = external)").within(1e5),
    g("cmd.vel", XYZ, Real, In, Some(MetrePerSecond), ZERO, "external reference velocity, NED {} (used only when reference = external)").within(1e3),
    g("cmd.acc", XYZ, Real, In, Some(MetrePerSecondSquared), ZERO, "external reference acceleration, NED {} (used only when reference = external)").within(1e4),
    g("cmd.yaw", One, Real, In, Some(Radian), ZERO, "external reference yaw (used only when reference = external)").within(1e6),
    g("motor.thrust", MOTORS, Real, Out(Motors, |o, m| o.motor_thrust[m]), Some(Newton), NONE, "motor {} thrust after saturation"),
    g("motor.requested", MOTORS, Real, Out(Motors, |o, m| o.motor_requested[m]), Some(Newton), NONE, "motor {} thrust the mixer requests, before saturation"),
    g("motor.command", MOTORS, Real, Out(Motors, |o, m| o.motor_command[m]), None, NONE, "motor {} normalized motor command 0–1"),
    g("u.thrust", One, Real, Out(Control, |o, _| o.thrust), Some(Newton), NONE, "collective thrust u1"),
    g("u.moment", XYZ, Real, Out(Control, |o, i| o.moment[i]), Some(NewtonMetre), NONE, "body moment, FRD {}"),
    g("ref.pos", XYZ, Real, Out(Reference, |o, i| o.diagnostics.x_ref[i]), Some(Metre), NONE, "reference-model position p_ref, NED {}"),
    g("ref.vel", XYZ, Real, Out(Reference, |o, i| o.diagnostics.x_ref[3 + i]), Some(MetrePerSecond), NONE, "reference-model velocity v_ref, NED {}"),
    g("user.pos", XYZ, Real, Out(Reference, |o, i| o.diagnostics.user.pos[i]), Some(Metre), NONE, "user trajectory position (mission sample or cmd.pos), NED {}"),
    g("user.vel", XYZ, Real, Out(Reference, |o, i| o.diagnostics.user.vel[i]), Some(MetrePerSecond), NONE, "user trajectory velocity (mission sample or cmd.vel), NED {}"),
    g("user.yaw", One, Real, Out(Reference, |o, _| o.diagnostics.user.yaw), Some(Radian), NONE, "user yaw reference"),
    g("error.norm", One, Real, Out(Errors, |o, _| o.diagnostics.error_norm), None, NONE, "‖x − x_ref‖, x = [p; v]"),
    g("error.user_norm", One, Real, Out(Errors, |o, _| o.diagnostics.user_error_norm), None, NONE, "‖[p; v] − [p_user; v_user]‖, the tracking error"),
    g("funnel.weighted_error", One, Real, Out(Funnel, |o, _| o.diagnostics.weighted_error), None, NONE, "eᵀMe (0 without funnel)"),
    g("funnel.diameter", One, Real, Out(Funnel, |o, _| o.diagnostics.diameter), None, NONE, "funnel diameter η_max − η² (1 without funnel)"),
    g("funnel.eta", One, Real, Out(Funnel, |o, _| o.diagnostics.eta), None, NONE, "η (0 without funnel)"),
    g("funnel.H", One, Real, Out(Funnel, |o, _| o.diagnostics.constraint), None, NONE, "funnel constraint H(t, e) of eq. (9), must stay > 0 (1 without funnel)"),
    g("funnel.xi", One, Real, Out(Funnel, |o, _| o.diagnostics.xi), None, NONE, "ξ of eq. (18) (0 without funnel)"),
    g("funnel.lambda_sat", One, Real, Out(Funnel, |o, _| o.diagnostics.lambda_sat), None, NONE, "λ_sat of eq. (13) (0 without funnel)"),
    g("funnel.case", One, Integer, Fixed(Role::EtaCase), None, NONE, "η-law case: 0 inactive, 1..5 = (16a)..(16e)"),
    g("adapt.norm.Kx", One, Real, Out(AdaptiveGains, |o, _| o.diagnostics.outer_gain_norms.kx), None, NONE, "Frobenius norm of the outer-loop adaptive gain K̂x"),
    g("adapt.norm.Kr", One, Real, Out(AdaptiveGains, |o, _| o.diagnostics.outer_gain_norms.kr), None, NONE, "Frobenius norm of the outer-loop adaptive gain K̂r"),
    g("adapt.norm.Theta", One, Real, Out(AdaptiveGains, |o, _| o.diagnostics.outer_gain_norms.theta), None, NONE, "Frobenius norm of the outer-loop adaptive gain Θ̂"),
    g("controller", One, VarType::Enumeration(&CONTROLLER_KIND_TYPE), Fixed(Role::Controller), None, &[Start::Integer(1)], "control law; when set it overrides the gains file's `controller` field"),
    g("reference", One, VarType::Enumeration(&REFERENCE_SOURCE_TYPE), Fixed(Role::Reference), None, &[Start::Integer(1)], "user trajectory source: the mission file, or the cmd.* inputs"),
    g("gains_file", One, VarType::String, Fixed(Role::File(FileParameter::Gains)), None, &[Start::String("")], "gains JSON file; empty = resources/gains/<controller>.json; relative paths are tried in the working directory, then in resources/"),
    g("mission_file", One, VarType::String, Fixed(Role::File(FileParameter::Mission)), None, &[Start::String("")], "mission JSON file; empty = resources/missions/lemniscate.json; relative paths as for gains_file"),
    g("", Gains, Real, Kind::Gain, None, NONE, "{}; overrides the gains file when set (start = the shipped funnel gains)"),
    // Added after the first release: at the end, so that no earlier value reference moves.
    g("funnel.warn_on_violation", One, VarType::Boolean, Fixed(Role::WarnOnViolation), None, &[Start::Boolean(true)], "true: a funnel violation (H ≤ 0) makes fmi2DoStep return fmi2Warning; false: it is logged as an event (logEvents) and the step returns fmi2OK, for masters that stop at the first warning"),
    g("yaw_reference", One, VarType::Enumeration(&YAW_REFERENCE_TYPE), Fixed(Role::YawReference), None, &[Start::Integer(1)], "yaw reference: smooth (C², default) or tangent_step (the reference simulator's steps); when set it overrides the gains file's `yaw_reference` field"),
    g("latency", One, Real, Fixed(Role::Latency), Some(Second), ZERO, "beyond the paper: the loop's latency, from the instant the measurement inputs were taken to the instant the thrust computed from them starts to act; > 0 predicts the measurement over it (fmu/README.md, \"Latency compensation\"); 0 = the paper's controller").between(0.0, MAX_LATENCY),
];

/// Causality, variability and `initial` follow from the role.
fn attributes(role: Role) -> (Causality, Variability, Option<Initial>) {
    match role {
        Role::Input(_) => (Causality::Input, Variability::Continuous, None),
        Role::Output { .. } => (
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Calculated),
        ),
        Role::EtaCase => (
            Causality::Output,
            Variability::Discrete,
            Some(Initial::Calculated),
        ),
        _ => (Causality::Parameter, Variability::Fixed, Some(Initial::Exact)),
    }
}

/// The names of a group's members, with what `{}` stands for in the description.
fn members(group: &Group) -> Vec<(String, String)> {
    match group.members {
        One => vec![(group.name.to_string(), String::new())],
        Dot(names) => names
            .iter()
            .map(|m| (format!("{}.{m}", group.name), m.to_string()))
            .collect(),
        Indexed(n) => (1..=n)
            .map(|m| (format!("{}[{m}]", group.name), m.to_string()))
            .collect(),
        Gains => GainParameter::VARIANTS
            .iter()
            .map(|p| (p.to_string(), p.get_message().unwrap_or_default().to_string()))
            .collect(),
    }
}

fn build() -> Vec<Var> {
    // The gain parameters start at the shipped funnel gains, so their rows come from the core's data.
    let defaults = crate::airframe::default_gains(ControllerKind::Funnel);
    let mut vars: Vec<Var> = Vec::new();
    let count = |vars: &[Var], f: fn(&Role) -> bool| vars.iter().filter(|v| f(&v.role)).count() as u8;
    for group in GROUPS {
        for (i, (name, member)) in members(group).into_iter().enumerate() {
            let (mut unit, mut start) = (group.unit, group.start.get(i).or(group.start.first()).cloned());
            let role = match group.kind {
                In => Role::Input(count(&vars, |r| matches!(r, Role::Input(_)))),
                Out(stage, _) => Role::Output {
                    flat: count(&vars, |r| matches!(r, Role::Output { .. })),
                    stage,
                },
                Kind::Gain => {
                    let p = GainParameter::VARIANTS[i];
                    let x = p
                        .read(&defaults)
                        .expect("the shipped funnel gains set every overridable scalar");
                    (unit, start) = (p.unit(), Some(Start::Real(x)));
                    Role::Gain(p)
                }
                Fixed(role) => role,
            };
            let (causality, variability, initial) = attributes(role);
            vars.push(Var {
                name,
                // Value references are the row numbers: unique in every base type by construction, and
                // `vr + 1` is the ModelStructure index.
                vr: vars.len() as u32,
                ty: group.ty,
                causality,
                variability,
                initial,
                unit,
                description: group.description.replace("{}", &member),
                start,
                role,
                range: group.range,
            });
        }
    }
    vars
}

/// Whether `flat` holds what the table's output rows read from `out`, in order: debug builds check
/// `flat::flatten` against it every tick, so that the table stays the one source of the output order.
#[doc(hidden)] // public for fmu/tests/table.rs, which checks that it can fail
pub fn reads_outputs(out: &StepOutput, flat: &[f64]) -> bool {
    let mut at = 0;
    for group in GROUPS {
        let (Out(_, read), n) = (group.kind, members_len(group)) else {
            continue;
        };
        let row = flat.get(at..at + n);
        if !row.is_some_and(|row| {
            row.iter()
                .enumerate()
                .all(|(i, x)| x.to_bits() == read(out, i).to_bits())
        }) {
            return false;
        }
        at += n;
    }
    at == flat.len()
}

/// `members(group).len()` without building the names: the check above runs every tick.
fn members_len(group: &Group) -> usize {
    match group.members {
        One => 1,
        Dot(names) => names.len(),
        Indexed(n) => n,
        Gains => GainParameter::VARIANTS.len(),
    }
}

pub(crate) static TABLE: Global<Vec<Var>> = Global::new();

/// The table, built once per load of the library (released at unload, see `unload.rs`).
pub fn variables() -> &'static [Var] {
    TABLE.get_or_init(build)
}
