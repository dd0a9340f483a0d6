//! One FMU instance as safe Rust: variable values, configuration, the controller and the state machine.
//!
//! The FFI layer (`ffi.rs`) only converts pointers to slices and strings and calls in here, so the whole
//! behaviour is testable without C.
//!
//! Semantics the modelDescription cannot say:
//! * Outputs after `fmi2DoStep(t, h)` are the controller's tick at `t` (computed from the inputs set before
//!   the call), i.e. the motor thrusts to apply over `[t, t + h]`. A step longer than [`MAX_TICK`] is split
//!   into ⌈h / MAX_TICK⌉ equal ticks with the inputs held, and the outputs are those of the last tick. Before the first step (initialization
//!   mode and right after `fmi2ExitInitializationMode`) they are that same tick evaluated without advancing
//!   the controller state, so the first step returns the same values if the inputs are unchanged.
//! * A parameter overrides the gains file only if the master set it. After `fmi2ExitInitializationMode`
//!   every parameter reads back the value in force (e.g. `funnel.delta1` from a custom gains file).
//! * The mission is sampled at the time since `startTime`.
use std::path::{Path, PathBuf};

use funnel_mrac::controller::{ControllerState, Measurement, StepOutput};
use funnel_mrac::{
    ConfigError, Controller, ControllerKind, ExternalReference, Gains, Mission, ReferenceInput, StepError,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::machine::{allowed, Func, MachineState};
use crate::vars::{
    self, controller_kind_from_value, controller_kind_value, Axis, BaseType, Causality, FileParameter,
    GainParameter, Input, LogCategory, Output, QuatComponent, ReferenceSource, Role, Start, Var, VarType,
    CONTROLLER_KIND_TYPE, DEFAULT_STEP_SIZE, REFERENCE_SOURCE_TYPE,
};

/// fmi2Status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// Why a call failed: the status to return and the message to log (under logStatusError/logStatusFatal).
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            status: Status::Error,
            message: message.into(),
        }
    }
}

pub type FmiResult<T = Status> = Result<T, Failure>;

/// Where log messages go. The FFI layer wraps the master's callback; tests capture into a vector.
pub trait LogSink: Send {
    fn log(&self, status: Status, category: LogCategory, message: &str);
}

/// The logger plus the categories the master enabled.
pub struct Logger {
    sink: Option<Box<dyn LogSink>>,
    enabled: [bool; LogCategory::ALL.len()],
}

impl Logger {
    pub fn new(sink: Option<Box<dyn LogSink>>, logging_on: bool) -> Self {
        Self {
            sink,
            enabled: [logging_on; LogCategory::ALL.len()],
        }
    }

    /// Errors and fatal errors always reach the master (it must learn why a call failed); warnings and
    /// events only when their category is enabled.
    pub fn log(&self, status: Status, category: LogCategory, message: &str) {
        let always = matches!(category, LogCategory::StatusError | LogCategory::StatusFatal);
        if let (true, Some(sink)) = (always || self.enabled[category.index()], &self.sink) {
            sink.log(status, category, message);
        }
    }

    pub fn event(&self, message: &str) {
        self.log(Status::Ok, LogCategory::Events, message);
    }

    pub fn warning(&self, message: &str) {
        self.log(Status::Warning, LogCategory::StatusWarning, message);
    }

    /// fmi2SetDebugLogging (FMI 2.0.5 §2.1.5): no categories switches all of them; `on` with categories
    /// outputs *only* those; `off` with categories stops those and keeps the rest. `logAll` names every
    /// category.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> FmiResult {
        if categories.is_empty() {
            self.enabled = [on; LogCategory::ALL.len()];
            return Ok(Status::Ok);
        }
        let mut named = [false; LogCategory::ALL.len()];
        for name in categories {
            match LogCategory::from_name(name) {
                Some(LogCategory::All) => named = [true; LogCategory::ALL.len()],
                Some(c) => named[c.index()] = true,
                None => {
                    let known: Vec<_> = LogCategory::ALL.iter().map(|c| c.name()).collect();
                    return Err(Failure::error(format!(
                        "fmi2SetDebugLogging: unknown log category \"{name}\"; the declared categories are {}",
                        known.join(", ")
                    )));
                }
            }
        }
        for (enabled, named) in self.enabled.iter_mut().zip(named) {
            if on {
                *enabled = named;
            } else if named {
                *enabled = false;
            }
        }
        Ok(Status::Ok)
    }
}

