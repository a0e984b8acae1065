//! Discrete equivalents of continuous systems and costs under a zero-order hold.
//!
//! A digital controller holds its output constant over each sample period T. For
//! ẋ = A x + B u with u held, the state at the sample instants obeys exactly
//! x\[k+1\] = Ad x\[k\] + Bd u\[k\] (thesis Appendix B.2.1, eqs B.5 and B.6), and the
//! continuous quadratic cost ∫ (xᵀQx + uᵀRu) dt sampled the same way becomes a
//! discrete cost with a cross term between state and input (eqs B.9, B.10, B.11 and B.12). Both are
//! computed by Van Loan's block-exponential method, so no integral is approximated:
//! one matrix exponential of a larger block matrix gives each result to rounding
//! error.
//!
//! The pseudo-inverse used by the design chapters (Chapter 9) lives here too.

use crate::{LinearError, Mat};

/// Matrix exponential e^A.
///
/// nalgebra's implementation: Higham's Padé approximation with scaling and squaring
/// (the algorithm of MATLAB's `expm` and SciPy's `scipy.linalg.expm`), accurate to a
/// few units of rounding for any A, including the nilpotent and lightly damped
/// oscillatory state matrices of flexible arms.
///
/// # Panics
/// If `a` is not square.
#[must_use]
pub fn expm(a: &Mat) -> Mat {
    assert!(
        a.is_square(),
        "expm: the matrix must be square, got {}×{}",
        a.nrows(),
        a.ncols()
    );
    if a.nrows() == 0 {
        return Mat::zeros(0, 0);
    }
    a.exp()
}

/// Zero-order-hold discretisation: returns (Ad, Bd) with Ad = e^{AT} and
/// Bd = ∫₀ᵀ e^{As} ds B (thesis eqs B.5 and B.6).
///
/// Van Loan's identity gives both from one exponential,
/// exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]],
/// which, unlike Bd = A⁻¹(Ad − I)B, needs no invertible A (rigid-body modes and
/// integrators are the normal case for a robot arm).
///
/// # Errors
/// [`LinearError::DimensionMismatch`] if `a` is not square or `b` has a different
/// number of rows; [`LinearError::InvalidArgument`] if the sample time is not positive
/// and finite or a matrix has a non-finite entry; [`LinearError::IllConditioned`]
/// if e^{AT} overflows (a sample time far too long for the dynamics).
pub fn c2d(a: &Mat, b: &Mat, sample_time_s: f64) -> Result<(Mat, Mat), LinearError> {
    check_state_input(a, b)?;
    check_sample_time(sample_time_s)?;
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    let n = a.nrows();
    let m = b.ncols();
    let mut block = Mat::zeros(n + m, n + m);
    block.view_mut((0, 0), (n, n)).copy_from(&(a * sample_time_s));
    block.view_mut((0, n), (n, m)).copy_from(&(b * sample_time_s));
    let e = sampled_exponential(&block, sample_time_s)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

/// The discrete equivalent of a continuous quadratic cost under a zero-order hold:
/// J = Σ_k (x\[k\]ᵀ Q x\[k\] + 2 x\[k\]ᵀ N u\[k\] + u\[k\]ᵀ R u\[k\]) (thesis Appendix B.2.1,
/// eqs B.9, B.10, B.11 and B.12).
///
/// `q` is n×n, `r` is m×m and `n` is the n×m cross term. Feed all three to a discrete
/// LQR with cross term (`dare` with N) to get the sampled-data optimum of the
/// continuous cost.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteCost {
    /// State weight Qd = ∫₀ᵀ e^{Aᵀt} Q e^{At} dt (n×n, symmetric).
    pub q: Mat,
    /// Input weight Rd = ∫₀ᵀ (Γ(t)ᵀ Q Γ(t) + R) dt with Γ(t) = ∫₀ᵗ e^{As} ds B
    /// (m×m, symmetric).
    pub r: Mat,
    /// Cross weight Nd = ∫₀ᵀ e^{Aᵀt} Q Γ(t) dt (n×m).
    pub n: Mat,
}

