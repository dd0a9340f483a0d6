//! Robust multi-constraint funnel MRAC (Theorem IV.1 of the paper) and the X8 flight pipeline.
#![forbid(unsafe_code)]

pub mod config;
pub mod controller;
pub mod error;
pub mod lyapunov;
pub mod projection;
pub mod trajectory;

pub use config::{ControllerKind, Gains};
pub use controller::{Controller, ExternalReference, Measurement, ReferenceInput, StepError, StepOutput};
pub use error::ConfigError;
pub use trajectory::{Mission, Trajectory, TrajectorySample};

/// The paper's lemniscate mission, shipped with the crate (and in the FMU's resources).
pub const DEFAULT_MISSION: &str = include_str!("../config/missions/lemniscate.json");
