//! Eigenvalues with an iteration cap.
//!
//! nalgebra's convenience methods (`complex_eigenvalues()`, `symmetric_eigen()`,
//! `symmetric_eigenvalues()`, `Schur::new`, `SymmetricEigen::new`) pass
//! `max_niter = 0`, which nalgebra 0.35 reads as "no limit": on a matrix its QR
//! iteration cannot deflate (a non-finite entry, some ill-conditioned or
//! ± symmetric spectra; nalgebra issues #611, #1528, and the linearised arm of
//! a robot with a base inertia of 1e-20 kg·m²) they never return. These
//! wrappers use the `try_new` forms with a cap and return [`EigenError`].

use nalgebra::linalg::{Schur, SymmetricEigen};
use nalgebra::{Complex, DMatrix, DVector};
use thiserror::Error;

/// Why no eigenvalues were computed; `what` names the matrix.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EigenError {
    #[error("eigenvalues of {what}: the matrix has a non-finite entry")]
    NonFinite { what: &'static str },
    #[error(
        "eigenvalues of {what}: the QR iteration did not converge in {iterations} iterations \
         (an ill-conditioned model)"
    )]
    NoConvergence { what: &'static str, iterations: usize },
}

/// Total QR iterations allowed for an n × n matrix: LAPACK's 30 per eigenvalue
/// plus a margin, as flexarm-linear's real Schur form.
pub fn iteration_cap(n: usize) -> usize {
    30 * n + 100
}

fn check_finite(m: &DMatrix<f64>, what: &'static str) -> Result<(), EigenError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(EigenError::NonFinite { what })
    }
}

/// The eigenvalues of the square matrix `a` (any order).
pub fn complex_eigenvalues(a: &DMatrix<f64>, what: &'static str) -> Result<Vec<Complex<f64>>, EigenError> {
    check_finite(a, what)?;
    let iterations = iteration_cap(a.nrows());
    let schur = Schur::try_new(a.clone(), f64::EPSILON, iterations)
        .ok_or(EigenError::NoConvergence { what, iterations })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// The eigenvalues of the symmetric matrix `a` (its lower triangle is read), any order.
pub fn symmetric_eigenvalues(a: &DMatrix<f64>, what: &'static str) -> Result<Vec<f64>, EigenError> {
    Ok(symmetric_eigen(a, what)?.eigenvalues.iter().copied().collect())
}

/// The eigenvalues and orthonormal eigenvectors (columns) of the symmetric
/// matrix `a` (its lower triangle is read), any order.
pub fn symmetric_eigen(
    a: &DMatrix<f64>,
    what: &'static str,
) -> Result<SymmetricEigen<f64, nalgebra::Dyn>, EigenError> {
    check_finite(a, what)?;
    let iterations = iteration_cap(a.nrows());
    SymmetricEigen::try_new(a.clone(), f64::EPSILON, iterations)
        .ok_or(EigenError::NoConvergence { what, iterations })
}

/// Right eigenvector for a known eigenvalue by two steps of inverse iteration
/// on (A − λ̃I), λ̃ a hair away from λ so the shifted matrix is invertible.
pub fn eigenvector(a: &DMatrix<f64>, lambda: Complex<f64>) -> DVector<Complex<f64>> {
    let n = a.nrows();
    let shift = lambda * Complex::new(1.0 + 1e-10, 1e-10);
    let shifted = DMatrix::from_fn(n, n, |r, c| {
        Complex::new(a[(r, c)], 0.0) - if r == c { shift } else { Complex::new(0.0, 0.0) }
    });
    let lu = shifted.lu();
    let mut v = DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..2 {
        if let Some(next) = lu.solve(&v) {
            let norm = next.norm();
            v = next / Complex::new(norm, 0.0);
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rotation by 90° has the eigenvalues ±i; a symmetric 2 × 2 [[2, 1], [1, 2]] has 1 and 3.
    #[test]
    fn small_matrices_have_their_known_eigenvalues() {
        let rotation = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
        let mut im: Vec<f64> = complex_eigenvalues(&rotation, "a rotation")
            .unwrap()
            .iter()
            .map(|l| {
                assert!(l.re.abs() < 1e-15);
                l.im
            })
            .collect();
        im.sort_by(f64::total_cmp);
        approx::assert_abs_diff_eq!(im[0], -1.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(im[1], 1.0, epsilon = 1e-15);
        let s = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let mut l = symmetric_eigenvalues(&s, "s").unwrap();
        l.sort_by(f64::total_cmp);
        approx::assert_abs_diff_eq!(l[0], 1.0, epsilon = 1e-14);
        approx::assert_abs_diff_eq!(l[1], 3.0, epsilon = 1e-14);
    }

    /// Matrices on which nalgebra's uncapped QR may never return: a NaN entry
    /// and the zero-diagonal tridiagonal of issue #1528 (and, fixed in 0.35,
    /// all zeros, issue #1291). Each answers at once, with its eigenvalues or
    /// a typed error.
    #[test]
    fn matrices_that_hang_nalgebra_return() {
        let zeros = DMatrix::<f64>::zeros(3, 3);
        assert_eq!(
            complex_eigenvalues(&zeros, "z").unwrap(),
            vec![Complex::new(0.0, 0.0); 3]
        );
        assert_eq!(symmetric_eigenvalues(&zeros, "z").unwrap(), vec![0.0; 3]);
        let mut nan = DMatrix::<f64>::identity(3, 3);
        nan[(1, 2)] = f64::NAN;
        assert_eq!(
            complex_eigenvalues(&nan, "the test matrix"),
            Err(EigenError::NonFinite {
                what: "the test matrix"
            })
        );
        assert_eq!(
            symmetric_eigenvalues(&nan, "the test matrix"),
            Err(EigenError::NonFinite {
                what: "the test matrix"
            })
        );
        let tridiagonal = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.58, 0.0, 0.0, 0.58, 0.0, 0.52, 0.0, 0.0, 0.52, 0.0, 0.51, 0.0, 0.0, 0.51, 0.0,
            ],
        );
        match complex_eigenvalues(&tridiagonal, "t") {
            Err(EigenError::NoConvergence { iterations, .. }) => assert_eq!(iterations, iteration_cap(4)),
            Ok(l) => assert!(l.iter().all(|l| l.im.abs() < 1e-12), "{l:?}"),
            Err(e) => panic!("{e}"),
        }
    }
}
