//! One FMU instance as safe Rust: the model data, the state machine, configuration, stepping, get/set and
//! snapshots. What the calls mean is documented once, in fmu/README.md ("Semantics").
//!
//! The FFI layer (`ffi.rs`) only converts pointers to slices and strings and calls in here, so the whole
//! behaviour is testable without C.
use funnel_mrac::controller::{ControllerState, StepOutput};
use funnel_mrac::{Airframe, ConfigError, Controller, ControllerKind, Gains, Mission, ReferenceInput};
use serde::{Deserialize, Serialize};
use strum::VariantArray;

use crate::clock::{sub_ticks, times_match, MAX_COMMUNICATION_STEP, MAX_TICK, MAX_TICKS_PER_STEP};
use crate::flat::{first_non_finite, flatten, FlatOutputs};
use crate::logging::{bail, fail, Failure, FmiResult, Logger, Status};
use crate::machine::{allowed, Func, MachineState};
use crate::resources::{config_failure, step_failure, Resources};
use crate::values::{InputValues, Parameters};
use crate::vars::{self, GainParameter, ReferenceSource, Role, DEFAULT_STEP_SIZE};

/// The configuration in force: what the controller was built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    pub gains: Gains,
    pub airframe: Airframe,
    pub mission: Option<Mission>,
    pub reference: ReferenceSource,
    /// The declared latency, s (parameter `latency`).
    pub latency: f64,
}

impl Configuration {
    /// The controller this configuration describes, at t = 0.
    fn controller(&self) -> Result<Controller, ConfigError> {
        Controller::new(&self.gains, &self.airframe, self.mission.as_ref())?.with_latency(self.latency)
    }
}

/// Everything that makes up the instance's model state (and therefore an FMU state snapshot); the
/// default is the instantiated state with every start value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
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
    /// Set once a communication step beyond [`MAX_COMMUNICATION_STEP`](crate::clock::MAX_COMMUNICATION_STEP) was logged; cleared by fmi2Reset.
    pub long_step_warned: bool,
}

/// A saved FMU state: a full copy of the model data, its `controller_state` filled in.
pub type Snapshot = ModelData;

/// Which FMI interface an instance was created through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    Fmi2,
    /// FMI 3.0 Co-Simulation; `event_mode_used` as given to fmi3InstantiateCoSimulation.
    Fmi3 {
        event_mode_used: bool,
    },
}

/// One FMU instance.
pub struct Model {
    pub resources: Resources,
    pub logger: Logger,
    pub data: ModelData,
    /// Boxed: an unboxed `None` leaves the controller's ~3.7 KB uninitialised, and LLVM tests a field of it
    /// before the niche when dropping the old value (memcheck: "conditional jump depends on uninitialised
    /// value" in every fmi2SetInteger, issue 11 finding 1); a null pointer is the whole of a boxed `None`.
    controller: Option<Box<Controller>>,
    /// `data.output` flattened for fmi2GetReal; `Some` exactly when `data.output` is.
    pub(crate) flat: Option<FlatOutputs>,
    pub interface: Interface,
    /// FMI 3.0 Event Mode: the importer activated the clock `tick`, so the outputs are the tick at the current
    /// time from the inputs now set (computed when read, again after any input is set).
    tick_active: bool,
    /// The controller's spare buffer holds the tick at the current time, prepared in Event Mode from the
    /// inputs still set, with dt = one tick: the next fmi3DoStep of one tick adopts it instead of computing it
    /// again. Cleared by any input set; never part of an FMU state.
    preview: bool,
}

impl Model {
    pub fn new(resources: Resources, logger: Logger) -> Self {
        Self::with_interface(resources, logger, Interface::Fmi2)
    }

    pub fn with_interface(resources: Resources, logger: Logger, interface: Interface) -> Self {
        Self {
            resources,
            logger,
            data: ModelData::default(),
            controller: None,
            flat: None,
            interface,
            tick_active: false,
            preview: false,
        }
    }

