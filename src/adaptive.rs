//! The adaptive law (20) for one MRAC loop: dead zone (21), blockwise projection (4) and optional e-modification.
//!
//! K̂ = [K̂x; K̂r; Θ̂] multiplies π = [x; r; −Φ], so with g = eᵀ(P + V_e M)B / H (a row of length m) the law
//! K̂̇ = Proj(K̂, −Γ μ(‖e‖) π g) splits into K̂x̂̇ = −Γx μ x g, K̂ṙ = −Γr μ r g and Θ̂̇ = +ΓΘ μ Φ g.
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::config::{Check, DeadZoneConfig, EModificationConfig, ProjectionConfig};
use crate::error::ConfigError;
use crate::error::InvalidState;
use crate::projection::EllipsoidProjection;

/// Adaptive gains of one MRAC loop: K̂x (n×m), K̂r (m×m), Θ̂ (N×m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveGains<Kx, Kr, Th> {
    pub kx: Kx,
    pub kr: Kr,
    pub theta: Th,
}

/// Which projection operators changed the adaptive-law derivative this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ProjectionFlags {
    pub kx: bool,
    pub kr: bool,
    pub theta: bool,
}

/// Frobenius norms of the adaptive gain blocks.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GainNorms {
    pub kx: f64,
    pub kr: f64,
    pub theta: f64,
}

/// Ramp dead zone μ of eq. (21).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadZone {
    e0: f64,
    e1: f64,
}

impl DeadZone {
    pub fn new(field: &str, config: &DeadZoneConfig) -> Result<Self, ConfigError> {
        Check::non_negative(&format!("{field}.e0"), config.e0)?;
        Check::positive(&format!("{field}.e1"), config.e1)?;
        Check::greater(
            &format!("{field}.e1"),
            config.e1,
            &format!("{field}.e0"),
            config.e0,
        )?;
        Ok(Self {
            e0: config.e0,
            e1: config.e1,
        })
    }

    pub fn factor(&self, error_norm: f64) -> f64 {
        ((error_norm - self.e0) / (self.e1 - self.e0)).clamp(0.0, 1.0)
    }
}

/// Adaptation rates, projection sets and leakage of one loop with state dimension N, input
/// dimension M and regressor dimension R.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveLaw<const N: usize, const M: usize, const R: usize> {
    gamma_x: SVector<f64, N>,
    gamma_r: SVector<f64, M>,
    gamma_theta: SVector<f64, R>,
    pub dead_zone: DeadZone,
    projection_kx: EllipsoidProjection,
    projection_kr: EllipsoidProjection,
    projection_theta: EllipsoidProjection,
    e_modification: Option<f64>,
}

pub type Gains<const N: usize, const M: usize, const R: usize> =
    AdaptiveGains<SMatrix<f64, N, M>, SMatrix<f64, M, M>, SMatrix<f64, R, M>>;

/// The adaptive gains' time derivative and which projections acted.
#[derive(Debug, Clone, PartialEq)]
pub struct GainRates<const N: usize, const M: usize, const R: usize> {
    pub rates: Gains<N, M, R>,
    pub projection: ProjectionFlags,
}