/// Exact discrete equivalent of the continuous cost ∫ (xᵀQx + uᵀRu) dt for the
/// system ẋ = Ax + Bu under a zero-order hold of period T (thesis eqs B.9, B.10, B.11 and B.12).
///
/// Over one sample, [x(t); u] = Φ(t) [x\[k\]; u\[k\]] with
/// Φ(t) = exp(Abar t), Abar = [[A, B], [0, 0]], so the cost of the sample is
/// [x; u]ᵀ W [x; u] with W = ∫₀ᵀ Φ(t)ᵀ blockdiag(Q, R) Φ(t) dt. W is computed by Van
/// Loan's method exactly as the thesis' MATRIXx routine in Appendix B.2.1 does:
/// Bbar = blockdiag(Q, R), Cbar = [[−Abarᵀ, Bbar], [0, Abar]], Dbar = exp(Cbar T);
/// with E1 its upper-right and D2 its lower-right block (D2 = exp(Abar T)),
/// W = D2ᵀ E1, and Qd, Nd, Rd are W's blocks. Qd and Rd are symmetrised to remove
/// rounding asymmetry before they reach a Riccati solver.
///
/// # Errors
/// [`LinearError::DimensionMismatch`] if the shapes disagree (A n×n, B n×m, Q n×n,
/// R m×m); [`LinearError::InvalidArgument`] if the sample time is not positive and
/// finite or an entry is non-finite; [`LinearError::IllConditioned`] if the
/// exponential overflows.
pub fn discrete_cost(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    sample_time_s: f64,
) -> Result<DiscreteCost, LinearError> {
    check_state_input(a, b)?;
    check_sample_time(sample_time_s)?;
    let n = a.nrows();
    let m = b.ncols();
    if q.shape() != (n, n) {
        return Err(mismatch(format!(
            "Q is {}×{} but A is {n}×{n}",
            q.nrows(),
            q.ncols()
        )));
    }
    if r.shape() != (m, m) {
        return Err(mismatch(format!(
            "R is {}×{} but B has {m} columns",
            r.nrows(),
            r.ncols()
        )));
    }
    for (matrix, name) in [(a, "A"), (b, "B"), (q, "Q"), (r, "R")] {
        check_finite(matrix, name)?;
    }

    let k = n + m;
    let mut abar = Mat::zeros(k, k);
    abar.view_mut((0, 0), (n, n)).copy_from(a);
    abar.view_mut((0, n), (n, m)).copy_from(b);
    let mut bbar = Mat::zeros(k, k);
    bbar.view_mut((0, 0), (n, n)).copy_from(q);
    bbar.view_mut((n, n), (m, m)).copy_from(r);

    let mut cbar = Mat::zeros(2 * k, 2 * k);
    cbar.view_mut((0, 0), (k, k)).copy_from(&(-abar.transpose()));
    cbar.view_mut((0, k), (k, k)).copy_from(&bbar);
    cbar.view_mut((k, k), (k, k)).copy_from(&abar);
    let dbar = sampled_exponential(&(cbar * sample_time_s), sample_time_s)?;
    let e1 = dbar.view((0, k), (k, k));
    let d2 = dbar.view((k, k), (k, k));
    let w = d2.transpose() * e1;

    let qd = w.view((0, 0), (n, n)).into_owned();
    let rd = w.view((n, n), (m, m)).into_owned();
    Ok(DiscreteCost {
        q: (&qd + qd.transpose()) * 0.5,
        r: (&rd + rd.transpose()) * 0.5,
        n: w.view((0, n), (n, m)).into_owned(),
    })
}

/// Moore–Penrose pseudo-inverse m⁺ by singular value decomposition.
///
/// Singular values at or below `tolerance` are treated as zero; the default,
/// max(rows, cols) · σ_max · ε, is NumPy's `pinv`/`matrix_rank` and MATLAB's `pinv`
/// choice: the rounding level of the SVD itself. The design methods of Chapter 9 use
/// pseudo-inverses where a gain or input matrix is not square or not of full rank.
///
/// A matrix with a non-finite entry has no meaningful pseudo-inverse; the result is
/// then all NaN. [`LinearError::IterationLimit`] if the decomposition does not converge.
///
/// # Panics
/// If `tolerance` is negative or NaN.
pub fn pinv(m: &Mat, tolerance: Option<f64>) -> Result<Mat, LinearError> {
    let (rows, cols) = m.shape();
    if rows == 0 || cols == 0 {
        return Ok(Mat::zeros(cols, rows));
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Ok(Mat::from_element(cols, rows, f64::NAN));
    }
    let svd = crate::analysis::svd(m.clone(), true, true)?;
    let tol = tolerance.unwrap_or_else(|| default_rank_tolerance(rows, cols, &svd.singular_values));
    assert!(tol >= 0.0, "pinv: the tolerance must be non-negative, got {tol}");
    Ok(svd
        .pseudo_inverse(tol)
        .expect("U and V were computed and the tolerance is non-negative"))
}

