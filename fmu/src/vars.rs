//! The FMU's variable table: the one source of the get/set dispatch, the modelDescription, the
//! documentation and the GUID.
//!
//! Every variable carries a typed [`Role`] saying which model quantity it is, so the model code never
//! works with bare value-reference numbers.
use std::fmt::Write as _;
use std::sync::OnceLock;

use funnel_mrac::{ControllerKind, Gains, YawReference};

/// The modelIdentifier: the shared library's file name and the model name.
pub const MODEL_IDENTIFIER: &str = "FunnelMRAC";
pub const MODEL_DESCRIPTION: &str =
    "Robust multi-constraint funnel MRAC flight controller for the X8 octocopter (Theorem IV.1)";

/// DefaultExperiment of the paper's mission: 21.5 s at the controller's 200 Hz.
pub const DEFAULT_START_TIME: f64 = 0.0;
pub const DEFAULT_STOP_TIME: f64 = 21.5;
pub const DEFAULT_STEP_SIZE: f64 = 0.005;

/// `<CoSimulation>` capability flags. They are hashed into the GUID, so they live with the table.
pub const CAPABILITIES: &[(&str, bool)] = &[
    ("needsExecutionTool", false),
    ("canHandleVariableCommunicationStepSize", true),
    ("canInterpolateInputs", false),
    ("canRunAsynchronuously", false),
    ("canBeInstantiatedOnlyOncePerProcess", false),
    ("canNotUseMemoryManagementFunctions", true),
    ("canGetAndSetFMUstate", true),
    ("canSerializeFMUstate", true),
    ("providesDirectionalDerivative", false),
];

/// Log categories declared in the modelDescription, with what each one carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    Events,
    StatusWarning,
    StatusError,
    StatusFatal,
    All,
}

impl LogCategory {
    pub const ALL: [LogCategory; 5] = [
        LogCategory::Events,
        LogCategory::StatusWarning,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
        LogCategory::All,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Events => "logEvents",
            Self::StatusWarning => "logStatusWarning",
            Self::StatusError => "logStatusError",
            Self::StatusFatal => "logStatusFatal",
            Self::All => "logAll",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            Self::Events => "state-machine transitions, configuration summary, FMU state save/restore",
            Self::StatusWarning => "warnings, e.g. the funnel constraint H reaching 0",
            Self::StatusError => "errors: illegal calls, bad values, invalid configuration (always logged)",
            Self::StatusFatal => "fatal errors: an internal panic (always logged)",
            Self::All => "every message",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// SI units used by the variables; each is declared in `<UnitDefinitions>` with its base-unit exponents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    Metre,
    MetrePerSecond,
    MetrePerSecondSquared,
    Radian,
    RadianPerSecond,
    Newton,
    NewtonMetre,
    Kilogram,
}

impl Unit {
    pub fn name(self) -> &'static str {
        match self {
            Self::Metre => "m",
            Self::MetrePerSecond => "m/s",
            Self::MetrePerSecondSquared => "m/s2",
            Self::Radian => "rad",
            Self::RadianPerSecond => "rad/s",
            Self::Newton => "N",
            Self::NewtonMetre => "N.m",
            Self::Kilogram => "kg",
        }
    }

    /// (base unit, exponent) pairs of `<BaseUnit>`.
    pub fn base_units(self) -> &'static [(&'static str, i32)] {
        match self {
            Self::Metre => &[("m", 1)],
            Self::MetrePerSecond => &[("m", 1), ("s", -1)],
            Self::MetrePerSecondSquared => &[("m", 1), ("s", -2)],
            Self::Radian => &[("rad", 1)],
            Self::RadianPerSecond => &[("rad", 1), ("s", -1)],
            Self::Newton => &[("kg", 1), ("m", 1), ("s", -2)],
            Self::NewtonMetre => &[("kg", 1), ("m", 2), ("s", -2)],
            Self::Kilogram => &[("kg", 1)],
        }
    }
}

/// An FMI enumeration type (`<TypeDefinitions>`); item values start at 1.
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    pub name: &'static str,
    pub items: &'static [(&'static str, &'static str)],
}

impl EnumType {
    pub fn value_of(&self, item: &str) -> Option<i32> {
        self.items
            .iter()
            .position(|(n, _)| *n == item)
            .map(|i| i as i32 + 1)
    }

