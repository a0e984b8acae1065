//! Optimal state feedback and steady-state Kalman estimators: `lqr`, `dlqr`, `lqe`, `dlqe`
//! in the conventions of MATLAB's Control System Toolbox and python-control.
//!
//! - [`lqr`]: continuous LQR (thesis §8.3), minimises ∫ xᵀQx + uᵀRu + 2xᵀNu dt;
//!   K = R⁻¹(BᵀX + Nᵀ) from [`care`](crate::riccati::care).
//! - [`dlqr`]: discrete LQR, minimises Σ xᵀQx + uᵀRu + 2xᵀNu;
//!   K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ) from [`dare`](crate::riccati::dare). The discrete
//!   equivalent of a continuous cost sampled with a zero-order hold has such a cross term N
//!   (thesis, Appendix B.2), so a sampled-data design passes its (Q_d, R_d, N_d) here.
//! - [`lqe`]: continuous Kalman–Bucy filter for ẋ = Ax + Bu + Gw, y = Cx + v, with
//!   E\[wwᵀ\] = Qn, E\[vvᵀ\] = Rn: P from the dual CARE, L = P Cᵀ Rn⁻¹.
//! - [`dlqe`]: steady-state discrete Kalman filter for x\[k+1\] = Ax + Bu + Gw, y = Cx + v, as
//!   MATLAB's `dlqe`: P is the a-priori (one-step prediction) covariance from the dual DARE,
//!   M = P Cᵀ (C P Cᵀ + Rn)⁻¹ the innovation gain of the measurement update
//!   x̂\[k|k\] = x̂\[k|k−1\] + M (y\[k\] − C x̂\[k|k−1\]), and the estimator poles are those of
//!   A − A M C.
//!
//! Feedback is u = −K x. Poles are sorted by real part, then by imaginary part.
//!
//! Estimator errors are reported in estimator terms: a failed dual Riccati solve whose
//! (Aᵀ, Cᵀ) is not stabilisable is [`LinearError::NotDetectable`], and an indefinite noise
//! intensity is `NotPositiveDefinite { what: "Rn" }`.

use crate::riccati::{RiccatiSolution, check_shapes, solve_care, solve_dare, spd_cholesky};
use crate::{Complex, LinearError, Mat};

/// A state-feedback regulator u = −K x.
#[derive(Debug, Clone, PartialEq)]
pub struct Regulator {
    /// K (m×n), u = −K x.
    pub gain: Mat,
    /// The stabilising Riccati solution X (n×n, symmetric).
    pub riccati: Mat,
    /// Eigenvalues of A − B K, sorted by real part, then imaginary part.
    pub closed_loop_poles: Vec<Complex>,
}

/// A steady-state state estimator (Kalman filter).
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    /// L (n×p) for [`lqe`]: dx̂/dt = A x̂ + B u + L (y − C x̂). M (n×p) for [`dlqe`]: the
    /// measurement-update gain, x̂\[k|k\] = x̂\[k|k−1\] + M (y\[k\] − C x̂\[k|k−1\]).
    pub gain: Mat,
    /// Steady-state error covariance P (n×n): for [`dlqe`] the a-priori covariance
    /// E\[(x\[k\] − x̂\[k|k−1\])(·)ᵀ\], as MATLAB's `dlqe` returns it.
    pub covariance: Mat,
    /// Estimator poles: eigenvalues of A − L C ([`lqe`]) or A − A M C ([`dlqe`]), sorted by
    /// real part, then imaginary part.
    pub poles: Vec<Complex>,
}

/// Continuous-time linear-quadratic regulator (thesis §8.3): the gain K minimising
/// ∫₀^∞ (xᵀQx + uᵀRu + 2xᵀNu) dt for ẋ = Ax + Bu, u = −Kx, with K = R⁻¹(BᵀX + Nᵀ) and X the
/// stabilising solution of [`care`](crate::riccati::care).
///
/// # Errors
/// Those of [`care`](crate::riccati::care).
pub fn lqr(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>) -> Result<Regulator, LinearError> {
    let RiccatiSolution { x, k, poles } = solve_care(a, b, q, r, n)?;
    Ok(Regulator {
        gain: k,
        riccati: x,
        closed_loop_poles: poles,
    })
}

