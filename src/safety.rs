//! Outer-loop safety mechanism (reference §7): the largest t ∈ (0, 1] such that μ = t·μ_raw keeps the total
//! thrust inside a sphere, the thrust direction inside a tilt cone, and the vertical command above free fall.
use nalgebra::Vector3;

use crate::config::{Check, SafetyConfig};
use crate::error::ConfigError;

#[derive(Debug, Clone, PartialEq)]
pub struct SafetyMechanism {
    thrust_max: f64,
    inv_tan_pitch: f64,
    inv_tan_roll: f64,
    alpha_plane: f64,
    epsilon: f64,
}

impl SafetyMechanism {
    pub fn new(config: &SafetyConfig) -> Result<Self, ConfigError> {
        Check::positive("safety.thrust_max", config.thrust_max)?;
        for (field, angle) in [
            ("safety.max_pitch_deg", config.max_pitch_deg),
            ("safety.max_roll_deg", config.max_roll_deg),
        ] {
            Check::positive(field, angle)?;
            if angle >= 90.0 {
                return Err(ConfigError::new(
                    field,
                    format!("must be < 90 degrees, got {angle}"),
                ));
            }
        }
        Check::positive("safety.alpha_plane", config.alpha_plane)?;
        Check::positive("safety.epsilon", config.epsilon)?;
        Ok(Self {
            thrust_max: config.thrust_max,
            inv_tan_pitch: 1.0 / config.max_pitch_deg.to_radians().tan(),
            inv_tan_roll: 1.0 / config.max_roll_deg.to_radians().tan(),
            alpha_plane: config.alpha_plane,
            epsilon: config.epsilon,
        })
    }

    /// The scale t ∈ (0, 1] for μ_raw, given the weight m̂g.
    ///
    /// Use of ε (the reference names it but does not say how): a μ_raw shorter than ε N is passed through,
    /// and a constraint whose root has a denominator below ε is skipped, since it cannot bind for t ≤ 1
    /// without dividing by a vanishing number. Negative and non-finite roots are discarded.
    pub fn scale(&self, mu_raw: &Vector3<f64>, weight: f64) -> f64 {
        let norm_sq = mu_raw.norm_squared();
        if norm_sq.sqrt() < self.epsilon {
            return 1.0;
        }
        let mut t: f64 = 1.0;
        let mut bound = |root: f64| {
            if root.is_finite() && root > 0.0 {
                t = t.min(root);
            }
        };
        // Thrust sphere ‖(tμx, tμy, tμz − W)‖ ≤ T_max: the positive root of the quadratic in t.
        let b = mu_raw.z * weight;
        let disc = b * b + norm_sq * (self.thrust_max * self.thrust_max - weight * weight);
        if disc >= 0.0 {
            bound((b + disc.sqrt()) / norm_sq);
        }
        // Tilt cone W − tμz ≥ t·c with c = √((μx/tanθ_max)² + (μy/tanφ_max)²).
        let c = ((mu_raw.x * self.inv_tan_pitch).powi(2) + (mu_raw.y * self.inv_tan_roll).powi(2)).sqrt();
        let cone_denominator = mu_raw.z + c;
        if cone_denominator > self.epsilon {
            bound(weight / cone_denominator);
        }
        // No-free-fall plane tμz ≤ α_plane·W.
        if mu_raw.z > self.epsilon {
            bound(self.alpha_plane * weight / mu_raw.z);
        }
        t
    }
}
