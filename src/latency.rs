//! Latency compensation, **beyond the paper** (it has no equation for a delay in the loop): each tick is computed
//! from the measured state predicted forward over the loop's latency τ with the controller's own nominal model and
//! the commands it issued meanwhile. The equations are in docs/controller.md ("Beyond the paper: latency compensation");
//! with τ = 0 (the default) nothing here runs and the controller is the paper's, bit for bit.
//!
//! **Timing.** Tick k's measurement is taken at s_k; the thrusts computed from it act from s_k + τ until those of
//! the next tick take over at s_{k+1} + τ, where s_{k+1} − s_k = h_k is the tick's length. Over the window
//! [s_k, s_k + τ] the vehicle therefore flies earlier ticks' commands: u_{k−1} over the window's last h_{k−1},
//! u_{k−2} over the h_{k−2} before it, and so on, the oldest one for whatever is left. [`CommandHistory`] keeps
//! exactly the commands that reach into the window (newest first); [`Predictor::predict`] integrates the rigid body
//! through them, oldest first, and the tick runs on the state at s_k + τ, the instant its own thrust starts to act.
//! Before a run's first command (its first τ) the vehicle is taken as unaccelerated. The mission keeps being
//! sampled at the controller's clock: where the latency sits (sensor or actuator side) is not declared, and for a
//! sensor-side delay the clock is already the prediction's instant (docs/controller.md, "the mission is not sampled τ ahead").
//!
//! **Model** (NED, body FRD). m̂, Ĵ and g are the gains file's `vehicle` block. A command is the tick's saturated
//! thrusts mapped through the airframe's *vehicle* effectiveness matrix (physical motor positions and the
//! reaction-torque coefficient K_τ/K_ω, [`Airframe::vehicle_effectiveness_columns`]) to the collective thrust T
//! and body moment τ_b: the mixer's c_t under-models the X8's yaw moment 3.5× (0.01 against 0.0353 m), and at two
//! ticks of delay a prediction with it loses the off-nominal funnel run (issue 22). Then
//! ω̇ = Ĵ⁻¹(τ_b − ω × Ĵω), Ṙ = R[ω]×, v̇_c = g e_z − (T/m̂) R e_z, ṗ_c = v_c for the centre of mass, without drag
//! or payload (the controller knows neither). The measured point is the tracking marker at `marker_offset` r, so
//! p = p_c + R r and v = v_c + R(ω × r): the prediction converts the measurement to the COM, integrates, and
//! converts back with the predicted attitude and rate. Each command's interval d is one second-order step (ω taken
//! as varying linearly across it): ω_½ = ω + ½d ω̇(ω), ω⁺ = ω + d ω̇(ω_½), q⁺ = q ⊗ Exp(d ω_½), the thrust
//! direction at the interval's middle attitude q ⊗ Exp(½d (ω + ¼d ω̇(ω))), v⁺ = v + d a, p⁺ = p + d v + ½d² a:
//! O(d³) per interval (tests/latency_prediction.rs holds it to an exact rigid-body propagation).
use std::fmt;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::airframe::Airframe;
use crate::error::{ConfigError, InvalidState};
use crate::measurement::Measurement;
use crate::mixer::Effectiveness;

/// The longest latency the prediction is declared for, s: ten ticks of 5 ms. The prediction runs open loop over τ
/// on a model without drag or payload, so what it misses grows with τ: on the exudyn X8 alone both laws still fly the
/// mission at 50 ms, but with the paper's ball, which the model lacks, the funnel law flies 20 ms and is lost at 30 ms
/// (fmu/README.md, "Latency compensation"); the rigid X8, which lacks nothing the model has, flew it at 100 ms
/// with the bound raised for the measurement.
pub const MAX_LATENCY: f64 = 0.05;

/// Commands the history holds: a latency of [`MAX_LATENCY`] at ticks down to 0.78 ms. With shorter ticks the
/// window's oldest part is predicted as for the first τ of a run, without acceleration.
pub const HISTORY_CAPACITY: usize = 64;

/// An interval shorter than this is not integrated (the rounding left over when the ticks sum to τ), s.
const NEGLIGIBLE_INTERVAL: f64 = 1e-12;

/// One tick's command as it reaches the vehicle, and for how long it acts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct IssuedCommand {
    /// The tick's length h, s.
    pub duration: f64,
    /// Collective thrust Σ T_i of the saturated motor thrusts, N, along −z_body.
    pub thrust: f64,
    /// Body moment of the saturated thrusts about the COM, FRD, N·m (the vehicle's effectiveness matrix).
    pub moment: Vector3<f64>,
}

