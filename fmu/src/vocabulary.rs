//! The vocabulary of the variable table: roles, units, FMI attributes, enumeration types. Names come from
//! strum derives so that each is written once. The table itself is `table.rs`; the lookups and the GUID
//! over it are `vars.rs`.
use strum::{Display, EnumMessage, EnumProperty, EnumString, IntoStaticStr, VariantArray};

/// The modelIdentifier: the shared library's file name and the model name.
pub const MODEL_IDENTIFIER: &str = "FunnelMRAC";
/// The FMU's version (the modelDescription's `version`; part of the GUID).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Display, IntoStaticStr, EnumString, EnumMessage, VariantArray)]
#[rustfmt::skip]
pub enum LogCategory {
    #[strum(serialize = "logEvents", message = "state-machine transitions, configuration summary, FMU state save/restore")] Events,
    #[strum(serialize = "logStatusWarning", message = "warnings, e.g. the funnel constraint H reaching 0 (a call returning fmi2Warning always logs why), or a communication step longer than the 10 ms the loop tolerates (once per run)")] StatusWarning,
    #[strum(serialize = "logStatusError", message = "errors: illegal calls, bad values, invalid configuration (always logged)")] StatusError,
    #[strum(serialize = "logStatusFatal", message = "fatal errors: an internal panic (always logged)")] StatusFatal,
    #[strum(serialize = "logAll", message = "every message")] All,
}

/// SI units used by the variables, declared in `<UnitDefinitions>` (their base-unit exponents are the renderer's,
/// fmu/tools/src/model_description.rs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Display, IntoStaticStr, EnumString)]
#[rustfmt::skip]
pub enum Unit {
    #[strum(serialize = "m")] Metre,
    #[strum(serialize = "m/s")] MetrePerSecond,
    #[strum(serialize = "m/s2")] MetrePerSecondSquared,
    #[strum(serialize = "rad")] Radian,
    #[strum(serialize = "rad/s")] RadianPerSecond,
    #[strum(serialize = "N")] Newton,
    #[strum(serialize = "N.m")] NewtonMetre,
    #[strum(serialize = "kg")] Kilogram,
    #[strum(serialize = "s")] Second,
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

    /// The item of a core enum (whose serde name is the item name) as its value.
    pub fn value<T: serde::Serialize>(&self, x: T) -> i32 {
        let name = serde_json::to_value(x).ok();
        let item = name
            .as_ref()
            .and_then(|n| n.as_str())
            .and_then(|n| self.value_of(n));
        item.unwrap_or_else(|| panic!("every {} is an item", self.name))
    }

    /// The core enum an item value stands for; `None` for a value that is no item.
    pub fn decode<T: serde::de::DeserializeOwned>(&self, value: i32) -> Option<T> {
        serde_json::from_value(self.item(value)?.into()).ok()
    }

