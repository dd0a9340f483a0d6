//! Tests of the continuous Lyapunov solver (paper eqs. (10) and (14), reference §5 and §6).
use funnel_mrac::lyapunov::{max_real_eigenvalue, residual, solve_continuous_lyapunov, LyapunovError};
use nalgebra::{DMatrix, SymmetricEigen};
use proptest::prelude::*;

/// A_ref = [[0, I3], [−K_P, −K_D]] with K_P = diag(5, 5, 6), K_D = diag(8, 8, 3) (reference §5).
fn a_ref() -> DMatrix<f64> {
    let kp = [5.0, 5.0, 6.0];
    let kd = [8.0, 8.0, 3.0];
    let mut a = DMatrix::zeros(6, 6);
    for i in 0..3 {
        a[(i, i + 3)] = 1.0;
        a[(i + 3, i)] = -kp[i];
        a[(i + 3, i + 3)] = -kd[i];
    }
    a
}

/// Q = diag(0.06, 0.06, 0.72, 0.06, 0.06, 0.12) (reference §5).
fn q_ref() -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        0.06, 0.06, 0.72, 0.06, 0.06, 0.12,
    ]))
}

/// Q_M = 1.5 · [...] (reference §6).
fn q_m_ref() -> DMatrix<f64> {
    #[rustfmt::skip]
    let base = [
        [2.0,    0.0,    0.0,    0.0,    0.0,   -0.001],
        [0.0,    2.0,    0.0,   -0.001,  0.001,  0.002],
        [0.0,    0.0,    2.0,   -0.001,  0.002,  0.003],
        [0.0,   -0.001, -0.001,  2.488,  0.0,    0.0],
        [0.0,    0.001,  0.002,  0.0,    4.559,  0.001],
        [-0.001, 0.002,  0.003,  0.0,    0.001,  5.725],
    ];
    DMatrix::from_fn(6, 6, |i, j| 1.5 * base[i][j])
}

/// Reference P (reference §5), printed to 4 decimals.
#[rustfmt::skip]
const P_DOC: [[f64; 6]; 6] = [
    [0.0705, 0.0,    0.0,  0.006,  0.0,    0.0],
    [0.0,    0.0705, 0.0,  0.0,    0.006,  0.0],
    [0.0,    0.0,    0.42, 0.0,    0.0,    0.06],
    [0.006,  0.0,    0.0,  0.0045, 0.0,    0.0],
    [0.0,    0.006,  0.0,  0.0,    0.0045, 0.0],
    [0.0,    0.0,    0.06, 0.0,    0.0,    0.04],
];

/// Upper triangle of the reference M (reference §6); the document prints "·" below the
/// diagonal (symmetric), represented here by NaN and not compared.
const NA: f64 = f64::NAN;
#[rustfmt::skip]
const M_DOC: [[f64; 6]; 6] = [
    [3.75375, 0.00075, 0.0015,    0.3,       0.000094,  0.0],
    [NA,      4.72303, -0.002287, -0.000094, 0.3,       0.000011],
    [NA,      NA,      9.833,     0.0,       -0.000013, 0.25],
    [NA,      NA,      NA,        0.27075,   0.0,       0.0],
    [NA,      NA,      NA,        NA,        0.464906,  0.000136],
    [NA,      NA,      NA,        NA,        NA,        1.514583],
];

/// "Matches to 4 decimals": |computed − document| < 5e-5 (half a unit in the 4th decimal).
const FOUR_DECIMALS: f64 = 5e-5;

fn assert_matches_doc(name: &str, x: &DMatrix<f64>, doc: &[[f64; 6]; 6]) {
    for (i, row) in doc.iter().enumerate() {
        for (j, &expected) in row.iter().enumerate() {
            if expected.is_nan() {
                continue;
            }
            let got = x[(i, j)];
            assert!(
                (got - expected).abs() < FOUR_DECIMALS,
                "{name}[{i}][{j}] = {got:.7}, document says {expected} (tolerance {FOUR_DECIMALS})"
            );
        }
    }
}