/// The commands that reach into the latency window, newest first, in a fixed-capacity array (no allocation per
/// tick). Entries beyond `len` are always zero, so that equal histories compare equal.
#[derive(Clone, Copy, PartialEq)]
pub struct CommandHistory {
    commands: [IssuedCommand; HISTORY_CAPACITY],
    len: usize,
}

impl Default for CommandHistory {
    fn default() -> Self {
        Self {
            commands: [IssuedCommand::default(); HISTORY_CAPACITY],
            len: 0,
        }
    }
}

impl CommandHistory {
    /// The first [`HISTORY_CAPACITY`] of `newest_first`.
    pub fn from_slice(newest_first: &[IssuedCommand]) -> Self {
        let len = newest_first.len().min(HISTORY_CAPACITY);
        let mut commands = [IssuedCommand::default(); HISTORY_CAPACITY];
        commands[..len].copy_from_slice(&newest_first[..len]);
        Self { commands, len }
    }

    /// The commands, newest first.
    #[inline]
    pub fn commands(&self) -> &[IssuedCommand] {
        &self.commands[..self.len]
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    pub(crate) fn clear(&mut self) {
        self.commands[..self.len].fill(IssuedCommand::default());
        self.len = 0;
    }
}

impl fmt::Debug for CommandHistory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.commands()).finish()
    }
}

impl Serialize for CommandHistory {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(self.len))?;
        for c in self.commands() {
            seq.serialize_element(c)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for CommandHistory {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Commands;
        impl<'de> Visitor<'de> for Commands {
            type Value = CommandHistory;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of at most {HISTORY_CAPACITY} issued commands")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<CommandHistory, A::Error> {
                let mut out = CommandHistory::default();
                while let Some(c) = seq.next_element::<IssuedCommand>()? {
                    if out.len == HISTORY_CAPACITY {
                        return Err(A::Error::custom(format!(
                            "more than {HISTORY_CAPACITY} issued commands"
                        )));
                    }
                    out.commands[out.len] = c;
                    out.len += 1;
                }
                Ok(out)
            }
        }
        deserializer.deserialize_seq(Commands)
    }
}

/// The rigid body the prediction integrates: the COM's position and velocity, attitude and body rate.
struct Body {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    attitude: UnitQuaternion<f64>,
    omega: Vector3<f64>,
}

/// The nominal model and the declared latency τ; τ = 0 switches the prediction off.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictor {
    latency: f64,
    mass: f64,
    gravity: f64,
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    vehicle: Effectiveness,
    marker_offset: Vector3<f64>,
}

impl Predictor {
    /// The nominal model (m̂, g, Ĵ validated by the caller: Ĵ symmetric positive definite) of `airframe`, with no
    /// latency declared.
    pub(crate) fn new(
        mass: f64,
        gravity: f64,
        inertia: Matrix3<f64>,
        airframe: &Airframe,
    ) -> Result<Self, ConfigError> {
        let inertia_inv = inertia
            .try_inverse()
            .ok_or_else(|| ConfigError::new("vehicle.inertia", "must be invertible"))?;
        Ok(Self {
            latency: 0.0,
            mass,
            gravity,
            inertia,
            inertia_inv,
            vehicle: Effectiveness::new(&airframe.vehicle_effectiveness_columns()),
            marker_offset: Vector3::from(airframe.marker_offset),
        })
    }

    /// Declares τ, s, in [0, [`MAX_LATENCY`]].
    pub(crate) fn set_latency(&mut self, latency: f64) -> Result<(), ConfigError> {
        if !(0.0..=MAX_LATENCY).contains(&latency) {
            return Err(ConfigError::new(
                "latency",
                format!(
                    "must be a number of seconds in [0, {MAX_LATENCY}] (0 = no compensation; the prediction is \
                     declared for at most {MAX_LATENCY} s), got {latency}"
                ),
            ));
        }
        self.latency = latency;
        Ok(())
    }

    /// τ, s.
    pub fn latency(&self) -> f64 {
        self.latency
    }

