//! Symmetric matrices: the one symmetry test every validation and the Lyapunov solver use.
use nalgebra::{Dim, Matrix, RawStorage};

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
