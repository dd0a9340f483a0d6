//! The tick's input from the vehicle (its own module so that the latency predictor, which the controller uses,
//! can read and write it without depending on the controller).
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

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
