//! The funnel of Theorem IV.1: constraint function H (9), V_e (15), λ_sat (13), σ_nom (12), ξ (18) and the
//! η switching law (16a–e), with parameters validated against every condition the theorem states.
use nalgebra::{DMatrix, Matrix6, Vector6};
use serde::{Deserialize, Serialize};

use crate::config::{Check, FunnelConfig, LambdaSatForm};
use crate::error::ConfigError;
use crate::error::InvalidState;
use crate::lyapunov::solve_continuous_lyapunov;
use crate::symmetric::{is_symmetric, rayleigh_quotient, smallest_eigenpair};

/// Which case of the η law (16a–e) fired; `Inactive` for the classical and baseline laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum EtaCase {
    #[default]
    Inactive = 0,
    /// (16a): H ≤ δ2, the funnel may only widen as fast as the error approaches it.
    NearBoundary = 1,
    /// (16b): η̇ = σ_nom.
    Nominal = 2,
    /// (16c): η at its lower bound √δ1.
    AtLowerBound = 3,
    /// (16d): η at its upper bound √(η_max − δ3).
    AtUpperBound = 4,
    /// (16e): ‖e‖ ≤ e_min, η frozen.
    Frozen = 5,
}

/// Added to ‖e‖ in the 2ξ̄_d/‖e‖ term of λ_sat, as the reference does, so that e = 0 gives a finite value.
const ERROR_NORM_FLOOR: f64 = 1e-15;

/// Validated funnel parameters and the matrices derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct Funnel {
    pub eta_max: f64,
    pub delta1: f64,
    pub delta2: f64,
    pub delta3: f64,
    pub e_min: f64,
    pub xi_bar_d: f64,
    pub nu: f64,
    pub u_max: f64,
    pub u_min: f64,
    pub du_min: f64,
    pub lambda_sat_form: LambdaSatForm,
    /// M of eq. (10).
    pub m: Matrix6<f64>,
    pub q_m: Matrix6<f64>,
    /// √δ1 and √(η_max − δ3): the bounds of η.
    pub eta_lower: f64,
    pub eta_upper: f64,
    /// η(t0) = √(η_max − diameter0).
    pub eta_initial: f64,
    lambda_min_q: f64,
    lambda_max_p: f64,
    lambda_min_q_m: f64,
    lambda_max_m: f64,
}

/// λ_sat and the eigenvector of the eigenvalue form's λ_min (the next tick's warm start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LambdaSat {
    pub value: f64,
    pub eigenvector: Option<Vector6<f64>>,
}

/// H, eᵀMe and V_e at one (η, e).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FunnelConstraint {
    pub h: f64,
    pub weighted_error: f64,
    pub v_e: f64,
}

/// Eigenvalues only: λ_sat needs them every tick, and the eigenvectors were most of the cost.
fn eigenvalues(m: &Matrix6<f64>) -> Vector6<f64> {
    m.symmetric_eigenvalues()
}

