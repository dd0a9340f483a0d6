//! The flight pipeline of any airframe as one object: measurement in, motor thrusts and diagnostics out.
//!
//! Per tick (reference §3): sample the user trajectory, run the outer MRAC loop (with the funnel when
//! selected), apply the safety mechanism, extract thrust and roll/pitch references, differentiate them,
//! run the inner rate MRAC loop, allocate to the airframe's motors and saturate. All states advance together
//! by forward Euler with the caller's step h (the reference's "RK4" is Euler in fact, quirk 7).
use nalgebra::{DMatrix, Matrix3, Matrix6, Matrix6x3, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

pub use crate::adaptive::{AdaptiveGains, GainNorms, ProjectionFlags};
pub use crate::differentiator::DifferentiatorState;
pub use crate::funnel::EtaCase;

use crate::adaptive::AdaptiveLaw;
use crate::airframe::Airframe;
use crate::attitude::{
    euler_from_rotation, euler_rate_matrix, euler_rate_matrix_derivative, rotation_from_quaternion,
    thrust_and_tilt_reference, wrap_angle,
};
use crate::config::{Check, ControllerKind, Gains};
use crate::differentiator::Differentiator;
use crate::error::ConfigError;
use crate::funnel::{Funnel, FunnelConstraint};
use crate::latency::{CommandHistory, Predictor};
use crate::lyapunov::{max_real_eigenvalue, solve_continuous_lyapunov};
pub use crate::measurement::Measurement;
use crate::mixer::Mixer;
use crate::motors::MotorValues;
use crate::safety::SafetyMechanism;
use crate::symmetric::symmetric_positive_definite;
use crate::trajectory::{Mission, Trajectory, TrajectorySample};
use crate::yaw::{mission_sample, YawReference, YawShaperState, YawTargetKind};

mod state_check;

/// A user trajectory supplied from outside instead of the mission (FMU parameter `reference = external`).
/// Yaw rate and acceleration are taken as zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ExternalReference {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub yaw: f64,
}

/// Where the user trajectory of this tick comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReferenceInput {
    /// Sample the mission trajectory the controller was built with at its internal time.
    Mission,
    External(ExternalReference),
}

/// Everything a user wants to plot or check about one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Controller time at the start of the tick, s.
    pub time: f64,
    /// Reference-model state x_ref = [p_ref; v_ref].
    pub x_ref: Vector6<f64>,
    /// The user trajectory sample of this tick.
    pub user: TrajectorySample,
    /// e = x − x_ref.
    pub error: Vector6<f64>,
    pub error_norm: f64,
    /// ‖[p; v] − [p_user; v_user]‖, the reference simulator's plotted "tracking error".
    pub user_error_norm: f64,
    /// eᵀMe (0 without funnel).
    pub weighted_error: f64,
    /// Funnel diameter η_max − η² (1 without funnel).
    pub diameter: f64,
    pub eta: f64,
    pub eta_dot: f64,
    pub eta_case: EtaCase,
    /// ξ of eq. (18).
    pub xi: f64,
    /// λ_sat of eq. (13) (selected form).
    pub lambda_sat: f64,
    /// σ_nom of eq. (12).
    pub sigma_nom: f64,
    /// H(t, e) of eq. (9) (1 without funnel).
    pub constraint: f64,
    /// V_e of eq. (15).
    pub v_e: f64,
    /// Dead-zone factor μ(‖e‖) of eq. (21), outer loop.
    pub dead_zone: f64,
    pub outer_projection: ProjectionFlags,
    pub inner_projection: ProjectionFlags,
    pub outer_gain_norms: GainNorms,
    pub inner_gain_norms: GainNorms,
    /// μ_PD, μ_ad, μ_raw = μ_PD + μ_ad, and μ after the safety mechanism (NED, N, gravity excluded).
    pub mu_pd: Vector3<f64>,
    pub mu_ad: Vector3<f64>,
    pub mu_raw: Vector3<f64>,
    pub mu: Vector3<f64>,
    /// The safety mechanism's scale t ∈ (0, 1].
    pub safety_scale: f64,
    /// Measured (φ, θ, ψ) and their references, rad.
    pub attitude: Vector3<f64>,
    pub attitude_ref: Vector3<f64>,
    /// ω_ref of the rate reference model, rad/s.
    pub rate_ref: Vector3<f64>,
}

/// The result of one tick: what goes to the motors, and why.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepOutput {
    /// Per-motor thrust after saturation, N (the airframe's motor order, reference §2.2 for the X8).
    pub motor_thrust: MotorValues,
    /// The mixer's output before saturation, N.
    pub motor_requested: MotorValues,
    /// Normalized command 0–1 from the airframe's thrust→command polynomial (reference §2.4).
    pub motor_command: MotorValues,
    /// u1, N.
    pub thrust: f64,
    /// (u2, u3, u4), FRD, N·m.
    pub moment: Vector3<f64>,
    pub diagnostics: Diagnostics,
}