/// Number of Real inputs.
pub const N_INPUTS: usize = 23;

impl Input {
    /// Position in [`InputValues`].
    fn slot(self) -> usize {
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
pub struct InputValues([f64; N_INPUTS]);

impl InputValues {
    fn start() -> Self {
        let mut values = [0.0; N_INPUTS];
        for v in vars::variables() {
            if let (Role::Input(input), Some(Start::Real(x))) = (v.role, &v.start) {
                values[input.slot()] = *x;
            }
        }
        Self(values)
    }

    fn get(&self, input: Input) -> f64 {
        self.0[input.slot()]
    }

    fn vector(&self, f: fn(Axis) -> Input) -> Vector3<f64> {
        Vector3::new(self.get(f(Axis::X)), self.get(f(Axis::Y)), self.get(f(Axis::Z)))
    }

    fn measurement(&self) -> Measurement {
        Measurement {
            position: self.vector(Input::Pos),
            velocity: self.vector(Input::Vel),
            quaternion: QuatComponent::ALL.map(|c| self.get(Input::Quat(c))),
            omega: self.vector(Input::Omega),
        }
    }

    fn external_reference(&self) -> ExternalReference {
        ExternalReference {
            position: self.vector(Input::CmdPos),
            velocity: self.vector(Input::CmdVel),
            acceleration: self.vector(Input::CmdAcc),
            yaw: self.get(Input::CmdYaw),
        }
    }
}

/// One Real parameter's value and whether the master set it.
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
    /// Indexed by `GainParameter as usize`.
    pub gains: [Overridable<f64>; GainParameter::ALL.len()],
}

impl Parameters {
    fn start() -> Self {
        let real = |p: GainParameter| match vars::by_role(Role::Gain(p)).start {
            Some(Start::Real(x)) => x,
            _ => unreachable!("gain parameters have a Real start"),
        };
        let int = |role| match vars::by_role(role).start {
            Some(Start::Integer(x)) => x,
            _ => unreachable!("enumeration parameters have an Integer start"),
        };
        let string = |role| match vars::by_role(role).start {
            Some(Start::String(s)) => s.to_string(),
            _ => unreachable!("file parameters have a String start"),
        };
        Self {
            controller: Overridable {
                value: int(Role::Controller),
                set_by_master: false,
            },
            reference: int(Role::Reference),
            yaw_reference: Overridable {
                value: int(Role::YawReference),
                set_by_master: false,
            },
            gains_file: string(Role::File(FileParameter::Gains)),
            mission_file: string(Role::File(FileParameter::Mission)),
            gains: GainParameter::ALL.map(|p| Overridable {
                value: real(p),
                set_by_master: false,
            }),
        }
    }

    fn reference_source(&self) -> ReferenceSource {
        ReferenceSource::from_value(self.reference).expect("validated by fmi2SetInteger")
    }

    fn controller_kind(&self) -> ControllerKind {
        controller_kind_from_value(self.controller.value).expect("validated by fmi2SetInteger")
    }
}

/// A copy of [`Mission`] whose layout suits the non-self-describing snapshot encoding (the core's type
/// skips `description` when it is `None`, which bincode cannot read back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionRecord {
    pub name: String,
    pub description: Option<String>,
    pub waypoints: Vec<[f64; 3]>,
    pub times: Vec<f64>,
    pub horizon: f64,
}

impl From<&Mission> for MissionRecord {
    fn from(m: &Mission) -> Self {
        Self {
            name: m.name.clone(),
            description: m.description.clone(),
            waypoints: m.waypoints.clone(),
            times: m.times.clone(),
            horizon: m.horizon,
        }
    }
}

