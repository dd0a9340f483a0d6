//! The values an instance stores: the Real inputs and the parameters, with their start values from the
//! table and the mapping of gain parameters onto the core's `Gains`.
use funnel_mrac::controller::Measurement;
use funnel_mrac::{ControllerKind, ExternalReference, Gains, YawReference};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use strum::VariantArray;

use crate::vars::{
    self, EnumType, FileParameter, GainParameter, ReferenceSource, Role, Start, CONTROLLER_KIND_TYPE,
    REFERENCE_SOURCE_TYPE, YAW_REFERENCE_TYPE,
};

/// Number of Real inputs.
pub const N_INPUTS: usize = 23;

/// Where each input group starts in [`InputValues`]: the table's order of the inputs (pos, vel, quat,
/// omega, cmd.pos, cmd.vel, cmd.acc, cmd.yaw), checked by fmu/tests/table.rs.
const POS: usize = 0;
const VEL: usize = 3;
const QUAT: usize = 6;
const OMEGA: usize = 10;
const CMD_POS: usize = 13;
const CMD_VEL: usize = 16;
const CMD_ACC: usize = 19;
const CMD_YAW: usize = 22;

/// The Real inputs, indexed by their [`Role::Input`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputValues(pub [f64; N_INPUTS]);

impl Default for InputValues {
    /// The start values of the table.
    fn default() -> Self {
        let mut values = [0.0; N_INPUTS];
        for v in vars::variables() {
            if let (Role::Input(i), Some(Start::Real(x))) = (v.role, &v.start) {
                values[i as usize] = *x;
            }
        }
        Self(values)
    }
}

impl InputValues {
    fn vector(&self, at: usize) -> Vector3<f64> {
        Vector3::new(self.0[at], self.0[at + 1], self.0[at + 2])
    }

    pub fn measurement(&self) -> Measurement {
        Measurement {
            position: self.vector(POS),
            velocity: self.vector(VEL),
            quaternion: [self.0[QUAT], self.0[QUAT + 1], self.0[QUAT + 2], self.0[QUAT + 3]],
            omega: self.vector(OMEGA),
        }
    }

    pub fn external_reference(&self) -> ExternalReference {
        ExternalReference {
            position: self.vector(CMD_POS),
            velocity: self.vector(CMD_VEL),
            acceleration: self.vector(CMD_ACC),
            yaw: self.0[CMD_YAW],
        }
    }
}

/// One parameter's value and whether the master set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Overridable<T> {
    pub value: T,
    pub set_by_master: bool,
}

impl<T> Overridable<T> {
    pub fn set(value: T) -> Self {
        Self {
            value,
            set_by_master: true,
        }
    }

    fn start(value: T) -> Self {
        Self {
            value,
            set_by_master: false,
        }
    }
}

/// The parameters; the enumerations as the core's types, converted to their FMI items only at get/set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub controller: Overridable<ControllerKind>,
    pub reference: ReferenceSource,
    pub yaw_reference: Overridable<YawReference>,
    pub gains_file: String,
    pub mission_file: String,
    pub warn_on_violation: bool,
    /// s; 0 = no latency compensation.
    pub latency: f64,
    /// Indexed by `GainParameter as usize`.
    pub gains: [Overridable<f64>; GainParameter::VARIANTS.len()],
}

impl Default for Parameters {
    /// The start values of the table.
    fn default() -> Self {
        let start = |role| vars::by_role(role).start.clone();
        fn item<T: serde::de::DeserializeOwned>(ty: &EnumType, start: Option<Start>) -> T {
            let value = match start {
                Some(Start::Integer(x)) => x,
                _ => unreachable!("enumeration parameters have an Integer start"),
            };
            ty.decode(value)
                .expect("an enumeration's start is one of its items")
        }
        let string = |role| match start(role) {
            Some(Start::String(s)) => s.to_string(),
            _ => unreachable!("file parameters have a String start"),
        };
        Self {
            controller: Overridable::start(item(&CONTROLLER_KIND_TYPE, start(Role::Controller))),
            reference: item(&REFERENCE_SOURCE_TYPE, start(Role::Reference)),
            yaw_reference: Overridable::start(item(&YAW_REFERENCE_TYPE, start(Role::YawReference))),
            gains_file: string(Role::File(FileParameter::Gains)),
            mission_file: string(Role::File(FileParameter::Mission)),
            warn_on_violation: matches!(start(Role::WarnOnViolation), Some(Start::Boolean(true))),
            latency: match start(Role::Latency) {
                Some(Start::Real(x)) => x,
                _ => unreachable!("latency has a Real start"),
            },
            gains: std::array::from_fn(|i| GainParameter::VARIANTS[i]).map(|g| match start(Role::Gain(g)) {
                Some(Start::Real(x)) => Overridable::start(x),
                _ => unreachable!("gain parameters have a Real start"),
            }),
        }
    }
}

/// `read` and `write` of the funnel section's plain scalars, each field named once.
macro_rules! funnel_scalars {
    ($($p:ident => $field:ident),* $(,)?) => {
        impl GainParameter {
            /// The value in `gains` this parameter stands for; `None` when the gains have no funnel section
            /// (or, for e_min, when the file asks for eq. (11)).
            pub fn read(self, gains: &Gains) -> Option<f64> {
                let f = match self {
                    Self::VehicleMass => return Some(gains.vehicle.mass),
                    _ => gains.funnel.as_ref()?,
                };
                match self {
                    $(Self::$p => Some(f.$field),)*
                    Self::EMin => f.e_min,
                    Self::VehicleMass => unreachable!("read above"),
                }
            }

            /// Writes `value` into `gains`; false when the gains have no funnel section to write to.
            pub fn write(self, gains: &mut Gains, value: f64) -> bool {
                let f = match (self, gains.funnel.as_mut()) {
                    (Self::VehicleMass, _) => {
                        gains.vehicle.mass = value;
                        return true;
                    }
                    (_, None) => return false,
                    (_, Some(f)) => f,
                };
                match self {
                    $(Self::$p => f.$field = value,)*
                    Self::EMin => f.e_min = Some(value),
                    Self::VehicleMass => unreachable!("written above"),
                }
                true
            }
        }
    };
}

funnel_scalars!(EtaMax => eta_max, Delta1 => delta1, Delta2 => delta2, Delta3 => delta3, Diameter0 => diameter0,
    UMax => u_max, UMin => u_min, DuMin => du_min, Nu => nu);
