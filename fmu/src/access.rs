//! fmi2Get*/fmi2Set* on the model: value-reference lookup, the per-variable set rules and the dispatch
//! from each variable's role to the value it stands for.
use crate::flat::{real_slots, RealSlot, N_REAL_OUTPUTS};
use crate::logging::{bail, fail, Failure, FmiResult, Status};
use crate::machine::{allowed, Func, MachineState};
use crate::model::Model;
use crate::values::Overridable;
use crate::vars::{
    self, Causality, FileParameter, Role, Var, VarType, CONTROLLER_KIND_TYPE, REFERENCE_SOURCE_TYPE,
    YAW_REFERENCE_TYPE,
};

impl Model {
    fn lookup(function: &str, vr: u32, base: VarType) -> FmiResult<&'static Var> {
        let var = vars::variables().get(vr as usize).ok_or_else(|| {
            fail!(
                "{function}: unknown value reference {vr} (the modelDescription defines 0..{})",
                vars::variables().len() - 1
            )
        })?;
        if var.ty.base() != base {
            bail!(
                "{function}: value reference {vr} is `{}`, a {} variable; use fmi2Get/Set{}",
                var.name,
                var.ty.base(),
                var.ty.base()
            );
        }
        Ok(var)
    }

    /// Per-variable set rules (FMI 2.0.5 §4.2.4 notes 1, 3, 6).
    fn check_settable(&self, function: &str, var: &Var) -> FmiResult<()> {
        let state = self.data.machine;
        let ok = match var.causality {
            Causality::Output => {
                bail!("{function}: `{}` is an output and cannot be set", var.name)
            }
            // FMI 2.0.5 note 1 reads as "not in instantiated" for inputs (they have no `initial`), but
            // fmpy's simulate_fmu sets input start values there, and accepting them loses nothing.
            Causality::Input => allowed(Func::SET_VALUES, state),
            Causality::Parameter => matches!(
                state,
                MachineState::Instantiated | MachineState::InitializationMode
            ),
        };
        if !ok {
            bail!(
                "{function}: cannot set `{}` in state {state}: fixed parameters can be set only before \
                   fmi2ExitInitializationMode",
                var.name
            );
        }
        Ok(())
    }

    // The get/set functions run every tick: they check every value reference first (so a bad one changes
    // nothing) and then look each up again rather than collecting into a Vec — no allocation per call.

    fn get_all<T>(
        &mut self,
        function: &str,
        base: VarType,
        vrs: &[u32],
        values: &mut [T],
        read: impl Fn(&mut Self, &'static Var) -> FmiResult<T>,
    ) -> FmiResult {
        for vr in vrs {
            Self::lookup(function, *vr, base)?;
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = read(self, Self::lookup(function, *vr, base)?)?;
        }
        Ok(Status::Ok)
    }

    fn set_all<T: Copy>(
        &mut self,
        function: &str,
        base: VarType,
        vrs: &[u32],
        values: &[T],
        check: impl Fn(&Var, T) -> FmiResult<()>,
        apply: impl Fn(&mut Self, Role, T),
    ) -> FmiResult {
        for (vr, value) in vrs.iter().zip(values) {
            let var = Self::lookup(function, *vr, base)?;
            self.check_settable(function, var)?;
            check(var, *value)?;
        }
        for (vr, value) in vrs.iter().zip(values) {
            apply(self, Self::lookup(function, *vr, base)?.role, *value);
        }
        Ok(Status::Ok)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> FmiResult {
        const F: &str = "fmi2GetReal";
        let slots = real_slots();
        let slot = |vr: &u32| slots.get(*vr as usize).copied().unwrap_or(RealSlot::NotReal);
        if self.flat.is_none() && vrs.iter().any(|vr| matches!(slot(vr), RealSlot::Output(_))) {
            self.output_source(F)?; // computes `flat` with the outputs
        }
        let (inputs, gains) = (&self.data.inputs.0, &self.data.parameters.gains);
        // Without outputs computed, no output was asked for (checked above).
        let flat = self.flat.as_ref().unwrap_or(&[0.0; N_REAL_OUTPUTS]);
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = match slot(vr) {
                RealSlot::Input(i) => inputs[i as usize],
                RealSlot::Gain(g) => gains[g as usize].value,
                RealSlot::Output(o) => flat[o as usize],
                RealSlot::Latency | RealSlot::NotReal => self.rare_real(*vr)?,
            };
        }
        Ok(Status::Ok)
    }

    /// The slots fmi2GetReal reads out of line, to keep its loop short: `latency`, and why `vr` has no Real slot.
    #[cold]
    fn rare_real(&self, vr: u32) -> FmiResult<f64> {
        match real_slots().get(vr as usize) {
            Some(RealSlot::Latency) => Ok(self.data.parameters.latency),
            _ => Err(Self::lookup("fmi2GetReal", vr, VarType::Real)
                .expect_err("a value reference without a Real slot fails the lookup")),
        }
    }

    /// The every-tick case, inputs only, without per-variable dispatch; anything else takes the general
    /// path (which also words the errors).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> FmiResult {
        let table = vars::variables();
        let settable = allowed(Func::SET_VALUES, self.data.machine);
        let input_in_range = |(vr, x): (&u32, &f64)| {
            table.get(*vr as usize).is_some_and(|v| {
                let (lo, hi) = v.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                matches!(v.role, Role::Input(_)) && x.is_finite() && lo <= *x && *x <= hi
            })
        };
        if !(settable && vrs.iter().zip(values).all(input_in_range)) {
            return self.set_real_general(vrs, values);
        }
        for (vr, x) in vrs.iter().zip(values) {
            if let Role::Input(i) = table[*vr as usize].role {
                self.data.inputs.0[i as usize] = *x;
            }
        }
        if !vrs.is_empty() {
            self.input_changed();
        }
        Ok(Status::Ok)
    }

    fn set_real_general(&mut self, vrs: &[u32], values: &[f64]) -> FmiResult {
        let finite = |var: &Var, value: f64| {
            match (value.is_finite(), var.range) {
            (false, _) => Err(fail!(
                "fmi2SetReal: `{}` = {value} rejected: the value must be finite; nothing was stored",
                var.name
            )),
            (true, Some((min, max))) if var.role == Role::Latency && !(min..=max).contains(&value) => Err(fail!(
                "fmi2SetReal: `{}` = {value} s rejected: the latency compensation is declared for [{min}, {max}] s \
                 (0 = off; fmu/README.md, \"Latency compensation\"); nothing was stored",
                var.name
            )),
            (true, Some((min, max))) if !(min..=max).contains(&value) => Err(fail!(
                "fmi2SetReal: `{}` = {value} rejected: outside the declared [{min:e}, {max:e}], far outside \
                 any flight; nothing was stored",
                var.name
            )),
            _ => Ok(()),
        }
        };
        self.set_all(
            "fmi2SetReal",
            VarType::Real,
            vrs,
            values,
            finite,
            |m, role, value| match role {
                Role::Input(i) => {
                    m.data.inputs.0[i as usize] = value;
                    m.input_changed();
                }
                Role::Gain(g) => {
                    m.data.parameters.gains[g as usize] = Overridable::set(value);
                    m.invalidate_configuration();
                }
                Role::Latency => {
                    m.data.parameters.latency = value;
                    m.invalidate_configuration();
                }
                _ => unreachable!("only Real roles pass the type check"),
            },
        )
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> FmiResult {
        self.get_all("fmi2GetInteger", VarType::Integer, vrs, values, |m, var| {
            let p = &m.data.parameters;
            Ok(match var.role {
                Role::Controller => CONTROLLER_KIND_TYPE.value(p.controller.value),
                Role::Reference => REFERENCE_SOURCE_TYPE.value(p.reference),
                Role::YawReference => YAW_REFERENCE_TYPE.value(p.yaw_reference.value),
                Role::EtaCase => m.output_source("fmi2GetInteger")?.diagnostics.eta_case as i32,
                _ => unreachable!("only Integer roles pass the type check"),
            })
        })
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        let item = |var: &Var, value: i32| match var.ty {
            VarType::Enumeration(ty) if ty.item(value).is_none() => {
                Err(not_an_item("fmi2SetInteger", var, i64::from(value)))
            }
            _ => Ok(()),
        };
        self.set_all(
            "fmi2SetInteger",
            VarType::Integer,
            vrs,
            values,
            item,
            |m, role, value| {
                const ITEM: &str = "checked to be an item above";
                let p = &mut m.data.parameters;
                match role {
                    Role::Controller => {
                        p.controller = Overridable::set(CONTROLLER_KIND_TYPE.decode(value).expect(ITEM))
                    }
                    Role::Reference => p.reference = REFERENCE_SOURCE_TYPE.decode(value).expect(ITEM),
                    Role::YawReference => {
                        p.yaw_reference = Overridable::set(YAW_REFERENCE_TYPE.decode(value).expect(ITEM))
                    }
                    _ => unreachable!("only settable Integer roles pass check_settable"),
                }
                m.invalidate_configuration();
            },
        )
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> FmiResult<Vec<String>> {
        let mut values = vec![String::new(); vrs.len()];
        self.get_all("fmi2GetString", VarType::String, vrs, &mut values, |m, var| {
            Ok(m.file_parameter(var.role).clone())
        })?;
        Ok(values)
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> FmiResult {
        let values: Vec<&String> = values.iter().collect();
        self.set_all(
            "fmi2SetString",
            VarType::String,
            vrs,
            &values,
            |_, _| Ok(()),
            |m, role, value| {
                m.file_parameter(role).clone_from(value);
                m.invalidate_configuration();
            },
        )
    }

    fn file_parameter(&mut self, role: Role) -> &mut String {
        match role {
            Role::File(FileParameter::Gains) => &mut self.data.parameters.gains_file,
            Role::File(FileParameter::Mission) => &mut self.data.parameters.mission_file,
            _ => unreachable!("only String roles pass the type check"),
        }
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> FmiResult {
        self.get_all("fmi2GetBoolean", VarType::Boolean, vrs, values, |m, _| {
            Ok(i32::from(m.data.parameters.warn_on_violation))
        })
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> FmiResult {
        self.set_all(
            "fmi2SetBoolean",
            VarType::Boolean,
            vrs,
            values,
            |_, _| Ok(()),
            |m, _, value| {
                m.data.parameters.warn_on_violation = value != 0;
            },
        )
    }
}

/// The refusal of an enumeration value that is no item (FMI 3.0 sets them as Int64, FMI 2.0 as Integer).
pub fn not_an_item(function: &str, var: &Var, value: i64) -> Failure {
    let (name, listing) = match var.ty {
        VarType::Enumeration(ty) => (ty.name.to_string(), ty.listing()),
        other => (other.to_string(), String::new()),
    };
    fail!(
        "{function}: `{}` = {value} is not an item of {name}: use one of {listing}; nothing was stored",
        var.name
    )
}