impl From<&MissionRecord> for Mission {
    fn from(m: &MissionRecord) -> Self {
        Self {
            name: m.name.clone(),
            description: m.description.clone(),
            waypoints: m.waypoints.clone(),
            times: m.times.clone(),
            horizon: m.horizon,
        }
    }
}

/// The configuration in force: what the controller was built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    pub gains: Gains,
    pub mission: Option<MissionRecord>,
    pub reference: ReferenceSource,
}

/// Everything that makes up the instance's model state (and therefore an FMU state snapshot).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelData {
    pub machine: MachineState,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Communication time reached, s.
    pub time: f64,
    pub inputs: InputValues,
    pub parameters: Parameters,
    pub configuration: Option<Configuration>,
    /// The controller's state, filled only in snapshots (the live one is inside the controller).
    pub controller_state: Option<ControllerState>,
    /// The outputs (see the module doc for their timing); `None` until computed.
    pub output: Option<StepOutput>,
    /// Set once the funnel constraint H ≤ 0 warning was given; cleared by fmi2Reset.
    pub constraint_warned: bool,
}

impl ModelData {
    fn start() -> Self {
        Self {
            machine: MachineState::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            inputs: InputValues::start(),
            parameters: Parameters::start(),
            configuration: None,
            controller_state: None,
            output: None,
            constraint_warned: false,
        }
    }
}

/// A saved FMU state: a full copy of the model data, controller state included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub data: ModelData,
}

/// Default files inside `resources/`.
pub fn default_gains_resource(kind: ControllerKind) -> String {
    format!("gains/{}.json", kind.name())
}
pub const DEFAULT_MISSION_RESOURCE: &str = "missions/lemniscate.json";

/// Relative communication-time tolerance of fmi2DoStep (libcosim rounds times to integer nanoseconds).
const TIME_RELATIVE_TOLERANCE: f64 = 1e-9;
const TIME_ABSOLUTE_TOLERANCE: f64 = 1e-12;

/// The longest forward-Euler tick the controller takes: its design rate. Longer communication steps are
/// split, because the internal dynamics are only Euler-stable for short ticks (the rate reference model
/// alone needs h < 2/K_P,ωref ≈ 0.044 s, the adaptive laws less).
pub const MAX_TICK: f64 = DEFAULT_STEP_SIZE;

/// Ticks for a communication step h: ⌈h / MAX_TICK⌉, with the time tolerance so that h = 0.005 s off by
/// rounding (libcosim's nanoseconds) stays one tick.
fn sub_ticks(h: f64) -> usize {
    let ratio = h / MAX_TICK;
    let ticks = (ratio * (1.0 - TIME_RELATIVE_TOLERANCE)).ceil();
    (ticks as usize).max(1)
}

fn times_match(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_RELATIVE_TOLERANCE * a.abs().max(b.abs()) + TIME_ABSOLUTE_TOLERANCE
}

/// One FMU instance.
pub struct Model {
    pub instance_name: String,
    pub resources: Option<PathBuf>,
    pub logger: Logger,
    pub data: ModelData,
    controller: Option<Controller>,
}

impl Model {
    pub fn new(instance_name: String, resources: Option<PathBuf>, logger: Logger) -> Self {
        Self {
            instance_name,
            resources,
            logger,
            data: ModelData::start(),
            controller: None,
        }
    }

    pub fn machine(&self) -> MachineState {
        self.data.machine
    }

    /// Moves the state machine after a call's result: fmi2Error and fmi2Fatal are sticky.
    pub fn after_call(&mut self, status: Status) {
        match status {
            Status::Error if self.data.machine != MachineState::Fatal => {
                self.data.machine = MachineState::Error
            }
            Status::Fatal => self.data.machine = MachineState::Fatal,
            _ => {}
        }
    }

