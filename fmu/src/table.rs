//! The variable table as data: one row per group of variables, expanded in order into [`Var`]s whose
//! value references are their row numbers.

use funnel_mrac::{ControllerKind, Gains};

use crate::unload::Global;
use strum::{EnumMessage, VariantArray};

use crate::vars::Unit::*;
use crate::vars::{
    Axis, Causality, FileParameter, GainParameter, Initial, Input, Motor, Output, QuatComponent, Role, Start,
    Unit, Var, VarType, Variability, CONTROLLER_KIND_TYPE, REFERENCE_SOURCE_TYPE, YAW_REFERENCE_TYPE,
};

/// How one group expands.
#[derive(Clone, Copy)]
enum Expand {
    /// One variable named as the group.
    One,
    /// `name.x`, `name.y`, `name.z`.
    Axes,
    /// `name.w` … `name.z`.
    Quat,
    /// `name[1]` … `name[8]`.
    Motors,
}

/// One group of the table. `{}` in the description stands for the axis, component or motor number;
/// `start` is empty (outputs), one value for every member, or one per member.
struct Group {
    name: &'static str,
    expand: Expand,
    ty: VarType,
    role: fn(usize) -> Role,
    unit: Option<Unit>,
    start: &'static [Start],
    description: &'static str,
    /// `(min, max)` of a Real input: values far outside any flight are refused naming the variable.
    range: Option<(f64, f64)>,
}

const fn g(
    name: &'static str,
    expand: Expand,
    ty: VarType,
    role: fn(usize) -> Role,
    unit: Option<Unit>,
    start: &'static [Start],
    description: &'static str,
) -> Group {
    Group {
        name,
        expand,
        ty,
        role,
        unit,
        start,
        description,
        range: None,
    }
}

impl Group {
    const fn within(self, bound: f64) -> Group {
        Group {
            range: Some((-bound, bound)),
            ..self
        }
    }
}

use Expand::*;
use VarType::{Integer, Real};
const ZERO: &[Start] = &[Start::Real(0.0)];
const UNIT_QUATERNION: &[Start] = &[
    Start::Real(1.0),
    Start::Real(0.0),
    Start::Real(0.0),
    Start::Real(0.0),
];
const NONE: &[Start] = &[];
fn axis(i: usize) -> Axis {
    Axis::VARIANTS[i]
}
fn input(i: Input) -> Role {
    Role::Input(i)
}
fn output(o: Output) -> Role {
    Role::Output(o)
}

