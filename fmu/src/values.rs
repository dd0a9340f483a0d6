//! The values an instance stores: the Real inputs and the parameters, with their start values from the
//! table and the mapping of gain parameters onto the core's `Gains`.
use funnel_mrac::controller::Measurement;
use funnel_mrac::{ControllerKind, ExternalReference, Gains};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use strum::VariantArray;

use crate::vars::{
    self, controller_kind_from_value, Axis, FileParameter, GainParameter, Input, QuatComponent,
    ReferenceSource, Role, Start,
};

/// Number of Real inputs.
pub const N_INPUTS: usize = 23;

impl Input {
    /// Position in [`InputValues`].
    pub fn slot(self) -> usize {
        match self {
            Input::Pos(a) => a as usize,
            Input::Vel(a) => 3 + a as usize,
            Input::Quat(c) => 6 + c as usize,
            Input::Omega(a) => 10 + a as usize,
            Input::CmdPos(a) => 13 + a as usize,
            Input::CmdVel(a) => 16 + a as usize,
            Input::CmdAcc(a) => 19 + a as usize,
            Input::CmdYaw => 22,
        }
    }
}

/// The Real inputs, stored by [`Input::slot`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputValues(pub [f64; N_INPUTS]);

impl Default for InputValues {
    /// The start values of the table.
    fn default() -> Self {
        let mut values = [0.0; N_INPUTS];
        for v in vars::variables() {
            if let (Role::Input(input), Some(Start::Real(x))) = (v.role, &v.start) {
                values[input.slot()] = *x;
            }
        }
        Self(values)
    }
}

impl InputValues {
    pub fn get(&self, input: Input) -> f64 {
        self.0[input.slot()]
    }

    fn vector(&self, f: fn(Axis) -> Input) -> Vector3<f64> {
        Vector3::new(self.get(f(Axis::X)), self.get(f(Axis::Y)), self.get(f(Axis::Z)))
    }

    pub fn measurement(&self) -> Measurement {
        Measurement {
            position: self.vector(Input::Pos),
            velocity: self.vector(Input::Vel),
            quaternion: [
                QuatComponent::W,
                QuatComponent::X,
                QuatComponent::Y,
                QuatComponent::Z,
            ]
            .map(|c| self.get(Input::Quat(c))),
            omega: self.vector(Input::Omega),
        }
    }

    pub fn external_reference(&self) -> ExternalReference {
        ExternalReference {
            position: self.vector(Input::CmdPos),
            velocity: self.vector(Input::CmdVel),
            acceleration: self.vector(Input::CmdAcc),
            yaw: self.get(Input::CmdYaw),
        }
    }
}

/// One parameter's value and whether the master set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Overridable<T> {
    pub value: T,
    pub set_by_master: bool,
}

/// The parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub controller: Overridable<i32>,
    pub reference: i32,
    pub yaw_reference: Overridable<i32>,
    pub gains_file: String,
    pub mission_file: String,
    pub warn_on_violation: bool,
    /// Indexed by `GainParameter as usize`.
    pub gains: [Overridable<f64>; GainParameter::VARIANTS.len()],
}

impl Default for Parameters {
    /// The start values of the table.
    fn default() -> Self {
        let start = |role| vars::by_role(role).start.clone();
        let real = |p| match start(Role::Gain(p)) {
            Some(Start::Real(x)) => x,
            _ => unreachable!("gain parameters have a Real start"),
        };
        let int = |role| match start(role) {
            Some(Start::Integer(x)) => x,
            _ => unreachable!("enumeration parameters have an Integer start"),
        };
        let string = |role| match start(role) {
            Some(Start::String(s)) => s.to_string(),
            _ => unreachable!("file parameters have a String start"),
        };
        fn unset<T>(value: T) -> Overridable<T> {
            Overridable {
                value,
                set_by_master: false,
            }
        }
        Self {
            controller: unset(int(Role::Controller)),
            reference: int(Role::Reference),
            yaw_reference: unset(int(Role::YawReference)),
            gains_file: string(Role::File(FileParameter::Gains)),
            mission_file: string(Role::File(FileParameter::Mission)),
            warn_on_violation: matches!(start(Role::WarnOnViolation), Some(Start::Boolean(true))),
            gains: std::array::from_fn(|i| unset(real(GainParameter::VARIANTS[i]))),
        }
    }
}

impl Parameters {
    pub fn gain(&self, g: GainParameter) -> Overridable<f64> {
        self.gains[g as usize]
    }

    /// The gain parameters the master set, with their values.
    pub fn set_gains(&self) -> impl Iterator<Item = (GainParameter, f64)> + '_ {
        GainParameter::VARIANTS
            .iter()
            .filter(|g| self.gain(**g).set_by_master)
            .map(|g| (*g, self.gain(*g).value))
    }

    pub fn reference_source(&self) -> ReferenceSource {
        ReferenceSource::from_value(self.reference).expect("validated by fmi2SetInteger")
    }

    pub fn controller_kind(&self) -> ControllerKind {
        controller_kind_from_value(self.controller.value).expect("validated by fmi2SetInteger")
    }
}

impl GainParameter {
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
        let slot = match self {
            Self::EMin => {
                f.e_min = Some(value);
                return true;
            }
            Self::EtaMax => &mut f.eta_max,
            Self::Delta1 => &mut f.delta1,
            Self::Delta2 => &mut f.delta2,
            Self::Delta3 => &mut f.delta3,
            Self::Diameter0 => &mut f.diameter0,
            Self::UMax => &mut f.u_max,
            Self::UMin => &mut f.u_min,
            Self::DuMin => &mut f.du_min,
            Self::Nu => &mut f.nu,
            Self::VehicleMass => unreachable!("handled above"),
        };
        *slot = value;
        true
    }
}
