//! The X8 allocation (reference §2.3), per-motor saturation and the thrust → normalized command map (§2.4).
use crate::config::{Check, MixerConfig};
use crate::error::ConfigError;

/// Signs of (roll u2, pitch u3, yaw u4) for motors 1–8 in the simulator numbering (reference §2.2).
const SIGNS: [[f64; 3]; 8] = [
    [1.0, -1.0, -1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, 1.0],
    [-1.0, -1.0, -1.0],
];

/// Thrust → normalized PX4 command fit of the flight code ("new ESCs (TMotor)"), highest power first.
const COMMAND_POLYNOMIAL: [f64; 8] = [
    3.18912e-6,
    -1.07583e-4,
    1.476715e-3,
    -1.076669e-2,
    4.598385e-2,
    -0.1215048,
    0.2857256,
    -1.181108e-2,
];

#[derive(Debug, Clone, PartialEq)]
pub struct Mixer {
    arm_x: f64,
    arm_y: f64,
    yaw_coefficient: f64,
    thrust_min: f64,
    thrust_max: f64,
}

impl Mixer {
    pub fn new(config: &MixerConfig) -> Result<Self, ConfigError> {
        Check::positive("mixer.arm_x", config.arm_x)?;
        Check::positive("mixer.arm_y", config.arm_y)?;
        Check::positive("mixer.yaw_coefficient", config.yaw_coefficient)?;
        Check::non_negative("mixer.thrust_min", config.thrust_min)?;
        Check::finite("mixer.thrust_max", config.thrust_max)?;
        Check::greater(
            "mixer.thrust_max",
            config.thrust_max,
            "mixer.thrust_min",
            config.thrust_min,
        )?;
        Ok(Self {
            arm_x: config.arm_x,
            arm_y: config.arm_y,
            yaw_coefficient: config.yaw_coefficient,
            thrust_min: config.thrust_min,
            thrust_max: config.thrust_max,
        })
    }

    /// Moore–Penrose inverse of the forward map; the rows are orthogonal, so it is T_i = ⅛(u1 + Σ σ u/l).
    pub fn allocate(&self, u: [f64; 4]) -> [f64; 8] {
        let scaled = [u[1] / self.arm_y, u[2] / self.arm_x, u[3] / self.yaw_coefficient];
        SIGNS.map(|s| 0.125 * (u[0] + s[0] * scaled[0] + s[1] * scaled[1] + s[2] * scaled[2]))
    }

    /// [u1, u2, u3, u4] produced by the given motor thrusts, as the mixer models the vehicle.
    pub fn forward(&self, thrusts: &[f64; 8]) -> [f64; 4] {
        let mut u = [0.0; 4];
        for (t, s) in thrusts.iter().zip(SIGNS.iter()) {
            u[0] += t;
            u[1] += s[0] * self.arm_y * t;
            u[2] += s[1] * self.arm_x * t;
            u[3] += s[2] * self.yaw_coefficient * t;
        }
        u
    }

    pub fn saturate(&self, thrusts: &[f64; 8]) -> [f64; 8] {
        thrusts.map(|t| t.clamp(self.thrust_min, self.thrust_max))
    }

    pub fn thrust_limits(&self) -> (f64, f64) {
        (self.thrust_min, self.thrust_max)
    }
}

/// Normalized motor command for a thrust in N. The fit covers 0.3–9.5 N and exceeds 1 near the
/// simulator's 10.625 N ceiling, so the result is clamped to [0, 1] (quirk 19).
pub fn normalized_command(thrust: f64) -> f64 {
    COMMAND_POLYNOMIAL
        .iter()
        .fold(0.0, |acc, c| acc * thrust + c)
        .clamp(0.0, 1.0)
}