/// Outer-loop state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OuterState {
    /// x_ref = [p_ref; v_ref].
    pub x_ref: Vector6<f64>,
    /// ∫(p_ref − p_user) dt of the reference command.
    pub command_integral: Vector3<f64>,
    pub gains: AdaptiveGains<Matrix6x3<f64>, Matrix3<f64>, Matrix6x3<f64>>,
    /// e of the previous tick, for the backward difference ė; `None` before the first tick (ė_0 = 0, quirk 8).
    pub previous_error: Option<Vector6<f64>>,
}

/// Inner-loop state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InnerState {
    /// ∫e_η dt of the angle loop.
    pub angle_error_integral: Vector3<f64>,
    /// ω_ref of the rate reference model.
    pub rate_ref: Vector3<f64>,
    /// ∫(ω_ref − ω_cmd) dt.
    pub rate_ref_integral: Vector3<f64>,
    /// ∫e_rot dt of the rate baseline.
    pub rate_error_integral: Vector3<f64>,
    pub gains: AdaptiveGains<Matrix3<f64>, Matrix3<f64>, nalgebra::Matrix6x3<f64>>,
}

/// The whole controller state, advanced once per tick.
///
/// Serialized by hand (below) only so that `commands` is left out of human-readable formats while it is empty:
/// a state without latency compensation writes the JSON it wrote before the field existed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ControllerState {
    /// Controller time, s.
    pub time: f64,
    pub outer: OuterState,
    /// η of the funnel; `None` for the classical and baseline laws.
    pub eta: Option<f64>,
    /// Eigenvector of λ_sat's λ_min at the last tick, the warm start of the next (`None`: full solve).
    pub lambda_sat_eigenvector: Option<Vector6<f64>>,
    pub inner: InnerState,
    pub roll_ref_differentiator: DifferentiatorState,
    pub pitch_ref_differentiator: DifferentiatorState,
    /// Last yaw reference, held while the horizontal speed is ~0 (reference §10.4).
    pub held_yaw: f64,
    /// The smooth yaw reference's offset (unused with `tangent_step`).
    pub yaw_shaper: YawShaperState,
    /// The commands issued during the declared latency, newest first (empty without latency compensation).
    #[serde(default)]
    pub commands: CommandHistory,
}

impl Serialize for ControllerState {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        // Compact formats (the FMU state's bincode) are not self-describing: every field is always written.
        let commands = !(serializer.is_human_readable() && self.commands.is_empty());
        let mut s = serializer.serialize_struct("ControllerState", 10 + usize::from(commands))?;
        s.serialize_field("time", &self.time)?;
        s.serialize_field("outer", &self.outer)?;
        s.serialize_field("eta", &self.eta)?;
        s.serialize_field("lambda_sat_eigenvector", &self.lambda_sat_eigenvector)?;
        s.serialize_field("inner", &self.inner)?;
        s.serialize_field("roll_ref_differentiator", &self.roll_ref_differentiator)?;
        s.serialize_field("pitch_ref_differentiator", &self.pitch_ref_differentiator)?;
        s.serialize_field("held_yaw", &self.held_yaw)?;
        s.serialize_field("yaw_shaper", &self.yaw_shaper)?;
        if commands {
            s.serialize_field("commands", &self.commands)?;
        } else {
            s.skip_field("commands")?;
        }
        s.end()
    }
}

/// Why a tick was refused; the state is left as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("measurement `{field}` is not finite ({value})")]
    NonFinite { field: &'static str, value: f64 },
    #[error("attitude quaternion has norm {norm}; expected a unit quaternion (w, x, y, z)")]
    BadQuaternion { norm: f64 },
    #[error("step size h = {h} s must be finite and > 0")]
    BadStep { h: f64 },
    #[error("reference = mission, but the controller was built without a mission")]
    NoMission,
}

/// What the outer loop gives the rest of the tick.
struct OuterLoop {
    e: Vector6<f64>,
    e_dot: Vector6<f64>,
    mu_pd: Vector3<f64>,
    mu_ad: Vector3<f64>,
    mu_raw: Vector3<f64>,
    constraint: FunnelConstraint,
    dead_zone: f64,
    projection: ProjectionFlags,
}

/// The safety-scaled force and the thrust and tilt references extracted from it.
struct Extraction {
    safety_scale: f64,
    mu: Vector3<f64>,
    thrust: f64,
    roll_ref: f64,
    pitch_ref: f64,
}

/// One tick of the η law.
struct FunnelUpdate {
    eta: f64,
    eta_dot: f64,
    case: EtaCase,
    xi: f64,
    lambda_sat: f64,
    eigenvector: Option<Vector6<f64>>,
    sigma_nom: f64,
    diameter: f64,
    next_eta: f64,
}

/// The inner loop's moment and what it plots.
struct InnerLoop {
    moment: Vector3<f64>,
    attitude: Vector3<f64>,
    attitude_ref: Vector3<f64>,
    projection: ProjectionFlags,
}

/// Per-motor thrusts requested by the mixer, after saturation, and as normalized commands.
struct Allocation {
    requested: MotorValues,
    thrust: MotorValues,
    command: MotorValues,
}