    /// "1 = funnel, 2 = classical, …", for messages and documentation.
    pub fn listing(&self) -> String {
        let items: Vec<_> = (1..)
            .zip(self.items)
            .map(|(i, (n, _))| format!("{i} = {n}"))
            .collect();
        items.join(", ")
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

#[rustfmt::skip]
pub static YAW_REFERENCE_TYPE: EnumType = EnumType {
    name: "YawReference",
    items: &[
        ("smooth", "C² in value, rate and acceleration: starts at rest at the measured yaw, absorbs every step of the target"),
        ("tangent_step", "the reference simulator's rule: tangent heading, held at low speed, cmd.yaw as it is (steps included)"),
    ],
};

/// Every enumeration of the interface, in `<TypeDefinitions>` order.
pub static ENUM_TYPES: [&EnumType; 3] = [&CONTROLLER_KIND_TYPE, &REFERENCE_SOURCE_TYPE, &YAW_REFERENCE_TYPE];

/// Where the user trajectory comes from (parameter `reference`); the names are the enumeration items.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Display)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase")]
pub enum ReferenceSource {
    Mission,
    External,
}

/// The FMI base type of a variable (Enumeration is read and written as Integer); displays as its XML
/// element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Display)]
pub enum VarType {
    Real,
    Integer,
    #[strum(to_string = "Enumeration")]
    Enumeration(&'static EnumType),
    Boolean,
    String,
}

impl VarType {
    /// The value space of the fmi2Get/Set functions: an Enumeration is read and written as an Integer.
    pub fn base(self) -> VarType {
        match self {
            Self::Enumeration(_) => Self::Integer,
            other => other,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Display)]
#[strum(serialize_all = "lowercase")]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Display)]
#[strum(serialize_all = "lowercase")]
pub enum Variability {
    Fixed,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Display)]
#[strum(serialize_all = "lowercase")]
pub enum Initial {
    Exact,
    Calculated,
}

/// A start value.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// The Real parameters that override one scalar of the gains file. The name is the variable name and
/// also the field path of the core's `ConfigError`, so a validation failure parses back into one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Display, EnumString, EnumMessage, EnumProperty, VariantArray)]
#[rustfmt::skip]
pub enum GainParameter {
    #[strum(serialize = "funnel.eta_max", message = "η_max of the funnel H = η_max − η² − eᵀMe (eq. 9)")] EtaMax,
    #[strum(serialize = "funnel.delta1", message = "δ1: lower bound η² ≥ δ1 (eq. 16c)")] Delta1,
    #[strum(serialize = "funnel.delta2", message = "δ2: near-boundary threshold H ≤ δ2 (eq. 16a)")] Delta2,
    #[strum(serialize = "funnel.delta3", message = "δ3: upper bound η² ≤ η_max − δ3 (eq. 16d); must exceed δ2 and e_min")] Delta3,
    #[strum(serialize = "funnel.diameter0", message = "initial funnel diameter η_max − η(t0)², in [δ3, η_max − δ1]")] Diameter0,
    #[strum(serialize = "funnel.e_min", message = "e_min: η is frozen while ‖e‖ ≤ e_min (eq. 16e)")] EMin,
    #[strum(serialize = "funnel.u_max", message = "u_max of ξ (eq. 18)", props(unit = "N"))] UMax,
    #[strum(serialize = "funnel.u_min", message = "u_min of ξ (eq. 18)", props(unit = "N"))] UMin,
    #[strum(serialize = "funnel.du_min", message = "Δu_min of ξ (eq. 18)", props(unit = "N"))] DuMin,
    #[strum(serialize = "funnel.nu", message = "ν of λ_sat (eq. 13); must be < λmin(Q)")] Nu,
    #[strum(serialize = "vehicle.mass", message = "m̂, the vehicle mass the controller assumes", props(unit = "kg"))] VehicleMass,
}

impl GainParameter {
    pub fn unit(self) -> Option<Unit> {
        self.get_str("unit")
            .map(|u| u.parse().expect("a gain's unit is a declared Unit"))
    }
}

/// The stages of a tick in the order it computes them, so that a non-finite output is reported by its cause
/// (the earliest stage) rather than by what it spread to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    Reference,
    Errors,
    Funnel,
    AdaptiveGains,
    Control,
    Motors,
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
    /// Index into `InputValues`: the inputs' order in the table.
    Input(u8),
    /// A Real output: its index into `FlatOutputs` and the stage of the tick that computes it.
    Output {
        flat: u8,
        stage: Stage,
    },
    /// The Integer output `funnel.case`.
    EtaCase,
    Gain(GainParameter),
    Controller,
    Reference,
    YawReference,
    File(FileParameter),
    /// Whether a funnel violation makes fmi2DoStep return fmi2Warning (else it is a logged event).
    WarnOnViolation,
    /// The loop's latency the controller compensates (beyond the paper), s.
    Latency,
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
    /// Declared `min`/`max` (Real inputs and the `latency` parameter).
    pub range: Option<(f64, f64)>,
}