    /// Whether a latency is declared (τ > 0): only then does a tick predict and record.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.latency > 0.0
    }

    /// What `thrusts` (saturated, per motor) do to the vehicle over `duration`.
    #[inline]
    pub fn command(&self, duration: f64, thrusts: &[f64]) -> IssuedCommand {
        let [thrust, x, y, z] = self.vehicle.forward(thrusts);
        IssuedCommand {
            duration,
            thrust,
            moment: Vector3::new(x, y, z),
        }
    }

    /// `next` := this tick's command (length `h`, the saturated `thrusts`) followed by the commands of `previous`
    /// that still reach into the window of the next tick.
    #[inline]
    pub(crate) fn record(
        &self,
        previous: &CommandHistory,
        next: &mut CommandHistory,
        h: f64,
        thrusts: &[f64],
    ) {
        let stale = next.len;
        next.commands[0] = self.command(h, thrusts);
        let (mut len, mut covered) = (1, h);
        for c in previous.commands() {
            if self.covers(covered) || len == HISTORY_CAPACITY {
                break;
            }
            next.commands[len] = *c;
            covered += c.duration;
            len += 1;
        }
        if stale > len {
            next.commands[len..stale].fill(IssuedCommand::default());
        }
        next.len = len;
    }

    /// The measurement (its quaternion of unit norm) predicted over τ through the commands of `history`.
    pub fn predict(&self, measurement: &Measurement, history: &CommandHistory) -> Measurement {
        let [w, x, y, z] = measurement.quaternion;
        let attitude = UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z));
        let r = self.marker_offset;
        let omega = measurement.omega;
        let mut body = Body {
            position: measurement.position - attitude * r,
            velocity: measurement.velocity - attitude * omega.cross(&r),
            attitude,
            omega,
        };
        let commands = history.commands();
        let total: f64 = commands.iter().map(|c| c.duration).sum();
        let uncovered = self.latency - total;
        if uncovered > NEGLIGIBLE_INTERVAL {
            body.position += body.velocity * uncovered;
            body.attitude *= UnitQuaternion::from_scaled_axis(body.omega * uncovered);
        }
        // Oldest first; `newer` is the time the newer commands act before the window ends.
        let mut newer = total;
        for c in commands.iter().rev() {
            newer -= c.duration;
            let d = c.duration.min(self.latency - newer);
            if d > NEGLIGIBLE_INTERVAL {
                self.fly(&mut body, c, d);
            }
        }
        let q = body.attitude;
        Measurement {
            position: body.position + q * r,
            velocity: body.velocity + q * body.omega.cross(&r),
            quaternion: [q.w, q.i, q.j, q.k],
            omega: body.omega,
        }
    }

    /// Whether commands acting for `covered` s fill the window (within the rounding of summed tick lengths).
    #[inline]
    fn covers(&self, covered: f64) -> bool {
        covered >= self.latency - NEGLIGIBLE_INTERVAL
    }

    /// ω̇ = Ĵ⁻¹(τ_b − ω × Ĵω).
    #[inline]
    fn angular_acceleration(&self, omega: &Vector3<f64>, moment: &Vector3<f64>) -> Vector3<f64> {
        self.inertia_inv * (moment - omega.cross(&(self.inertia * omega)))
    }

    /// One command held over `d` (the module doc's second-order step).
    fn fly(&self, body: &mut Body, c: &IssuedCommand, d: f64) {
        let omega_dot = self.angular_acceleration(&body.omega, &c.moment);
        let quarter = body.omega + omega_dot * (0.25 * d);
        let half = body.omega + omega_dot * (0.5 * d);
        let middle = body.attitude * UnitQuaternion::from_scaled_axis(quarter * (0.5 * d));
        let acceleration =
            Vector3::new(0.0, 0.0, self.gravity) - middle * Vector3::new(0.0, 0.0, c.thrust / self.mass);
        body.position += body.velocity * d + acceleration * (0.5 * d * d);
        body.velocity += acceleration * d;
        body.attitude *= UnitQuaternion::from_scaled_axis(half * d);
        body.omega += self.angular_acceleration(&half, &c.moment) * d;
    }

    /// A history this controller can have recorded: at most the commands that reach into the window (none when
    /// τ = 0), each with a finite length > 0 and a finite thrust and moment.
    pub(crate) fn check(&self, history: &CommandHistory) -> Result<(), InvalidState> {
        const QUANTITY: &str = "commands";
        let mut covered = 0.0;
        for (i, c) in history.commands().iter().enumerate() {
            if self.covers(covered) {
                let why = if self.latency == 0.0 {
                    "must be empty: no latency is declared (latency = 0)".to_string()
                } else {
                    format!(
                        "holds command {i} although the {i} newer ones already cover the declared latency {} s \
                         ({covered} s): a history keeps only the commands that reach into the latency window",
                        self.latency
                    )
                };
                return Err(InvalidState::new(
                    QUANTITY,
                    format!("{why}; the state holds {} commands", history.len),
                ));
            }
            if !(c.duration.is_finite() && c.duration > 0.0) {
                return Err(InvalidState::new(
                    format!("{QUANTITY}[{i}].duration"),
                    format!("must be a finite tick length > 0 s, got {}", c.duration),
                ));
            }
            InvalidState::finite(&format!("{QUANTITY}[{i}].thrust"), &[c.thrust])?;
            InvalidState::finite(&format!("{QUANTITY}[{i}].moment"), c.moment.as_slice())?;
            covered += c.duration;
        }
        Ok(())
    }
}