fn assert_exactly_symmetric(name: &str, x: &DMatrix<f64>) {
    assert_eq!(x, &x.transpose(), "{name} is not exactly symmetric");
}

#[test]
fn p_matches_reference_document() {
    let p = solve_continuous_lyapunov(&a_ref(), &q_ref()).expect("A_ref is Hurwitz");
    assert_matches_doc("P", &p, &P_DOC);
    assert_exactly_symmetric("P", &p);
    assert!(residual(&a_ref(), &p, &q_ref()) < 1e-12);
}

#[test]
fn p_lambda_max_matches_reference_document() {
    let p = solve_continuous_lyapunov(&a_ref(), &q_ref()).unwrap();
    let eig = SymmetricEigen::new(p).eigenvalues;
    let lmax = eig.max();
    assert!(
        (lmax - 0.42925).abs() < FOUR_DECIMALS,
        "λmax(P) = {lmax}, document says 0.42925"
    );
    assert!(
        eig.min() > 0.0,
        "P must be positive definite, eigenvalues {eig:?}"
    );
}

#[test]
fn m_matches_reference_document() {
    let m = solve_continuous_lyapunov(&a_ref(), &q_m_ref()).expect("A_ref is Hurwitz");
    assert_matches_doc("M", &m, &M_DOC);
    assert_exactly_symmetric("M", &m);
    assert!(residual(&a_ref(), &m, &q_m_ref()) < 1e-12);
    // Document: eig(M) ∈ [0.2451, 9.8405].
    let eig = SymmetricEigen::new(m).eigenvalues;
    assert!(
        (eig.min() - 0.2451).abs() < FOUR_DECIMALS,
        "λmin(M) = {}",
        eig.min()
    );
    assert!(
        (eig.max() - 9.8405).abs() < FOUR_DECIMALS,
        "λmax(M) = {}",
        eig.max()
    );
}

#[test]
fn a_ref_spectral_abscissa() {
    // Eigenvalues of A_ref: roots of s² + K_D s + K_P per axis:
    // x, y: −4 ± √11, z: (−3 ± √(9 − 24))/2 = −1.5 ± i√15/2.
    let expected = -4.0 + 11f64.sqrt();
    let got = max_real_eigenvalue(&a_ref());
    assert!(
        (got - expected).abs() < 1e-10,
        "max Re λ(A_ref) = {got}, expected {expected}"
    );
}

#[test]
fn scalar_case_is_closed_form() {
    // a x + x a + q = 0  ⇒  x = −q/(2a).
    let a = DMatrix::from_element(1, 1, -2.5);
    let q = DMatrix::from_element(1, 1, 3.0);
    let x = solve_continuous_lyapunov(&a, &q).unwrap();
    assert!((x[(0, 0)] - 0.6).abs() < 1e-15);
}

#[test]
fn non_hurwitz_is_rejected() {
    let q = DMatrix::<f64>::identity(2, 2);
    // Unstable: eigenvalue +1.
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    match solve_continuous_lyapunov(&a, &q) {
        Err(LyapunovError::NotHurwitz { max_real_part }) => {
            assert!((max_real_part - 1.0).abs() < 1e-12)
        }
        other => panic!("expected NotHurwitz, got {other:?}"),
    }
    // Marginally stable (pure rotation, eigenvalues ±i): not Hurwitz either.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    assert!(matches!(
        solve_continuous_lyapunov(&a, &q),
        Err(LyapunovError::NotHurwitz { .. })
    ));
    // A double integrator (the open-loop translational plant) is not Hurwitz.
    let mut a = DMatrix::zeros(6, 6);
    for i in 0..3 {
        a[(i, i + 3)] = 1.0;
    }
    assert!(matches!(
        solve_continuous_lyapunov(&a, &DMatrix::identity(6, 6)),
        Err(LyapunovError::NotHurwitz { .. })
    ));
    // NaN in A is reported as NotHurwitz (with a NaN abscissa), never as a solution.
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, f64::NAN, 0.0, -1.0]);
    match solve_continuous_lyapunov(&a, &q) {
        Err(LyapunovError::NotHurwitz { max_real_part }) => assert!(max_real_part.is_nan()),
        other => panic!("expected NotHurwitz, got {other:?}"),
    }
}

