//! Robust multi-constraint funnel MRAC (Theorem IV.1 of the paper) and the flight pipeline of any multirotor
//! described as data (the paper's X8, the reference's quadrotor).
#![forbid(unsafe_code)]

pub mod adaptive;
pub mod airframe;
pub mod attitude;
pub mod config;
pub mod controller;
pub mod differentiator;
pub mod error;
pub mod funnel;
pub mod latency;
pub mod lyapunov;
pub mod measurement;
pub mod mixer;
pub mod motors;
pub mod projection;
pub mod safety;
pub mod symmetric;
pub mod trajectory;
pub mod yaw;

pub use airframe::Airframe;
pub use config::{ControllerKind, Gains};
pub use controller::{Controller, ExternalReference, Measurement, ReferenceInput, StepError, StepOutput};
pub use error::{ConfigError, InvalidState};
pub use motors::{MotorValues, MAX_MOTORS};
pub use trajectory::{Mission, Trajectory, TrajectorySample};
pub use yaw::YawReference;

/// The paper's lemniscate mission, shipped with the crate (and in the FMU's resources).
pub const DEFAULT_MISSION: &str = include_str!("../config/missions/lemniscate.json");