/// How far a measured quaternion's norm may be from 1 before the tick is refused; within it, it is normalized.
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Outer-loop parameters (reference §5) and the matrices derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct OuterParams {
    pub k_p: Vector3<f64>,
    pub k_d: Vector3<f64>,
    pub k_i: Vector3<f64>,
    /// A_ref = [[0, I], [−K_P, −K_D]] of eq. (2).
    pub a_ref: Matrix6<f64>,
    /// B_ref = [0; I/m̂].
    pub b_ref: Matrix6x3<f64>,
    /// Q and P of eq. (14).
    pub q: Matrix6<f64>,
    pub p: Matrix6<f64>,
    pub law: AdaptiveLaw<6, 3, 6>,
}

/// Inner-loop parameters (reference §8).
#[derive(Debug, Clone, PartialEq)]
pub struct InnerParams {
    pub k_p_angle: Vector3<f64>,
    pub k_i_angle: Vector3<f64>,
    pub k_p_rate: Vector3<f64>,
    pub k_i_rate: Vector3<f64>,
    pub k_p_rate_ref: Vector3<f64>,
    pub k_i_rate_ref: Vector3<f64>,
    /// P_rot of A_rotᵀP + PA_rot = −Q_rot with A_rot = −K_P,ωref.
    pub p: Matrix3<f64>,
    pub law: AdaptiveLaw<3, 3, 6>,
}

/// The controller: validated parameters, the mission trajectory, and the state.
#[derive(Debug, Clone)]
pub struct Controller {
    kind: ControllerKind,
    mass: f64,
    gravity: f64,
    inertia: Matrix3<f64>,
    outer: OuterParams,
    funnel: Option<Funnel>,
    safety: Option<SafetyMechanism>,
    differentiator: Differentiator,
    inner: InnerParams,
    mixer: Mixer,
    /// Latency compensation (beyond the paper): off unless [`Controller::with_latency`] declares a latency.
    predictor: Predictor,
    trajectory: Option<Trajectory>,
    yaw_reference: YawReference,
    state: Box<ControllerState>,
    /// The buffer [`Controller::step`] writes the next state into before it swaps it with `state`: a tick then
    /// copies neither the state nor its gain blocks (`None` only while a tick has it).
    spare: Option<Box<ControllerState>>,
    /// Whether `spare` holds the state a [`Controller::prepare`] computed from `state`, for [`Controller::commit`].
    prepared: bool,
}

fn diag3(field: &str, v: &[f64; 3], allow_zero: bool) -> Result<Vector3<f64>, ConfigError> {
    for (i, x) in v.iter().enumerate() {
        let name = format!("{field}[{i}]");
        if allow_zero {
            Check::non_negative(&name, *x)?;
        } else {
            Check::positive(&name, *x)?;
        }
    }
    Ok(Vector3::from_column_slice(v))
}

fn lyapunov6(field: &str, a: &Matrix6<f64>, q: &Matrix6<f64>) -> Result<Matrix6<f64>, ConfigError> {
    let x = solve_continuous_lyapunov(
        &DMatrix::from_column_slice(6, 6, a.as_slice()),
        &DMatrix::from_column_slice(6, 6, q.as_slice()),
    )
    .map_err(|e| ConfigError::new(field, format!("Lyapunov equation (14): {e}")))?;
    Ok(Matrix6::from_column_slice(x.as_slice()))
}

impl OuterParams {
    fn new(gains: &Gains, mass: f64) -> Result<Self, ConfigError> {
        let cfg = &gains.outer;
        let k_p = diag3("outer.k_p", &cfg.k_p, false)?;
        let k_d = diag3("outer.k_d", &cfg.k_d, false)?;
        let k_i = diag3("outer.k_i", &cfg.k_i, true)?;
        let mut a_ref = Matrix6::zeros();
        a_ref.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
        a_ref
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&Matrix3::from_diagonal(&-k_p));
        a_ref
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&Matrix3::from_diagonal(&-k_d));
        let spectral_abscissa = max_real_eigenvalue(&DMatrix::from_column_slice(6, 6, a_ref.as_slice()));
        if spectral_abscissa >= 0.0 {
            return Err(ConfigError::new(
                "outer.k_p",
                format!("A_ref must be Hurwitz, its largest eigenvalue real part is {spectral_abscissa}"),
            ));
        }
        let mut b_ref = Matrix6x3::zeros();
        b_ref
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(Matrix3::identity() / mass));
        let q = Matrix6::from_fn(|i, j| cfg.q[i][j]);
        symmetric_positive_definite("outer.q", &DMatrix::from_column_slice(6, 6, q.as_slice()), false)?;
        // Exactly symmetric from here on (a no-op for a symmetric file), so P and λ_sat's matrix are too.
        let q = (q + q.transpose()) * 0.5;
        let p = lyapunov6("outer.q", &a_ref, &q)?;
        let law = AdaptiveLaw::new(
            "outer",
            &cfg.gamma_x,
            &cfg.gamma_r,
            &cfg.gamma_theta,
            &cfg.dead_zone,
            &cfg.projection,
            &cfg.e_modification,
        )?;
        Ok(Self {
            k_p,
            k_d,
            k_i,
            a_ref,
            b_ref,
            q,
            p,
            law,
        })
    }
}

