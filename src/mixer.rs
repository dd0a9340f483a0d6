//! The one allocation law: motor thrusts from (u1, moments) through the airframe's effectiveness matrix, per-motor
//! saturation, and the thrust → normalized command map (reference §2.3–§2.4).
//!
//! The effectiveness matrix B (4 × n) maps thrusts to [u1, u2, u3, u4]: column i is (1, −y_i, x_i, −σ_i c_t) for a
//! motor at `mixer_position` (x_i, y_i) with spin σ_i. The allocation is its Moore–Penrose inverse B⁺ = Bᵀ(BBᵀ)⁻¹:
//! the exact inverse when n = 4, otherwise the least-squares-smallest thrusts (min Σ T_i²) that produce u exactly,
//! as the reference's mixers do. It is evaluated as B⁺u = S⁺(D⁻¹u) with B = DS, D = diag(row maxima): scaling the
//! rows changes nothing mathematically (Bᵀ(BBᵀ)⁻¹ = Sᵀ(SSᵀ)⁻¹D⁻¹) but gives the four rows comparable size, and for
//! the X8 (S = the ±1 sign table, S⁺ = Sᵀ/8) it is, operation for operation, the former T_i = ⅛(u1 + Σ σ u/l):
//! u/l divides as before, and ±0.125 scales every term exactly.
use nalgebra::{DMatrix, Matrix4};

use crate::airframe::Airframe;
use crate::error::ConfigError;
use crate::motors::{MotorValues, MAX_MOTORS};

/// An effectiveness matrix (4 × n, thrusts → [u1, u2, u3, u4]) in fixed-capacity columns: the allocation's
/// ([`Airframe::effectiveness_columns`]) or the vehicle's ([`Airframe::vehicle_effectiveness_columns`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Effectiveness {
    count: usize,
    columns: [[f64; 4]; MAX_MOTORS],
}

impl Effectiveness {
    /// The first [`MAX_MOTORS`] of `columns` (all of them for any valid airframe).
    pub fn new(columns: &[[f64; 4]]) -> Self {
        let mut fixed = [[0.0; 4]; MAX_MOTORS];
        for (column, b) in fixed.iter_mut().zip(columns) {
            *column = *b;
        }
        Self {
            count: columns.len().min(MAX_MOTORS),
            columns: fixed,
        }
    }

    /// [u1, u2, u3, u4] = B·T.
    #[inline]
    pub fn forward(&self, thrusts: &[f64]) -> [f64; 4] {
        let mut u = [0.0; 4];
        for (t, b) in thrusts.iter().zip(&self.columns[..self.count]) {
            for k in 0..4 {
                u[k] += b[k] * t;
            }
        }
        u
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Mixer {
    count: usize,
    /// B: columns (1, −y_i, x_i, −σ_i c_t).
    effectiveness: Effectiveness,
    /// D: the largest |entry| of each row of B.
    row_scale: [f64; 4],
    /// Rows of S⁺ = Sᵀ(SSᵀ)⁻¹.
    allocation: [[f64; 4]; MAX_MOTORS],
    thrust_min: MotorValues,
    thrust_max: MotorValues,
    command_polynomial: Vec<f64>,
}

impl Mixer {
    /// Validates the airframe (every field, and that its layout can produce thrust and three independent moments).
    pub fn new(airframe: &Airframe) -> Result<Self, ConfigError> {
        airframe.validate()?;
        let count = airframe.motors.len();
        let (s, row_scale) = airframe.scaled_effectiveness()?;
        let effectiveness = Effectiveness::new(&airframe.effectiveness_columns());
        let pseudo_inverse = if count == 4 {
            Matrix4::from_fn(|k, i| s[(k, i)])
                .try_inverse()
                .map(|m| DMatrix::from_column_slice(4, 4, m.as_slice()))
        } else {
            let gram = Matrix4::from_fn(|a, b| s.row(a).dot(&s.row(b)));
            gram.try_inverse()
                .map(|g| s.transpose() * DMatrix::from_column_slice(4, 4, g.as_slice()))
        }
        .ok_or_else(|| ConfigError::new("motors", "the effectiveness matrix is not invertible"))?;
        let mut allocation = [[0.0; 4]; MAX_MOTORS];
        for (i, row) in allocation.iter_mut().take(count).enumerate() {
            *row = [0, 1, 2, 3].map(|k| pseudo_inverse[(i, k)]);
        }
        let limits = |f: fn(&crate::airframe::Motor) -> f64| {
            MotorValues::from_slice(&airframe.motors.iter().map(f).collect::<Vec<_>>())
        };
        Ok(Self {
            count,
            effectiveness,
            row_scale,
            allocation,
            thrust_min: limits(|m| m.thrust_min),
            thrust_max: limits(|m| m.thrust_max),
            command_polynomial: airframe.command_polynomial.clone(),
        })
    }

    pub fn motor_count(&self) -> usize {
        self.count
    }

    /// B⁺u, before saturation. Each sum starts from its first term so that a −0 stays −0, as before.
    #[inline]
    pub fn allocate(&self, u: [f64; 4]) -> MotorValues {
        let scaled = [0, 1, 2, 3].map(|k| u[k] / self.row_scale[k]);
        let mut out = MotorValues::zeros(self.count);
        for (t, a) in out.iter_mut().zip(&self.allocation) {
            *t = a[0] * scaled[0] + a[1] * scaled[1] + a[2] * scaled[2] + a[3] * scaled[3];
        }
        out
    }

    /// [u1, u2, u3, u4] = B·T, as the mixer models the vehicle.
    pub fn forward(&self, thrusts: &[f64]) -> [f64; 4] {
        self.effectiveness.forward(thrusts)
    }

    #[inline]
    pub fn saturate(&self, thrusts: &MotorValues) -> MotorValues {
        let mut out = *thrusts;
        let limits = self.thrust_min.iter().zip(self.thrust_max.iter());
        // f64::clamp without its assert (lo ≤ hi is checked once, by the airframe's validation); NaN stays NaN.
        for (t, (lo, hi)) in out.iter_mut().zip(limits) {
            *t = if *t < *lo {
                *lo
            } else if *t > *hi {
                *hi
            } else {
                *t
            };
        }
        out
    }

    /// (thrust_min, thrust_max) of motor `i`, N.
    pub fn thrust_limits(&self, i: usize) -> (f64, f64) {
        (self.thrust_min[i], self.thrust_max[i])
    }

    /// Normalized motor command for a thrust in N, clamped to [0, 1]: the X8's fit covers 0.3–9.5 N and exceeds 1
    /// near the simulator's 10.625 N ceiling (quirk 19).
    #[inline]
    pub fn command(&self, thrust: f64) -> f64 {
        self.command_polynomial
            .iter()
            .fold(0.0, |acc, c| acc * thrust + c)
            .clamp(0.0, 1.0)
    }
}
