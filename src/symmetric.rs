//! Symmetric matrices: the one symmetry test (validation, the Lyapunov solver) and λ_sat's certified
//! smallest eigenvalue.
use nalgebra::{Dim, Matrix, Matrix6, RawStorage, Vector6};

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

/// Certified-bound width of [`smallest_eigenpair`]'s fast path, relative to ‖A‖_F: the returned value ρ is
/// within `SMALLEST_EIGENVALUE_RTOL · ‖A‖_F` of λ_min(A) (see there for the argument).
pub const SMALLEST_EIGENVALUE_RTOL: f64 = 1e-12;

/// Allowance for the rounding of forming A − σI and of the Cholesky factorization, relative to ‖A‖_F. A
/// Cholesky factorization of C that completes in floating point is the exact one of C + ΔC with
/// ‖ΔC‖₂ ≤ γ₇·tr|C| ≲ 7.8e-16·6·2‖A‖_F ≈ 1e-14‖A‖_F for 6×6 and ‖C‖ ≤ 2‖A‖_F (Higham, Thm 10.3); doubled.
pub const CHOLESKY_ROUNDING_RTOL: f64 = 2e-14;

/// Rayleigh-quotient iterations tried from the warm start before falling back to the full solve: each
/// converges cubically, so two suffice for a start from a neighbouring matrix; more means the start was poor.
const MAX_RAYLEIGH_ITERATIONS: usize = 3;

/// Residual ‖Ax − ρx‖ (relative to ‖A‖_F) below which the certificate is worth trying: by Kato–Temple
/// ρ − λ_min ≤ ‖r‖²/gap, so for any spectral gap above 1e-4‖A‖_F ρ is then within the tolerance.
const TRY_CERTIFICATE_RTOL: f64 = 1e-8;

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
/// Fast path: Rayleigh-quotient iteration from the warm start gives a unit x and ρ = xᵀAx, an upper bound of
/// λ_min (Rayleigh). The answer is certified by a lower bound: if the Cholesky factorization of
/// A − σI with σ = ρ − `SMALLEST_EIGENVALUE_RTOL`·‖A‖_F completes, A − σI is positive definite up to the
/// factorization's rounding, so λ_min > σ − `CHOLESKY_ROUNDING_RTOL`·‖A‖_F. Hence
/// |ρ − λ_min| ≤ (1e-12 + 2e-14)·‖A‖_F plus the rounding of ρ itself (≈ 6u‖A‖_F) — the same order as the
/// full solve's own backward error. No assumption on the spectral gap or on the warm start is needed: a bad
/// start only fails the certificate, and then (or for a non-finite `a`) the full symmetric eigen-solve runs.
/// The same factorization gives one step of inverse iteration with a shift within 1e-12‖A‖ of λ_min,
/// which makes the returned vector an excellent warm start for the next, slightly different matrix.
pub fn smallest_eigenpair(a: &Matrix6<f64>, warm: Option<&Vector6<f64>>) -> SmallestEigenpair {
    warm.and_then(|x| certified_from_warm_start(a, x))
        .unwrap_or_else(|| full_solve(a))
}

fn certified_from_warm_start(a: &Matrix6<f64>, warm: &Vector6<f64>) -> Option<SmallestEigenpair> {
    let scale = a.norm();
    let warm_norm = warm.norm();
    if !(scale.is_finite() && scale > 0.0 && warm_norm.is_finite() && warm_norm > 0.0) {
        return None;
    }
    let mut x = warm / warm_norm;
    for _ in 0..=MAX_RAYLEIGH_ITERATIONS {
        let ax = a * x;
        let rho = x.dot(&ax);
        let residual = (ax - x * rho).norm();
        if residual <= TRY_CERTIFICATE_RTOL * scale {
            let sigma = rho - SMALLEST_EIGENVALUE_RTOL * scale;
            let shifted = a - Matrix6::from_diagonal_element(sigma);
            if let Some(cholesky) = shifted.cholesky() {
                let next = cholesky.solve(&x);
                let next_norm = next.norm();
                let vector = if next_norm.is_finite() && next_norm > 0.0 {
                    next / next_norm
                } else {
                    x
                };
                return Some(SmallestEigenpair {
                    value: rho,
                    vector,
                    certified: true,
                });
            }
        }
        // Rayleigh-quotient step: (A − ρI) y = x. A singular A − ρI means ρ is an eigenvalue to working
        // precision, which the certificate above will have settled unless ρ is not the smallest one.
        let y = (a - Matrix6::from_diagonal_element(rho)).lu().solve(&x)?;
        let y_norm = y.norm();
        if !(y_norm.is_finite() && y_norm > 0.0) {
            return None;
        }
        x = y / y_norm;
    }
    None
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