impl<const N: usize, const M: usize, const R: usize> AdaptiveLaw<N, M, R> {
    /// `field` is the JSON section (e.g. `outer`) the rates come from, for error messages.
    pub fn new(
        field: &str,
        gamma_x: &[f64; N],
        gamma_r: &[f64; M],
        gamma_theta: &[f64; R],
        dead_zone: &DeadZoneConfig,
        projection: &ProjectionConfig,
        e_modification: &EModificationConfig,
    ) -> Result<Self, ConfigError> {
        // Γ is diagonal here, so "symmetric positive definite" means every entry > 0.
        Check::all_positive(&format!("{field}.gamma_x"), gamma_x)?;
        Check::all_positive(&format!("{field}.gamma_r"), gamma_r)?;
        Check::all_positive(&format!("{field}.gamma_theta"), gamma_theta)?;
        let proj = |name: &str, a: f64| {
            EllipsoidProjection::new(a, projection.alpha)
                .map_err(|rule| ConfigError::new(format!("{field}.projection.{name}"), rule))
        };
        let e_modification = if e_modification.enabled {
            Some(Check::non_negative(
                &format!("{field}.e_modification.sigma"),
                e_modification.sigma,
            )?)
        } else {
            None
        };
        Ok(Self {
            gamma_x: SVector::from_column_slice(gamma_x),
            gamma_r: SVector::from_column_slice(gamma_r),
            gamma_theta: SVector::from_column_slice(gamma_theta),
            dead_zone: DeadZone::new(&format!("{field}.dead_zone"), dead_zone)?,
            projection_kx: proj("semi_axis_kx", projection.semi_axis_kx)?,
            projection_kr: proj("semi_axis_kr", projection.semi_axis_kr)?,
            projection_theta: proj("semi_axis_theta", projection.semi_axis_theta)?,
            e_modification,
        })
    }

    pub fn zero_gains() -> Gains<N, M, R> {
        AdaptiveGains {
            kx: SMatrix::zeros(),
            kr: SMatrix::zeros(),
            theta: SMatrix::zeros(),
        }
    }

    /// μ_ad = K̂xᵀx + K̂rᵀr − Θ̂ᵀΦ, i.e. K̂ᵀπ of eq. (19).
    pub fn control(
        gains: &Gains<N, M, R>,
        x: &SVector<f64, N>,
        r: &SVector<f64, M>,
        phi: &SVector<f64, R>,
    ) -> SVector<f64, M> {
        gains.kx.tr_mul(x) + gains.kr.tr_mul(r) - gains.theta.tr_mul(phi)
    }

    /// K̂̇ for the row g = eᵀ(P + V_e M)B/H and the dead-zone factor μ(‖e‖).
    pub fn rates(
        &self,
        gains: &Gains<N, M, R>,
        x: &SVector<f64, N>,
        r: &SVector<f64, M>,
        phi: &SVector<f64, R>,
        g: &SMatrix<f64, 1, M>,
        dead_zone: f64,
    ) -> GainRates<N, M, R> {
        let g_norm = g.norm();
        let (kx, kx_active) = self.block(
            &gains.kx,
            x,
            &self.gamma_x,
            g,
            -dead_zone,
            g_norm,
            &self.projection_kx,
        );
        let (kr, kr_active) = self.block(
            &gains.kr,
            r,
            &self.gamma_r,
            g,
            -dead_zone,
            g_norm,
            &self.projection_kr,
        );
        let (theta, theta_active) = self.block(
            &gains.theta,
            phi,
            &self.gamma_theta,
            g,
            dead_zone,
            g_norm,
            &self.projection_theta,
        );
        GainRates {
            rates: AdaptiveGains { kx, kr, theta },
            projection: ProjectionFlags {
                kx: kx_active,
                kr: kr_active,
                theta: theta_active,
            },
        }
    }

    /// One block: Proj(K, Γ(s·v g − σ‖g‖K)·μ) with s = ±μ folded into `signed_dead_zone`.
    ///
    /// The e-modification term always opposes the gain (−σ‖g‖K̂, scaled by the dead zone so that it,
    /// too, rests when the error is small): a literal reading of the reference, which adds it inside the
    /// signed bracket, pushes K̂x and K̂r away from zero and diverges with the payload.
    #[allow(clippy::too_many_arguments)]
    fn block<const B: usize>(
        &self,
        gain: &SMatrix<f64, B, M>,
        regressor: &SVector<f64, B>,
        gamma: &SVector<f64, B>,
        g: &SMatrix<f64, 1, M>,
        signed_dead_zone: f64,
        g_norm: f64,
        projection: &EllipsoidProjection,
    ) -> (SMatrix<f64, B, M>, bool) {
        let mut rate = regressor * g * signed_dead_zone;
        if let Some(sigma) = self.e_modification {
            rate -= gain * (sigma * g_norm * signed_dead_zone.abs());
        }
        for (mut row, gamma_i) in rate.row_iter_mut().zip(gamma.iter()) {
            row *= *gamma_i;
        }
        let active = projection.project(gain.as_slice(), rate.as_mut_slice());
        (rate, active)
    }