    /// The one guard: is `func` legal in the current state?
    pub fn guard(&self, func: Func, name: &str) -> FmiResult<()> {
        if allowed(func).contains(self.data.machine) {
            Ok(())
        } else if self.data.machine == MachineState::Fatal {
            Err(Failure {
                status: Status::Fatal,
                message: format!("{name}: the instance had a fatal error; only fmi2FreeInstance is allowed"),
            })
        } else {
            Err(Failure::error(format!(
                "{name}: illegal call sequence: not allowed in state {}",
                self.data.machine.name()
            )))
        }
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> FmiResult {
        if !start.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetupExperiment: startTime must be finite, got {start}"
            )));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Failure::error(format!(
                    "fmi2SetupExperiment: stopTime must be finite and >= startTime ({start}), got {stop}"
                )));
            }
        }
        self.data.start_time = start;
        self.data.stop_time = stop;
        self.data.time = start;
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> FmiResult {
        self.data.machine = MachineState::InitializationMode;
        self.logger.event("entered initialization mode");
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> FmiResult {
        let mut status = self.ensure_configured()?;
        self.ensure_initial_output()?;
        self.publish_values_in_force();
        self.data.time = self.data.start_time;
        self.data.machine = MachineState::StepComplete;
        status = status.max(self.check_constraint());
        let c = self.data.configuration.as_ref().expect("configured above");
        self.logger.event(&format!(
            "initialized: controller = {}, reference = {}, yaw_reference = {}, start time {} s",
            c.gains.controller.name(),
            match c.reference {
                ReferenceSource::Mission => "mission",
                ReferenceSource::External => "external",
            },
            c.gains.yaw_reference.name(),
            self.data.start_time
        ));
        Ok(status)
    }

    pub fn terminate(&mut self) -> FmiResult {
        self.data.machine = MachineState::Terminated;
        self.logger.event("terminated");
        Ok(Status::Ok)
    }

    /// Back to `instantiated` with every start value; the logging setup is kept.
    pub fn reset(&mut self) -> FmiResult {
        self.data = ModelData::start();
        self.controller = None;
        self.logger.event("reset to the instantiated state");
        Ok(Status::Ok)
    }

    // ---------------------------------------------------------------------------------------------
    // Configuration

    fn resolve_file(&self, parameter: &str, value: &str) -> FmiResult<PathBuf> {
        let path = match value.strip_prefix("file:") {
            Some(_) => crate::uri::file_uri_to_path(value).ok_or_else(|| {
                Failure::error(format!(
                    "parameter {parameter} = \"{value}\" is not a valid file URI; give a path or file:///absolute/path"
                ))
            })?,
            None => PathBuf::from(value),
        };
        if path.is_absolute() {
            return if path.is_file() {
                Ok(path)
            } else {
                Err(Failure::error(format!(
                    "parameter {parameter} = \"{value}\": no such file {}",
                    path.display()
                )))
            };
        }
        let mut tried = Vec::new();
        if let Ok(cwd) = std::env::current_dir() {
            let candidate = cwd.join(&path);
            if candidate.is_file() {
                return Ok(candidate);
            }
            tried.push(candidate);
        }
        if let Some(resources) = &self.resources {
            let candidate = resources.join(&path);
            if candidate.is_file() {
                return Ok(candidate);
            }
            tried.push(candidate);
        }
        let tried: Vec<_> = tried.iter().map(|p| p.display().to_string()).collect();
        Err(Failure::error(format!(
            "parameter {parameter} = \"{value}\": no such file (tried {}); give an absolute path",
            tried.join(" and ")
        )))
    }

    /// A default file from resources/, or `None` (with a warning) when the master gave no usable resource
    /// location; the caller then uses the copy compiled into the library, which is the same file.
    fn default_resource(&self, relative: &str) -> Option<PathBuf> {
        let path = self.resources.as_ref().map(|r| r.join(relative));
        match path {
            Some(p) if p.is_file() => Some(p),
            other => {
                let where_ = other.map_or("no fmuResourceLocation was given".to_string(), |p| {
                    format!("{} does not exist", p.display())
                });
                self.logger.warning(&format!(
                    "default resource {relative}: {where_}; using the copy built into the library"
                ));
                None
            }
        }
    }

    fn load_gains(&self, kind: ControllerKind) -> FmiResult<(Gains, String)> {
        let p = &self.data.parameters;
        let path = if p.gains_file.is_empty() {
            self.default_resource(&default_gains_resource(kind))
        } else {
            Some(self.resolve_file("gains_file", &p.gains_file)?)
        };
        match path {
            Some(path) => {
                let gains = Gains::from_file(&path).map_err(|e| {
                    // The core prefixes the field with the path, which this message already names.
                    let prefix = format!("{}: ", path.display());
                    let field = e.field.strip_prefix(&prefix).unwrap_or(&e.field);
                    Failure::error(format!(
                        "gains file {} (parameter gains_file) is invalid: `{field}`: {}",
                        path.display(),
                        e.rule
                    ))
                })?;
                Ok((gains, path.display().to_string()))
            }
            None => Ok((Gains::reference(kind), "the built-in default gains".to_string())),
        }
    }

    fn load_mission(&self) -> FmiResult<Mission> {
        let p = &self.data.parameters;
        let path = if p.mission_file.is_empty() {
            self.default_resource(DEFAULT_MISSION_RESOURCE)
        } else {
            Some(self.resolve_file("mission_file", &p.mission_file)?)
        };
        match path {
            Some(path) => Mission::from_file(&path).map_err(|e| {
                Failure::error(format!(
                    "mission file {} (parameter mission_file) is invalid: `{}`: {}",
                    path.display(),
                    e.field,
                    e.rule
                ))
            }),
            None => {
                Ok(Mission::from_json_str(funnel_mrac::DEFAULT_MISSION)
                    .expect("the built-in mission is valid"))
            }
        }
    }

    /// Explains a validation failure in terms of the FMU's parameters.
    fn config_failure(&self, e: &ConfigError, gains_source: &str) -> Failure {
        let p = &self.data.parameters;
        let set: Vec<String> = GainParameter::ALL
            .iter()
            .filter(|g| p.gains[**g as usize].set_by_master)
            .map(|g| format!("{} = {}", g.name(), p.gains[*g as usize].value))
            .collect();
        let set_note = if set.is_empty() {
            String::new()
        } else {
            format!(" (parameters set by the master: {})", set.join(", "))
        };
        let message = match GainParameter::ALL.iter().find(|g| g.name() == e.field) {
            Some(g) if p.gains[*g as usize].set_by_master => format!(
                "fmi2ExitInitializationMode: parameter {} = {} is invalid: {}{set_note}; set a valid value before fmi2ExitInitializationMode",
                g.name(),
                p.gains[*g as usize].value,
                e.rule
            ),
            Some(g) => format!(
                "fmi2ExitInitializationMode: {} from {gains_source} is invalid: {}{set_note}; fix the file or set the parameter {}",
                g.name(),
                e.rule,
                g.name()
            ),
            None => format!(
                "fmi2ExitInitializationMode: `{}` from {gains_source} is invalid: {}{set_note}",
                e.field, e.rule
            ),
        };
        Failure::error(message)
    }

    /// Builds the controller from the parameters and files, once per set of parameter values.
    fn ensure_configured(&mut self) -> FmiResult {
        if self.controller.is_some() {
            return Ok(Status::Ok);
        }
        let mut status = Status::Ok;
        let p = self.data.parameters.clone();
        let kind = p.controller_kind();
        let (mut gains, source) = self.load_gains(kind)?;
        if p.controller.set_by_master {
            gains.controller = kind;
        }
        if p.yaw_reference.set_by_master {
            gains.yaw_reference =
                vars::yaw_reference_from_value(p.yaw_reference.value).expect("validated by fmi2SetInteger");
        }
        for g in GainParameter::ALL {
            let o = p.gains[g as usize];
            if !o.set_by_master {
                continue;
            }
            let applies = g == GainParameter::VehicleMass || gains.controller == ControllerKind::Funnel;
            if !(applies && g.write(&mut gains, o.value)) {
                self.logger.warning(&format!(
                    "parameter {} = {} is ignored: controller = {} has no funnel",
                    g.name(),
                    o.value,
                    gains.controller.name()
                ));
                status = Status::Warning;
            }
        }
        let reference = p.reference_source();
        let mission = match reference {
            ReferenceSource::Mission => Some(self.load_mission()?),
            ReferenceSource::External => {
                if !p.mission_file.is_empty() {
                    self.logger.warning(&format!(
                        "parameter mission_file = \"{}\" is ignored: reference = external",
                        p.mission_file
                    ));
                    status = Status::Warning;
                }
                None
            }
        };
        let controller =
            Controller::new(&gains, mission.as_ref()).map_err(|e| self.config_failure(&e, &source))?;
        self.logger.event(&format!(
            "configured controller = {} from {source}",
            gains.controller.name()
        ));
        self.data.configuration = Some(Configuration {
            gains,
            mission: mission.as_ref().map(MissionRecord::from),
            reference,
        });
        self.controller = Some(controller);
        Ok(status)
    }

    /// From stepComplete on, parameters read back the configuration in force (in initialization mode they
    /// still read what was set, or the start value).
    fn publish_values_in_force(&mut self) {
        let gains = &self.data.configuration.as_ref().expect("configured").gains;
        let params = &mut self.data.parameters;
        params.controller.value = controller_kind_value(gains.controller);
        params.yaw_reference.value = vars::yaw_reference_value(gains.yaw_reference);
        for g in GainParameter::ALL {
            if let Some(x) = g.read(gains) {
                params.gains[g as usize].value = x;
            }
        }
    }

    fn reference_input(&self) -> ReferenceInput {
        match self.data.parameters.reference_source() {
            ReferenceSource::Mission => ReferenceInput::Mission,
            ReferenceSource::External => ReferenceInput::External(self.data.inputs.external_reference()),
        }
    }

    fn step_failure(&self, function: &str, e: &StepError) -> Failure {
        let what = match e {
            StepError::NonFinite { field, value } => {
                let var = match *field {
                    "quaternion" => "quat.*",
                    "reference.position" => "cmd.pos.*",
                    "reference.velocity" => "cmd.vel.*",
                    "reference.acceleration" => "cmd.acc.*",
                    "reference.yaw" => "cmd.yaw",
                    "position" => "pos.*",
                    "velocity" => "vel.*",
                    "omega" => "omega.*",
                    other => other,
                };
                format!("input {var} is not finite ({value})")
            }
            StepError::BadQuaternion { norm } => format!(
                "inputs quat.w/x/y/z have norm {norm}; set a unit quaternion (w, x, y, z), body FRD → NED"
            ),
            other => other.to_string(),
        };
        Failure::error(format!("{function}: {what}"))
    }

    /// In initialization mode (and at its exit) the outputs are the first tick evaluated in place.
    fn ensure_initial_output(&mut self) -> FmiResult<()> {
        if self.data.output.is_some() {
            return Ok(());
        }
        self.ensure_configured()?;
        let controller = self.controller.as_ref().expect("configured above");
        // h only scales the state increments and the first tick's ė, neither of which is an output.
        let (output, _) = controller
            .evaluate(
                &self.data.inputs.measurement(),
                &self.reference_input(),
                DEFAULT_STEP_SIZE,
            )
            .map_err(|e| self.step_failure("initial outputs", &e))?;
        self.data.output = Some(output);
        Ok(())
    }

    /// The H ≤ 0 warning, once per episode.
    fn check_constraint(&mut self) -> Status {
        let Some(out) = &self.data.output else {
            return Status::Ok;
        };
        let h = out.diagnostics.constraint;
        if h <= 0.0 && !self.data.constraint_warned {
            self.data.constraint_warned = true;
            self.logger.warning(&format!(
                "funnel constraint violated at t = {} s: H = {h} <= 0 (error eᵀMe = {}, diameter = {}); \
                 reported once per run",
                self.data.start_time + out.diagnostics.time,
                out.diagnostics.weighted_error,
                out.diagnostics.diameter
            ));
            return Status::Warning;
        }
        Status::Ok
    }

    pub fn do_step(&mut self, tc: f64, h: f64) -> FmiResult {
        if !(h.is_finite() && h > 0.0) {
            return Err(Failure::error(format!(
                "fmi2DoStep: communicationStepSize must be finite and > 0, got {h}"
            )));
        }
        if !times_match(tc, self.data.time) {
            return Err(Failure::error(format!(
                "fmi2DoStep: currentCommunicationPoint {tc} does not match the FMU's time {}; \
                 each step must start where the previous one ended",
                self.data.time
            )));
        }
        if let Some(stop) = self.data.stop_time {
            if tc + h > stop && !times_match(tc + h, stop) {
                return Err(Failure::error(format!(
                    "fmi2DoStep: the step [{tc}, {}] goes beyond stopTime {stop} given to fmi2SetupExperiment",
                    tc + h
                )));
            }
        }
        let measurement = self.data.inputs.measurement();
        let reference = self.reference_input();
        let ticks = sub_ticks(h);
        let dt = h / ticks as f64;
        let mut controller = self
            .controller
            .take()
            .expect("stepComplete implies a configured controller");
        let saved = controller.state().clone();
        let mut status = Status::Ok;
        for _ in 0..ticks {
            match controller.step(&measurement, &reference, dt) {
                Ok(output) => self.data.output = Some(output),
                Err(e) => {
                    // The inputs are the same for every tick, so this is the first one; restoring keeps a
                    // refused step free of side effects regardless.
                    controller.set_state(saved);
                    self.controller = Some(controller);
                    return Err(self.step_failure("fmi2DoStep", &e));
                }
            }
            status = status.max(self.check_constraint());
        }
        self.controller = Some(controller);
        // Adopting the master's clock keeps the time-match check free of accumulated rounding.
        self.data.time = tc + h;
        Ok(status)
    }

    // ---------------------------------------------------------------------------------------------
    // Get / Set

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
                var.ty.base().name(),
                var.ty.base().name()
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
            state.name()
        )))
    }

    /// A parameter changed: the controller must be rebuilt and the outputs recomputed.
    fn invalidate_configuration(&mut self) {
        self.controller = None;
        self.data.configuration = None;
        self.data.output = None;
    }

    /// Outputs need a computed tick; in initialization mode it is computed on demand.
    fn output_source(&mut self, function: &str) -> FmiResult<&StepOutput> {
        if self.data.machine == MachineState::InitializationMode {
            self.ensure_initial_output()?;
        }
        self.data.output.as_ref().ok_or_else(|| {
            Failure::error(format!(
                "{function}: outputs are not available in state {}: nothing was computed yet",
                self.data.machine.name()
            ))
        })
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
                Role::YawReference => self.data.parameters.yaw_reference.value,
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
                Role::YawReference => {
                    self.data.parameters.yaw_reference = Overridable {
                        value,
                        set_by_master: true,
                    }
                }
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

    // ---------------------------------------------------------------------------------------------
    // FMU state

    pub fn snapshot(&self) -> Snapshot {
        let mut data = self.data.clone();
        data.controller_state = self.controller.as_ref().map(|c| c.state().clone());
        Snapshot { data }
    }

    /// Restores a snapshot; the controller is rebuilt only when its configuration differs.
    pub fn restore(&mut self, snapshot: &Snapshot) -> FmiResult {
        let mut data = snapshot.data.clone();
        let state = data.controller_state.take();
        let controller = match (&data.configuration, state) {
            (Some(config), Some(state)) => {
                let reuse = self.data.configuration.as_ref() == Some(config) && self.controller.is_some();
                let mut controller = if reuse {
                    self.controller.take().expect("checked above")
                } else {
                    let mission = config.mission.as_ref().map(Mission::from);
                    Controller::new(&config.gains, mission.as_ref()).map_err(|e| {
                        Failure::error(format!(
                            "fmi2SetFMUstate: the saved configuration no longer validates: {e}"
                        ))
                    })?
                };
                controller.set_state(state);
                Some(controller)
            }
            (None, None) => None,
            _ => {
                return Err(Failure::error(
                    "fmi2SetFMUstate: inconsistent FMU state (configuration and controller state must come together)",
                ))
            }
        };
        self.data = data;
        self.controller = controller;
        self.logger.event(&format!(
            "FMU state restored: state {}, time {} s",
            self.data.machine.name(),
            self.data.time
        ));
        Ok(Status::Ok)
    }

    pub fn time(&self) -> f64 {
        self.data.time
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

/// The enumeration names, for messages and documentation.
pub fn enumeration_summary() -> String {
    let list = |ty: &vars::EnumType| {
        ty.items
            .iter()
            .enumerate()
            .map(|(i, (n, _))| format!("{} = {n}", i + 1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{}: {}; {}: {}",
        CONTROLLER_KIND_TYPE.name,
        list(&CONTROLLER_KIND_TYPE),
        REFERENCE_SOURCE_TYPE.name,
        list(&REFERENCE_SOURCE_TYPE)
    )
}

/// Used by `Model::resolve_file` and the FFI layer.
pub fn resources_from_uri(uri: &str) -> Option<PathBuf> {
    crate::uri::file_uri_to_path(uri).filter(|p: &PathBuf| Path::new(p).is_absolute())
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    struct Capture(Arc<Mutex<Vec<LogCategory>>>);

    impl LogSink for Capture {
        fn log(&self, _status: Status, category: LogCategory, _message: &str) {
            self.0.lock().unwrap().push(category);
        }
    }

    /// Which categories get through after `set_debug_logging(on, names)` on a logger created with
    /// `logging_on`, when one message of every category is logged.
    fn passed(logging_on: bool, on: bool, names: &[&str]) -> Vec<LogCategory> {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut logger = Logger::new(Some(Box::new(Capture(seen.clone()))), logging_on);
        logger.set_debug_logging(on, names).unwrap();
        for c in [
            LogCategory::Events,
            LogCategory::StatusWarning,
            LogCategory::StatusError,
            LogCategory::StatusFatal,
        ] {
            logger.log(Status::Ok, c, "m");
        }
        let out = seen.lock().unwrap().clone();
        out
    }

    #[test]
    fn every_input_has_its_own_slot() {
        let mut slots: Vec<usize> = vars::variables()
            .iter()
            .filter_map(|v| match v.role {
                Role::Input(input) => Some(input.slot()),
                _ => None,
            })
            .collect();
        slots.sort();
        assert_eq!(slots, (0..N_INPUTS).collect::<Vec<_>>());
    }

    #[test]
    fn set_debug_logging_follows_fmi_2_0_5_section_2_1_5() {
        use LogCategory::*;
        assert_eq!(
            passed(true, true, &[]),
            [Events, StatusWarning, StatusError, StatusFatal]
        );
        assert_eq!(
            passed(true, false, &[]),
            [StatusError, StatusFatal],
            "errors always pass"
        );
        assert_eq!(
            passed(true, true, &["logEvents"]),
            [Events, StatusError, StatusFatal]
        );
        assert_eq!(
            passed(false, true, &["logStatusWarning"]),
            [StatusWarning, StatusError, StatusFatal]
        );
        assert_eq!(
            passed(true, false, &["logEvents"]),
            [StatusWarning, StatusError, StatusFatal]
        );
        assert_eq!(
            passed(false, true, &["logAll"]),
            [Events, StatusWarning, StatusError, StatusFatal]
        );
        assert_eq!(passed(true, false, &["logAll"]), [StatusError, StatusFatal]);
        let mut logger = Logger::new(None, true);
        assert!(logger.set_debug_logging(true, &["logNope"]).is_err());
    }
}
