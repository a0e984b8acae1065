//! Structural analysis of (A, B, C): eigenvalues, controllability and observability
//! (thesis §8.1), rank.
//!
//! The Kalman matrices [`ctrb`] and [`obsv`] are provided because the thesis (and
//! every textbook) states the rank conditions with them, but their columns A^k B grow
//! like ‖A‖^k: for the 14–28 state models of a flexible arm, with natural frequencies
//! up to hundreds of rad/s, ‖A‖^{n−1} spans far more than the 16 digits of a double
//! and the numerical rank of the Kalman matrix is meaningless. The yes/no answers
//! [`is_controllable`] and [`is_observable`] therefore use the
//! Popov–Belevitch–Hautus (PBH) test instead, one well-scaled n×(n+m) matrix per
//! eigenvalue, which also says *which* modes are uncontrollable or unobservable.

use nalgebra::DMatrix;
use nalgebra::linalg::balancing::balance_parlett_reinsch;

use crate::discretize::default_rank_tolerance;
use crate::{Complex, LinearError, Mat};

/// Default relative tolerance of the PBH tests ([`uncontrollable_modes`]): a mode is
/// declared uncontrollable when σ_min([A − λI, B]) ≤ 1e-12 · ‖[A, B]‖₂, in the
/// rescaled units described there.
///
/// An uncontrollable mode gives σ at the rounding level of the SVD (≈ 1e-16 relative),
/// or at worst the eigenvalue error κ(λ) ε ‖A‖, which the Newton refinement removes. A
/// controllable mode's σ is the size of its input coupling: ≈ 1e-3–1e-1 relative for a
/// modal model in physical coordinates ([[0, 1], [−ω², −2ζω]] per mode, 1–50 Hz,
/// ζ = 1 %), and down to ≈ 5e-12 when 28 such states are mixed by a random, badly
/// conditioned similarity (cond ≈ 1e4), the hardest case in this module's tests.
/// 1e-12 separates the two with margin on both sides.
pub const DEFAULT_PBH_RELATIVE_TOLERANCE: f64 = 1e-12;

/// Eigenvalues of the square matrix `a`, sorted by real part, then imaginary part.
///
/// Real Schur decomposition (Francis double-shift QR, nalgebra) of the
/// Parlett–Reinsch balanced matrix, as MATLAB's `eig` balances by default. The
/// eigenvalues are read from the 1×1 and 2×2 diagonal blocks of the quasi-triangular
/// factor, so complex ones come in exact conjugate pairs. If QR does not converge
/// (nalgebra has no exceptional shifts), the matrix is rotated by a fixed orthogonal
/// similarity — which changes no eigenvalue — and QR restarted.
///
/// # Panics
/// If `a` is not square, has a non-finite entry, or QR fails on every rotation tried
/// (never observed); [`try_eigenvalues`] returns these as errors.
#[must_use]
pub fn eigenvalues(a: &Mat) -> Vec<Complex> {
    try_eigenvalues(a).unwrap_or_else(|e| panic!("eigenvalues: {e}"))
}