impl InnerParams {
    fn new(gains: &Gains) -> Result<Self, ConfigError> {
        let cfg = &gains.inner;
        let k_p_rate_ref = diag3("inner.k_p_rate_ref", &cfg.k_p_rate_ref, false)?;
        let q = diag3("inner.q", &cfg.q, false)?;
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            3,
            k_p_rate_ref.iter().map(|k| -k),
        ));
        let p = solve_continuous_lyapunov(
            &a,
            &DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(q.as_slice())),
        )
        .map_err(|e| ConfigError::new("inner.q", format!("Lyapunov equation for P_rot: {e}")))?;
        Ok(Self {
            k_p_angle: diag3("inner.k_p_angle", &cfg.k_p_angle, false)?,
            k_i_angle: diag3("inner.k_i_angle", &cfg.k_i_angle, true)?,
            k_p_rate: diag3("inner.k_p_rate", &cfg.k_p_rate, false)?,
            k_i_rate: diag3("inner.k_i_rate", &cfg.k_i_rate, true)?,
            k_p_rate_ref,
            k_i_rate_ref: diag3("inner.k_i_rate_ref", &cfg.k_i_rate_ref, true)?,
            p: Matrix3::from_column_slice(p.as_slice()),
            law: AdaptiveLaw::new(
                "inner",
                &cfg.gamma_x,
                &cfg.gamma_r,
                &cfg.gamma_theta,
                &cfg.dead_zone,
                &cfg.projection,
                &cfg.e_modification,
            )?,
        })
    }
}

/// `names` are the components' full names (e.g. `position.x`), so the error says which one is bad.
fn check_components(names: &[&'static str], values: &[f64]) -> Result<(), StepError> {
    match names.iter().zip(values).find(|(_, x)| !x.is_finite()) {
        Some((field, value)) => Err(StepError::NonFinite { field, value: *value }),
        None => Ok(()),
    }
}

impl Measurement {
    /// Rejects non-finite values and non-unit quaternions; returns the normalized quaternion.
    fn validated_quaternion(&self) -> Result<[f64; 4], StepError> {
        check_components(
            &["position.x", "position.y", "position.z"],
            self.position.as_slice(),
        )?;
        check_components(
            &["velocity.x", "velocity.y", "velocity.z"],
            self.velocity.as_slice(),
        )?;
        check_components(&["omega.x", "omega.y", "omega.z"], self.omega.as_slice())?;
        check_components(
            &["quaternion.w", "quaternion.x", "quaternion.y", "quaternion.z"],
            &self.quaternion,
        )?;
        let norm = self.quaternion.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(StepError::BadQuaternion { norm });
        }
        Ok(self.quaternion.map(|x| x / norm))
    }
}

impl ExternalReference {
    fn validate(&self) -> Result<(), StepError> {
        check_components(
            &[
                "reference.position.x",
                "reference.position.y",
                "reference.position.z",
            ],
            self.position.as_slice(),
        )?;
        check_components(
            &[
                "reference.velocity.x",
                "reference.velocity.y",
                "reference.velocity.z",
            ],
            self.velocity.as_slice(),
        )?;
        check_components(
            &[
                "reference.acceleration.x",
                "reference.acceleration.y",
                "reference.acceleration.z",
            ],
            self.acceleration.as_slice(),
        )?;
        check_components(&["reference.yaw"], &[self.yaw])
    }

    fn sample(&self) -> TrajectorySample {
        TrajectorySample {
            pos: self.position,
            vel: self.velocity,
            acc: self.acceleration,
            jerk: Vector3::zeros(),
            yaw: self.yaw,
            yaw_rate: 0.0,
            yaw_acc: 0.0,
        }
    }
}

impl Controller {
    /// Validates the gains (every rule of Theorem IV.1 and the pipeline) and the airframe, and builds the
    /// controller at t = 0.
    pub fn new(gains: &Gains, airframe: &Airframe, mission: Option<&Mission>) -> Result<Self, ConfigError> {
        let mass = Check::positive("vehicle.mass", gains.vehicle.mass)?;
        let gravity = Check::positive("vehicle.gravity", gains.vehicle.gravity)?;
        let inertia = Matrix3::from_fn(|i, j| gains.vehicle.inertia[i][j]);
        symmetric_positive_definite(
            "vehicle.inertia",
            &DMatrix::from_column_slice(3, 3, inertia.as_slice()),
            false,
        )?;
        let outer = OuterParams::new(gains, mass)?;
        let funnel = match (gains.controller, &gains.funnel) {
            (ControllerKind::Funnel, Some(cfg)) => Some(Funnel::new(cfg, &outer.a_ref, &outer.p, &outer.q)?),
            (ControllerKind::Funnel, None) => {
                return Err(ConfigError::new(
                    "funnel",
                    "controller = funnel needs a `funnel` section",
                ))
            }
            _ => None,
        };
        let safety = if gains.safety.enabled {
            Some(SafetyMechanism::new(&gains.safety)?)
        } else {
            None
        };
        let trajectory = mission.map(Trajectory::from_mission).transpose()?;
        let mut controller = Self {
            kind: gains.controller,
            mass,
            gravity,
            inertia,
            outer,
            funnel,
            safety,
            differentiator: Differentiator::new(&gains.differentiator)?,
            inner: InnerParams::new(gains)?,
            mixer: Mixer::new(airframe)?,
            predictor: Predictor::new(mass, gravity, inertia, airframe)?,
            trajectory,
            yaw_reference: gains.yaw_reference,
            state: Box::new(ControllerState::initial(None)),
            spare: None,
            prepared: false,
        };
        controller.reset();
        controller.spare = Some(controller.state.clone());
        Ok(controller)
    }

