//! The X8 flight pipeline as one object: measurement in, motor thrusts and diagnostics out.
//!
//! Per tick (reference §3): sample the user trajectory, run the outer MRAC loop (with the funnel when
//! selected), apply the safety mechanism, extract thrust and roll/pitch references, differentiate them,
//! run the inner rate MRAC loop, allocate to the eight motors and saturate. All states advance together
//! by forward Euler with the caller's step h (the reference's "RK4" is Euler in fact, quirk 7).
use nalgebra::{Matrix3, Matrix6x3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::config::{ControllerKind, Gains};
use crate::error::ConfigError;
use crate::trajectory::{Mission, Trajectory, TrajectorySample};

/// What the vehicle's estimator reports at the start of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Tracking-point position, NED, m.
    pub position: Vector3<f64>,
    /// Tracking-point velocity, NED, m/s.
    pub velocity: Vector3<f64>,
    /// Attitude quaternion (w, x, y, z), body FRD → NED.
    pub quaternion: [f64; 4],
    /// Body rates, FRD, rad/s.
    pub omega: Vector3<f64>,
}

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

/// Which case of the η law (16a–e) fired; `Inactive` for the classical and baseline laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum EtaCase {
    #[default]
    Inactive = 0,
    /// (16a): H ≤ δ2, the funnel may only widen as fast as the error approaches it.
    NearBoundary = 1,
    /// (16b): η̇ = σ_nom.
    Nominal = 2,
    /// (16c): η at its lower bound √δ1.
    AtLowerBound = 3,
    /// (16d): η at its upper bound √(η_max − δ3).
    AtUpperBound = 4,
    /// (16e): ‖e‖ ≤ e_min, η frozen.
    Frozen = 5,
}

/// Which projection operators changed the adaptive-law derivative this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ProjectionFlags {
    pub kx: bool,
    pub kr: bool,
    pub theta: bool,
}

/// Frobenius norms of the adaptive gain blocks.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GainNorms {
    pub kx: f64,
    pub kr: f64,
    pub theta: f64,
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
    /// Per-motor thrust after saturation, N (simulator numbering, reference §2.2).
    pub motor_thrust: [f64; 8],
    /// The mixer's output before saturation, N.
    pub motor_requested: [f64; 8],
    /// Normalized command 0–1 from the thrust→command polynomial (reference §2.4).
    pub motor_command: [f64; 8],
    /// u1, N.
    pub thrust: f64,
    /// (u2, u3, u4), FRD, N·m.
    pub moment: Vector3<f64>,
    pub diagnostics: Diagnostics,
}

/// Adaptive gains of one MRAC loop: K̂x (n×m), K̂r (m×m), Θ̂ (N×m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveGains<Kx, Kr, Th> {
    pub kx: Kx,
    pub kr: Kr,
    pub theta: Th,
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

/// State of the 2nd-order differentiator 225s/(s² + 15s + 225).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DifferentiatorState {
    pub x1: f64,
    pub x2: f64,
}

/// The whole controller state, advanced once per tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// Controller time, s.
    pub time: f64,
    pub outer: OuterState,
    /// η of the funnel; `None` for the classical and baseline laws.
    pub eta: Option<f64>,
    pub inner: InnerState,
    pub roll_ref_differentiator: DifferentiatorState,
    pub pitch_ref_differentiator: DifferentiatorState,
    /// Last yaw reference, held while the horizontal speed is ~0 (reference §10.4).
    pub held_yaw: f64,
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

/// The controller: validated parameters, the mission trajectory, and the state.
#[derive(Debug, Clone)]
pub struct Controller {
    kind: ControllerKind,
    trajectory: Option<Trajectory>,
    state: ControllerState,
    _gains: Gains,
}

impl Controller {
    /// Validates the gains (every rule of Theorem IV.1 and the pipeline) and builds the controller at t = 0.
    pub fn new(_gains: &Gains, _mission: Option<&Mission>) -> Result<Self, ConfigError> {
        todo!("core")
    }

    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// Replaces the state (FMU state restore). The caller guarantees it came from a controller with the same gains.
    pub fn set_state(&mut self, state: ControllerState) {
        self.state = state;
    }

    /// Back to t = 0 with the initial state.
    pub fn reset(&mut self) {
        todo!("core")
    }

    /// Computes the tick's output and the next state without committing it.
    pub fn evaluate(
        &self,
        _measurement: &Measurement,
        _reference: &ReferenceInput,
        _h: f64,
    ) -> Result<(StepOutput, ControllerState), StepError> {
        todo!("core")
    }

    /// Computes the tick's output from (state, measurement) and advances the state by h.
    pub fn step(
        &mut self,
        measurement: &Measurement,
        reference: &ReferenceInput,
        h: f64,
    ) -> Result<StepOutput, StepError> {
        let (output, next) = self.evaluate(measurement, reference, h)?;
        self.state = next;
        Ok(output)
    }
}
