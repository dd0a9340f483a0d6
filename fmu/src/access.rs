//! fmi2Get*/fmi2Set* on the model: value-reference lookup, the per-variable set rules and the dispatch
//! from each variable's role to the value it stands for.
use funnel_mrac::controller::StepOutput;

use crate::logging::{Failure, FmiResult, Status};
use crate::machine::MachineState;
use crate::model::Model;
use crate::values::Overridable;
use crate::vars::{self, BaseType, Causality, FileParameter, Output, Role, Var, VarType};

impl Model {
    fn lookup(function: &str, vr: u32, base: BaseType) -> FmiResult<&'static Var> {
        let var = vars::by_vr(vr).ok_or_else(|| {
            Failure::error(format!(
                "{function}: unknown value reference {vr} (the modelDescription defines 0..{})",
                vars::variables().len() - 1
            ))
        })?;
        if var.ty.base() != base {
            return Err(Failure::error(format!(
                "{function}: value reference {vr} is `{}`, a {} variable; use fmi2Get/Set{}",
                var.name,
                var.ty.base(),
                var.ty.base()
            )));
        }
        Ok(var)
    }

    /// Per-variable set rules (FMI 2.0.5 §4.2.4 notes 1, 3, 6).
    fn check_settable(&self, function: &str, var: &Var) -> FmiResult<()> {
        let state = self.data.machine;
        let ok = match var.causality {
            Causality::Output => {
                return Err(Failure::error(format!(
                    "{function}: `{}` is an output and cannot be set",
                    var.name
                )))
            }
            // FMI 2.0.5 note 1 reads as "not in instantiated" for inputs (they have no `initial`), but
            // fmpy's simulate_fmu sets input start values there, and accepting them loses nothing.
            Causality::Input => matches!(
                state,
                MachineState::Instantiated | MachineState::InitializationMode | MachineState::StepComplete
            ),
            Causality::Parameter => matches!(
                state,
                MachineState::Instantiated | MachineState::InitializationMode
            ),
        };
        if ok {
            return Ok(());
        }
        Err(Failure::error(format!(
            "{function}: cannot set `{}` in state {}: fixed parameters can be set only before fmi2ExitInitializationMode",
            var.name,
            state
        )))
    }

    // The get/set functions run every tick: they check every value reference first (so a bad one changes
    // nothing) and then look each up again rather than collecting into a Vec — no allocation per call.

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> FmiResult {
        for vr in vrs {
            Self::lookup("fmi2GetReal", *vr, BaseType::Real)?;
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::lookup("fmi2GetReal", *vr, BaseType::Real)?;
            *value = match var.role {
                Role::Input(input) => self.data.inputs.get(input),
                Role::Gain(g) => self.data.parameters.gains[g as usize].value,
                Role::Output(o) => real_output(self.output_source("fmi2GetReal")?, o),
                _ => unreachable!("only Real roles pass the type check"),
            };
        }
        Ok(Status::Ok)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> FmiResult {
        for (vr, value) in vrs.iter().zip(values) {
            let var = Self::lookup("fmi2SetReal", *vr, BaseType::Real)?;
            self.check_settable("fmi2SetReal", var)?;
            if !value.is_finite() {
                return Err(Failure::error(format!(
                    "fmi2SetReal: `{}` = {value} rejected: the value must be finite; nothing was stored",
                    var.name
                )));
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            let var = Self::lookup("fmi2SetReal", *vr, BaseType::Real)?;
            match var.role {
                Role::Input(input) => {
                    self.data.inputs.0[input.slot()] = *value;
                    if self.data.machine == MachineState::InitializationMode {
                        self.data.output = None;
                    }
                }
                Role::Gain(g) => {
                    self.data.parameters.gains[g as usize] = Overridable {
                        value: *value,
                        set_by_master: true,
                    };
                    self.invalidate_configuration();
                }
                _ => unreachable!("only Real roles pass the type check"),
            }
        }
        Ok(Status::Ok)
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> FmiResult {
        for vr in vrs {
            Self::lookup("fmi2GetInteger", *vr, BaseType::Integer)?;
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let var = Self::lookup("fmi2GetInteger", *vr, BaseType::Integer)?;
            *value = match var.role {
                Role::Controller => self.data.parameters.controller.value,
                Role::Reference => self.data.parameters.reference,
                Role::Output(Output::EtaCase) => {
                    self.output_source("fmi2GetInteger")?.diagnostics.eta_case as i32
                }
                _ => unreachable!("only Integer roles pass the type check"),
            };
        }
        Ok(Status::Ok)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        let mut vars = Vec::with_capacity(vrs.len());
        for (vr, value) in vrs.iter().zip(values) {
            let var = Self::lookup("fmi2SetInteger", *vr, BaseType::Integer)?;
            self.check_settable("fmi2SetInteger", var)?;
            if let VarType::Enumeration(ty) = var.ty {
                if ty.item(*value).is_none() {
                    let items: Vec<_> = ty
                        .items
                        .iter()
                        .enumerate()
                        .map(|(i, (n, _))| format!("{} = {n}", i + 1))
                        .collect();
                    return Err(Failure::error(format!(
                        "fmi2SetInteger: `{}` = {value} is not an item of {}: use one of {}; nothing was stored",
                        var.name,
                        ty.name,
                        items.join(", ")
                    )));
                }
            }
            vars.push((var, *value));
        }
        for (var, value) in vars {
            match var.role {
                Role::Controller => {
                    self.data.parameters.controller = Overridable {
                        value,
                        set_by_master: true,
                    }
                }
                Role::Reference => self.data.parameters.reference = value,
                _ => unreachable!("only settable Integer roles pass check_settable"),
            }
            self.invalidate_configuration();
        }
        Ok(Status::Ok)
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> FmiResult<Vec<String>> {
        vrs.iter()
            .map(|vr| {
                let var = Self::lookup("fmi2GetString", *vr, BaseType::String)?;
                Ok(match var.role {
                    Role::File(FileParameter::Gains) => self.data.parameters.gains_file.clone(),
                    Role::File(FileParameter::Mission) => self.data.parameters.mission_file.clone(),
                    _ => unreachable!("only String roles pass the type check"),
                })
            })
            .collect()
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> FmiResult {
        let mut vars = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let var = Self::lookup("fmi2SetString", *vr, BaseType::String)?;
            self.check_settable("fmi2SetString", var)?;
            vars.push(var);
        }
        for (var, value) in vars.into_iter().zip(values) {
            match var.role {
                Role::File(FileParameter::Gains) => self.data.parameters.gains_file = value.clone(),
                Role::File(FileParameter::Mission) => self.data.parameters.mission_file = value.clone(),
                _ => unreachable!("only String roles pass the type check"),
            }
            self.invalidate_configuration();
        }
        Ok(Status::Ok)
    }

    /// There are no Boolean variables: any value reference is an error, an empty list is fine.
    pub fn check_boolean(&self, function: &str, vrs: &[u32]) -> FmiResult {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(vr) => Self::lookup(function, *vr, BaseType::Boolean).map(|_| Status::Ok),
        }
    }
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
