//! Minimum-jerk piecewise 7th-order polynomial trajectory and yaw reference.
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    pub name: String,
    pub waypoints: Vec<[f64; 3]>,
    pub times: Vec<f64>,
    pub horizon: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrajectorySample {
    pub pos: Vector3<f64>,
    pub vel: Vector3<f64>,
    pub acc: Vector3<f64>,
    pub jerk: Vector3<f64>,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_acc: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {}

impl Trajectory {
    pub fn from_mission(_mission: &Mission) -> Result<Self, crate::error::ConfigError> {
        todo!("trajectory helper")
    }
    pub fn sample(&self, _t: f64, _held_yaw: &mut f64) -> TrajectorySample {
        todo!("trajectory helper")
    }
}