/// [`eigenvalues`], with a typed error where it panics: for matrices from user input.
///
/// # Errors
/// [`LinearError::DimensionMismatch`] if `a` is not square, [`LinearError::IllConditioned`]
/// if it has a non-finite entry or QR does not converge (within its iteration cap) on
/// any rotation tried.
pub fn try_eigenvalues(a: &Mat) -> Result<Vec<Complex>, LinearError> {
    if !a.is_square() {
        return Err(LinearError::DimensionMismatch {
            what: format!("eigenvalues of a {}×{} matrix", a.nrows(), a.ncols()),
        });
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(LinearError::IllConditioned {
            reason: "eigenvalues: the matrix has a non-finite entry".into(),
        });
    }
    let n = a.nrows();
    let mut values = Vec::with_capacity(n);
    match n {
        0 => {}
        1 => values.push(Complex::new(a[(0, 0)], 0.0)),
        _ => {
            let t = quasi_triangular(a).ok_or_else(|| LinearError::IllConditioned {
                reason: format!("eigenvalues: the QR algorithm did not converge for this {n}×{n} matrix"),
            })?;
            let mut k = 0;
            while k < n {
                if k + 1 < n && t[(k + 1, k)] != 0.0 {
                    let (l1, l2) =
                        block_eigenvalues(t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
                    values.push(l1);
                    values.push(l2);
                    k += 2;
                } else {
                    values.push(Complex::new(t[(k, k)], 0.0));
                    k += 1;
                }
            }
        }
    }
    sort_complex(&mut values);
    Ok(values)
}

/// Sorts by real part, then imaginary part (the order of [`eigenvalues`] and
/// [`crate::state_space::StateSpace::poles`]).
pub(crate) fn sort_complex(values: &mut [Complex]) {
    values.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

/// The quasi-upper-triangular factor T of a real Schur form of `a` (n ≥ 2);
/// `None` when QR reaches its iteration cap on every rotation tried.
fn quasi_triangular(a: &Mat) -> Option<Mat> {
    let n = a.nrows();
    let max_iterations = 100 * n.max(10);
    let mut balanced = a.clone();
    balance_parlett_reinsch(&mut balanced);
    for attempt in 0..4 {
        let candidate = if attempt == 0 {
            balanced.clone()
        } else {
            // A fixed Householder reflection H = I − 2vvᵀ/vᵀv; H A H is similar to A.
            let v = nalgebra::DVector::from_fn(n, |i, _| 1.0 + ((i * (2 * attempt + 1)) % 7) as f64);
            let h = Mat::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
            &h * &balanced * &h
        };
        if let Some(schur) = candidate.try_schur(f64::EPSILON, max_iterations) {
            return Some(schur.unpack().1);
        }
    }
    None
}

/// Eigenvalues of [[a, b], [c, d]], real or a conjugate pair.
fn block_eigenvalues(a: f64, b: f64, c: f64, d: f64) -> (Complex, Complex) {
    let mean = 0.5 * (a + d);
    let half_difference = 0.5 * (a - d);
    let discriminant = half_difference * half_difference + b * c;
    if discriminant >= 0.0 {
        // Real pair; the larger-magnitude root first, the other from the determinant
        // (avoids cancellation).
        let root = discriminant.sqrt();
        let big = if mean >= 0.0 { mean + root } else { mean - root };
        let determinant = a * d - b * c;
        let small = if big == 0.0 { 0.0 } else { determinant / big };
        (Complex::new(big, 0.0), Complex::new(small, 0.0))
    } else {
        let imaginary = (-discriminant).sqrt();
        (Complex::new(mean, imaginary), Complex::new(mean, -imaginary))
    }
}

/// Kalman controllability matrix [B, AB, A²B, …, Aⁿ⁻¹B] (n × nm).
///
/// (A, B) is controllable iff it has rank n (thesis §8.1). For more than a handful of
/// states prefer [`is_controllable`]: see the module documentation.
///
/// # Panics
/// If `a` is not square or `b` has a different number of rows.
#[must_use]
pub fn ctrb(a: &Mat, b: &Mat) -> Mat {
    assert!(
        a.is_square(),
        "ctrb: A must be square, got {}×{}",
        a.nrows(),
        a.ncols()
    );
    assert_eq!(b.nrows(), a.nrows(), "ctrb: B must have as many rows as A");
    let n = a.nrows();
    let m = b.ncols();
    let mut out = Mat::zeros(n, n * m);
    let mut block = b.clone();
    for k in 0..n {
        out.view_mut((0, k * m), (n, m)).copy_from(&block);
        if k + 1 < n {
            block = a * block;
        }
    }
    out
}

/// Kalman observability matrix [C; CA; CA²; …; CAⁿ⁻¹] (np × n), the transpose of
/// `ctrb(Aᵀ, Cᵀ)` by duality (thesis §8.1).
///
/// # Panics
/// If `a` is not square or `c` has a different number of columns.
#[must_use]
pub fn obsv(a: &Mat, c: &Mat) -> Mat {
    assert!(
        a.is_square(),
        "obsv: A must be square, got {}×{}",
        a.nrows(),
        a.ncols()
    );
    assert_eq!(
        c.ncols(),
        a.nrows(),
        "obsv: C must have as many columns as A has rows"
    );
    ctrb(&a.transpose(), &c.transpose()).transpose()
}

/// Numerical rank: the number of singular values above `tolerance`.
///
/// The default tolerance is max(rows, cols) · σ_max · ε, as [`crate::discretize::pinv`]
/// and NumPy's `matrix_rank`. An empty matrix has rank 0.
/// [`LinearError::IterationLimit`] if the singular value decomposition does not converge.
///
/// # Panics
/// If `m` has a non-finite entry or `tolerance` is negative or NaN.
pub fn rank(m: &Mat, tolerance: Option<f64>) -> Result<usize, LinearError> {
    let (rows, cols) = m.shape();
    if rows == 0 || cols == 0 {
        return Ok(0);
    }
    assert!(
        m.iter().all(|v| v.is_finite()),
        "rank: the matrix has a non-finite entry"
    );
    let singular_values = svd(m.clone(), false, false)?.singular_values;
    let tol = tolerance.unwrap_or_else(|| default_rank_tolerance(rows, cols, &singular_values));
    assert!(tol >= 0.0, "rank: the tolerance must be non-negative, got {tol}");
    Ok(singular_values.iter().filter(|&&s| s > tol).count())
}

/// nalgebra's singular value decomposition (unordered, its default tolerance
/// 5ε, for `f64` and complex `f64`) with an iteration cap: by default it
/// iterates without a limit.
pub(crate) fn svd<T: nalgebra::ComplexField>(
    m: DMatrix<T>,
    compute_u: bool,
    compute_v: bool,
) -> Result<nalgebra::SVD<T, nalgebra::Dyn, nalgebra::Dyn>, LinearError> {
    let iterations = 30 * m.nrows().max(m.ncols()) + 100;
    let eps: T::RealField = nalgebra::convert(5.0 * f64::EPSILON);
    nalgebra::SVD::try_new_unordered(m, compute_u, compute_v, eps, iterations).ok_or(
        LinearError::IterationLimit {
            what: "singular value decomposition",
            iterations,
        },
    )
}

/// The eigenvalues of A whose modes B cannot move: the PBH test, λ is uncontrollable
/// iff rank [A − λI, B] < n (thesis §8.1).
///
/// Made numerically meaningful for the 14–28 state, lightly damped, badly scaled
/// models of flexible arms (‖A‖ ≈ ω_max² ≈ 1e5 in physical coordinates, modes whose
/// input coupling is 1e5 times smaller):
///
/// 1. The pair is first put in better units, which changes no rank: A is balanced
///    (Parlett–Reinsch, A → D⁻¹AD, B → D⁻¹B) and every nonzero column of B is
///    scaled to the norm of the balanced A. The answer is therefore independent of the
///    units of the states and of each input.
/// 2. Each computed eigenvalue λ is tested with the smallest singular value σ of the
///    complex matrix M(λ) = [A − λI, B]: the mode is uncontrollable when
///    σ ≤ `tolerance` · ‖[A, B]‖₂ (both in the units of step 1). The tolerance is
///    *relative*; the default is [`DEFAULT_PBH_RELATIVE_TOLERANCE`].
/// 3. Rounding puts λ̂ a distance of about κ(λ) ε ‖A‖ from the exact eigenvalue, and σ
///    of an uncontrollable mode is only bounded by that distance. So when σ is not
///    already below the threshold, λ is refined by a few Newton steps
///    λ ← λ + σ · conj(u₁ᴴ v₁) on σ(λ) (u, v the singular vectors, u₁, v₁ their first n
///    entries), which converge to the exact uncontrollable eigenvalue where σ vanishes,
///    confined to a disk of radius √ε · ‖A‖ around λ̂. A controllable mode's σ cannot
///    drop by more than that radius.
///
/// Each uncontrollable eigenvalue is returned once, sorted as [`eigenvalues`]; both
/// members of a complex-conjugate pair are listed. A multiple eigenvalue, which
/// rounding splits into a tight cluster (within √ε · ‖A‖₂), is tested at each member
/// and at the cluster's mean — the mean is accurate even for a defective eigenvalue
/// whose members are not — and reported once, as the mean, if any of them fails.
///
/// [`LinearError::IterationLimit`] (or the eigenvalues' error) if a decomposition does
/// not converge.
///
/// # Panics
/// If the shapes disagree, an entry is non-finite or `tolerance` is negative or NaN.
pub fn uncontrollable_modes(a: &Mat, b: &Mat, tolerance: Option<f64>) -> Result<Vec<Complex>, LinearError> {
    assert!(
        a.is_square(),
        "uncontrollable_modes: A must be square, got {}×{}",
        a.nrows(),
        a.ncols()
    );
    assert_eq!(
        b.nrows(),
        a.nrows(),
        "uncontrollable_modes: B must have as many rows as A"
    );
    assert!(
        b.iter().all(|v| v.is_finite()),
        "uncontrollable_modes: B has a non-finite entry"
    );
    let relative = tolerance.unwrap_or(DEFAULT_PBH_RELATIVE_TOLERANCE);
    assert!(
        relative >= 0.0,
        "uncontrollable_modes: the tolerance must be non-negative, got {relative}"
    );
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let lambdas = try_eigenvalues(a)?;
    let test = PbhTest::new(a, b, relative)?;

    let mut found = Vec::new();
    let mut used = vec![false; n];
    for i in 0..n {
        if used[i] {
            continue;
        }
        // The cluster of not-yet-used eigenvalues within the radius of λ_i.
        let members: Vec<usize> = (i..n)
            .filter(|&j| !used[j] && (lambdas[j] - lambdas[i]).norm() <= test.radius)
            .collect();
        for &j in &members {
            used[j] = true;
        }
        if members.len() == 1 {
            if test.fails(lambdas[i])? {
                found.push(lambdas[i]);
            }
        } else {
            let mean = members.iter().map(|&j| lambdas[j]).sum::<Complex>() / members.len() as f64;
            // A cluster of a real matrix's eigenvalues around a real value has a real mean.
            let mean = if mean.im.abs() <= test.radius {
                Complex::new(mean.re, 0.0)
            } else {
                mean
            };
            let mut fails = test.fails(mean)?;
            for &j in &members {
                fails = fails || test.fails(lambdas[j])?;
            }
            if fails {
                found.push(mean);
            }
        }
    }
    sort_complex(&mut found);
    Ok(found)
}

/// The rescaled pair of [`uncontrollable_modes`] and its thresholds.
struct PbhTest {
    /// [A, B] after balancing and input scaling, as a complex matrix.
    m: DMatrix<Complex>,
    /// Diagonal of the balanced A (the λ-independent part of M's diagonal).
    diagonal: Vec<f64>,
    /// σ at or below this is rank deficient.
    threshold: f64,
    /// √ε ‖A‖: eigenvalue clusters and the refinement disk.
    radius: f64,
}

impl PbhTest {
    fn new(a: &Mat, b: &Mat, relative: f64) -> Result<Self, LinearError> {
        let (n, m) = (a.nrows(), b.ncols());
        let mut a_balanced = a.clone();
        let d = balance_parlett_reinsch(&mut a_balanced);
        let norm_a = spectral_norm(&a_balanced)?;
        let target = if norm_a > 0.0 { norm_a } else { 1.0 };
        let mut ab = Mat::zeros(n, n + m);
        ab.view_mut((0, 0), (n, n)).copy_from(&a_balanced);
        for j in 0..m {
            let mut column = b.column(j).component_div(&d);
            let norm = column.norm();
            if norm > 0.0 {
                column *= target / norm;
            }
            ab.view_mut((0, n + j), (n, 1)).copy_from(&column);
        }
        Ok(Self {
            threshold: relative * spectral_norm(&ab)?,
            radius: f64::EPSILON.sqrt() * target,
            diagonal: (0..n).map(|i| a_balanced[(i, i)]).collect(),
            m: ab.map(|v| Complex::new(v, 0.0)),
        })
    }

    /// Whether [A − λI, B] is rank deficient at λ or, after refinement, near it.
    fn fails(&self, lambda: Complex) -> Result<bool, LinearError> {
        const NEWTON_STEPS: usize = 4;
        let mut current = lambda;
        for step in 0..=NEWTON_STEPS {
            let (sigma, correction) = self.smallest_singular_value(current, step < NEWTON_STEPS)?;
            if sigma <= self.threshold {
                return Ok(true);
            }
            // σ is 1-Lipschitz in λ: nothing within the disk can reach the threshold.
            if sigma > self.threshold + self.radius {
                return Ok(false);
            }
            let Some(correction) = correction else {
                return Ok(false);
            };
            current += correction;
            if (current - lambda).norm() > self.radius {
                return Ok(false);
            }
        }
        Ok(false)
    }

    /// σ_min([A − λI, B]) and, if asked, the Newton correction σ · conj(u₁ᴴ v₁) towards
    /// the nearby λ where σ vanishes.
    fn smallest_singular_value(
        &self,
        lambda: Complex,
        with_correction: bool,
    ) -> Result<(f64, Option<Complex>), LinearError> {
        let n = self.diagonal.len();
        let mut m = self.m.clone();
        for i in 0..n {
            m[(i, i)] = Complex::new(self.diagonal[i], 0.0) - lambda;
        }
        let svd = svd(m, with_correction, with_correction)?;
        let (index, sigma) = svd
            .singular_values
            .iter()
            .copied()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("n ≥ 1 singular values");
        let correction = match (&svd.u, &svd.v_t) {
            (Some(u), Some(v_t)) => {
                // v = (row of Vᴴ)ᴴ, so u₁ᴴ v₁ = Σ conj(u_i) conj(v_t[index, i]).
                let inner: Complex = (0..n).map(|i| (u[(i, index)] * v_t[(index, i)]).conj()).sum();
                Some(inner.conj() * sigma)
            }
            _ => None,
        };
        Ok((sigma, correction))
    }
}

/// The eigenvalues of A whose modes C cannot see: [`uncontrollable_modes`] of the dual
/// pair (Aᵀ, Cᵀ), i.e. rank [A − λI; C] < n (thesis §8.1). `tolerance` is relative to
/// ‖[Aᵀ, Cᵀ]‖₂ as there.
///
/// # Panics
/// As [`uncontrollable_modes`].
pub fn unobservable_modes(a: &Mat, c: &Mat, tolerance: Option<f64>) -> Result<Vec<Complex>, LinearError> {
    assert!(
        a.is_square(),
        "unobservable_modes: A must be square, got {}×{}",
        a.nrows(),
        a.ncols()
    );
    assert_eq!(
        c.ncols(),
        a.nrows(),
        "unobservable_modes: C must have as many columns as A has rows"
    );
    uncontrollable_modes(&a.transpose(), &c.transpose(), tolerance)
}

/// Whether every mode of A can be moved by B: no eigenvalue fails the PBH test with
/// the default tolerance. More reliable than the rank of [`ctrb`] beyond a few states
/// (the Kalman matrix is hopelessly ill-conditioned for a 14-state arm model).
///
/// # Panics
/// As [`uncontrollable_modes`].
pub fn is_controllable(a: &Mat, b: &Mat) -> Result<bool, LinearError> {
    Ok(uncontrollable_modes(a, b, None)?.is_empty())
}

/// Whether every mode of A is seen by C: the PBH test on the dual pair, as
/// [`is_controllable`].
///
/// # Panics
/// As [`unobservable_modes`].
pub fn is_observable(a: &Mat, c: &Mat) -> Result<bool, LinearError> {
    Ok(unobservable_modes(a, c, None)?.is_empty())
}

/// ‖m‖₂, the largest singular value (0 for an empty matrix).
fn spectral_norm(m: &Mat) -> Result<f64, LinearError> {
    if m.is_empty() {
        return Ok(0.0);
    }
    Ok(svd(m.clone(), false, false)?
        .singular_values
        .iter()
        .copied()
        .fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;

    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng, rngs::StdRng};
    use std::f64::consts::PI;

    /// With a NaN entry nalgebra's convergence test never holds: the capped
    /// decomposition stops at its cap with the typed error; on a finite matrix
    /// it gives the singular values of nalgebra's uncapped one.
    #[test]
    fn the_singular_value_decomposition_is_capped() {
        let mut m = Mat::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0]);
        let capped = svd(m.clone(), false, false).unwrap().singular_values;
        assert_eq!(capped, m.clone().svd_unordered(false, false).singular_values);
        m[(1, 1)] = f64::NAN;
        assert_eq!(
            svd(m, false, false).map(|_| ()),
            Err(LinearError::IterationLimit {
                what: "singular value decomposition",
                iterations: 190
            })
        );
    }

    fn close(x: Complex, y: Complex, tol: f64) -> bool {
        (x - y).norm() <= tol * y.norm().max(1.0)
    }

    /// Every expected value matched by a distinct computed one (order-free: sorting by
    /// real part is not stable under rounding when real parts coincide).
    fn assert_same_set(got: &[Complex], expected: &[Complex], tol: f64) {
        assert_eq!(got.len(), expected.len(), "{got:?} vs {expected:?}");
        let mut taken = vec![false; got.len()];
        for e in expected {
            let k = (0..got.len())
                .find(|&k| !taken[k] && close(got[k], *e, tol))
                .unwrap_or_else(|| panic!("{e} not in {got:?}"));
            taken[k] = true;
        }
    }

    #[test]
    fn eigenvalues_of_a_companion_matrix_are_the_polynomial_roots() {
        // s⁴ + 5s³ + 13s² + 19s + 10 = (s + 1)(s + 2)(s² + 2s + 5).
        let a = Mat::from_row_slice(
            4,
            4,
            &[
                -5.0, -13.0, -19.0, -10.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
        );
        let expected = [
            Complex::new(-2.0, 0.0),
            Complex::new(-1.0, -2.0),
            Complex::new(-1.0, 0.0),
            Complex::new(-1.0, 2.0),
        ];
        let got = eigenvalues(&a);
        assert_same_set(&got, &expected, 1e-12);
        assert!(
            got.windows(2).all(|w| w[0].re <= w[1].re),
            "sorted by real part: {got:?}"
        );
        assert!(eigenvalues(&Mat::zeros(0, 0)).is_empty());
        assert_eq!(
            eigenvalues(&Mat::from_element(1, 1, 3.5)),
            vec![Complex::new(3.5, 0.0)]
        );
    }

    #[test]
    fn eigenvalues_of_2x2_blocks_real_and_complex() {
        // [[1, 2], [3, 4]]: (5 ± √33)/2.
        let got = eigenvalues(&Mat::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]));
        let s = 33.0_f64.sqrt();
        assert!(close(got[0], Complex::new((5.0 - s) / 2.0, 0.0), 1e-14));
        assert!(close(got[1], Complex::new((5.0 + s) / 2.0, 0.0), 1e-14));
        // A rotation by 0.3 rad: e^{±0.3j}, an exact conjugate pair.
        let (sn, cs) = 0.3_f64.sin_cos();
        let got = eigenvalues(&Mat::from_row_slice(2, 2, &[cs, -sn, sn, cs]));
        assert!(close(got[0], Complex::new(cs, -sn), 1e-15) && close(got[1], Complex::new(cs, sn), 1e-15));
        assert_eq!(got[0], got[1].conj());
    }

    #[test]
    fn eigenvalues_of_a_badly_scaled_oscillator_chain() {
        // Block diagonal [[0, 1], [−ω², −2ζω]] for ω = 2π·(1 … 50 Hz): the roots
        // −ζω ± jω√(1 − ζ²) of each block, to a relative 1e-12 of ω despite ‖A‖ ≈ 1e5.
        let zeta = 0.01;
        let omegas: Vec<f64> = (0..7).map(|i| 2.0 * PI * 50.0_f64.powf(i as f64 / 6.0)).collect();
        let mut a = Mat::zeros(14, 14);
        let mut expected = Vec::new();
        for (i, &w) in omegas.iter().enumerate() {
            a[(2 * i, 2 * i + 1)] = 1.0;
            a[(2 * i + 1, 2 * i)] = -w * w;
            a[(2 * i + 1, 2 * i + 1)] = -2.0 * zeta * w;
            let wd = w * (1.0 - zeta * zeta).sqrt();
            expected.extend([Complex::new(-zeta * w, wd), Complex::new(-zeta * w, -wd)]);
        }
        assert_same_set(&eigenvalues(&a), &expected, 1e-12);
    }

    #[test]
    fn ctrb_and_obsv_rank_of_a_chain_and_of_a_decoupled_state() {
        // Integrator chain ẋ1 = x2, ẋ2 = x3, ẋ3 = u, y = x1: controllable and observable.
        let chain = Mat::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let b = Mat::from_column_slice(3, 1, &[0.0, 0.0, 1.0]);
        let c = Mat::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        let k = ctrb(&chain, &b);
        // [B, AB, A²B] is the anti-identity, [C; CA; CA²] the identity.
        assert_eq!(
            k,
            Mat::from_row_slice(3, 3, &[0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0])
        );
        assert_eq!(obsv(&chain, &c), Mat::identity(3, 3));
        assert_eq!(rank(&k, None).unwrap(), 3);
        assert_eq!(rank(&obsv(&chain, &c), None).unwrap(), 3);
        assert!(is_controllable(&chain, &b).unwrap() && is_observable(&chain, &c).unwrap());

        // A fourth state ẋ4 = −2 x4, neither driven nor measured.
        let mut a = Mat::zeros(4, 4);
        a.view_mut((0, 0), (3, 3)).copy_from(&chain);
        a[(3, 3)] = -2.0;
        let b4 = Mat::from_column_slice(4, 1, &[0.0, 0.0, 1.0, 0.0]);
        let c4 = Mat::from_row_slice(1, 4, &[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(ctrb(&a, &b4).shape(), (4, 4));
        assert_eq!(obsv(&a, &c4).shape(), (4, 4));
        assert_eq!(rank(&ctrb(&a, &b4), None).unwrap(), 3);
        assert_eq!(rank(&obsv(&a, &c4), None).unwrap(), 3);
        assert!(!is_controllable(&a, &b4).unwrap() && !is_observable(&a, &c4).unwrap());
        assert_same_set(
            &uncontrollable_modes(&a, &b4, None).unwrap(),
            &[Complex::new(-2.0, 0.0)],
            1e-12,
        );
        assert_same_set(
            &unobservable_modes(&a, &c4, None).unwrap(),
            &[Complex::new(-2.0, 0.0)],
            1e-12,
        );
        // Driving x4 as well makes the pair controllable.
        let b42 = Mat::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
        assert!(is_controllable(&a, &b42).unwrap());
    }

    #[test]
    fn kalman_matrix_matches_its_definition() {
        let a = Mat::from_row_slice(2, 2, &[1.0, 2.0, -1.0, 0.5]);
        let b = Mat::from_row_slice(2, 2, &[1.0, 0.0, 2.0, 1.0]);
        // [B, AB] with AB = [[5, 2], [0, 0.5]].
        let expected = Mat::from_row_slice(2, 4, &[1.0, 0.0, 5.0, 2.0, 2.0, 1.0, 0.0, 0.5]);
        assert_relative_eq!(ctrb(&a, &b), expected);
        // obsv with C = [1, 1]: [C; CA] = [[1, 1], [0, 2.5]].
        let c = Mat::from_row_slice(1, 2, &[1.0, 1.0]);
        assert_relative_eq!(obsv(&a, &c), Mat::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 2.5]));
    }

    #[test]
    fn rank_tolerance() {
        let d = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 1e-3, 1e-10, 0.0]));
        assert_eq!(rank(&d, None).unwrap(), 3);
        assert_eq!(rank(&d, Some(1e-6)).unwrap(), 2);
        assert_eq!(rank(&Mat::zeros(0, 2), None).unwrap(), 0);
        assert_eq!(rank(&Mat::zeros(3, 2), None).unwrap(), 0);
        // Rank 2 of a 3×3 product of 3×2 and 2×3 factors.
        let u = Mat::from_row_slice(3, 2, &[1.0, 0.0, 2.0, 1.0, -1.0, 3.0]);
        let v = Mat::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 0.0, 1.0, 4.0]);
        assert_eq!(rank(&(u * v), None).unwrap(), 2);
    }

    /// A lightly damped modal model with `modes` oscillators (ζ = 1 %, log-spaced
    /// 1–50 Hz) in physical coordinates [[0, 1], [−ω², −2ζω]] per mode, two inputs on
    /// the velocities and two outputs on the positions with random gains, hidden by a
    /// random similarity transform T = 2I + U(−1, 1). Mode `hidden` (if any) gets no
    /// input and no output. Returns (A, B, C, the exact eigenvalues of the hidden mode).
    fn hidden_mode_system(modes: usize, hidden: Option<usize>, seed: u64) -> (Mat, Mat, Mat, Vec<Complex>) {
        let n = 2 * modes;
        let zeta = 0.01;
        let mut rng = StdRng::seed_from_u64(seed);
        let mut a = Mat::zeros(n, n);
        let mut b = Mat::zeros(n, 2);
        let mut c = Mat::zeros(2, n);
        let mut pair = Vec::new();
        for i in 0..modes {
            let f = 50.0_f64.powf(i as f64 / (modes - 1) as f64);
            let w = 2.0 * PI * f;
            let k = 2 * i;
            a[(k, k + 1)] = 1.0;
            a[(k + 1, k)] = -w * w;
            a[(k + 1, k + 1)] = -2.0 * zeta * w;
            if Some(i) == hidden {
                let wd = w * (1.0 - zeta * zeta).sqrt();
                pair = vec![Complex::new(-zeta * w, -wd), Complex::new(-zeta * w, wd)];
            } else {
                for j in 0..2 {
                    b[(k + 1, j)] = rng.random_range(0.5..2.0);
                    c[(j, k)] = rng.random_range(0.5..2.0);
                }
            }
        }
        let t = Mat::from_fn(
            n,
            n,
            |i, j| if i == j { 2.0 } else { 0.0 } + rng.random_range(-1.0..1.0),
        );
        let t_inv = t.clone().try_inverse().unwrap();
        (&t * a * &t_inv, &t * b, c * t_inv, pair)
    }

    #[test]
    fn uncontrollable_modes_finds_exactly_the_decoupled_pair() {
        // 14 states (the brief's case: the hidden mode low, middle and at 50 Hz) and 28.
        // Forming T A T⁻¹ moves the eigenvalues by about cond(T) ε ‖A‖, hence 1e-6.
        for (modes, hidden, seed) in [(7, 3, 1), (7, 0, 2), (7, 6, 3), (14, 9, 4), (14, 0, 5)] {
            let (a, b, c, pair) = hidden_mode_system(modes, Some(hidden), seed);
            let found = uncontrollable_modes(&a, &b, None).unwrap();
            assert_same_set(&found, &pair, 1e-6);
            let unseen = unobservable_modes(&a, &c, None).unwrap();
            assert_same_set(&unseen, &pair, 1e-6);
            assert!(!is_controllable(&a, &b).unwrap() && !is_observable(&a, &c).unwrap());
        }
    }

    #[test]
    fn uncontrollable_modes_is_empty_when_b_excites_everything() {
        for (modes, seed) in [(7, 6), (7, 7), (14, 8), (14, 9)] {
            let (a, b, c, _) = hidden_mode_system(modes, None, seed);
            assert!(uncontrollable_modes(&a, &b, None).unwrap().is_empty());
            assert!(unobservable_modes(&a, &c, None).unwrap().is_empty());
            assert!(is_controllable(&a, &b).unwrap() && is_observable(&a, &c).unwrap());
            // One input alone still reaches every mode, at any scale of its units.
            assert!(is_controllable(&a, &(b.columns(0, 1) * 1e-6)).unwrap());
        }
    }

    #[test]
    fn a_repeated_mode_with_one_input_is_uncontrollable_once() {
        // Two identical oscillators driven by the same input: each alone is
        // controllable, together they are not (rank [A − λI, B] = n − 1).
        let w2 = 9.0;
        let block = Mat::from_row_slice(2, 2, &[0.0, 1.0, -w2, -0.06]);
        let mut a = Mat::zeros(4, 4);
        a.view_mut((0, 0), (2, 2)).copy_from(&block);
        a.view_mut((2, 2), (2, 2)).copy_from(&block);
        let b = Mat::from_column_slice(4, 1, &[0.0, 1.0, 0.0, 1.0]);
        // λ = −0.03 ± j√(9 − 0.0009), each once.
        let wd = (w2 - 0.03_f64.powi(2)).sqrt();
        assert_same_set(
            &uncontrollable_modes(&a, &b, None).unwrap(),
            &[Complex::new(-0.03, -wd), Complex::new(-0.03, wd)],
            1e-10,
        );
        let b2 = Mat::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert!(is_controllable(&a, &b2).unwrap());
    }

    #[test]
    fn newton_refinement_recovers_an_inaccurate_eigenvalue() {
        // x3 = −2 is uncontrollable. Offered λ = −2 + 1e-10 ‖A‖ (an eigenvalue error
        // far above the threshold), the refinement still finds the rank drop; a
        // controllable eigenvalue offered the same way is not flagged.
        let a = Mat::from_row_slice(3, 3, &[-1.0, 5.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0, -2.0]);
        let b = Mat::from_column_slice(3, 1, &[1.0, 1.0, 0.0]);
        let test = PbhTest::new(&a, &b, DEFAULT_PBH_RELATIVE_TOLERANCE).unwrap();
        let offset = Complex::new(3e-10, 2e-10) * spectral_norm(&a).unwrap();
        assert!(
            test.smallest_singular_value(Complex::new(-2.0, 0.0) + offset, false)
                .unwrap()
                .0
                > test.threshold
        );
        assert!(test.fails(Complex::new(-2.0, 0.0) + offset).unwrap());
        assert!(!test.fails(Complex::new(-1.0, 0.0) + offset).unwrap());
        assert!(!test.fails(Complex::new(-3.0, 0.0) + offset).unwrap());
    }

    /// Matrices that make `eigenvalues` panic are typed errors from
    /// `try_eigenvalues`; a good one gives the same values.
    #[test]
    fn try_eigenvalues_returns_errors_where_eigenvalues_panics() {
        let mut a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        assert_eq!(try_eigenvalues(&a).unwrap(), eigenvalues(&a));
        a[(0, 1)] = f64::NAN;
        assert!(matches!(
            try_eigenvalues(&a),
            Err(LinearError::IllConditioned { .. })
        ));
        assert!(matches!(
            try_eigenvalues(&Mat::zeros(2, 3)),
            Err(LinearError::DimensionMismatch { .. })
        ));
    }
}