/// max(rows, cols) · σ_max · ε: the rank tolerance shared by [`pinv`] and
/// [`crate::analysis::rank`].
pub(crate) fn default_rank_tolerance(
    rows: usize,
    cols: usize,
    singular_values: &nalgebra::DVector<f64>,
) -> f64 {
    let sigma_max = singular_values.iter().copied().fold(0.0, f64::max);
    rows.max(cols) as f64 * sigma_max * f64::EPSILON
}

fn mismatch(what: String) -> LinearError {
    LinearError::DimensionMismatch { what }
}

/// A square, B with as many rows.
pub(crate) fn check_state_input(a: &Mat, b: &Mat) -> Result<(), LinearError> {
    if !a.is_square() {
        return Err(mismatch(format!(
            "A must be square, got {}×{}",
            a.nrows(),
            a.ncols()
        )));
    }
    if b.nrows() != a.nrows() {
        return Err(mismatch(format!(
            "B has {} rows but A is {}×{}",
            b.nrows(),
            a.nrows(),
            a.ncols()
        )));
    }
    Ok(())
}

/// A sample time must be a positive, finite number of seconds.
pub(crate) fn check_sample_time(sample_time_s: f64) -> Result<(), LinearError> {
    if sample_time_s.is_finite() && sample_time_s > 0.0 {
        Ok(())
    } else {
        Err(LinearError::InvalidArgument {
            reason: format!("the sample time must be positive and finite, got {sample_time_s} s"),
        })
    }
}

/// Every entry finite.
/// e^M for M already scaled by the sample time, refused when it overflows
/// (a sample time far too long for the dynamics: e^{AT} has no finite value).
fn sampled_exponential(m: &Mat, sample_time_s: f64) -> Result<Mat, LinearError> {
    let e = expm(m);
    if e.iter().all(|v| v.is_finite()) {
        Ok(e)
    } else {
        Err(LinearError::IllConditioned {
            reason: format!(
                "the exponential overflows at the sample time {} s",
                seconds_text(sample_time_s)
            ),
        })
    }
}

/// A time in scientific notation to six significant digits, trailing zeros
/// dropped: `1e300` for the period of a 1e-300 Hz rate (not 9.999999999999999e299).
fn seconds_text(t: f64) -> String {
    let text = format!("{t:.5e}");
    let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    format!("{mantissa}e{exponent}")
}

