//! Symmetric matrices: the one symmetry test (validation, the Lyapunov solver) and λ_sat's certified
//! smallest eigenvalue.
use nalgebra::{DMatrix, Dim, Matrix, Matrix6, RawStorage, Vector6};

use crate::error::ConfigError;

/// Relative asymmetry below which a matrix counts as symmetric (rounding of a JSON round trip or a solve).
const SYMMETRY_RTOL: f64 = 1e-12;

/// Whether `m` is square and equals its transpose up to rounding: max |mᵢⱼ − mⱼᵢ| ≤ 1e-12 · max(max |mᵢⱼ|, 1).
///
/// The floor at 1 makes the tolerance absolute for small matrices, as the residual checks of the solvers are.
/// A non-finite entry makes the matrix non-symmetric.
pub fn is_symmetric<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> bool {
    let (rows, cols) = m.shape();
    if rows != cols {
        return false;
    }
    let mut asymmetry = 0.0f64;
    let mut largest = 0.0f64;
    for i in 0..rows {
        for j in 0..cols {
            let (a, b) = (m[(i, j)], m[(j, i)]);
            if !a.is_finite() {
                return false;
            }
            asymmetry = asymmetry.max((a - b).abs());
            largest = largest.max(a.abs());
        }
    }
    asymmetry <= SYMMETRY_RTOL * largest.max(1.0)
}

/// A configuration matrix's rule: finite, symmetric and positive (semi)definite; `field` names it in the error.
pub(crate) fn symmetric_positive_definite(
    field: &str,
    m: &DMatrix<f64>,
    semi: bool,
) -> Result<(), ConfigError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ConfigError::new(field, "must contain only finite numbers"));
    }
    if !is_symmetric(m) {
        return Err(ConfigError::new(field, "must be symmetric"));
    }
    let lambda_min = m.clone().symmetric_eigen().eigenvalues.min();
    if (semi && lambda_min < -1e-12) || (!semi && lambda_min <= 0.0) {
        let what = if semi {
            "positive semidefinite"
        } else {
            "positive definite"
        };
        return Err(ConfigError::new(
            field,
            format!("must be {what}, smallest eigenvalue is {lambda_min}"),
        ));
    }
    Ok(())
}

/// Certified-bound width of [`smallest_eigenpair`]'s fast path, relative to ‖A‖_F: the returned value ρ is
/// within `SMALLEST_EIGENVALUE_RTOL · ‖A‖_F` of λ_min(A) (see there for the argument).
pub const SMALLEST_EIGENVALUE_RTOL: f64 = 1e-12;

/// Allowance for the rounding of forming A − σI and of the Cholesky factorization, relative to ‖A‖_F. A
/// Cholesky factorization of C that completes in floating point is the exact one of C + ΔC with
/// ‖ΔC‖₂ ≤ γ₇·tr|C| ≲ 7.8e-16·6·2‖A‖_F ≈ 1e-14‖A‖_F for 6×6 and ‖C‖ ≤ 2‖A‖_F (Higham, Thm 10.3); doubled.
pub const CHOLESKY_ROUNDING_RTOL: f64 = 2e-14;

/// Inverse-iteration steps tried from the warm start before falling back to the full solve. Each step
/// shrinks the residual by about 3‖r‖/gap, so a start from a neighbouring matrix needs one to three.
const MAX_INVERSE_ITERATIONS: usize = 4;

/// Residual ‖Ax − ρx‖ (relative to ‖A‖_F) below which the certificate is tried: by Kato–Temple
/// ρ − λ_min ≤ ‖r‖²/gap, so for a spectral gap above 1e-2‖A‖_F ρ is then within the tolerance.
const CERTIFY_RESIDUAL_RTOL: f64 = 1e-7;

/// The smallest eigenvalue of a symmetric matrix and a unit eigenvector for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallestEigenpair {
    pub value: f64,
    pub vector: Vector6<f64>,
    /// Whether the certified fast path gave it (otherwise the full symmetric eigen-solve did).
    pub certified: bool,
}