#[rustfmt::skip]
static GROUPS: &[Group] = &[
    g("pos", Axes, Real, |i| input(Input::Pos(axis(i))), Some(Metre), ZERO, "measured position of the tracking point, NED {}").within(1e5),
    g("vel", Axes, Real, |i| input(Input::Vel(axis(i))), Some(MetrePerSecond), ZERO, "measured velocity of the tracking point, NED {}").within(1e3),
    g("quat", Quat, Real, |i| input(Input::Quat(QuatComponent::VARIANTS[i])), None, UNIT_QUATERNION, "attitude quaternion body FRD → NED, component {} (unit norm within 1e-3)"),
    g("omega", Axes, Real, |i| input(Input::Omega(axis(i))), Some(RadianPerSecond), ZERO, "measured body rate, FRD {}").within(1e3),
    g("cmd.pos", Axes, Real, |i| input(Input::CmdPos(axis(i))), Some(Metre), ZERO, "external reference position, NED {} (used only when reference = external)").within(1e5),
    g("cmd.vel", Axes, Real, |i| input(Input::CmdVel(axis(i))), Some(MetrePerSecond), ZERO, "external reference velocity, NED {} (used only when reference = external)").within(1e3),
    g("cmd.acc", Axes, Real, |i| input(Input::CmdAcc(axis(i))), Some(MetrePerSecondSquared), ZERO, "external reference acceleration, NED {} (used only when reference = external)").within(1e4),
    g("cmd.yaw", One, Real, |_| input(Input::CmdYaw), Some(Radian), ZERO, "external reference yaw (used only when reference = external)").within(1e6),
    g("motor.thrust", Motors, Real, |m| output(Output::MotorThrust(Motor(m))), Some(Newton), NONE, "motor {} thrust after saturation"),
    g("motor.requested", Motors, Real, |m| output(Output::MotorRequested(Motor(m))), Some(Newton), NONE, "motor {} thrust the mixer requests, before saturation"),
    g("motor.command", Motors, Real, |m| output(Output::MotorCommand(Motor(m))), None, NONE, "motor {} normalized motor command 0–1"),
    g("u.thrust", One, Real, |_| output(Output::Thrust), Some(Newton), NONE, "collective thrust u1"),
    g("u.moment", Axes, Real, |i| output(Output::Moment(axis(i))), Some(NewtonMetre), NONE, "body moment, FRD {}"),
    g("ref.pos", Axes, Real, |i| output(Output::RefPos(axis(i))), Some(Metre), NONE, "reference-model position p_ref, NED {}"),
    g("ref.vel", Axes, Real, |i| output(Output::RefVel(axis(i))), Some(MetrePerSecond), NONE, "reference-model velocity v_ref, NED {}"),
    g("user.pos", Axes, Real, |i| output(Output::UserPos(axis(i))), Some(Metre), NONE, "user trajectory position (mission sample or cmd.pos), NED {}"),
    g("user.vel", Axes, Real, |i| output(Output::UserVel(axis(i))), Some(MetrePerSecond), NONE, "user trajectory velocity (mission sample or cmd.vel), NED {}"),
    g("user.yaw", One, Real, |_| output(Output::UserYaw), Some(Radian), NONE, "user yaw reference"),
    g("error.norm", One, Real, |_| output(Output::ErrorNorm), None, NONE, "‖x − x_ref‖, x = [p; v]"),
    g("error.user_norm", One, Real, |_| output(Output::UserErrorNorm), None, NONE, "‖[p; v] − [p_user; v_user]‖, the tracking error"),
    g("funnel.weighted_error", One, Real, |_| output(Output::WeightedError), None, NONE, "eᵀMe (0 without funnel)"),
    g("funnel.diameter", One, Real, |_| output(Output::Diameter), None, NONE, "funnel diameter η_max − η² (1 without funnel)"),
    g("funnel.eta", One, Real, |_| output(Output::Eta), None, NONE, "η (0 without funnel)"),
    g("funnel.H", One, Real, |_| output(Output::Constraint), None, NONE, "funnel constraint H(t, e) of eq. (9), must stay > 0 (1 without funnel)"),
    g("funnel.xi", One, Real, |_| output(Output::Xi), None, NONE, "ξ of eq. (18) (0 without funnel)"),
    g("funnel.lambda_sat", One, Real, |_| output(Output::LambdaSat), None, NONE, "λ_sat of eq. (13) (0 without funnel)"),
    g("funnel.case", One, Integer, |_| output(Output::EtaCase), None, NONE, "η-law case: 0 inactive, 1..5 = (16a)..(16e)"),
    g("adapt.norm.Kx", One, Real, |_| output(Output::NormKx), None, NONE, "Frobenius norm of the outer-loop adaptive gain K̂x"),
    g("adapt.norm.Kr", One, Real, |_| output(Output::NormKr), None, NONE, "Frobenius norm of the outer-loop adaptive gain K̂r"),
    g("adapt.norm.Theta", One, Real, |_| output(Output::NormTheta), None, NONE, "Frobenius norm of the outer-loop adaptive gain Θ̂"),
    g("controller", One, VarType::Enumeration(&CONTROLLER_KIND_TYPE), |_| Role::Controller, None, &[Start::Integer(1)], "control law; when set it overrides the gains file's `controller` field"),
    g("reference", One, VarType::Enumeration(&REFERENCE_SOURCE_TYPE), |_| Role::Reference, None, &[Start::Integer(1)], "user trajectory source: the mission file, or the cmd.* inputs"),
    g("gains_file", One, VarType::String, |_| Role::File(FileParameter::Gains), None, &[Start::String("")], "gains JSON file; empty = resources/gains/<controller>.json; relative paths are tried in the working directory, then in resources/"),
    g("mission_file", One, VarType::String, |_| Role::File(FileParameter::Mission), None, &[Start::String("")], "mission JSON file; empty = resources/missions/lemniscate.json; relative paths as for gains_file"),
];