#[test]
fn non_finite_q_is_rejected() {
    let a = -DMatrix::<f64>::identity(3, 3);
    let mut q = DMatrix::<f64>::identity(3, 3);
    q[(1, 2)] = f64::INFINITY;
    assert!(solve_continuous_lyapunov(&a, &q).is_err());
}

#[test]
fn shape_mismatch_is_rejected() {
    let a = -DMatrix::<f64>::identity(3, 3);
    assert_eq!(
        solve_continuous_lyapunov(&a, &DMatrix::identity(4, 4)),
        Err(LyapunovError::Shape {
            rows: 3,
            cols: 3,
            q_rows: 4,
            q_cols: 4
        })
    );
    assert_eq!(
        solve_continuous_lyapunov(&DMatrix::zeros(2, 3), &DMatrix::identity(2, 2)),
        Err(LyapunovError::Shape {
            rows: 2,
            cols: 3,
            q_rows: 2,
            q_cols: 2
        })
    );
    assert_eq!(
        solve_continuous_lyapunov(&a, &DMatrix::zeros(3, 2)),
        Err(LyapunovError::Shape {
            rows: 3,
            cols: 3,
            q_rows: 3,
            q_cols: 2
        })
    );
}

/// A random n×n Hurwitz matrix: a random matrix R with entries in [−2, 2], shifted so that its
/// spectral abscissa is −margin (A = R − (max Re λ(R) + margin) I).
fn hurwitz(n: usize, entries: &[f64], margin: f64) -> DMatrix<f64> {
    let r = DMatrix::from_column_slice(n, n, &entries[..n * n]);
    let shift = max_real_eigenvalue(&r) + margin;
    r - DMatrix::identity(n, n) * shift
}

fn random_case() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, f64)> {
    (1usize..=8).prop_flat_map(|n| {
        (
            Just(n),
            prop::collection::vec(-2.0..2.0f64, n * n),
            prop::collection::vec(-1.0..1.0f64, n * n),
            0.2..3.0f64,
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Random Hurwitz A of size 1..8 and random symmetric positive definite Q = CᵀC + I/2:
    /// the residual is below 1e-10, X is exactly symmetric and positive definite (Lyapunov's
    /// theorem, which is what makes eᵀPe a Lyapunov function in eq. (14)).
    #[test]
    fn random_hurwitz_spd_q((n, r, c, margin) in random_case()) {
        let a = hurwitz(n, &r, margin);
        prop_assert!(max_real_eigenvalue(&a) < 0.0);
        let c = DMatrix::from_column_slice(n, n, &c);
        let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.5;
        let x = solve_continuous_lyapunov(&a, &q).expect("Hurwitz A must be solvable");
        let res = residual(&a, &x, &q);
        prop_assert!(res < 1e-10, "n = {}, residual = {:e}", n, res);
        prop_assert_eq!(&x, &x.transpose());
        let lmin = SymmetricEigen::new(x).eigenvalues.min();
        prop_assert!(lmin > 0.0, "X not positive definite, λmin = {}", lmin);
    }

    /// Same with a non-symmetric Q (no symmetrisation happens): the residual is still tiny.
    #[test]
    fn random_hurwitz_general_q((n, r, c, margin) in random_case()) {
        let a = hurwitz(n, &r, margin);
        let q = DMatrix::from_column_slice(n, n, &c);
        let x = solve_continuous_lyapunov(&a, &q).expect("Hurwitz A must be solvable");
        let res = residual(&a, &x, &q);
        prop_assert!(res < 1e-10, "n = {}, residual = {:e}", n, res);
    }

    /// `max_real_eigenvalue` is consistent under a shift: R − (abscissa(R) + margin) I has
    /// spectral abscissa −margin.
    #[test]
    fn spectral_abscissa_follows_identity_shift((n, r, _c, margin) in random_case()) {
        let a = hurwitz(n, &r, margin);
        prop_assert!((max_real_eigenvalue(&a) + margin).abs() < 1e-8);
    }
}