/// λ_min of the symmetric 6×6 `a`, from a warm-start vector (last tick's eigenvector) when one is given.
///
/// Fast path: for a unit x, ρ = xᵀAx is an upper bound of λ_min (Rayleigh). The answer is certified by a
/// lower bound: if the Cholesky factorization of A − σI with σ = ρ − `SMALLEST_EIGENVALUE_RTOL`·‖A‖_F
/// completes, A − σI is positive definite up to the factorization's rounding, so
/// λ_min > σ − `CHOLESKY_ROUNDING_RTOL`·‖A‖_F. Hence |ρ − λ_min| ≤ (1e-12 + 2e-14)·‖A‖_F plus the rounding
/// of ρ itself (≈ 6u‖A‖_F, the order of the full solve's own backward error). Nothing is assumed about the
/// spectral gap or the warm start: a bad start only fails the certificate, and then (or for a non-finite
/// `a`) the full symmetric eigen-solve runs.
///
/// Until ρ is that close, x is improved by inverse iteration with a shift σ = ρ − 2‖Ax − ρx‖ just below
/// λ_min (by Weinstein's bound an eigenvalue lies within ‖Ax − ρx‖ of ρ; when the Cholesky factorization of
/// A − σI fails, that eigenvalue is not the smallest and the start is given up). Positive-definite shifts
/// keep every solve a Cholesky one, which is far cheaper than the LU of a Rayleigh-quotient step.
pub fn smallest_eigenpair(a: &Matrix6<f64>, warm: Option<&Vector6<f64>>) -> SmallestEigenpair {
    warm.and_then(|x| certified_from_warm_start(a, x))
        .unwrap_or_else(|| full_solve(a))
}

fn certified_from_warm_start(a: &Matrix6<f64>, warm: &Vector6<f64>) -> Option<SmallestEigenpair> {
    let scale = a.norm();
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let tolerance = SMALLEST_EIGENVALUE_RTOL * scale;
    let mut x = unit(warm)?;
    for _ in 0..=MAX_INVERSE_ITERATIONS {
        let ax = a * x;
        let rho = x.dot(&ax);
        let residual = (ax - x * rho).norm();
        let certifying = residual <= CERTIFY_RESIDUAL_RTOL * scale;
        let shift = if certifying {
            rho - tolerance
        } else {
            rho - 2.0 * residual - CHOLESKY_ROUNDING_RTOL * scale
        };
        let Some(cholesky) = (a - Matrix6::from_diagonal_element(shift)).cholesky() else {
            if certifying {
                // ρ is not yet within the tolerance (a small spectral gap): iterate with a lower shift.
                let shift = rho - 2.0 * residual - CHOLESKY_ROUNDING_RTOL * scale;
                x = unit(&(a - Matrix6::from_diagonal_element(shift)).cholesky()?.solve(&x))?;
                continue;
            }
            return None;
        };
        let next = unit(&cholesky.solve(&x));
        if certifying {
            // λ_min ∈ (shift − rounding, ρ] is proven. The step just taken, with a shift that close to λ_min,
            // has converged by a factor ~1e-12/gap, so its Rayleigh quotient is λ_min to rounding; it is
            // taken when it lies in the proven interval (it always should), ρ otherwise.
            let (value, vector) = match next {
                Some(v) => {
                    let refined = v.dot(&(a * v));
                    let value = if refined >= shift && refined <= rho {
                        refined
                    } else {
                        rho
                    };
                    (value, v)
                }
                None => (rho, x),
            };
            return Some(SmallestEigenpair {
                value,
                vector,
                certified: true,
            });
        }
        x = next?;
    }
    None
}

/// The Rayleigh quotient xᵀAx of x normalized, and that unit x: an upper bound of λ_min(A) for any
/// non-zero x, so it can settle "λ_min < threshold" without a solve. `None` for a zero or non-finite x.
// Every funnel tick, on the matrix λ_sat has just formed (inlined with it).
#[inline(always)]
pub fn rayleigh_quotient(a: &Matrix6<f64>, x: &Vector6<f64>) -> Option<(f64, Vector6<f64>)> {
    let x = unit(x)?;
    Some((x.dot(&(a * x)), x))
}

/// `v / ‖v‖`, or `None` for a zero or non-finite `v`.
fn unit(v: &Vector6<f64>) -> Option<Vector6<f64>> {
    let norm = v.norm();
    (norm.is_finite() && norm > 0.0).then(|| v / norm)
}

fn full_solve(a: &Matrix6<f64>) -> SmallestEigenpair {
    let eigen = a.symmetric_eigen();
    let (index, value) = eigen.eigenvalues.argmin();
    SmallestEigenpair {
        value,
        vector: eigen.eigenvectors.column(index).into_owned(),
        certified: false,
    }
}