#[rustfmt::skip]
static LATER_GROUPS: &[Group] = &[
    g("funnel.warn_on_violation", One, VarType::Boolean, |_| Role::WarnOnViolation, None, &[Start::Boolean(true)], "true: a funnel violation (H ≤ 0) makes fmi2DoStep return fmi2Warning; false: it is logged as an event (logEvents) and the step returns fmi2OK, for masters that stop at the first warning"),
    g("yaw_reference", One, VarType::Enumeration(&YAW_REFERENCE_TYPE), |_| Role::YawReference, None, &[Start::Integer(1)], "yaw reference: smooth (C², default) or tangent_step (the reference simulator's steps); when set it overrides the gains file's `yaw_reference` field"),
];

impl GainParameter {
    fn unit(self) -> Option<Unit> {
        match self {
            Self::UMax | Self::UMin | Self::DuMin => Some(Newton),
            Self::VehicleMass => Some(Kilogram),
            _ => None,
        }
    }
}

/// Causality, variability and `initial` follow from the role.
fn attributes(role: Role, ty: VarType) -> (Causality, Variability, Option<Initial>) {
    match role {
        Role::Input(_) => (Causality::Input, Variability::Continuous, None),
        Role::Output(_) if ty == Real => (
            Causality::Output,
            Variability::Continuous,
            Some(Initial::Calculated),
        ),
        Role::Output(_) => (
            Causality::Output,
            Variability::Discrete,
            Some(Initial::Calculated),
        ),
        _ => (Causality::Parameter, Variability::Fixed, Some(Initial::Exact)),
    }
}

fn push(
    vars: &mut Vec<Var>,
    name: String,
    ty: VarType,
    role: Role,
    unit: Option<Unit>,
    start: Option<Start>,
    description: String,
) {
    let (causality, variability, initial) = attributes(role, ty);
    // Value references are the row numbers: unique in every base type by construction, and `vr + 1` is
    // the ModelStructure index.
    let vr = vars.len() as u32;
    vars.push(Var {
        name,
        vr,
        ty,
        causality,
        variability,
        initial,
        unit,
        description,
        start,
        role,
        range: None,
    });
}

fn expand(vars: &mut Vec<Var>, groups: &[Group]) {
    for group in groups {
        let members: Vec<(String, String)> = match group.expand {
            One => vec![(group.name.to_string(), String::new())],
            Axes => Axis::VARIANTS
                .iter()
                .map(|a| (format!("{}.{a}", group.name), a.to_string()))
                .collect(),
            Quat => QuatComponent::VARIANTS
                .iter()
                .map(|c| (format!("{}.{c}", group.name), c.to_string()))
                .collect(),
            Motors => (1..=8)
                .map(|m| (format!("{}[{m}]", group.name), m.to_string()))
                .collect(),
        };
        for (i, (name, member)) in members.into_iter().enumerate() {
            let start = group.start.get(i).or(group.start.first()).cloned();
            let description = group.description.replace("{}", &member);
            push(
                vars,
                name,
                group.ty,
                (group.role)(i),
                group.unit,
                start,
                description,
            );
            vars.last_mut().expect("pushed").range = group.range;
        }
    }
}

fn build() -> Vec<Var> {
    let mut vars = Vec::new();
    expand(&mut vars, GROUPS);
    // The gain parameters start at the shipped funnel gains, so their rows come from the core's data.
    let defaults = Gains::reference(ControllerKind::Funnel);
    for p in GainParameter::VARIANTS.iter().copied() {
        let start = p
            .read(&defaults)
            .expect("the shipped funnel gains set every overridable scalar");
        let what = p.get_message().unwrap_or_default();
        let description =
            format!("{what}; overrides the gains file when set (start = the shipped funnel gains)");
        push(
            &mut vars,
            p.to_string(),
            Real,
            Role::Gain(p),
            p.unit(),
            Some(Start::Real(start)),
            description,
        );
    }
    // Added after the first release: at the end, so that no earlier value reference moves.
    expand(&mut vars, LATER_GROUPS);
    vars
}

pub(crate) static TABLE: Global<Vec<Var>> = Global::new();

/// The table, built once per load of the library (released at unload, see [`crate::unload`]).
pub fn variables() -> &'static [Var] {
    TABLE.get_or_init(build)
}