pub(crate) fn check_finite(m: &Mat, name: &str) -> Result<(), LinearError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(LinearError::InvalidArgument {
            reason: format!("{name} has a non-finite entry"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn expm_of_a_rotation_generator_is_a_rotation() {
        // exp([[0, −θ], [θ, 0]]) = [[cos θ, −sin θ], [sin θ, cos θ]].
        let theta = 0.7_f64;
        let e = expm(&Mat::from_row_slice(2, 2, &[0.0, -theta, theta, 0.0]));
        let expected = Mat::from_row_slice(2, 2, &[theta.cos(), -theta.sin(), theta.sin(), theta.cos()]);
        assert_relative_eq!(e, expected, epsilon = 1e-14);
        assert_eq!(expm(&Mat::zeros(0, 0)).shape(), (0, 0));
    }

    #[test]
    fn c2d_of_a_double_integrator() {
        // ẍ = u: Ad = [[1, T], [0, 1]], Bd = [T²/2, T].
        let t = 0.013;
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = Mat::from_column_slice(2, 1, &[0.0, 1.0]);
        let (ad, bd) = c2d(&a, &b, t).unwrap();
        assert_relative_eq!(
            ad,
            Mat::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            bd,
            Mat::from_column_slice(2, 1, &[t * t / 2.0, t]),
            max_relative = 1e-13
        );
    }

    #[test]
    fn c2d_of_a_scalar_first_order_system() {
        // ẋ = a x + b u: Ad = e^{aT}, Bd = (e^{aT} − 1) b / a.
        for (a, b, t) in [(-3.0_f64, 2.0, 0.1), (0.5, -1.5, 0.7), (-40.0, 1.0, 0.002)] {
            let (ad, bd) = c2d(&Mat::from_element(1, 1, a), &Mat::from_element(1, 1, b), t).unwrap();
            assert_relative_eq!(ad[(0, 0)], (a * t).exp(), max_relative = 1e-14);
            assert_relative_eq!(bd[(0, 0)], (a * t).exp_m1() * b / a, max_relative = 1e-13);
        }
    }

    /// A sample time far too long for an unstable system (e^{1e300} has no
    /// finite value) is refused, in c2d and in the discrete cost, instead of
    /// returning infinities and NaN.
    #[test]
    fn an_overflowing_exponential_is_refused() {
        let a = Mat::from_row_slice(1, 1, &[1.0]);
        let b = Mat::from_row_slice(1, 1, &[1.0]);
        let q = Mat::identity(1, 1);
        assert!(matches!(
            c2d(&a, &b, 1e300),
            Err(LinearError::IllConditioned { .. })
        ));
        assert!(matches!(
            discrete_cost(&a, &b, &q, &q, 1e300),
            Err(LinearError::IllConditioned { .. })
        ));
        assert!(c2d(&a, &b, 1.0).is_ok());
        let err = c2d(&a, &b, 1.0 / 1e-300).unwrap_err().to_string();
        assert!(err.ends_with("overflows at the sample time 1e300 s"), "{err}");
    }

    #[test]
    fn c2d_rejects_bad_input() {
        let a = Mat::zeros(2, 2);
        let b = Mat::zeros(2, 1);
        for t in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(c2d(&a, &b, t), Err(LinearError::InvalidArgument { .. })),
                "T = {t}"
            );
        }
        assert!(matches!(
            c2d(&Mat::zeros(2, 3), &b, 0.1),
            Err(LinearError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            c2d(&a, &Mat::zeros(3, 1), 0.1),
            Err(LinearError::DimensionMismatch { .. })
        ));
        let mut bad = a.clone();
        bad[(0, 1)] = f64::NAN;
        assert!(matches!(
            c2d(&bad, &b, 0.1),
            Err(LinearError::InvalidArgument { .. })
        ));
        let q = Mat::identity(2, 2);
        let r = Mat::identity(1, 1);
        assert!(matches!(
            discrete_cost(&a, &b, &Mat::identity(3, 3), &r, 0.1),
            Err(LinearError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            discrete_cost(&a, &b, &q, &Mat::identity(2, 2), 0.1),
            Err(LinearError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            discrete_cost(&a, &b, &q, &r, -1.0),
            Err(LinearError::InvalidArgument { .. })
        ));
    }

    /// Closed-form Φ(t) = [[e^{At}, Γ(t)], [0, I]] for the damped oscillator
    /// A = [[0, 1], [−ωn², −2ζωn]], B = [0; 1] (Cayley–Hamilton for e^{At}, and
    /// Γ(t) = A⁻¹ (e^{At} − I) B since A is invertible) — no matrix exponential code.
    fn oscillator_phi(wn: f64, zeta: f64, t: f64) -> Mat {
        let sigma = -zeta * wn;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let (s, c) = (wd * t).sin_cos();
        let eat =
            (Mat::identity(2, 2) * c + (&a - Mat::identity(2, 2) * sigma) * (s / wd)) * (sigma * t).exp();
        // A⁻¹ = [[−2ζωn, −1], [ωn², 0]] / ωn².
        let a_inv = Mat::from_row_slice(2, 2, &[-2.0 * zeta * wn, -1.0, wn * wn, 0.0]) / (wn * wn);
        let gamma = a_inv * (&eat - Mat::identity(2, 2)) * Mat::from_column_slice(2, 1, &[0.0, 1.0]);
        let mut phi = Mat::identity(3, 3);
        phi.view_mut((0, 0), (2, 2)).copy_from(&eat);
        phi.view_mut((0, 2), (2, 1)).copy_from(&gamma);
        phi
    }

    #[test]
    fn discrete_cost_matches_simpson_quadrature() {
        let (wn, zeta, t) = (3.0, 0.2, 0.4);
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let b = Mat::from_column_slice(2, 1, &[0.0, 1.0]);
        let q = Mat::from_row_slice(2, 2, &[2.0, 0.3, 0.3, 1.0]);
        let r = Mat::from_element(1, 1, 0.5);
        let cost = discrete_cost(&a, &b, &q, &r, t).unwrap();

        // W = ∫₀ᵀ Φ(t)ᵀ blockdiag(Q, R) Φ(t) dt by composite Simpson.
        let mut weight = Mat::zeros(3, 3);
        weight.view_mut((0, 0), (2, 2)).copy_from(&q);
        weight[(2, 2)] = r[(0, 0)];
        let intervals = 2000;
        let h = t / intervals as f64;
        let mut w = Mat::zeros(3, 3);
        for i in 0..=intervals {
            let phi = oscillator_phi(wn, zeta, i as f64 * h);
            let coefficient = if i == 0 || i == intervals {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w += phi.transpose() * &weight * phi * coefficient;
        }
        w *= h / 3.0;

        assert_relative_eq!(cost.q, w.view((0, 0), (2, 2)).into_owned(), max_relative = 1e-11);
        assert_relative_eq!(cost.n, w.view((0, 2), (2, 1)).into_owned(), max_relative = 1e-10);
        assert_relative_eq!(cost.r, w.view((2, 2), (1, 1)).into_owned(), max_relative = 1e-11);
        assert_eq!(cost.q, cost.q.transpose());
    }

    #[test]
    fn discrete_cost_of_a_scalar_integrator() {
        // ẋ = u, x(t) = x + t u: ∫₀ᵀ q (x + t u)² + r u² dt
        //   = q T x² + q T² x u + (q T³/3 + r T) u², so Qd = qT, Nd = qT²/2, Rd = qT³/3 + rT.
        let (q, r, t) = (2.0, 0.3, 0.05);
        let cost = discrete_cost(
            &Mat::zeros(1, 1),
            &Mat::from_element(1, 1, 1.0),
            &Mat::from_element(1, 1, q),
            &Mat::from_element(1, 1, r),
            t,
        )
        .unwrap();
        assert_relative_eq!(cost.q[(0, 0)], q * t, max_relative = 1e-14);
        assert_relative_eq!(cost.n[(0, 0)], q * t * t / 2.0, max_relative = 1e-14);
        assert_relative_eq!(cost.r[(0, 0)], q * t.powi(3) / 3.0 + r * t, max_relative = 1e-14);
    }

    #[test]
    fn pinv_of_a_rank_deficient_matrix_satisfies_the_penrose_conditions() {
        // 4×3 of rank 2: the third column is the sum of the first two.
        let m = Mat::from_row_slice(
            4,
            3,
            &[1.0, 2.0, 3.0, 0.5, -1.0, -0.5, 2.0, 0.0, 2.0, -1.0, 4.0, 3.0],
        );
        let p = pinv(&m, None).unwrap();
        assert_eq!(p.shape(), (3, 4));
        let tol = 1e-13;
        assert_relative_eq!(&m * &p * &m, m, epsilon = tol);
        assert_relative_eq!(&p * &m * &p, p, epsilon = tol);
        let mp = &m * &p;
        let pm = &p * &m;
        assert_relative_eq!(mp.transpose(), mp, epsilon = tol);
        assert_relative_eq!(pm.transpose(), pm, epsilon = tol);
        // m p is the orthogonal projector onto the 2-dimensional range: trace 2.
        assert_relative_eq!(mp.trace(), 2.0, epsilon = tol);
    }

    #[test]
    fn pinv_of_an_invertible_matrix_is_its_inverse_and_tolerance_drops_small_values() {
        let m = Mat::from_row_slice(2, 2, &[4.0, 7.0, 2.0, 6.0]);
        // inverse = [[6, −7], [−2, 4]] / 10.
        let expected = Mat::from_row_slice(2, 2, &[0.6, -0.7, -0.2, 0.4]);
        assert_relative_eq!(pinv(&m, None).unwrap(), expected, epsilon = 1e-14);
        // diag(1, 1e-9): the default keeps 1e-9, a tolerance of 1e-6 drops it.
        let d = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 1e-9]));
        assert_relative_eq!(pinv(&d, None).unwrap()[(1, 1)], 1e9, max_relative = 1e-12);
        assert_eq!(pinv(&d, Some(1e-6)).unwrap()[(1, 1)], 0.0);
        assert_eq!(pinv(&Mat::zeros(0, 3), None).unwrap().shape(), (3, 0));
        assert_eq!(pinv(&Mat::zeros(2, 3), None).unwrap(), Mat::zeros(3, 2));
    }
}