    /// Declares the loop's latency τ (s, 0 … [`MAX_LATENCY`](crate::latency::MAX_LATENCY)): the time from the
    /// instant a tick's measurement was taken to the instant the thrust computed from it starts to act. With
    /// τ > 0 each tick runs on the measurement predicted over τ (`crate::latency`, beyond the paper); τ = 0, the
    /// default, is the paper's controller bit for bit. A configuration: the controller restarts at t = 0.
    pub fn with_latency(mut self, latency: f64) -> Result<Self, ConfigError> {
        self.predictor.set_latency(latency)?;
        self.reset();
        if let Some(spare) = self.spare.as_mut() {
            spare.commands.clear();
        }
        Ok(self)
    }

    /// The declared latency τ, s.
    pub fn latency(&self) -> f64 {
        self.predictor.latency()
    }

    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    pub fn yaw_reference(&self) -> YawReference {
        self.yaw_reference
    }

    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    pub fn funnel(&self) -> Option<&Funnel> {
        self.funnel.as_ref()
    }

    pub fn outer_params(&self) -> &OuterParams {
        &self.outer
    }

    pub fn inner_params(&self) -> &InnerParams {
        &self.inner
    }

    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// Replaces the state (FMU state restore). The caller guarantees it came from a controller with the same gains.
    pub fn set_state(&mut self, state: ControllerState) {
        self.prepared = false;
        *self.state = state;
    }

    /// Back to t = 0 with the initial state.
    pub fn reset(&mut self) {
        self.set_state(ControllerState::initial(
            self.funnel.as_ref().map(|f| f.eta_initial),
        ));
    }

    /// Computes the tick's output and the next state without committing it.
    pub fn evaluate(
        &self,
        measurement: &Measurement,
        reference: &ReferenceInput,
        h: f64,
    ) -> Result<(StepOutput, ControllerState), StepError> {
        let mut next = (*self.state).clone();
        let output = self.tick(measurement, reference, h, &mut next)?;
        Ok((output, next))
    }

