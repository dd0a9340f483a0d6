//! Continuous algebraic Lyapunov equation AᵀX + XA + Q = 0.
use nalgebra::DMatrix;

/// Why a Lyapunov equation could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    #[error("matrix A is {rows}x{cols}, Q is {q_rows}x{q_cols}: both must be square and of the same size")]
    Shape { rows: usize, cols: usize, q_rows: usize, q_cols: usize },
    #[error("A is not Hurwitz (max real part of its eigenvalues = {max_real_part})")]
    NotHurwitz { max_real_part: f64 },
    #[error("the Kronecker system is singular")]
    Singular,
    #[error("residual ‖AᵀX + XA + Q‖ = {residual} exceeds tolerance {tolerance}")]
    Residual { residual: f64, tolerance: f64 },
}

/// Solves AᵀX + XA + Q = 0 for X.
pub fn solve_continuous_lyapunov(_a: &DMatrix<f64>, _q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    todo!("lyapunov helper")
}

/// Largest real part of the eigenvalues of a square matrix.
pub fn max_real_eigenvalue(_a: &DMatrix<f64>) -> f64 {
    todo!("lyapunov helper")
}
