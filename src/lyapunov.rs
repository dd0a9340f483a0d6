//! Continuous algebraic Lyapunov equation AᵀX + XA + Q = 0.
//!
//! The controller needs two solutions of this equation, both with A = A_ref (the Hurwitz
//! reference-model matrix):
//!
//! * P in paper eq. (14), −Q = A_refᵀP + PA_ref, whose λmax(P) enters λ_sat and whose
//!   quadratic form eᵀPe is the Lyapunov function of the tracking error;
//! * M in paper eq. (10), −Q_M = A_refᵀM + MA_ref, the compatibility condition between the
//!   reference trajectory and the funnel constraint set (H = η_max − η² − eᵀMe).
//!
//! Both are written in the paper with −Q on the left; here the equation is rearranged as
//! AᵀX + XA + Q = 0, which is the same equation. For a Hurwitz A and a symmetric positive
//! definite Q the solution is unique, symmetric and positive definite, which is what the
//! stability argument of Theorem IV.1 relies on; the solver therefore refuses a non-Hurwitz A
//! instead of returning a matrix that would silently break that argument.
//!
//! The matrices are small (n = 6 for the translational loop), so the equation is solved in its
//! Kronecker (vectorised) form with a dense LU factorisation. That costs O(n⁶) and is meant for
//! n up to about 10–20; it runs once at configuration time, never inside the control loop.
use nalgebra::{DMatrix, DVector, Schur};

use crate::symmetric::is_symmetric;

/// Relative tolerance on the residual: a solution is accepted when
/// ‖AᵀX + XA + Q‖_F ≤ `RESIDUAL_RTOL` · max(1, ‖Q‖_F).
pub const RESIDUAL_RTOL: f64 = 1e-9;

/// Iteration cap for the Schur (QR) iteration used to get the eigenvalues of A, per unit of
/// dimension. The default nalgebra call iterates without a limit, which would hang on a matrix
/// containing NaN.
const SCHUR_ITERATIONS_PER_DIM: usize = 1000;

/// Why a Lyapunov equation could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    #[error("matrix A is {rows}x{cols}, Q is {q_rows}x{q_cols}: both must be square and of the same size")]
    Shape {
        rows: usize,
        cols: usize,
        q_rows: usize,
        q_cols: usize,
    },
    #[error("A is not Hurwitz (max real part of its eigenvalues = {max_real_part})")]
    NotHurwitz { max_real_part: f64 },
    #[error("the Kronecker system is singular")]
    Singular,
    #[error("residual ‖AᵀX + XA + Q‖ = {residual} exceeds tolerance {tolerance}")]
    Residual { residual: f64, tolerance: f64 },
}

/// Solves AᵀX + XA + Q = 0 for X.
///
/// This is paper eq. (14) with (A, Q) = (A_ref, Q), giving P, and eq. (10) with
/// (A, Q) = (A_ref, Q_M), giving M.
///
/// Steps, and why each is there:
/// 1. A and Q must be square and of equal size ([`LyapunovError::Shape`]).
/// 2. A must be Hurwitz (all eigenvalues with negative real part, see
///    [`max_real_eigenvalue`]); otherwise the solution either does not exist, is not unique, or
///    is not positive definite for a positive definite Q, and the funnel MRAC stability proof
///    does not apply ([`LyapunovError::NotHurwitz`], also returned when A contains NaN).
/// 3. With column-major vectorisation, vec(AᵀX) = (I ⊗ Aᵀ) vec(X) and
///    vec(XA) = (Aᵀ ⊗ I) vec(X), so (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X) = −vec(Q) is solved by LU
///    ([`LyapunovError::Singular`] if the factorisation cannot solve it; for a Hurwitz A the
///    operator's eigenvalues λᵢ + λⱼ are all non-zero, so this only happens numerically).
/// 4. If Q is symmetric the exact solution is symmetric; X is replaced by (X + Xᵀ)/2 to remove
///    rounding asymmetry, so that downstream symmetric eigen-decompositions (λmax(P), eig(M))
///    see an exactly symmetric matrix.
/// 5. The residual ‖AᵀX + XA + Q‖_F is checked against
///    [`RESIDUAL_RTOL`] · max(1, ‖Q‖_F) ([`LyapunovError::Residual`]), which also catches
///    non-finite entries in Q.
pub fn solve_continuous_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let (rows, cols) = a.shape();
    let (q_rows, q_cols) = q.shape();
    if rows != cols || q_rows != q_cols || rows != q_rows {
        return Err(LyapunovError::Shape {
            rows,
            cols,
            q_rows,
            q_cols,
        });
    }
    let n = rows;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }

    let max_real_part = max_real_eigenvalue(a);
    // NaN (non-finite A, or no Schur convergence) is rejected too.
    if max_real_part.is_nan() || max_real_part >= 0.0 {
        return Err(LyapunovError::NotHurwitz { max_real_part });
    }

    let identity = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let kron = identity.kronecker(&at) + at.kronecker(&identity);
    // DMatrix storage is column-major, so its slice is exactly vec(Q).
    let rhs = -DVector::from_column_slice(q.as_slice());
    let vec_x = kron.lu().solve(&rhs).ok_or(LyapunovError::Singular)?;
    let mut x = DMatrix::from_column_slice(n, n, vec_x.as_slice());

    if is_symmetric(q) {
        x = (&x + x.transpose()) * 0.5;
    }

    let res = residual(a, &x, q);
    let tolerance = RESIDUAL_RTOL * q.norm().max(1.0);
    // A NaN residual (non-finite Q or X) is an error too.
    if res.is_nan() || res > tolerance {
        return Err(LyapunovError::Residual {
            residual: res,
            tolerance,
        });
    }
    Ok(x)
}

/// Frobenius norm of the residual AᵀX + XA + Q of a candidate solution X.
///
/// Panics if the shapes are incompatible (a programming error; [`solve_continuous_lyapunov`]
/// checks shapes before calling it).
pub fn residual(a: &DMatrix<f64>, x: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    (a.transpose() * x + x * a + q).norm()
}

/// Largest real part of the eigenvalues of a square matrix (its spectral abscissa).
///
/// A is Hurwitz exactly when this is negative. The eigenvalues come from nalgebra's real Schur
/// decomposition (complex pairs from its 2×2 blocks). Returns `f64::NEG_INFINITY` for a 0×0
/// matrix and NaN if A contains a non-finite entry or the Schur iteration does not converge.
///
/// Panics if `a` is not square.
pub fn max_real_eigenvalue(a: &DMatrix<f64>) -> f64 {
    assert!(
        a.is_square(),
        "max_real_eigenvalue: matrix is {}x{}, expected square",
        a.nrows(),
        a.ncols()
    );
    let n = a.nrows();
    if n == 0 {
        return f64::NEG_INFINITY;
    }
    if a.iter().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    let max_iterations = SCHUR_ITERATIONS_PER_DIM * n.max(1);
    match Schur::try_new(a.clone(), f64::EPSILON, max_iterations) {
        Some(schur) => schur
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max),
        None => f64::NAN,
    }
}
