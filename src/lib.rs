//! Robust multi-constraint funnel MRAC (Theorem IV.1 of the paper) and the X8 flight pipeline.
#![forbid(unsafe_code)]

pub mod error;
pub mod lyapunov;
pub mod projection;
pub mod trajectory;