    pub fn item(&self, value: i32) -> Option<&'static str> {
        usize::try_from(value - 1)
            .ok()
            .and_then(|i| self.items.get(i))
            .map(|(n, _)| *n)
    }
}

pub static CONTROLLER_KIND_TYPE: EnumType = EnumType {
    name: "ControllerKind",
    items: &[
        ("funnel", "robust MRAC with the funnel constraint (Theorem IV.1)"),
        ("classical", "the same MRAC without the funnel (H = 1)"),
        ("baseline", "the same pipeline with adaptation off"),
    ],
};

pub static REFERENCE_SOURCE_TYPE: EnumType = EnumType {
    name: "ReferenceSource",
    items: &[
        ("mission", "sample the mission trajectory (mission_file)"),
        ("external", "follow the cmd.* inputs"),
    ],
};

pub static YAW_REFERENCE_TYPE: EnumType = EnumType {
    name: "YawReference",
    items: &[
        (
            "smooth",
            "C² in value, rate and acceleration: starts at rest at the measured yaw, absorbs every step of the target",
        ),
        (
            "tangent_step",
            "the reference simulator's rule: tangent heading, held at low speed, cmd.yaw as it is (steps included)",
        ),
    ],
};

pub fn yaw_reference_value(yaw: YawReference) -> i32 {
    match yaw {
        YawReference::Smooth => 1,
        YawReference::TangentStep => 2,
    }
}

pub fn yaw_reference_from_value(value: i32) -> Option<YawReference> {
    match value {
        1 => Some(YawReference::Smooth),
        2 => Some(YawReference::TangentStep),
        _ => None,
    }
}

pub fn controller_kind_value(kind: ControllerKind) -> i32 {
    match kind {
        ControllerKind::Funnel => 1,
        ControllerKind::Classical => 2,
        ControllerKind::Baseline => 3,
    }
}

pub fn controller_kind_from_value(value: i32) -> Option<ControllerKind> {
    match value {
        1 => Some(ControllerKind::Funnel),
        2 => Some(ControllerKind::Classical),
        3 => Some(ControllerKind::Baseline),
        _ => None,
    }
}

/// Where the user trajectory comes from (parameter `reference`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ReferenceSource {
    Mission = 1,
    External = 2,
}

impl ReferenceSource {
    pub fn from_value(value: i32) -> Option<Self> {
        match value {
            1 => Some(Self::Mission),
            2 => Some(Self::External),
            _ => None,
        }
    }
}

/// The FMI base type of a variable (Enumeration is read and written as Integer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Enumeration(&'static EnumType),
    String,
}

impl VarType {
    pub fn base(self) -> BaseType {
        match self {
            Self::Real => BaseType::Real,
            Self::Integer | Self::Enumeration(_) => BaseType::Integer,
            Self::String => BaseType::String,
        }
    }

    pub fn xml_element(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Enumeration(_) => "Enumeration",
            Self::String => "String",
        }
    }
}

/// The value spaces of the fmi2Get/Set functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl BaseType {
    pub fn name(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::Input => "input",
            Self::Output => "output",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

impl Initial {
    pub fn name(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Calculated => "calculated",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    String(&'static str),
}

/// A Cartesian axis of a 3-vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X = 0,
    Y = 1,
    Z = 2,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self as usize]
    }
}

/// A component of the attitude quaternion (w, x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuatComponent {
    W = 0,
    X = 1,
    Y = 2,
    Z = 3,
}

impl QuatComponent {
    pub const ALL: [QuatComponent; 4] = [Self::W, Self::X, Self::Y, Self::Z];

    pub fn name(self) -> &'static str {
        ["w", "x", "y", "z"][self as usize]
    }
}

/// One of the eight motors, in the simulator's numbering (1-based in names, 0-based here).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Motor(pub usize);

/// The Real inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    Pos(Axis),
    Vel(Axis),
    Quat(QuatComponent),
    Omega(Axis),
    CmdPos(Axis),
    CmdVel(Axis),
    CmdAcc(Axis),
    CmdYaw,
}