/// Discrete-time linear-quadratic regulator: the gain K minimising
/// Σ (xᵀQx + uᵀRu + 2xᵀNu) for x\[k+1\] = Ax + Bu, u = −Kx, with
/// K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ) and X the stabilising solution of
/// [`dare`](crate::riccati::dare). For the discrete equivalent of a continuous design pass
/// the sampled weights with their cross term N (thesis, Appendix B.2).
///
/// # Errors
/// Those of [`dare`](crate::riccati::dare).
pub fn dlqr(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>) -> Result<Regulator, LinearError> {
    let RiccatiSolution { x, k, poles } = solve_dare(a, b, q, r, n)?;
    Ok(Regulator {
        gain: k,
        riccati: x,
        closed_loop_poles: poles,
    })
}

/// Continuous Kalman–Bucy filter for ẋ = Ax + Bu + Gw, y = Cx + v, E\[wwᵀ\] = Qn δ,
/// E\[vvᵀ\] = Rn δ, w and v uncorrelated: P solves A P + P Aᵀ − P Cᵀ Rn⁻¹ C P + G Qn Gᵀ = 0,
/// i.e. P = care(Aᵀ, Cᵀ, G Qn Gᵀ, Rn); L = P Cᵀ Rn⁻¹; poles are those of A − L C.
///
/// A is n×n, G n×w, C p×n, Qn w×w, Rn p×p symmetric positive definite.
///
/// # Errors
/// Those of [`care`](crate::riccati::care) in estimator terms: `NotDetectable` for an
/// undetectable (A, C), `NotPositiveDefinite { what: "Rn" }`.
pub fn lqe(a: &Mat, g: &Mat, c: &Mat, qn: &Mat, rn: &Mat) -> Result<Estimator, LinearError> {
    let (at, ct, gqg) = dual_problem(a, g, c, qn, rn)?;
    let RiccatiSolution { x: p, k, poles } = solve_care(&at, &ct, &gqg, rn, None).map_err(estimator_error)?;
    // The dual gain is K = Rn⁻¹ C P, so L = P Cᵀ Rn⁻¹ = Kᵀ and A − L C = (Aᵀ − Cᵀ K)ᵀ: the
    // poles are the dual closed loop's.
    Ok(Estimator {
        gain: k.transpose(),
        covariance: p,
        poles,
    })
}

/// Steady-state discrete Kalman filter (MATLAB's `dlqe`) for x\[k+1\] = Ax + Bu + Gw,
/// y = Cx + v: P, the a-priori covariance, solves
/// P = A P Aᵀ − A P Cᵀ (C P Cᵀ + Rn)⁻¹ C P Aᵀ + G Qn Gᵀ, i.e.
/// P = dare(Aᵀ, Cᵀ, G Qn Gᵀ, Rn); M = P Cᵀ (C P Cᵀ + Rn)⁻¹; poles are those of A − A M C.
///
/// # Errors
/// As [`lqe`], with [`dare`](crate::riccati::dare) as the solver.
pub fn dlqe(a: &Mat, g: &Mat, c: &Mat, qn: &Mat, rn: &Mat) -> Result<Estimator, LinearError> {
    let (at, ct, gqg) = dual_problem(a, g, c, qn, rn)?;
    let RiccatiSolution { x: p, poles, .. } =
        solve_dare(&at, &ct, &gqg, rn, None).map_err(estimator_error)?;
    // M = P Cᵀ (C P Cᵀ + Rn)⁻¹ = ((C P Cᵀ + Rn)⁻¹ C P)ᵀ. The dual gain is
    // K = (Rn + C P Cᵀ)⁻¹ C P Aᵀ = (A M)ᵀ, so A − A M C = (Aᵀ − Cᵀ K)ᵀ.
    let pct = &p * c.transpose();
    let innovation = spd_cholesky(&(c * &pct + rn), "C P Cᵀ + Rn")?;
    let gain = innovation.solve(&pct.transpose()).transpose();
    Ok(Estimator {
        gain,
        covariance: p,
        poles,
    })
}

/// Shapes checked in estimator names; returns (Aᵀ, Cᵀ, G Qn Gᵀ).
fn dual_problem(a: &Mat, g: &Mat, c: &Mat, qn: &Mat, rn: &Mat) -> Result<(Mat, Mat, Mat), LinearError> {
    let n = a.nrows();
    if g.nrows() != n {
        return Err(LinearError::DimensionMismatch {
            what: format!("G must have {n} rows like A, got {}x{}", g.nrows(), g.ncols()),
        });
    }
    if qn.shape() != (g.ncols(), g.ncols()) {
        return Err(LinearError::DimensionMismatch {
            what: format!(
                "Qn must be {0}x{0} (G has {0} columns), got {1}x{2}",
                g.ncols(),
                qn.nrows(),
                qn.ncols()
            ),
        });
    }
    let gqg = g * qn * g.transpose();
    let (at, ct) = (a.transpose(), c.transpose());
    check_shapes(["Aᵀ", "Cᵀ", "G Qn Gᵀ", "Rn", "-"], &at, &ct, &gqg, rn, None)?;
    Ok((at, ct, gqg))
}

