//! Continuous convex projection operator, eq. (4).
use serde::{Deserialize, Serialize};

/// Projection onto the ellipsoid family of the reference (centre 0, one semi-axis a, inner ratio α).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EllipsoidProjection {
    semi_axis: f64,
    alpha: f64,
}

impl EllipsoidProjection {
    pub fn new(semi_axis: f64, alpha: f64) -> Result<Self, String> {
        Ok(Self { semi_axis, alpha })
    }
    pub fn h(&self, _theta: &[f64]) -> f64 {
        todo!("projection helper")
    }
    pub fn project(&self, _theta: &[f64], _theta_dot: &mut [f64]) -> bool {
        todo!("projection helper")
    }
}