    /// The tick: its output, and every field of `next` overwritten with the state advanced by h (what `next`
    /// held before is not read). On `Err`, returned before any computation, `next` is untouched.
    fn tick(
        &self,
        measurement: &Measurement,
        reference: &ReferenceInput,
        h: f64,
        next: &mut ControllerState,
    ) -> Result<StepOutput, StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::BadStep { h });
        }
        let quaternion = measurement.validated_quaternion()?;
        let mut held_yaw = self.state.held_yaw;
        let (mut user, yaw_kind) = match reference {
            ReferenceInput::Mission => {
                let trajectory = self.trajectory.as_ref().ok_or(StepError::NoMission)?;
                mission_sample(trajectory, self.state.time, &mut held_yaw)
            }
            ReferenceInput::External(external) => {
                external.validate()?;
                (external.sample(), YawTargetKind::Input)
            }
        };
        // Latency compensation (beyond the paper): the tick acts on the state at the instant its thrust will act.
        let predicted;
        let (measurement, quaternion) = if self.predictor.is_active() {
            let measured = Measurement {
                quaternion,
                ..*measurement
            };
            predicted = self.predictor.predict(&measured, &self.state.commands);
            (&predicted, predicted.quaternion)
        } else {
            (measurement, quaternion)
        };
        let rotation = rotation_from_quaternion(&quaternion);
        // The yaw shaper and the inner loop both need them: three libm calls, taken once.
        let attitude = euler_from_rotation(&rotation);
        let mut yaw_shaper = self.state.yaw_shaper;
        self.yaw_reference
            .apply(&mut yaw_shaper, &mut user, yaw_kind, attitude.z, h);
        let outer = self.outer_loop(measurement, &rotation, &user, h, &mut next.outer);
        let extraction = self.extract_thrust_and_tilt(&outer.mu_raw, user.yaw);
        let funnel = self.funnel_update(&outer, extraction.thrust, h);
        let inner = self.inner_loop(measurement.omega, &attitude, &extraction, &user, h, next);
        let allocation = self.allocate(extraction.thrust, &inner.moment);
        if self.predictor.is_active() {
            self.predictor
                .record(&self.state.commands, &mut next.commands, h, &allocation.thrust);
        } else if !next.commands.is_empty() {
            next.commands.clear();
        }

        let state = &self.state.outer;
        let (p, v) = (measurement.position, measurement.velocity);
        let user_x = Vector6::new(
            user.pos.x, user.pos.y, user.pos.z, user.vel.x, user.vel.y, user.vel.z,
        );
        let diag = Diagnostics {
            time: self.state.time,
            x_ref: state.x_ref,
            user,
            error: outer.e,
            error_norm: outer.e.norm(),
            user_error_norm: (Vector6::new(p.x, p.y, p.z, v.x, v.y, v.z) - user_x).norm(),
            weighted_error: outer.constraint.weighted_error,
            diameter: funnel.as_ref().map_or(1.0, |f| f.diameter),
            eta: funnel.as_ref().map_or(0.0, |f| f.eta),
            eta_dot: funnel.as_ref().map_or(0.0, |f| f.eta_dot),
            eta_case: funnel.as_ref().map_or(EtaCase::Inactive, |f| f.case),
            xi: funnel.as_ref().map_or(0.0, |f| f.xi),
            lambda_sat: funnel.as_ref().map_or(0.0, |f| f.lambda_sat),
            sigma_nom: funnel.as_ref().map_or(0.0, |f| f.sigma_nom),
            constraint: outer.constraint.h,
            v_e: outer.constraint.v_e,
            dead_zone: outer.dead_zone,
            outer_projection: outer.projection,
            inner_projection: inner.projection,
            outer_gain_norms: AdaptiveLaw::<6, 3, 6>::norms(&state.gains),
            inner_gain_norms: AdaptiveLaw::<3, 3, 6>::norms(&self.state.inner.gains),
            mu_pd: outer.mu_pd,
            mu_ad: outer.mu_ad,
            mu_raw: outer.mu_raw,
            mu: extraction.mu,
            safety_scale: extraction.safety_scale,
            attitude: inner.attitude,
            attitude_ref: inner.attitude_ref,
            rate_ref: self.state.inner.rate_ref,
        };
        next.time = self.state.time + h;
        next.eta = funnel.as_ref().map(|f| f.next_eta);
        next.lambda_sat_eigenvector = funnel.as_ref().and_then(|f| f.eigenvector);
        next.held_yaw = held_yaw;
        next.yaw_shaper = yaw_shaper;
        Ok(StepOutput {
            motor_thrust: allocation.thrust,
            motor_requested: allocation.requested,
            motor_command: allocation.command,
            thrust: extraction.thrust,
            moment: inner.moment,
            diagnostics: diag,
        })
    }

    /// Outer MRAC loop (reference §5, eqs. (2), (19), (20)): reference model, μ = μ_PD + μ_ad, the funnel's
    /// constraint H and V_e at this error; every field of `next` is overwritten with the state advanced by h.
    fn outer_loop(
        &self,
        measurement: &Measurement,
        rotation: &Matrix3<f64>,
        user: &TrajectorySample,
        h: f64,
        next: &mut OuterState,
    ) -> OuterLoop {
        let outer = &self.outer;
        let state = &self.state.outer;
        let (p, v) = (measurement.position, measurement.velocity);
        let x = Vector6::new(p.x, p.y, p.z, v.x, v.y, v.z);
        let p_ref = state.x_ref.fixed_rows::<3>(0).into_owned();
        let v_ref = state.x_ref.fixed_rows::<3>(3).into_owned();
        let r = (-outer.k_i.component_mul(&state.command_integral)
            + user.acc
            + outer.k_p.component_mul(&user.pos)
            + outer.k_d.component_mul(&user.vel))
            * self.mass;
        let x_ref_dot = outer.a_ref * state.x_ref + outer.b_ref * r;
        let v_ref_dot = x_ref_dot.fixed_rows::<3>(3).into_owned();
        let e = x - state.x_ref;
        let e_dot = (e - state.previous_error.unwrap_or(e)) / h;
        let mu_pd = -(outer.k_p.component_mul(&(p - p_ref)) + outer.k_d.component_mul(&(v - v_ref))
            - v_ref_dot)
            * self.mass;
        let v_body = rotation.transpose() * v;
        let drag_regressor = v_body * (-0.5 * v_body.norm());
        let phi = Vector6::new(
            mu_pd.x,
            mu_pd.y,
            mu_pd.z,
            drag_regressor.x,
            drag_regressor.y,
            drag_regressor.z,
        );
        let mu_ad = AdaptiveLaw::<6, 3, 6>::control(&state.gains, &x, &r, &phi);

        let constraint = match (&self.funnel, self.state.eta) {
            (Some(funnel), Some(eta)) => funnel.constraint(eta, &e, &outer.p),
            _ => FunnelConstraint {
                h: 1.0,
                weighted_error: 0.0,
                v_e: (e.transpose() * outer.p * e)[0],
            },
        };
        let weighting = match &self.funnel {
            Some(funnel) => outer.p + funnel.m * constraint.v_e,
            None => outer.p,
        };
        // g = eᵀ(P + V_e M)B / H with B = [0; I].
        let g: SMatrix<f64, 1, 3> = (e.transpose() * weighting).fixed_columns::<3>(3) / constraint.h;
        let dead_zone = outer.law.dead_zone.factor(e.norm());
        let mut projection = ProjectionFlags::default();
        if self.kind != ControllerKind::Baseline {
            projection = outer
                .law
                .advance(&state.gains, &mut next.gains, &x, &r, &phi, &g, dead_zone, h);
        } else {
            next.gains.clone_from(&state.gains);
        }
        next.x_ref = state.x_ref + x_ref_dot * h;
        next.command_integral = state.command_integral + (p_ref - user.pos) * h;
        next.previous_error = Some(e);
        OuterLoop {
            e,
            e_dot,
            mu_pd,
            mu_ad,
            mu_raw: mu_pd + mu_ad,
            constraint,
            dead_zone,
            projection,
        }
    }

    /// Safety mechanism and thrust/attitude extraction (reference §4, §7).
    fn extract_thrust_and_tilt(&self, mu_raw: &Vector3<f64>, yaw: f64) -> Extraction {
        let weight = self.mass * self.gravity;
        let safety_scale = self.safety.as_ref().map_or(1.0, |s| s.scale(mu_raw, weight));
        let mu = mu_raw * safety_scale;
        let (thrust, roll_ref, pitch_ref) = thrust_and_tilt_reference(&mu, weight, yaw);
        Extraction {
            safety_scale,
            mu,
            thrust,
            roll_ref,
            pitch_ref,
        }
    }

    /// The funnel's ξ, λ_sat, σ_nom and η̇, and the next η (eqs. (12), (13), (16), (18)); `None` without funnel.
    fn funnel_update(&self, outer: &OuterLoop, thrust: f64, h: f64) -> Option<FunnelUpdate> {
        let (funnel, eta) = (self.funnel.as_ref()?, self.state.eta?);
        let xi = funnel.xi(thrust);
        let lambda_sat = funnel.lambda_sat(
            eta,
            &outer.e,
            &outer.constraint,
            &self.outer.p,
            &self.outer.q,
            self.state.lambda_sat_eigenvector.as_ref(),
        );
        let sigma_nom = (eta * xi).min(lambda_sat.value);
        let (eta_dot, case) = funnel.eta_rate(eta, &outer.e, &outer.e_dot, outer.constraint.h, sigma_nom);
        Some(FunnelUpdate {
            eta,
            eta_dot,
            case,
            xi,
            lambda_sat: lambda_sat.value,
            eigenvector: lambda_sat.eigenvector,
            sigma_nom,
            diameter: funnel.diameter(eta),
            next_eta: funnel.advance_eta(eta, eta_dot, h),
        })
    }

    /// Reference differentiators for φ_ref, θ_ref and the inner angle/rate MRAC loop (reference §8); every
    /// field of `next.inner` and of the differentiator states in `next` is overwritten with them advanced by h.
    fn inner_loop(
        &self,
        omega: Vector3<f64>,
        attitude: &Vector3<f64>,
        extraction: &Extraction,
        user: &TrajectorySample,
        h: f64,
        next: &mut ControllerState,
    ) -> InnerLoop {
        let (roll_ref, pitch_ref) = (extraction.roll_ref, extraction.pitch_ref);
        let roll_state = &self.state.roll_ref_differentiator;
        let pitch_state = &self.state.pitch_ref_differentiator;
        let roll_d = self.differentiator.evaluate(roll_state, roll_ref);
        let pitch_d = self.differentiator.evaluate(pitch_state, pitch_ref);

        let inner = &self.inner;
        let istate = &self.state.inner;
        let attitude = *attitude;
        let attitude_ref = Vector3::new(roll_ref, pitch_ref, user.yaw);
        let attitude_ref_rate = Vector3::new(roll_d.rate, pitch_d.rate, user.yaw_rate);
        let attitude_ref_acc = Vector3::new(roll_d.acceleration, pitch_d.acceleration, user.yaw_acc);
        let angle_error = Vector3::new(
            attitude.x - attitude_ref.x,
            attitude.y - attitude_ref.y,
            wrap_angle(attitude.z - attitude_ref.z),
        );
        let j = euler_rate_matrix(&attitude);
        // J is singular only at θ = ±90°, which the tilt cone keeps far away.
        let attitude_rate = j.try_inverse().map_or(Vector3::zeros(), |j_inv| j_inv * omega);
        let j_dot = euler_rate_matrix_derivative(&attitude, &attitude_rate);
        let angle_error_rate = attitude_rate - attitude_ref_rate;
        let rate_command_euler = -inner.k_p_angle.component_mul(&angle_error)
            - inner.k_i_angle.component_mul(&istate.angle_error_integral)
            + attitude_ref_rate;
        let rate_command = j * rate_command_euler;
        let rate_command_dot = j_dot * rate_command_euler
            + j * (-inner.k_p_angle.component_mul(&angle_error_rate)
                - inner.k_i_angle.component_mul(&angle_error)
                + attitude_ref_acc);
        let r_rot = inner.k_p_rate_ref.component_mul(&rate_command)
            - inner.k_i_rate_ref.component_mul(&istate.rate_ref_integral)
            + rate_command_dot;
        let rate_ref_dot = -inner.k_p_rate_ref.component_mul(&istate.rate_ref) + r_rot;
        let e_rot = omega - istate.rate_ref;
        let moment_pi = -(self.inertia
            * (inner.k_p_rate.component_mul(&e_rot)
                + inner.k_i_rate.component_mul(&istate.rate_error_integral)
                - rate_ref_dot));
        let phi_rot = Vector6::new(
            moment_pi.x,
            moment_pi.y,
            moment_pi.z,
            omega.y * omega.z,
            omega.x * omega.z,
            omega.x * omega.y,
        );
        let moment_ad = AdaptiveLaw::<3, 3, 6>::control(&istate.gains, &omega, &r_rot, &phi_rot);
        let moment = moment_pi + omega.cross(&(self.inertia * omega)) + moment_ad;
        let mut projection = ProjectionFlags::default();
        if self.kind != ControllerKind::Baseline {
            // Plain MRAC, deliberately: the reference's inner-loop funnel weights this by (P + V_e M)/H_rot, but
            // its η_rot is never initialised (η_rot ≡ 0, H_rot ≈ 1.00658 at the X8 gains), so it is this law
            // scaled by ≈ 0.9935 (reference §14 item 5; docs/controller.md, the choices after the equation table).
            let g_rot: SMatrix<f64, 1, 3> = e_rot.transpose() * inner.p;
            let dz = inner.law.dead_zone.factor(e_rot.norm());
            projection = inner.law.advance(
                &istate.gains,
                &mut next.inner.gains,
                &omega,
                &r_rot,
                &phi_rot,
                &g_rot,
                dz,
                h,
            );
        } else {
            next.inner.gains.clone_from(&istate.gains);
        }
        let euler_step = |s: &DifferentiatorState, d: &DifferentiatorState| DifferentiatorState {
            x1: s.x1 + d.x1 * h,
            x2: s.x2 + d.x2 * h,
        };
        next.inner.angle_error_integral = istate.angle_error_integral + angle_error * h;
        next.inner.rate_ref = istate.rate_ref + rate_ref_dot * h;
        next.inner.rate_ref_integral = istate.rate_ref_integral + (istate.rate_ref - rate_command) * h;
        next.inner.rate_error_integral = istate.rate_error_integral + e_rot * h;
        next.roll_ref_differentiator = euler_step(roll_state, &roll_d.state_dot);
        next.pitch_ref_differentiator = euler_step(pitch_state, &pitch_d.state_dot);
        InnerLoop {
            moment,
            attitude,
            attitude_ref,
            projection,
        }
    }

    /// Allocation to the airframe's motors, saturation and the normalized commands.
    fn allocate(&self, thrust: f64, moment: &Vector3<f64>) -> Allocation {
        let requested = self.mixer.allocate([thrust, moment.x, moment.y, moment.z]);
        let saturated = self.mixer.saturate(&requested);
        Allocation {
            requested,
            command: saturated.map(|t| self.mixer.command(t)),
            thrust: saturated,
        }
    }

    /// Computes the tick's output from (state, measurement) and advances the state by h.
    pub fn step(
        &mut self,
        measurement: &Measurement,
        reference: &ReferenceInput,
        h: f64,
    ) -> Result<StepOutput, StepError> {
        let result = self.prepare(measurement, reference, h);
        self.commit();
        result
    }

    /// The tick of [`Self::step`] without advancing the state: the next state waits in a spare buffer until
    /// [`Self::commit`] adopts it. A caller that may still refuse the tick after seeing its output (the FMU,
    /// on a non-finite output) so needs no copy of the state, as [`Self::evaluate`] makes.
    #[inline]
    pub fn prepare(
        &mut self,
        measurement: &Measurement,
        reference: &ReferenceInput,
        h: f64,
    ) -> Result<StepOutput, StepError> {
        // The spare buffer is always there between ticks; only a tick that panicked could have lost it.
        let mut next = self.spare.take().unwrap_or_else(|| self.state.clone());
        let result = self.tick(measurement, reference, h, &mut next);
        self.spare = Some(next);
        self.prepared = result.is_ok();
        result
    }

    /// Adopts the state the last [`Self::prepare`] computed; `false`, and the state unchanged, when there is
    /// none: no prepare since the last commit, a refused one, or the state was set or reset since.
    pub fn commit(&mut self) -> bool {
        match (std::mem::take(&mut self.prepared), self.spare.as_mut()) {
            (true, Some(next)) => {
                std::mem::swap(&mut self.state, next);
                true
            }
            _ => false,
        }
    }
}

impl ControllerState {
    fn initial(eta: Option<f64>) -> Self {
        Self {
            time: 0.0,
            outer: OuterState {
                x_ref: Vector6::zeros(),
                command_integral: Vector3::zeros(),
                gains: AdaptiveLaw::<6, 3, 6>::zero_gains(),
                previous_error: None,
            },
            eta,
            lambda_sat_eigenvector: None,
            inner: InnerState {
                angle_error_integral: Vector3::zeros(),
                rate_ref: Vector3::zeros(),
                rate_ref_integral: Vector3::zeros(),
                rate_error_integral: Vector3::zeros(),
                gains: AdaptiveLaw::<3, 3, 6>::zero_gains(),
            },
            roll_ref_differentiator: DifferentiatorState::default(),
            pitch_ref_differentiator: DifferentiatorState::default(),
            held_yaw: 0.0,
            yaw_shaper: YawShaperState::default(),
            commands: CommandHistory::default(),
        }
    }
}