fn estimator_error(e: LinearError) -> LinearError {
    match e {
        LinearError::NotStabilizable => LinearError::NotDetectable,
        LinearError::NotPositiveDefinite { what: "R" } => LinearError::NotPositiveDefinite { what: "Rn" },
        LinearError::NotPositiveDefinite { what: "R + BᵀXB" } => LinearError::NotPositiveDefinite {
            what: "C P Cᵀ + Rn",
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lyapunov::test_systems::*;
    use approx::assert_relative_eq;

    fn m(rows: usize, cols: usize, v: &[f64]) -> Mat {
        Mat::from_row_slice(rows, cols, v)
    }

    fn assert_poles(poles: &[Complex], expected: &[(f64, f64)], tol: f64) {
        assert_eq!(poles.len(), expected.len());
        for (p, &(re, im)) in poles.iter().zip(expected) {
            assert!(
                (p.re - re).abs() <= tol && (p.im - im).abs() <= tol,
                "pole {p} vs {re} + {im}i"
            );
        }
    }

    #[test]
    fn double_integrator_lqr() {
        // x = [position, velocity], Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3],
        // closed loop s² + √3 s + 1: poles (−√3 ± i)/2.
        let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        let reg = lqr(&a, &b, &Mat::identity(2, 2), &m(1, 1, &[1.0]), None).unwrap();
        let s3 = 3f64.sqrt();
        assert_relative_eq!(reg.gain, m(1, 2, &[1.0, s3]), max_relative = 1e-13);
        assert_relative_eq!(reg.riccati, m(2, 2, &[s3, 1.0, 1.0, s3]), max_relative = 1e-13);
        assert_poles(
            &reg.closed_loop_poles,
            &[(-s3 / 2.0, -0.5), (-s3 / 2.0, 0.5)],
            1e-13,
        );
    }

    #[test]
    fn scalar_dlqr() {
        // a = 2, b = q = r = 1: x = 2 + √5, k = a b x / (r + b² x), pole a − b k = 2/(3 + √5).
        let x = 2.0 + 5f64.sqrt();
        let reg = dlqr(
            &m(1, 1, &[2.0]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[1.0]),
            None,
        )
        .unwrap();
        assert_relative_eq!(reg.riccati[(0, 0)], x, max_relative = 1e-14);
        assert_relative_eq!(reg.gain[(0, 0)], 2.0 * x / (1.0 + x), max_relative = 1e-14);
        assert_poles(&reg.closed_loop_poles, &[((3.0 - 5f64.sqrt()) / 2.0, 0.0)], 1e-14);
    }

    /// Independent reference: the Riccati difference equation (value iteration) run to its
    /// fixed point.
    fn dare_by_value_iteration(a: &Mat, b: &Mat, q: &Mat, r: &Mat) -> Mat {
        let mut x = q.clone();
        for _ in 0..100_000 {
            let btxa = b.transpose() * &x * a;
            let s = r + b.transpose() * &x * b;
            let next = a.transpose() * &x * a - btxa.transpose() * s.try_inverse().unwrap() * &btxa + q;
            if (&next - &x).norm() <= 1e-15 * next.norm() {
                return next;
            }
            x = next;
        }
        panic!("value iteration did not converge");
    }

    #[test]
    fn dlqr_matches_value_iteration_on_sampled_double_integrator() {
        let dt = 0.1;
        let a = m(2, 2, &[1.0, dt, 0.0, 1.0]);
        let b = m(2, 1, &[0.5 * dt * dt, dt]);
        let q = m(2, 2, &[1.0, 0.0, 0.0, 0.1]);
        let r = m(1, 1, &[0.01]);
        let x_ref = dare_by_value_iteration(&a, &b, &q, &r);
        let k_ref = (&r + b.transpose() * &x_ref * &b).try_inverse().unwrap() * b.transpose() * &x_ref * &a;
        let reg = dlqr(&a, &b, &q, &r, None).unwrap();
        assert_relative_eq!(reg.riccati, x_ref, max_relative = 1e-11);
        assert_relative_eq!(reg.gain, k_ref, max_relative = 1e-11);
        let eig = reference_eigenvalues(&(&a - &b * &k_ref));
        let mut expected: Vec<(f64, f64)> = eig.iter().map(|l| (l.re, l.im)).collect();
        expected.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        assert_poles(&reg.closed_loop_poles, &expected, 1e-11);
    }

    #[test]
    fn lqr_cross_term_equals_hand_reduction() {
        // u = v − R⁻¹Nᵀx turns (A, Q, N) into (A − BR⁻¹Nᵀ, Q − NR⁻¹Nᵀ, 0), and K = K̃ + R⁻¹Nᵀ.
        let (a, b) = flexible_arm(6, 2, 31);
        let q = Mat::identity(6, 6) * 2.0;
        let r = m(2, 2, &[1.0, 0.2, 0.2, 0.5]);
        let n = random(6, 2, 32) * 0.3;
        let rinv_nt = r.clone().try_inverse().unwrap() * n.transpose();
        let reg = lqr(&a, &b, &q, &r, Some(&n)).unwrap();
        let reduced = lqr(&(&a - &b * &rinv_nt), &b, &(&q - &n * &rinv_nt), &r, None).unwrap();
        assert_relative_eq!(reg.riccati, reduced.riccati, max_relative = 1e-9);
        assert_relative_eq!(reg.gain, &reduced.gain + &rinv_nt, max_relative = 1e-9);
        assert!(max_real_part(&(&a - &b * &reg.gain)) < 0.0);

        let (ad, bd) = zoh(&a, &b, 0.01);
        let reg = dlqr(&ad, &bd, &q, &r, Some(&n)).unwrap();
        let reduced = dlqr(&(&ad - &bd * &rinv_nt), &bd, &(&q - &n * &rinv_nt), &r, None).unwrap();
        assert_relative_eq!(reg.riccati, reduced.riccati, max_relative = 1e-9);
        assert_relative_eq!(reg.gain, &reduced.gain + &rinv_nt, max_relative = 1e-9);
        assert!(spectral_radius(&(&ad - &bd * &reg.gain)) < 1.0);
    }

    #[test]
    fn scalar_kalman_bucy() {
        // 2 a p − p² c²/rn + g² qn = 0 → p = (a rn + √(a² rn² + g² qn c² rn)) / c².
        // a = −1, g = c = 1, qn = 3, rn = 1: p = 1, L = p c / rn = 1, pole a − L c = −2.
        let est = lqe(
            &m(1, 1, &[-1.0]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[1.0]),
            &m(1, 1, &[3.0]),
            &m(1, 1, &[1.0]),
        )
        .unwrap();
        assert_relative_eq!(est.covariance[(0, 0)], 1.0, max_relative = 1e-14);
        assert_relative_eq!(est.gain[(0, 0)], 1.0, max_relative = 1e-14);
        assert_poles(&est.poles, &[(-2.0, 0.0)], 1e-14);
    }

    #[test]
    fn scalar_discrete_kalman_filter() {
        // Random walk a = c = g = qn = rn = 1: P = P − P²/(P + 1) + 1 → P² = P + 1,
        // P = φ = (1 + √5)/2; M = P/(P + 1) = 1/φ; pole a − a M c = 1 − 1/φ.
        let one = m(1, 1, &[1.0]);
        let est = dlqe(&one, &one, &one, &one, &one).unwrap();
        let phi = 0.5 * (1.0 + 5f64.sqrt());
        assert_relative_eq!(est.covariance[(0, 0)], phi, max_relative = 1e-14);
        assert_relative_eq!(est.gain[(0, 0)], 1.0 / phi, max_relative = 1e-14);
        assert_poles(&est.poles, &[(1.0 - 1.0 / phi, 0.0)], 1e-14);
    }

    #[test]
    fn dlqe_matches_the_filter_recursion() {
        // Independent reference: iterate the Kalman filter's covariance recursion
        // P ← A (P − P Cᵀ (C P Cᵀ + Rn)⁻¹ C P) Aᵀ + G Qn Gᵀ to its fixed point.
        let (a, _) = flexible_arm(4, 1, 41);
        let (ad, _) = zoh(&a, &Mat::zeros(4, 1), 0.02);
        let g = random(4, 2, 42);
        let c = random(2, 4, 43);
        let qn = m(2, 2, &[1.0, 0.3, 0.3, 2.0]);
        let rn = m(2, 2, &[0.1, 0.0, 0.0, 0.2]);
        let mut p = Mat::identity(4, 4);
        for _ in 0..200_000 {
            let s = &c * &p * c.transpose() + &rn;
            let post = &p - &p * c.transpose() * s.try_inverse().unwrap() * &c * &p;
            let next = &ad * post * ad.transpose() + &g * &qn * g.transpose();
            let done = (&next - &p).norm() <= 1e-15 * next.norm();
            p = next;
            if done {
                break;
            }
        }
        let m_ref = &p * c.transpose() * (&c * &p * c.transpose() + &rn).try_inverse().unwrap();
        let est = dlqe(&ad, &g, &c, &qn, &rn).unwrap();
        assert_relative_eq!(est.covariance, p, max_relative = 1e-9);
        assert_relative_eq!(est.gain, m_ref, max_relative = 1e-9);
        assert!(spectral_radius(&(&ad - &ad * &est.gain * &c)) < 1.0);
        let mut expected: Vec<(f64, f64)> = reference_eigenvalues(&(&ad - &ad * &m_ref * &c))
            .iter()
            .map(|l| (l.re, l.im))
            .collect();
        expected.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        assert_poles(&est.poles, &expected, 1e-9);
    }

    #[test]
    fn lqe_gain_solves_the_filter_riccati_equation() {
        let (a, _) = flexible_arm(14, 1, 51);
        let g = random(14, 3, 52);
        let c = random(3, 14, 53);
        let qn = Mat::identity(3, 3);
        let rn = Mat::identity(3, 3) * 0.01;
        let est = lqe(&a, &g, &c, &qn, &rn).unwrap();
        let p = &est.covariance;
        // A P + P Aᵀ − P Cᵀ Rn⁻¹ C P + G Qn Gᵀ = 0 and L = P Cᵀ Rn⁻¹, evaluated here.
        let gqg = &g * &qn * g.transpose();
        let rn_inv = rn.clone().try_inverse().unwrap();
        let res = &a * p + p * a.transpose() - p * c.transpose() * &rn_inv * &c * p + &gqg;
        let rel = res.norm() / gqg.norm();
        eprintln!("lqe n = 14: relative residual {rel:e}");
        assert!(rel <= 1e-9);
        assert_relative_eq!(est.gain, p * c.transpose() * rn_inv, max_relative = 1e-12);
        assert!(max_real_part(&(&a - &est.gain * &c)) < 0.0);
    }

    #[test]
    fn estimator_errors_are_named_for_the_estimator() {
        // An unstable mode the output does not see.
        let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let g = Mat::identity(2, 2);
        let c = m(1, 2, &[0.0, 1.0]);
        let one = m(1, 1, &[1.0]);
        assert_eq!(
            lqe(&a, &g, &c, &Mat::identity(2, 2), &one),
            Err(LinearError::NotDetectable)
        );
        let ad = m(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        assert_eq!(
            dlqe(&ad, &g, &c, &Mat::identity(2, 2), &one),
            Err(LinearError::NotDetectable)
        );
        let bad = m(1, 1, &[-1.0]);
        assert_eq!(
            lqe(&a, &g, &m(1, 2, &[1.0, 1.0]), &Mat::identity(2, 2), &bad),
            Err(LinearError::NotPositiveDefinite { what: "Rn" })
        );
        assert!(matches!(
            lqe(&a, &g, &c, &Mat::identity(3, 3), &one),
            Err(LinearError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            dlqe(&ad, &g, &m(1, 3, &[1.0, 1.0, 1.0]), &Mat::identity(2, 2), &one),
            Err(LinearError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn regulator_errors() {
        let a = m(2, 2, &[1.0, 0.0, 0.0, -2.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        let one = m(1, 1, &[1.0]);
        assert_eq!(
            lqr(&a, &b, &Mat::identity(2, 2), &one, None),
            Err(LinearError::NotStabilizable)
        );
        let ad = m(2, 2, &[1.5, 0.0, 0.0, 0.5]);
        assert_eq!(
            dlqr(&ad, &b, &Mat::identity(2, 2), &one, None),
            Err(LinearError::NotStabilizable)
        );
        assert!(matches!(
            lqr(&a, &Mat::identity(2, 2), &Mat::identity(2, 2), &one, None),
            Err(LinearError::DimensionMismatch { .. })
        ));
    }
}