/// The outputs; each reads one number of the controller's `StepOutput`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    MotorThrust(Motor),
    MotorRequested(Motor),
    MotorCommand(Motor),
    Thrust,
    Moment(Axis),
    RefPos(Axis),
    RefVel(Axis),
    UserPos(Axis),
    UserVel(Axis),
    UserYaw,
    ErrorNorm,
    UserErrorNorm,
    WeightedError,
    Diameter,
    Eta,
    Constraint,
    Xi,
    LambdaSat,
    EtaCase,
    NormKx,
    NormKr,
    NormTheta,
}

/// The Real parameters that override one scalar of the gains file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GainParameter {
    EtaMax,
    Delta1,
    Delta2,
    Delta3,
    Diameter0,
    EMin,
    UMax,
    UMin,
    DuMin,
    Nu,
    VehicleMass,
}

impl GainParameter {
    pub const ALL: [GainParameter; 11] = [
        Self::EtaMax,
        Self::Delta1,
        Self::Delta2,
        Self::Delta3,
        Self::Diameter0,
        Self::EMin,
        Self::UMax,
        Self::UMin,
        Self::DuMin,
        Self::Nu,
        Self::VehicleMass,
    ];

    /// The variable name, which is also the field path the core's `ConfigError` uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::EtaMax => "funnel.eta_max",
            Self::Delta1 => "funnel.delta1",
            Self::Delta2 => "funnel.delta2",
            Self::Delta3 => "funnel.delta3",
            Self::Diameter0 => "funnel.diameter0",
            Self::EMin => "funnel.e_min",
            Self::UMax => "funnel.u_max",
            Self::UMin => "funnel.u_min",
            Self::DuMin => "funnel.du_min",
            Self::Nu => "funnel.nu",
            Self::VehicleMass => "vehicle.mass",
        }
    }

    fn description(self) -> &'static str {
        match self {
            Self::EtaMax => "η_max of the funnel H = η_max − η² − eᵀMe (eq. 9)",
            Self::Delta1 => "δ1: lower bound η² ≥ δ1 (eq. 16c)",
            Self::Delta2 => "δ2: near-boundary threshold H ≤ δ2 (eq. 16a)",
            Self::Delta3 => "δ3: upper bound η² ≤ η_max − δ3 (eq. 16d); must exceed δ2 and e_min",
            Self::Diameter0 => "initial funnel diameter η_max − η(t0)², in [δ3, η_max − δ1]",
            Self::EMin => "e_min: η is frozen while ‖e‖ ≤ e_min (eq. 16e)",
            Self::UMax => "u_max of ξ (eq. 18)",
            Self::UMin => "u_min of ξ (eq. 18)",
            Self::DuMin => "Δu_min of ξ (eq. 18)",
            Self::Nu => "ν of λ_sat (eq. 13); must be < λmin(Q)",
            Self::VehicleMass => "m̂, the vehicle mass the controller assumes",
        }
    }

    fn unit(self) -> Option<Unit> {
        match self {
            Self::UMax | Self::UMin | Self::DuMin => Some(Unit::Newton),
            Self::VehicleMass => Some(Unit::Kilogram),
            _ => None,
        }
    }

    /// The value in `gains` this parameter stands for; `None` when the gains have no funnel section
    /// (or, for e_min, when the file asks for eq. (11)).
    pub fn read(self, gains: &Gains) -> Option<f64> {
        if self == Self::VehicleMass {
            return Some(gains.vehicle.mass);
        }
        let f = gains.funnel.as_ref()?;
        match self {
            Self::EtaMax => Some(f.eta_max),
            Self::Delta1 => Some(f.delta1),
            Self::Delta2 => Some(f.delta2),
            Self::Delta3 => Some(f.delta3),
            Self::Diameter0 => Some(f.diameter0),
            Self::EMin => f.e_min,
            Self::UMax => Some(f.u_max),
            Self::UMin => Some(f.u_min),
            Self::DuMin => Some(f.du_min),
            Self::Nu => Some(f.nu),
            Self::VehicleMass => unreachable!("handled above"),
        }
    }

    /// Writes `value` into `gains`; false when the gains have no funnel section to write to.
    pub fn write(self, gains: &mut Gains, value: f64) -> bool {
        if self == Self::VehicleMass {
            gains.vehicle.mass = value;
            return true;
        }
        let Some(f) = gains.funnel.as_mut() else {
            return false;
        };
        match self {
            Self::EtaMax => f.eta_max = value,
            Self::Delta1 => f.delta1 = value,
            Self::Delta2 => f.delta2 = value,
            Self::Delta3 => f.delta3 = value,
            Self::Diameter0 => f.diameter0 = value,
            Self::EMin => f.e_min = Some(value),
            Self::UMax => f.u_max = value,
            Self::UMin => f.u_min = value,
            Self::DuMin => f.du_min = value,
            Self::Nu => f.nu = value,
            Self::VehicleMass => unreachable!("handled above"),
        }
        true
    }
}

