//! The 2nd-order differentiator ω_n² s/(s² + 2ζω_n s + ω_n²) applied to φ_ref and θ_ref (reference §4).
use serde::{Deserialize, Serialize};

use crate::config::{Check, DifferentiatorConfig};
use crate::error::ConfigError;

/// State of the 2nd-order differentiator 225s/(s² + 15s + 225).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DifferentiatorState {
    pub x1: f64,
    pub x2: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differentiator {
    omega_sq: f64,
    two_zeta_omega: f64,
}

/// What one evaluation gives: the state derivative, the filtered rate and the filtered second derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DifferentiatorOutput {
    pub state_dot: DifferentiatorState,
    pub rate: f64,
    pub acceleration: f64,
}

impl Differentiator {
    pub fn new(config: &DifferentiatorConfig) -> Result<Self, ConfigError> {
        let wn = Check::positive("differentiator.natural_frequency", config.natural_frequency)?;
        let zeta = Check::positive("differentiator.damping_ratio", config.damping_ratio)?;
        Ok(Self {
            omega_sq: wn * wn,
            two_zeta_omega: 2.0 * zeta * wn,
        })
    }

    /// State-space form A = [[−2ζω_n, −ω_n²], [1, 0]], B = [1; 0], C = [ω_n², 0]; the second derivative is C·ẋ.
    pub fn evaluate(&self, state: &DifferentiatorState, input: f64) -> DifferentiatorOutput {
        let x1_dot = -self.two_zeta_omega * state.x1 - self.omega_sq * state.x2 + input;
        DifferentiatorOutput {
            state_dot: DifferentiatorState {
                x1: x1_dot,
                x2: state.x1,
            },
            rate: self.omega_sq * state.x1,
            acceleration: self.omega_sq * x1_dot,
        }
    }
}