impl Funnel {
    /// Builds the funnel for the reference model A_ref with Lyapunov pair (P, Q) of eq. (14).
    pub fn new(
        config: &FunnelConfig,
        a_ref: &Matrix6<f64>,
        p: &Matrix6<f64>,
        q: &Matrix6<f64>,
    ) -> Result<Self, ConfigError> {
        let eta_max = Check::positive("funnel.eta_max", config.eta_max)?;
        let delta1 = Check::positive("funnel.delta1", config.delta1)?;
        let delta2 = Check::positive("funnel.delta2", config.delta2)?;
        let delta3 = Check::finite("funnel.delta3", config.delta3)?;
        Check::greater("funnel.delta3", delta3, "funnel.delta2", delta2)?;
        if eta_max <= delta1 + delta3 {
            return Err(ConfigError::new(
                "funnel.eta_max",
                format!("must be > delta1 + delta3 ({}), got {eta_max}", delta1 + delta3),
            ));
        }
        let xi_bar_d = Check::non_negative("funnel.xi_bar_d", config.xi_bar_d)?;
        let q_m = Matrix6::from_fn(|i, j| config.q_m[i][j]);
        for (i, row) in config.q_m.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                Check::finite(&format!("funnel.q_m[{i}][{j}]"), *v)?;
            }
        }
        if !is_symmetric(&q_m) {
            return Err(ConfigError::new("funnel.q_m", "must be symmetric"));
        }
        // Exactly symmetric from here on (a no-op for a symmetric file), so M and the per-tick λ_sat matrix are too.
        let q_m = (q_m + q_m.transpose()) * 0.5;
        let lambda_min_q_m = eigenvalues(&q_m).min();
        if lambda_min_q_m < -1e-12 {
            return Err(ConfigError::new(
                "funnel.q_m",
                format!("must be positive semidefinite, smallest eigenvalue is {lambda_min_q_m}"),
            ));
        }
        let m = solve_continuous_lyapunov(
            &DMatrix::from_iterator(6, 6, a_ref.iter().copied()),
            &DMatrix::from_iterator(6, 6, q_m.iter().copied()),
        )
        .map_err(|e| ConfigError::new("funnel.q_m", format!("Lyapunov equation (10) for M: {e}")))?;
        let m = Matrix6::from_iterator(m.iter().copied());
        let eigenvalues_m = eigenvalues(&m);
        let lambda_min_m = eigenvalues_m.min();
        if lambda_min_m <= 0.0 {
            return Err(ConfigError::new(
                "funnel.q_m",
                format!("M of eq. (10) must be positive definite, its smallest eigenvalue is {lambda_min_m}"),
            ));
        }
        let lambda_max_m = eigenvalues_m.max();
        let lambda_min_q = eigenvalues(q).min();
        let lambda_max_p = eigenvalues(p).max();
        let e_min = match config.e_min {
            Some(e_min) => Check::non_negative("funnel.e_min", e_min)?,
            // eq. (11); needs λmin(Q_M) > 0.
            None if lambda_min_q_m > 0.0 => 2.0 * xi_bar_d * lambda_max_m / lambda_min_q_m,
            None => {
                return Err(ConfigError::new(
                    "funnel.e_min",
                    "cannot be computed from eq. (11) because λmin(Q_M) = 0: give it explicitly",
                ))
            }
        };
        if delta3 <= e_min {
            return Err(ConfigError::new(
                "funnel.delta3",
                format!("must be > e_min ({e_min}), got {delta3}"),
            ));
        }
        let nu = Check::non_negative("funnel.nu", config.nu)?;
        if nu >= lambda_min_q {
            return Err(ConfigError::new(
                "funnel.nu",
                format!("must be < λmin(Q) ({lambda_min_q}), got {nu}"),
            ));
        }
        let u_min = Check::non_negative("funnel.u_min", config.u_min)?;
        let u_max = Check::finite("funnel.u_max", config.u_max)?;
        Check::greater("funnel.u_max", u_max, "funnel.u_min", u_min)?;
        let du_min = Check::positive("funnel.du_min", config.du_min)?;
        let diameter0 = Check::finite("funnel.diameter0", config.diameter0)?;
        if diameter0 < delta3 || diameter0 > eta_max - delta1 {
            return Err(ConfigError::new(
                "funnel.diameter0",
                format!(
                    "must lie in [delta3, eta_max − delta1] = [{delta3}, {}] so that η(t0) ∈ [√δ1, √(η_max − δ3)], got {diameter0}",
                    eta_max - delta1
                ),
            ));
        }
        Ok(Self {
            eta_max,
            delta1,
            delta2,
            delta3,
            e_min,
            xi_bar_d,
            nu,
            u_max,
            u_min,
            du_min,
            lambda_sat_form: config.lambda_sat_form,
            m,
            q_m,
            eta_lower: delta1.sqrt(),
            eta_upper: (eta_max - delta3).sqrt(),
            eta_initial: (eta_max - diameter0).sqrt(),
            lambda_min_q,
            lambda_max_p,
            lambda_min_q_m,
            lambda_max_m,
        })
    }

    /// Funnel diameter η_max − η².
    pub fn diameter(&self, eta: f64) -> f64 {
        self.eta_max - eta * eta
    }

    /// H(t, e) of eq. (9) and V_e of eq. (15).
    // Every funnel tick, on the outer loop's error and P (inlined: −50 instructions with the two below, callgrind).
    #[inline(always)]
    pub fn constraint(&self, eta: f64, e: &Vector6<f64>, p: &Matrix6<f64>) -> FunnelConstraint {
        let weighted_error = (e.transpose() * self.m * e)[0];
        let h = self.diameter(eta) - weighted_error;
        let v_e = (e.transpose() * p * e)[0] / h;
        FunnelConstraint {
            h,
            weighted_error,
            v_e,
        }
    }

    /// ξ of eq. (18) on the scalar control effort (the total thrust after the safety mechanism, quirk 13).
    pub fn xi(&self, effort: f64) -> f64 {
        (self.u_max - effort) / (effort - self.u_min).max(self.du_min)
    }

    /// λ_sat of eq. (13) in the selected form. The eigenvalue form is clamped at 0 and maps NaN to 0, as the
    /// reference does; the conservative form is the paper's expression as written.
    ///
    /// The eigenvalue form needs λ_min of a symmetric 6×6 matrix that moves little from tick to tick: `warm`
    /// is last tick's eigenvector ([`LambdaSat::eigenvector`]), from which [`smallest_eigenpair`] certifies
    /// λ_min to 1e-12·‖·‖_F without a full eigen-solve (`None`: the full solve).
    pub fn lambda_sat(
        &self,
        eta: f64,
        e: &Vector6<f64>,
        c: &FunnelConstraint,
        p: &Matrix6<f64>,
        q: &Matrix6<f64>,
        warm: Option<&Vector6<f64>>,
    ) -> LambdaSat {
        let e_norm = e.norm() + ERROR_NORM_FLOOR;
        let disturbance = 2.0 * self.xi_bar_d / e_norm;
        let denominator = 2.0 * self.lambda_max_p * eta;
        match self.lambda_sat_form {
            LambdaSatForm::Eigenvalue => {
                let a = self.lambda_sat_matrix(e, c, p, q);
                // With H > 0 (and the denominator > 0), λ_min < ν means λ_sat is clamped to 0. Any unit
                // vector's Rayleigh quotient bounds λ_min from above, so last tick's eigenvector settles that
                // case without solving, exact up to the rounding of ρ (most ticks of a nominal flight are in it).
                if c.h > 0.0 {
                    if let Some((rho, x)) = warm.and_then(|x| rayleigh_quotient(&a, x)) {
                        if rho < self.nu {
                            return LambdaSat {
                                value: 0.0,
                                eigenvector: Some(x),
                            };
                        }
                    }
                }
                let smallest = smallest_eigenpair(&a, warm);
                let value = c.h * (smallest.value - self.nu) / denominator;
                LambdaSat {
                    value: if value.is_nan() { 0.0 } else { value.max(0.0) },
                    eigenvector: smallest
                        .vector
                        .iter()
                        .all(|x| x.is_finite())
                        .then_some(smallest.vector),
                }
            }
            LambdaSatForm::Conservative => LambdaSat {
                value: c.h
                    * (self.lambda_min_q + c.v_e * self.lambda_min_q_m
                        - self.nu
                        - disturbance * (self.lambda_max_p + c.v_e * self.lambda_max_m))
                    / denominator,
                eigenvector: None,
            },
        }
    }

    /// Q + V_e Q_M − (P + V_e M)·2ξ̄_d/‖e‖: the matrix whose λ_min the eigenvalue form of eq. (13) takes.
    /// Exactly symmetric when `p` and `q` are, as the controller's `OuterParams` are (Q and Q_M are
    /// symmetrized at construction, P and M by the Lyapunov solver): the solvers read only its lower triangle.
    // Every funnel tick: inlined, the 6×6 matrix is formed where λ_sat reads it instead of returned through memory.
    #[inline(always)]
    pub fn lambda_sat_matrix(
        &self,
        e: &Vector6<f64>,
        c: &FunnelConstraint,
        p: &Matrix6<f64>,
        q: &Matrix6<f64>,
    ) -> Matrix6<f64> {
        let disturbance = 2.0 * self.xi_bar_d / (e.norm() + ERROR_NORM_FLOOR);
        q + self.q_m * c.v_e - (p + self.m * c.v_e) * disturbance
    }

    /// η̇ by the code form of (16a–e) (quirk 9: H ≤ δ2 rather than H = δ2, which never holds in discrete time).
    pub fn eta_rate(
        &self,
        eta: f64,
        e: &Vector6<f64>,
        e_dot: &Vector6<f64>,
        h: f64,
        sigma_nom: f64,
    ) -> (f64, EtaCase) {
        if e.norm() <= self.e_min {
            return (0.0, EtaCase::Frozen);
        }
        if eta <= self.eta_lower {
            (sigma_nom.max(0.0), EtaCase::AtLowerBound)
        } else if eta >= self.eta_upper {
            (sigma_nom.min(0.0), EtaCase::AtUpperBound)
        } else if h <= self.delta2 {
            let approach = -(e.transpose() * self.m * e_dot)[0] / eta;
            (approach.min(sigma_nom), EtaCase::NearBoundary)
        } else {
            (sigma_nom, EtaCase::Nominal)
        }
    }

    /// A restored η: finite and inside [√δ1, √(η_max − δ3)], where [`Self::advance_eta`] keeps it (outside,
    /// the funnel diameter and H lose the bounds Theorem IV.1 relies on).
    pub fn check_eta(&self, eta: f64) -> Result<(), InvalidState> {
        InvalidState::finite("eta", &[eta])?;
        if (self.eta_lower..=self.eta_upper).contains(&eta) {
            Ok(())
        } else {
            Err(InvalidState::new(
                "eta",
                format!(
                    "must lie in [√delta1, √(eta_max − delta3)] = [{}, {}], got {eta:?}",
                    self.eta_lower, self.eta_upper
                ),
            ))
        }
    }

    /// One Euler step of η, kept inside [√δ1, √(η_max − δ3)] (the cases (16c–d) stop it only at the bound;
    /// a discrete step may overshoot, so the bound is enforced here).
    pub fn advance_eta(&self, eta: f64, eta_dot: f64, step: f64) -> f64 {
        (eta + step * eta_dot).clamp(self.eta_lower, self.eta_upper)
    }
}