    /// One forward-Euler step `next` = K̂ + h·K̂̇ of the law from `gains` = K̂, each block then confined to its
    /// projection set ([`EllipsoidProjection::confine`]: the discrete counterpart of Theorem III.1's invariance);
    /// returns which projections acted. The same arithmetic as [`Self::rates`] followed by the Euler step: each
    /// block's rate reads only that block, so the blocks are advanced one after the other, written straight
    /// into the next state without a copy of the rates or of the gains.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &self,
        gains: &Gains<N, M, R>,
        next: &mut Gains<N, M, R>,
        x: &SVector<f64, N>,
        r: &SVector<f64, M>,
        phi: &SVector<f64, R>,
        g: &SMatrix<f64, 1, M>,
        dead_zone: f64,
        h: f64,
    ) -> ProjectionFlags {
        let g_norm = g.norm();
        let kx = self.advance_block(
            &gains.kx,
            &mut next.kx,
            x,
            &self.gamma_x,
            g,
            -dead_zone,
            g_norm,
            &self.projection_kx,
            h,
        );
        let kr = self.advance_block(
            &gains.kr,
            &mut next.kr,
            r,
            &self.gamma_r,
            g,
            -dead_zone,
            g_norm,
            &self.projection_kr,
            h,
        );
        let theta = self.advance_block(
            &gains.theta,
            &mut next.theta,
            phi,
            &self.gamma_theta,
            g,
            dead_zone,
            g_norm,
            &self.projection_theta,
            h,
        );
        ProjectionFlags { kx, kr, theta }
    }

    #[allow(clippy::too_many_arguments)]
    fn advance_block<const B: usize>(
        &self,
        gain: &SMatrix<f64, B, M>,
        next: &mut SMatrix<f64, B, M>,
        regressor: &SVector<f64, B>,
        gamma: &SVector<f64, B>,
        g: &SMatrix<f64, 1, M>,
        signed_dead_zone: f64,
        g_norm: f64,
        projection: &EllipsoidProjection,
        h: f64,
    ) -> bool {
        let (rate, active) = self.block(gain, regressor, gamma, g, signed_dead_zone, g_norm, projection);
        *next = gain + rate * h;
        projection.confine(next.as_mut_slice());
        active
    }

    pub fn norms(gains: &Gains<N, M, R>) -> GainNorms {
        GainNorms {
            kx: gains.kx.norm(),
            kr: gains.kr.norm(),
            theta: gains.theta.norm(),
        }
    }

    /// A restored state's gains: every entry finite and each block inside its projection set (the invariant
    /// [`Self::advance`] keeps). `field` names the gains in the state (e.g. `outer.gains`); the error
    /// names the block (`outer.gains.kx`) and the rule.
    pub fn check_gains(&self, field: &str, gains: &Gains<N, M, R>) -> Result<(), InvalidState> {
        let blocks = [
            ("kx", gains.kx.as_slice(), &self.projection_kx),
            ("kr", gains.kr.as_slice(), &self.projection_kr),
            ("theta", gains.theta.as_slice(), &self.projection_theta),
        ];
        for (name, theta, projection) in blocks {
            let quantity = format!("{field}.{name}");
            InvalidState::finite(&quantity, theta)?;
            projection
                .check_contains(theta)
                .map_err(|rule| InvalidState::new(quantity, rule))?;
        }
        Ok(())
    }

    /// Projection sets of the three blocks (K̂x, K̂r, Θ̂), for checks of Theorem III.1's invariance.
    pub fn projections(&self) -> [&EllipsoidProjection; 3] {
        [&self.projection_kx, &self.projection_kr, &self.projection_theta]
    }
}