    fn event_mode_used(&self) -> bool {
        self.interface
            == Interface::Fmi3 {
                event_mode_used: true,
            }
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
        if allowed(func, self.data.machine) {
            Ok(())
        } else if self.data.machine == MachineState::Fatal {
            Err(Failure {
                status: Status::Fatal,
                message: format!("{name}: the instance had a fatal error; only fmi2FreeInstance is allowed"),
            })
        } else {
            Err(fail!(
                "{name}: illegal call sequence: not allowed in state {}",
                self.data.machine
            ))
        }
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> FmiResult {
        if !start.is_finite() {
            bail!("fmi2SetupExperiment: startTime must be finite, got {start}");
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                bail!("fmi2SetupExperiment: stopTime must be finite and >= startTime ({start}), got {stop}");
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
        self.data.machine = if self.event_mode_used() {
            MachineState::EventMode
        } else {
            MachineState::StepComplete
        };
        status = status.max(self.check_constraint());
        let c = self.data.configuration.as_ref().expect("configured above");
        self.logger.event(&format!(
            "initialized: controller = {}, reference = {}, yaw_reference = {}, start time {} s",
            c.gains.controller.name(),
            c.reference,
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
        self.data = ModelData::default();
        self.controller = None;
        self.flat = None;
        (self.tick_active, self.preview) = (false, false);
        self.logger.event("reset to the instantiated state");
        Ok(Status::Ok)
    }

    // ---------------------------------------------------------------------------------------------
    // FMI 3.0 Event Mode (fmu/README.md, "FMI 3.0"): the tick at time t can be computed in the event at t, so
    // that the importer reads the thrusts from the measurements it just set; fmi3DoStep(t, h) then flies the
    // step exactly as fmi2DoStep does (adopting the tick already computed when it is the same one).

    pub fn enter_event_mode(&mut self, function: &str) -> FmiResult {
        if !self.event_mode_used() {
            bail!("{function}: the instance was instantiated with eventModeUsed = false, so it has no Event Mode");
        }
        self.data.machine = MachineState::EventMode;
        Ok(Status::Ok)
    }

    pub fn enter_step_mode(&mut self) -> FmiResult {
        self.tick_active = false;
        self.data.machine = MachineState::StepComplete;
        Ok(Status::Ok)
    }

    /// fmi3SetClock of `tick`: activating it makes the outputs the tick at the current time.
    pub fn set_tick(&mut self, active: bool) -> FmiResult {
        if active && !self.tick_active {
            self.clear_output();
        }
        self.tick_active = active;
        Ok(Status::Ok)
    }

    /// fmi3UpdateDiscreteStates: computes the active tick (its outputs stay readable) and deactivates the clock.
    pub fn update_discrete_states(&mut self, function: &str) -> FmiResult {
        if self.tick_active {
            self.output_source(function)?;
            self.tick_active = false;
        }
        Ok(Status::Ok)
    }

    /// The tick at the current time from the inputs set, prepared (not committed) with dt = one tick.
    fn preview_tick(&mut self, function: &str) -> FmiResult<()> {
        let (measurement, reference) = (self.data.inputs.measurement(), self.reference_input());
        let controller = self
            .controller
            .as_mut()
            .expect("Event Mode implies a configured controller");
        let output = controller
            .prepare(&measurement, &reference, MAX_TICK)
            .map_err(|e| step_failure(function, &e))?;
        let flat = flatten(&output);
        if let Some((name, x)) = first_non_finite(&flat) {
            bail!(
                "{function}: the tick at t = {} s computes a non-finite `{name}` ({x}) from the inputs set (are the \
                 inputs far outside any flight?)",
                self.data.time
            );
        }
        (self.data.output, self.flat, self.preview) = (Some(output), Some(flat), true);
        Ok(())
    }

    // ---------------------------------------------------------------------------------------------
    // Configuration

    /// Builds the controller from the parameters and files, once per set of parameter values.
    fn ensure_configured(&mut self) -> FmiResult {
        if self.controller.is_some() {
            return Ok(Status::Ok);
        }
        let mut status = Status::Ok;
        let p = self.data.parameters.clone();
        let kind = p.controller.value;
        let (mut gains, source) = self.resources.load_gains(&p, kind, &self.logger)?;
        if p.controller.set_by_master {
            gains.controller = kind;
        }
        if p.yaw_reference.set_by_master {
            gains.yaw_reference = p.yaw_reference.value;
        }
        for g in GainParameter::VARIANTS.iter().copied() {
            let o = p.gains[g as usize];
            if !o.set_by_master {
                continue;
            }
            let applies = g == GainParameter::VehicleMass || gains.controller == ControllerKind::Funnel;
            if !(applies && g.write(&mut gains, o.value)) {
                self.logger.status_warning(&format!(
                    "parameter {} = {} is ignored: controller = {} has no funnel",
                    g,
                    o.value,
                    gains.controller.name()
                ));
                status = Status::Warning;
            }
        }
        let reference = p.reference;
        let mission = match reference {
            ReferenceSource::Mission => Some(self.resources.load_mission(&p, &self.logger)?),
            ReferenceSource::External => {
                if !p.mission_file.is_empty() {
                    self.logger.status_warning(&format!(
                        "parameter mission_file = \"{}\" is ignored: reference = external",
                        p.mission_file
                    ));
                    status = Status::Warning;
                }
                None
            }
        };
        let airframe = self.resources.load_airframe(&self.logger)?;
        let configuration = Configuration {
            gains,
            airframe,
            mission,
            reference,
            latency: p.latency,
        };
        let controller = configuration
            .controller()
            .map_err(|e| config_failure(&p, &e, &source))?;
        self.logger.event(&format!(
            "configured controller = {} from {source}, latency = {} s",
            configuration.gains.controller.name(),
            configuration.latency
        ));
        self.data.configuration = Some(configuration);
        self.controller = Some(Box::new(controller));
        Ok(status)
    }

    /// From stepComplete on, parameters read back the configuration in force (in initialization mode they
    /// still read what was set, or the start value).
    fn publish_values_in_force(&mut self) {
        let gains = &self.data.configuration.as_ref().expect("configured").gains;
        let params = &mut self.data.parameters;
        params.controller.value = gains.controller;
        params.yaw_reference.value = gains.yaw_reference;
        for g in GainParameter::VARIANTS.iter().copied() {
            if let Some(x) = g.read(gains) {
                params.gains[g as usize].value = x;
            }
        }
    }

    fn reference_input(&self) -> ReferenceInput {
        match self.data.parameters.reference {
            ReferenceSource::Mission => ReferenceInput::Mission,
            ReferenceSource::External => ReferenceInput::External(self.data.inputs.external_reference()),
        }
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
            .map_err(|e| step_failure("initial outputs", &e))?;
        let flat = flatten(&output);
        if let Some((name, x)) = first_non_finite(&flat) {
            bail!("initial outputs: the first tick computes a non-finite `{name}` ({x}) from the inputs set");
        }
        self.data.output = Some(output);
        self.flat = Some(flat);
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
            let warn = self.data.parameters.warn_on_violation;
            let message = format!(
                "funnel constraint violated at t = {} s: H = {h} <= 0 (error eᵀMe = {}, diameter = {}); \
                 reported once per run",
                self.data.start_time + out.diagnostics.time,
                out.diagnostics.weighted_error,
                out.diagnostics.diameter
            );
            if !warn {
                self.logger.event(&message);
                return Status::Ok;
            }
            self.logger.status_warning(&message);
            return Status::Warning;
        }
        Status::Ok
    }

    pub fn do_step(&mut self, tc: f64, h: f64) -> FmiResult {
        if !(h.is_finite() && h > 0.0) {
            bail!("fmi2DoStep: communicationStepSize must be finite and > 0, got {h}");
        }
        // Found by fmu/tests/fuzz.rs: an accepted step ending at t = inf left a state fmi2SetFMUstate refuses.
        if !(tc + h).is_finite() {
            bail!("fmi2DoStep: the step from {tc} by {h} s would end at a non-finite time");
        }
        if !times_match(tc, self.data.time) {
            bail!(
                "fmi2DoStep: currentCommunicationPoint {tc} does not match the FMU's time {}; \
                 each step must start where the previous one ended",
                self.data.time
            );
        }
        if let Some(stop) = self.data.stop_time {
            if tc + h > stop && !times_match(tc + h, stop) {
                bail!(
                    "fmi2DoStep: the step [{tc}, {}] goes beyond stopTime {stop} given to fmi2SetupExperiment",
                    tc + h
                );
            }
        }
        let measurement = self.data.inputs.measurement();
        let reference = self.reference_input();
        let ticks = sub_ticks(h);
        if ticks > MAX_TICKS_PER_STEP {
            bail!(
                "fmi2DoStep: communicationStepSize {h} s would take {:.3e} controller ticks of {MAX_TICK} s with \
                 the inputs held; one step may take at most {MAX_TICKS_PER_STEP}. Use a communication step of at \
                 most {MAX_COMMUNICATION_STEP} s (fmu/README.md, \"The communication step\")",
                h / MAX_TICK
            );
        }
        let dt = h / ticks as f64;
        const CONFIGURED: &str = "stepComplete implies a configured controller";
        // A refused step has no side effects: state, outputs and the warning latch are as before it. A
        // one-tick step commits nothing before its checks pass; only longer ones need a copy to roll back to.
        let rollback = (ticks > 1).then(|| {
            let state = self.controller.as_ref().expect(CONFIGURED).state().clone();
            (state, self.data.output, self.flat, self.data.constraint_warned)
        });
        let mut status = Status::Ok;
        // The tick Event Mode computed from these inputs at this time is this step's, if the step is one tick.
        let previewed = std::mem::take(&mut self.preview) && ticks == 1 && dt == MAX_TICK;
        for tick in 0..ticks {
            let controller = self.controller.as_mut().expect(CONFIGURED);
            if previewed && controller.commit() {
                status = status.max(self.check_constraint());
                continue;
            }
            // The tick waits in the controller's spare buffer until its outputs pass the check.
            let failure = match controller.prepare(&measurement, &reference, dt) {
                Ok(output) => {
                    let flat = flatten(&output);
                    let failure = first_non_finite(&flat).map(|(name, x)| {
                        let t = tc + tick as f64 * dt;
                        fail!(
                            "fmi2DoStep: the tick at t = {t} s computes a non-finite `{name}` ({x}); the step \
                             is refused and the outputs keep their last finite values (are the inputs far \
                             outside any flight?)"
                        )
                    });
                    if failure.is_none() {
                        controller.commit();
                        (self.data.output, self.flat) = (Some(output), Some(flat));
                    }
                    failure
                }
                Err(e) => Some(step_failure("fmi2DoStep", &e)),
            };
            if let Some(failure) = failure {
                if let Some((state, output, flat, warned)) = rollback {
                    self.controller.as_mut().expect(CONFIGURED).set_state(state);
                    (self.data.output, self.flat, self.data.constraint_warned) = (output, flat, warned);
                }
                return Err(failure);
            }
            status = status.max(self.check_constraint());
        }
        // Adopting the master's clock keeps the time-match check free of accumulated rounding.
        self.data.time = tc + h;
        let long = h > MAX_COMMUNICATION_STEP && !times_match(h, MAX_COMMUNICATION_STEP);
        if long && !std::mem::replace(&mut self.data.long_step_warned, true) {
            self.logger.warning(&format!(
                "fmi2DoStep: communicationStepSize {h} s is longer than {MAX_COMMUNICATION_STEP} s, the longest the \
                 loop tolerates (fmu/README.md, \"The communication step\"): flown as {ticks} ticks of {dt} s with \
                 the inputs held, it may diverge; use a communication step of at most {MAX_COMMUNICATION_STEP} s \
                 ({MAX_TICK} s is the design rate). Reported once per run"
            ));
        }
        Ok(status)
    }

    /// A parameter changed: the controller must be rebuilt and the outputs recomputed.
    pub(crate) fn invalidate_configuration(&mut self) {
        self.controller = None;
        self.data.configuration = None;
        self.clear_output();
    }

    /// An input was set: a tick prepared in Event Mode is stale, and with the clock active (or in
    /// initialization mode) the outputs are recomputed when next read.
    pub(crate) fn input_changed(&mut self) {
        self.preview = false;
        if self.tick_active || self.data.machine == MachineState::InitializationMode {
            self.clear_output();
        }
    }

    /// The outputs are recomputed when next read.
    pub(crate) fn clear_output(&mut self) {
        (self.data.output, self.flat) = (None, None);
    }

    /// Outputs need a computed tick; in initialization mode it is computed on demand.
    pub(crate) fn output_source(&mut self, function: &str) -> FmiResult<&StepOutput> {
        if self.data.machine == MachineState::InitializationMode {
            self.ensure_initial_output()?;
        }
        // In Event Mode the outputs are cleared only by activating the tick (or an input set while it is active):
        // they are that tick's, even if the clock was deactivated before they were read.
        if self.data.machine == MachineState::EventMode && self.data.output.is_none() {
            self.preview_tick(function)?;
        }
        self.data.output.as_ref().ok_or_else(|| {
            fail!(
                "{function}: outputs are not available in state {}: nothing was computed yet",
                self.data.machine
            )
        })
    }

    // ---------------------------------------------------------------------------------------------
    // FMU state

    pub fn snapshot(&self) -> Snapshot {
        let mut data = self.data.clone();
        data.controller_state = self.controller.as_ref().map(|c| c.state().clone());
        data
    }

    /// Restores a snapshot; the controller is rebuilt only when its configuration differs.
    pub fn restore(&mut self, snapshot: &Snapshot) -> FmiResult {
        validate_restored(snapshot)?;
        if snapshot.machine == MachineState::EventMode && !self.event_mode_used() {
            bail!(
                "fmi2SetFMUstate: the state is refused: it was saved in eventMode, which this instance does not \
                 have (FMI 3.0 with eventModeUsed = true only)"
            );
        }
        (self.tick_active, self.preview) = (false, false);
        let mut data = snapshot.clone();
        let state = data.controller_state.take();
        let controller = match (&data.configuration, state) {
            (Some(config), Some(state)) => {
                let reuse = self.data.configuration.as_ref() == Some(config) && self.controller.is_some();
                let mut controller = if reuse {
                    self.controller.take().expect("checked above")
                } else {
                    Box::new(config.controller().map_err(|e| {
                        fail!(
                            "fmi2SetFMUstate: the saved configuration no longer validates: {e}"
                        )
                    })?)
                };
                if let Err(e) = controller.restore_state(state) {
                    if reuse {
                        self.controller = Some(controller);
                    }
                    bail!("fmi2SetFMUstate: the state is refused: its controller state breaks {e}");
                }
                Some(controller)
            }
            (None, None) => None,
            _ => {
                return Err(Failure::error(
                    "fmi2SetFMUstate: inconsistent FMU state (configuration and controller state must come together)",
                ))
            }
        };
        self.flat = data.output.as_ref().map(flatten);
        self.data = data;
        self.controller = controller;
        self.logger.event(&format!(
            "FMU state restored: state {}, time {} s",
            self.data.machine, self.data.time
        ));
        Ok(Status::Ok)
    }
}

/// A restored state is checked like the inputs it carries: finite times, a time the instance can continue
/// from (in [startTime, stopTime], the controller's matching it), every Real input and the `latency` parameter
/// finite and within its declared range, and finite outputs. (An enumeration value that is no item does not decode; the controller
/// state's own invariants are the core's to check: `ControllerState::validate`, called by `Model::restore`.)
pub fn validate_restored(data: &ModelData) -> FmiResult<()> {
    let fail = |what: String| Err(fail!("fmi2SetFMUstate: the state is refused: {what}"));
    for (what, t) in [("time", data.time), ("startTime", data.start_time)] {
        if !t.is_finite() {
            return fail(format!("its {what} is {t}"));
        }
    }
    if let Some(stop) = data
        .stop_time
        .filter(|s| !(s.is_finite() && *s >= data.start_time))
    {
        return fail(format!("its stopTime is {stop}"));
    }
    // The time must be one the instance can continue from: in [startTime, stopTime], and the controller's
    // (the mission is sampled at it) the time elapsed since startTime.
    let (t, t0) = (data.time, data.start_time);
    if t < t0 && !times_match(t, t0) {
        return fail(format!("its time {t} s is before its startTime {t0} s"));
    }
    if let Some(stop) = data.stop_time.filter(|stop| t > *stop && !times_match(t, *stop)) {
        return fail(format!("its time {t} s is beyond its stopTime {stop} s"));
    }
    if let Some(ct) = data.controller_state.as_ref().map(|c| c.time) {
        // The controller sums its ticks while the instance adopts the master's clock at every step (accepted
        // within 1e-9 relative): rounding lets them drift apart, by far less than 1e-6 of the time.
        const CLOCK_TOLERANCE: f64 = 1e-6;
        if (t0 + ct - t).abs() > CLOCK_TOLERANCE * t.abs().max(ct.abs()).max(MAX_TICK) {
            return fail(format!(
                "its controller time {ct} s must equal the communication time minus startTime ({} s)",
                t - t0
            ));
        }
    }
    for v in vars::variables() {
        let (what, x) = match v.role {
            Role::Input(i) => ("input", data.inputs.0[i as usize]),
            Role::Latency => ("parameter", data.parameters.latency),
            _ => continue,
        };
        if !x.is_finite() || v.range.is_some_and(|(lo, hi)| !(lo..=hi).contains(&x)) {
            return fail(format!(
                "{what} `{}` = {x} is not finite or outside its declared range",
                v.name
            ));
        }
    }
    if let Some((name, x)) = data
        .output
        .as_ref()
        .and_then(|out| first_non_finite(&flatten(out)))
    {
        return fail(format!("output `{name}` = {x}"));
    }
    Ok(())
}