/// The String parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileParameter {
    Gains,
    Mission,
}

/// Which model quantity a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Input(Input),
    Output(Output),
    Gain(GainParameter),
    Controller,
    Reference,
    YawReference,
    File(FileParameter),
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` for inputs, which must not carry the attribute.
    pub initial: Option<Initial>,
    pub unit: Option<Unit>,
    pub description: String,
    /// Required for inputs and parameters, absent for calculated outputs.
    pub start: Option<Start>,
    pub role: Role,
}

impl Var {
    /// 1-based position in `<ModelVariables>`, as ModelStructure refers to it.
    pub fn index(&self) -> usize {
        self.vr as usize + 1
    }
}

struct TableBuilder {
    vars: Vec<Var>,
}

impl TableBuilder {
    fn push(
        &mut self,
        name: String,
        ty: VarType,
        role: Role,
        unit: Option<Unit>,
        start: Option<Start>,
        description: String,
    ) {
        let (causality, variability, initial) = match role {
            Role::Input(_) => (Causality::Input, Variability::Continuous, None),
            Role::Output(_) => {
                let variability = if ty == VarType::Real {
                    Variability::Continuous
                } else {
                    Variability::Discrete
                };
                (Causality::Output, variability, Some(Initial::Calculated))
            }
            Role::Gain(_) | Role::Controller | Role::Reference | Role::YawReference | Role::File(_) => {
                (Causality::Parameter, Variability::Fixed, Some(Initial::Exact))
            }
        };
        // Value references are the row numbers: unique in every base type by construction, and
        // `vr + 1` is the ModelStructure index.
        let vr = self.vars.len() as u32;
        self.vars.push(Var {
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
        });
    }

    fn real_input(
        &mut self,
        name: String,
        input: Input,
        unit: Option<Unit>,
        start: f64,
        description: String,
    ) {
        self.push(
            name,
            VarType::Real,
            Role::Input(input),
            unit,
            Some(Start::Real(start)),
            description,
        );
    }

    fn output(&mut self, name: String, output: Output, unit: Option<Unit>, description: String) {
        let ty = if output == Output::EtaCase {
            VarType::Integer
        } else {
            VarType::Real
        };
        self.push(name, ty, Role::Output(output), unit, None, description);
    }
}

fn build_table() -> Vec<Var> {
    let mut t = TableBuilder { vars: Vec::new() };
    let s = |text: &str| text.to_string();
    use Unit::*;

    for a in Axis::ALL {
        let n = a.name();
        t.real_input(
            format!("pos.{n}"),
            Input::Pos(a),
            Some(Metre),
            0.0,
            format!("measured position of the tracking point, NED {n}"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.real_input(
            format!("vel.{n}"),
            Input::Vel(a),
            Some(MetrePerSecond),
            0.0,
            format!("measured velocity of the tracking point, NED {n}"),
        );
    }
    for c in QuatComponent::ALL {
        let n = c.name();
        let start = if c == QuatComponent::W { 1.0 } else { 0.0 };
        t.real_input(
            format!("quat.{n}"),
            Input::Quat(c),
            None,
            start,
            format!("attitude quaternion body FRD → NED, component {n} (unit norm within 1e-3)"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.real_input(
            format!("omega.{n}"),
            Input::Omega(a),
            Some(RadianPerSecond),
            0.0,
            format!("measured body rate, FRD {n}"),
        );
    }
    for (prefix, unit, what, make) in [
        ("cmd.pos", Metre, "position", Input::CmdPos as fn(Axis) -> Input),
        ("cmd.vel", MetrePerSecond, "velocity", Input::CmdVel),
        ("cmd.acc", MetrePerSecondSquared, "acceleration", Input::CmdAcc),
    ] {
        for a in Axis::ALL {
            let n = a.name();
            t.real_input(
                format!("{prefix}.{n}"),
                make(a),
                Some(unit),
                0.0,
                format!("external reference {what}, NED {n} (used only when reference = external)"),
            );
        }
    }
    t.real_input(
        s("cmd.yaw"),
        Input::CmdYaw,
        Some(Radian),
        0.0,
        s("external reference yaw (used only when reference = external)"),
    );

    for (prefix, unit, what, make) in [
        (
            "motor.thrust",
            Some(Newton),
            "thrust after saturation",
            Output::MotorThrust as fn(Motor) -> Output,
        ),
        (
            "motor.requested",
            Some(Newton),
            "thrust the mixer requests, before saturation",
            Output::MotorRequested,
        ),
        (
            "motor.command",
            None,
            "normalized motor command 0–1",
            Output::MotorCommand,
        ),
    ] {
        for m in 0..8 {
            t.output(
                format!("{prefix}[{}]", m + 1),
                make(Motor(m)),
                unit,
                format!("motor {} {what}", m + 1),
            );
        }
    }
    t.output(
        s("u.thrust"),
        Output::Thrust,
        Some(Newton),
        s("collective thrust u1"),
    );
    for a in Axis::ALL {
        let n = a.name();
        t.output(
            format!("u.moment.{n}"),
            Output::Moment(a),
            Some(NewtonMetre),
            format!("body moment, FRD {n}"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.output(
            format!("ref.pos.{n}"),
            Output::RefPos(a),
            Some(Metre),
            format!("reference-model position p_ref, NED {n}"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.output(
            format!("ref.vel.{n}"),
            Output::RefVel(a),
            Some(MetrePerSecond),
            format!("reference-model velocity v_ref, NED {n}"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.output(
            format!("user.pos.{n}"),
            Output::UserPos(a),
            Some(Metre),
            format!("user trajectory position (mission sample or cmd.pos), NED {n}"),
        );
    }
    for a in Axis::ALL {
        let n = a.name();
        t.output(
            format!("user.vel.{n}"),
            Output::UserVel(a),
            Some(MetrePerSecond),
            format!("user trajectory velocity (mission sample or cmd.vel), NED {n}"),
        );
    }
    t.output(
        s("user.yaw"),
        Output::UserYaw,
        Some(Radian),
        s("user yaw reference"),
    );
    t.output(
        s("error.norm"),
        Output::ErrorNorm,
        None,
        s("‖x − x_ref‖, x = [p; v]"),
    );
    t.output(
        s("error.user_norm"),
        Output::UserErrorNorm,
        None,
        s("‖[p; v] − [p_user; v_user]‖, the tracking error"),
    );
    t.output(
        s("funnel.weighted_error"),
        Output::WeightedError,
        None,
        s("eᵀMe (0 without funnel)"),
    );
    t.output(
        s("funnel.diameter"),
        Output::Diameter,
        None,
        s("funnel diameter η_max − η² (1 without funnel)"),
    );
    t.output(s("funnel.eta"), Output::Eta, None, s("η (0 without funnel)"));
    t.output(
        s("funnel.H"),
        Output::Constraint,
        None,
        s("funnel constraint H(t, e) of eq. (9), must stay > 0 (1 without funnel)"),
    );
    t.output(
        s("funnel.xi"),
        Output::Xi,
        None,
        s("ξ of eq. (18) (0 without funnel)"),
    );
    t.output(
        s("funnel.lambda_sat"),
        Output::LambdaSat,
        None,
        s("λ_sat of eq. (13) (0 without funnel)"),
    );
    t.output(
        s("funnel.case"),
        Output::EtaCase,
        None,
        s("η-law case: 0 inactive, 1..5 = (16a)..(16e)"),
    );
    t.output(
        s("adapt.norm.Kx"),
        Output::NormKx,
        None,
        s("Frobenius norm of the outer-loop adaptive gain K̂x"),
    );
    t.output(
        s("adapt.norm.Kr"),
        Output::NormKr,
        None,
        s("Frobenius norm of the outer-loop adaptive gain K̂r"),
    );
    t.output(
        s("adapt.norm.Theta"),
        Output::NormTheta,
        None,
        s("Frobenius norm of the outer-loop adaptive gain Θ̂"),
    );

    t.push(
        s("controller"),
        VarType::Enumeration(&CONTROLLER_KIND_TYPE),
        Role::Controller,
        None,
        Some(Start::Integer(controller_kind_value(ControllerKind::Funnel))),
        s("control law; when set it overrides the gains file's `controller` field"),
    );
    t.push(
        s("reference"),
        VarType::Enumeration(&REFERENCE_SOURCE_TYPE),
        Role::Reference,
        None,
        Some(Start::Integer(ReferenceSource::Mission as i32)),
        s("user trajectory source: the mission file, or the cmd.* inputs"),
    );
    t.push(
        s("gains_file"),
        VarType::String,
        Role::File(FileParameter::Gains),
        None,
        Some(Start::String("")),
        s("gains JSON file; empty = resources/gains/<controller>.json; relative paths are tried in the working directory, then in resources/"),
    );
    t.push(
        s("mission_file"),
        VarType::String,
        Role::File(FileParameter::Mission),
        None,
        Some(Start::String("")),
        s("mission JSON file; empty = resources/missions/lemniscate.json; relative paths as for gains_file"),
    );
    let defaults = Gains::reference(ControllerKind::Funnel);
    for p in GainParameter::ALL {
        let start = p
            .read(&defaults)
            .expect("the shipped funnel gains set every overridable scalar");
        t.push(
            s(p.name()),
            VarType::Real,
            Role::Gain(p),
            p.unit(),
            Some(Start::Real(start)),
            format!(
                "{}; overrides the gains file when set (start = the shipped funnel gains)",
                p.description()
            ),
        );
    }
    // Last, so that the value references of the rows before it stay as they were.
    t.push(
        s("yaw_reference"),
        VarType::Enumeration(&YAW_REFERENCE_TYPE),
        Role::YawReference,
        None,
        Some(Start::Integer(yaw_reference_value(YawReference::Smooth))),
        s("yaw reference: smooth (C², default) or tangent_step (the reference simulator's steps); when set it overrides the gains file's `yaw_reference` field"),
    );
    t.vars
}

/// The table, built once per process.
pub fn variables() -> &'static [Var] {
    static TABLE: OnceLock<Vec<Var>> = OnceLock::new();
    TABLE.get_or_init(build_table)
}

/// The variable with value reference `vr`.
pub fn by_vr(vr: u32) -> Option<&'static Var> {
    variables().get(vr as usize)
}

pub fn by_name(name: &str) -> Option<&'static Var> {
    variables().iter().find(|v| v.name == name)
}

pub fn by_role(role: Role) -> &'static Var {
    variables()
        .iter()
        .find(|v| v.role == role)
        .expect("every role has a row in the table")
}

/// The units used by any variable, in declaration order.
pub fn units_in_use() -> Vec<Unit> {
    let mut units: Vec<Unit> = variables().iter().filter_map(|v| v.unit).collect();
    units.sort();
    units.dedup();
    units
}

/// FNV-1a, 128 bit: a stable hash that needs no dependency; it only has to change with the interface.
struct Fnv128(u128);

impl Fnv128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u128::from(*b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") hash differently.
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(Self::PRIME);
    }
}

fn compute_guid() -> String {
    let mut h = Fnv128(Fnv128::OFFSET);
    h.write(MODEL_IDENTIFIER.as_bytes());
    h.write(env!("CARGO_PKG_VERSION").as_bytes());
    for (flag, on) in CAPABILITIES {
        h.write(flag.as_bytes());
        h.write(&[u8::from(*on)]);
    }
    for ty in [&CONTROLLER_KIND_TYPE, &REFERENCE_SOURCE_TYPE] {
        h.write(ty.name.as_bytes());
        for (item, _) in ty.items {
            h.write(item.as_bytes());
        }
    }
    for v in variables() {
        let mut row = String::new();
        let _ = write!(
            row,
            "{}|{}|{}|{}|{}|{}|{}|{:?}",
            v.name,
            v.vr,
            v.ty.xml_element(),
            v.causality.name(),
            v.variability.name(),
            v.initial.map_or("", Initial::name),
            v.unit.map_or("", Unit::name),
            v.start,
        );
        h.write(row.as_bytes());
    }
    let x = h.0;
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        (x >> 96) as u32,
        (x >> 80) as u16,
        (x >> 64) as u16,
        (x >> 48) as u16,
        (x & 0xffff_ffff_ffff) as u64
    )
}

/// The GUID written into the modelDescription and checked by fmi2Instantiate.
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(compute_guid)
}
