//! Algebraic Riccati equations: continuous (`care`) and discrete (`dare`), with the cross
//! term N that the discrete equivalent of a continuous quadratic cost carries (thesis,
//! Appendix B.2) and that LQR design (§8.3) needs.
//!
//! - [`care`]: AᵀX + XA − (XB + N) R⁻¹ (BᵀX + Nᵀ) + Q = 0,
//! - [`dare`]: X = AᵀXA − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q,
//!
//! each returning the unique stabilising solution X (symmetric), or a typed error.
//!
//! # Cross term
//!
//! Both equations are first reduced to N = 0 by the standard change of variables
//! u = v − R⁻¹Nᵀx: Ã = A − B R⁻¹ Nᵀ, Q̃ = Q − N R⁻¹ Nᵀ. The stabilising solution is the
//! same; the gain is K = K̃ + R⁻¹Nᵀ (continuous) and the same identity holds in discrete
//! time. All residuals and stability checks are made on the original equation.
//!
//! # Algorithms
//!
//! **CARE** — Hamiltonian matrix sign function (J. D. Roberts, "Linear model reduction and
//! solution of the algebraic Riccati equation by use of the sign function", Int. J. Control
//! 32, 1980; R. Byers, "Solving the algebraic Riccati equation with the matrix sign
//! function", Linear Algebra Appl. 85, 1987):
//!
//! 1. H = [[Ã, −G], [−Q̃, −Ãᵀ]], G = B R⁻¹ Bᵀ. The iteration is run on the symmetric
//!    S = J H, J = [[0, I], [−I, 0]], which keeps the Hamiltonian structure exact:
//!    Z ← (cZ + Z⁻¹/c)/2 becomes S ← (cS + J S⁻¹ J / c)/2, S symmetrised every step.
//! 2. Determinantal scaling c = |det Z|^(−1/2n) (Byers 1987), with log|det| accumulated
//!    from the pivots of the (blocked Gauss–Jordan) inverse so that it cannot overflow;
//!    scaling stops once the relative change ‖S_{k+1} − S_k‖_F/‖S_{k+1}‖_F is below 10⁻².
//!    Once the change is ≤ 10⁻⁶ the iteration is in its quadratic regime (the iterate's
//!    error is ≈ change²) and one more step takes it to its rounding floor (N. J. Higham,
//!    *Functions of Matrices*, SIAM 2008, §5.8, on terminating the iteration); it stops
//!    there, or at once on a change ≤ 10⁻¹⁰. That step costs one 2n×2n inverse, about a
//!    fifth of a Newton–Kleinman step, which it often makes unnecessary (4. below).
//!    Eigenvalues on or near the imaginary axis (an uncontrollable or unobservable
//!    marginal mode: no stabilising solution) prevent convergence; the iteration is capped
//!    at [`MAX_SIGN_ITERATIONS`].
//! 3. W = sign(H); the stable invariant subspace is the null space of W + I, and X solves
//!    the overdetermined [W12; W22 + I] X = −[W11 + I; W21] (Householder QR least squares).
//! 4. Newton–Kleinman steps (D. L. Kleinman, "On an iterative technique for Riccati
//!    equation computations", IEEE Trans. Automat. Control 13, 1968) in correction form,
//!    (Ã − G X)ᵀ ΔX + ΔX (Ã − G X) = −Res(X), solved with the Bartels–Stewart
//!    [`lyap`](crate::lyapunov::lyap) machinery: one if the normwise residual of the reduced
//!    equation exceeds 10·n·ε (ε = 2.2·10⁻¹⁶), a second one if it is still above 10⁻¹⁴, a
//!    step kept only if it lowers the residual. This is the remedy for the lightly damped
//!    flexible-arm cases where the sign function loses digits (the SciPy-reference
//!    fixtures, with rank-n/2 Q and a cond = 100 similarity, reach 2·10⁻¹² to 2·10⁻¹⁰ and
//!    take one or two steps). When the sign function is already at that level (the bench
//!    systems of `benches/solvers.rs`, Q = I: 1.7·10⁻¹⁴ at 14 states) the step, a real
//!    Schur form and a Lyapunov solve, is skipped.
//!
//! **DARE** — structure-preserving doubling algorithm (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin
//! and C.-S. Wang, "Structure-preserving algorithms for periodic discrete-time algebraic
//! Riccati equations", Int. J. Control 77(8), 2004): with A₀ = Ã, G₀ = B R⁻¹ Bᵀ, H₀ = Q̃,
//!
//! W = I + G H, A ← A W⁻¹ A, G ← G + A W⁻¹ G Aᵀ, H ← H + Aᵀ H W⁻¹ A,
//!
//! until H stops changing (relative change ≤ 10⁻¹³ or the rounding floor); X = H. The
//! convergence is quadratic with ratio ρ(A − BK)², so lightly damped modes sampled fast
//! (ρ ≈ 1 − 10⁻⁵ at 1 kHz) cost only ~15 doublings. If the residual is not yet at rounding
//! level, up to two Newton steps follow: (Ã − BK)ᵀ ΔX (Ã − BK) − ΔX + Res(X) = 0
//! ([`dlyap`](crate::lyapunov::dlyap) machinery; G. A. Hewer, "An iterative technique for
//! the computation of the steady state gains for the discrete optimal regulator", IEEE
//! Trans. Automat. Control 16, 1971).
//!
//! SDA converges to the stabilising solution when (Q̃, Ã) is detectable; without that (e.g.
//! Q = 0 with A unstable: H₀ = 0 is a fixed point) its limit does not stabilise. Then, if
//! (A, B) is stabilisable, the Newton–Hewer iteration is run from the stabilising gain of
//! the same problem with Q = I, and converges to the stabilising solution when one exists.
//!
//! # Acceptance checks
//!
//! R must be symmetric positive definite (Cholesky), else
//! [`LinearError::NotPositiveDefinite`]. Q enters through its symmetric part (xᵀQx sees
//! nothing else). The returned X is exactly symmetric, the closed loop A − BK must be
//! strictly stable (Re λ < 0, or |λ| < 1), and the normwise relative residual must not
//! exceed [`RICCATI_RESIDUAL_TOL`]:
//!
//! - CARE: ‖Res‖_F / (‖Q‖_F + 2‖AᵀX‖_F + ‖(XB + N) R⁻¹ (BᵀX + Nᵀ)‖_F),
//! - DARE: ‖Res‖_F / (‖Q‖_F + ‖X‖_F + ‖AᵀXA‖_F + ‖(AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ)‖_F),
//!
//! i.e. the residual relative to the terms it is the rounding error of. (For well-scaled
//! problems this is within a small factor of ‖Res‖/‖Q‖; for a model in physical
//! coordinates, where ‖AᵀX‖ ≫ ‖Q‖, ‖Res‖/‖Q‖ cannot reach 10⁻⁹ even for a correctly
//! rounded X.) When a solve fails and (A, B) has an uncontrollable mode with Re λ ≥ 0
//! (|λ| ≥ 1) by the PBH test, the error is [`LinearError::NotStabilizable`].

use crate::inverse::{InverseWork, invert_in_place};
use nalgebra::linalg::Cholesky;

use crate::lyapunov::{RealSchur, all_finite, is_symmetric, symmetrize};
use crate::{Complex, LinearError, Mat};

/// Largest accepted normwise relative residual of [`care`] and [`dare`] (see the module
/// documentation for its definition).
pub const RICCATI_RESIDUAL_TOL: f64 = 1e-9;

/// Iteration cap of the Newton sign iteration in [`care`].
pub const MAX_SIGN_ITERATIONS: usize = 100;

/// Iteration cap of the doubling algorithm in [`dare`] (each iteration doubles the number of
/// Riccati-difference steps accounted for: 2¹⁰⁰ steps is past any convergence).
pub const MAX_DOUBLING_ITERATIONS: usize = 100;

/// Iteration cap of the Newton–Hewer fallback in [`dare`].
const MAX_HEWER_ITERATIONS: usize = 50;

/// Relative change of the sign iteration below which it is in its quadratic regime: one
/// more step, then stop.
const SIGN_QUADRATIC: f64 = 1e-6;
/// Relative change of the sign iteration at which it stops at once.
const SIGN_TOL: f64 = 1e-10;
const SDA_TOL: f64 = 1e-13;
/// Residual below which the DARE refinement steps, and a second CARE step, are skipped.
const REFINED: f64 = 1e-14;

/// Stabilising solution X of the continuous algebraic Riccati equation
/// AᵀX + XA − (XB + N) R⁻¹ (BᵀX + Nᵀ) + Q = 0 (Hamiltonian sign function with
/// determinantal scaling, then Newton–Kleinman refinement; see the module documentation).
///
/// A is n×n, B n×m, Q n×n (its symmetric part is used), R m×m symmetric positive
/// definite, N (optional) n×m. The optimal feedback is u = −Kx, K = R⁻¹(BᵀX + Nᵀ)
/// ([`crate::design::lqr`]).
///
/// # Errors
/// - [`LinearError::DimensionMismatch`] for inconsistent shapes;
/// - [`LinearError::NotPositiveDefinite`] if R is not symmetric positive definite;
/// - [`LinearError::NotStabilizable`] if the solve fails and (A, B) has an uncontrollable
///   mode with Re λ ≥ 0;
/// - [`LinearError::NoConvergence`] if the sign iteration hits [`MAX_SIGN_ITERATIONS`]
///   (typically an unobservable marginal mode: Hamiltonian eigenvalues on the axis);
/// - [`LinearError::NoStabilizingSolution`] if the computed X does not stabilise A − BK;
/// - [`LinearError::Residual`] if the normwise residual exceeds [`RICCATI_RESIDUAL_TOL`];
/// - [`LinearError::IllConditioned`] for non-finite input or a singular iteration matrix.
pub fn care(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>) -> Result<Mat, LinearError> {
    solve_care(a, b, q, r, n).map(|s| s.x)
}

/// Stabilising solution X of the discrete algebraic Riccati equation
/// X = AᵀXA − (AᵀXB + N)(R + BᵀXB)⁻¹(BᵀXA + Nᵀ) + Q (structure-preserving doubling; see the
/// module documentation).
///
/// Shapes as [`care`]. The optimal feedback is u = −Kx, K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ)
/// ([`crate::design::dlqr`]). With N from the discrete equivalent of a continuous cost
/// (thesis Appendix B.2) this is the sampled-data LQR.
///
/// # Errors
/// As [`care`], with |λ| ≥ 1 for the unstable modes, [`MAX_DOUBLING_ITERATIONS`] as the cap,
/// and [`LinearError::NotPositiveDefinite`] also if R + BᵀXB is not positive definite.
pub fn dare(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>) -> Result<Mat, LinearError> {
    solve_dare(a, b, q, r, n).map(|s| s.x)
}

/// A Riccati solution with its optimal gain and the closed-loop poles.
pub(crate) struct RiccatiSolution {
    /// Stabilising solution X.
    pub(crate) x: Mat,
    /// K with u = −Kx.
    pub(crate) k: Mat,
    /// Eigenvalues of A − BK, sorted by real part, then imaginary part.
    pub(crate) poles: Vec<Complex>,
}

/// The common preparation of both equations: checks, Cholesky of R, the cross-term
/// reduction and G = B R⁻¹ Bᵀ.
struct Prepared {
    chol_r: Cholesky<f64, nalgebra::Dyn>,
    /// Symmetric part of Q.
    q: Mat,
    /// Ã = A − B R⁻¹ Nᵀ.
    a_red: Mat,
    /// Q̃ = Q − N R⁻¹ Nᵀ.
    q_red: Mat,
    /// G = B R⁻¹ Bᵀ.
    g: Mat,
}

/// Checks the shapes of (A, B, Q, R, N): A n×n, B n×m, Q n×n, R m×m, N n×m.
pub(crate) fn check_shapes(
    names: [&str; 5],
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    n: Option<&Mat>,
) -> Result<(), LinearError> {
    let [an, bn, qn, rn, nn] = names;
    let mismatch = |what: String| Err(LinearError::DimensionMismatch { what });
    if !a.is_square() {
        return mismatch(format!("{an} must be square, got {}x{}", a.nrows(), a.ncols()));
    }
    let ns = a.nrows();
    if b.nrows() != ns {
        return mismatch(format!(
            "{bn} must have {ns} rows like {an}, got {}x{}",
            b.nrows(),
            b.ncols()
        ));
    }
    let m = b.ncols();
    if q.shape() != (ns, ns) {
        return mismatch(format!("{qn} must be {ns}x{ns}, got {}x{}", q.nrows(), q.ncols()));
    }
    if r.shape() != (m, m) {
        return mismatch(format!("{rn} must be {m}x{m}, got {}x{}", r.nrows(), r.ncols()));
    }
    if let Some(n) = n
        && n.shape() != (ns, m)
    {
        return mismatch(format!("{nn} must be {ns}x{m}, got {}x{}", n.nrows(), n.ncols()));
    }
    Ok(())
}

/// Cholesky factor of a symmetric positive definite matrix, or NotPositiveDefinite.
pub(crate) fn spd_cholesky(m: &Mat, what: &'static str) -> Result<Cholesky<f64, nalgebra::Dyn>, LinearError> {
    if !is_symmetric(m, 1e-12) {
        return Err(LinearError::NotPositiveDefinite { what });
    }
    let mut sym = m.clone();
    symmetrize(&mut sym);
    sym.cholesky().ok_or(LinearError::NotPositiveDefinite { what })
}

impl Prepared {
    fn new(a: &Mat, b: &Mat, q: &Mat, r: &Mat, n: Option<&Mat>) -> Result<Self, LinearError> {
        check_shapes(["A", "B", "Q", "R", "N"], a, b, q, r, n)?;
        if !all_finite(a) || !all_finite(b) || !all_finite(q) || !all_finite(r) || !n.is_none_or(all_finite) {
            return Err(LinearError::IllConditioned {
                reason: "non-finite entry in A, B, Q, R or N".into(),
            });
        }
        let chol_r = spd_cholesky(r, "R")?;
        let mut q_sym = q.clone();
        symmetrize(&mut q_sym);
        let mut g = b * chol_r.solve(&b.transpose());
        symmetrize(&mut g);
        let (a_red, q_red) = match n {
            Some(n) => {
                let rinv_nt = chol_r.solve(&n.transpose());
                let mut q_red = &q_sym - n * &rinv_nt;
                symmetrize(&mut q_red);
                (a - b * &rinv_nt, q_red)
            }
            None => (a.clone(), q_sym.clone()),
        };
        Ok(Prepared {
            chol_r,
            q: q_sym,
            a_red,
            q_red,
            g,
        })
    }
}

impl RiccatiSolution {
    /// The trivial answer for a system without states.
    fn stateless(inputs: usize) -> Self {
        RiccatiSolution {
            x: Mat::zeros(0, 0),
            k: Mat::zeros(inputs, 0),
            poles: Vec::new(),
        }
    }
}

pub(crate) fn solve_care(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    n: Option<&Mat>,
) -> Result<RiccatiSolution, LinearError> {
    let p = Prepared::new(a, b, q, r, n)?;
    if a.nrows() == 0 {
        return Ok(RiccatiSolution::stateless(b.ncols()));
    }
    let result = care_sign(&p.a_red, &p.g, &p.q_red)
        .and_then(|x0| care_refine(&p, x0))
        .and_then(|x| care_finish(&p, a, b, n, x));
    result.map_err(|e| classify_failure(e, a, b, false))
}

pub(crate) fn solve_dare(
    a: &Mat,
    b: &Mat,
    q: &Mat,
    r: &Mat,
    n: Option<&Mat>,
) -> Result<RiccatiSolution, LinearError> {
    let p = Prepared::new(a, b, q, r, n)?;
    if a.nrows() == 0 {
        return Ok(RiccatiSolution::stateless(b.ncols()));
    }
    let result = dare_sda(&p.a_red, &p.g, &p.q_red)
        .and_then(|x0| dare_refine(&p, b, r, x0))
        .and_then(|x| dare_finish(&p, a, b, r, n, x));
    let result = match result {
        // SDA converged to a non-stabilising solution although (A, B) is stabilisable:
        // (Q̃, Ã) is not detectable (e.g. Q = 0 with A unstable). Newton–Hewer from a
        // stabilising gain finds the stabilising solution if there is one.
        Err(LinearError::NoStabilizingSolution { .. }) if is_stabilizable(a, b, true) => {
            dare_hewer(&p, b, r)
                .and_then(|x| dare_finish(&p, a, b, r, n, x))
                .map_err(|e| match e {
                    LinearError::NotPositiveDefinite { .. } | LinearError::Residual { .. } => e,
                    // Typically the iterates' closed loop approaching the unit circle: an
                    // unobservable mode on it, for which no stabilising solution exists.
                    other => LinearError::NoStabilizingSolution {
                        reason: format!("doubling and the Newton–Hewer fallback both failed: {other}"),
                    },
                })
        }
        other => other,
    };
    result.map_err(|e| classify_failure(e, a, b, true))
}

/// Eigenvalues of `m` sorted by real part, then imaginary part.
pub(crate) fn sorted_eigenvalues(m: &Mat) -> Result<Vec<Complex>, LinearError> {
    let mut poles = RealSchur::new(m)?.eigenvalues();
    poles.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Ok(poles)
}

/// Newton iteration for the sign of the Hamiltonian, run on S = J H; returns the X of the
/// stable invariant subspace (not yet refined).
fn care_sign(a: &Mat, g: &Mat, q: &Mat) -> Result<Mat, LinearError> {
    let n = a.nrows();
    let n2 = 2 * n;
    // S = J H = [[−Q, −Aᵀ], [−A, G]].
    let mut s = Mat::zeros(n2, n2);
    s.view_mut((0, 0), (n, n)).copy_from(&(-q));
    s.view_mut((0, n), (n, n)).copy_from(&(-a.transpose()));
    s.view_mut((n, 0), (n, n)).copy_from(&(-a));
    s.view_mut((n, n), (n, n)).copy_from(g);
    let mut s_inv = Mat::zeros(n2, n2);
    let mut work = InverseWork::new(n2);
    let mut scaling = true;
    let mut change = f64::INFINITY;
    let mut converged = false;
    let mut quadratic = false;
    for _ in 0..MAX_SIGN_ITERATIONS {
        s_inv.as_mut_slice().copy_from_slice(s.as_slice());
        let Some(log_det) = invert_in_place(&mut s_inv, &mut work) else {
            return Err(LinearError::NoStabilizingSolution {
                reason: "the Hamiltonian matrix is singular (an eigenvalue at 0)".into(),
            });
        };
        let c = if scaling {
            (-log_det / n2 as f64).exp()
        } else {
            1.0
        };
        if !(c.is_finite() && c > 0.0) {
            return Err(LinearError::IllConditioned {
                reason: "sign iteration: scaling factor overflow".into(),
            });
        }
        // S ← (c S + J S⁻¹ J / c) / 2 with J M J = [[−M22, M21], [M12, −M11]]: column j of
        // J M J is column j + n of M (j < n) or j − n (j ≥ n), halves swapped, one negated.
        // Sums of squares of the change and of the new S, in four lanes so that the loop
        // vectorises.
        let mut sums = SquareSums::default();
        let half_c = 0.5 * c;
        let half_inv_c = 0.5 / c;
        {
            let m_inv = s_inv.as_slice();
            let s_data = s.as_mut_slice();
            for j in 0..n2 {
                let (src, top_sign) = if j < n { (j + n, -1.0) } else { (j - n, 1.0) };
                let m_col = &m_inv[src * n2..(src + 1) * n2];
                let s_col = &mut s_data[j * n2..(j + 1) * n2];
                let (s_top, s_bottom) = s_col.split_at_mut(n);
                let (m_top, m_bottom) = m_col.split_at(n);
                sums.combine(s_top, half_c, m_bottom, top_sign * half_inv_c);
                sums.combine(s_bottom, half_c, m_top, -top_sign * half_inv_c);
            }
        }
        let (diff2, norm2) = sums.totals();
        symmetrize(&mut s);
        change = (diff2 / norm2).sqrt();
        if !change.is_finite() {
            return Err(LinearError::IllConditioned {
                reason: "sign iteration produced non-finite values".into(),
            });
        }
        if change < 1e-2 {
            scaling = false;
        }
        // In the quadratic regime the iterate's error is ≈ change²: after change ≤ 10⁻⁶ one
        // more step leaves it at the rounding floor (see the module documentation).
        if change <= SIGN_TOL || quadratic {
            converged = true;
            break;
        }
        quadratic = change <= SIGN_QUADRATIC;
    }
    if !converged {
        return Err(LinearError::NoConvergence {
            iterations: MAX_SIGN_ITERATIONS,
            change,
        });
    }
    // W = sign(H) = −J S: W11 = −S21, W12 = −S22, W21 = S11, W22 = S12.
    // [W12; W22 + I] X = −[W11 + I; W21]  ⇔  [−S22; S12 + I] X = [S21 − I; −S11].
    let mut lhs = Mat::zeros(n2, n);
    let mut rhs = Mat::zeros(n2, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&(-s.view((n, n), (n, n))));
    lhs.view_mut((n, 0), (n, n)).copy_from(&s.view((0, n), (n, n)));
    rhs.view_mut((0, 0), (n, n)).copy_from(&s.view((n, 0), (n, n)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-s.view((0, 0), (n, n))));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] -= 1.0;
    }
    let qr = lhs.qr();
    qr.q_tr_mul(&mut rhs);
    let r = qr.r();
    let rmax = r.diagonal().amax();
    let rmin = r.diagonal().iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
    if rmin.is_nan() || rmin <= n2 as f64 * f64::EPSILON * rmax {
        return Err(LinearError::NoStabilizingSolution {
            reason: "the stable invariant subspace of the Hamiltonian is not the graph of a matrix".into(),
        });
    }
    let mut x =
        r.solve_upper_triangular(&rhs.rows(0, n))
            .ok_or_else(|| LinearError::NoStabilizingSolution {
                reason: "singular least-squares system for X".into(),
            })?;
    if !all_finite(&x) {
        return Err(LinearError::NoStabilizingSolution {
            reason: "non-finite X from the sign function".into(),
        });
    }
    symmetrize(&mut x);
    Ok(x)
}

/// s ← α s + β m elementwise, accumulating ‖Δs‖² and ‖s‖² in four independent lanes (a
/// single running sum would serialise the loop on the addition latency).
#[derive(Default)]
struct SquareSums {
    diff2: [f64; 4],
    norm2: [f64; 4],
}

impl SquareSums {
    fn combine(&mut self, s: &mut [f64], alpha: f64, m: &[f64], beta: f64) {
        let mut s_chunks = s.chunks_exact_mut(4);
        let mut m_chunks = m.chunks_exact(4);
        for (sc, mc) in (&mut s_chunks).zip(&mut m_chunks) {
            for l in 0..4 {
                let new = alpha * sc[l] + beta * mc[l];
                let d = new - sc[l];
                self.diff2[l] += d * d;
                self.norm2[l] += new * new;
                sc[l] = new;
            }
        }
        for (old, &mv) in s_chunks.into_remainder().iter_mut().zip(m_chunks.remainder()) {
            let new = alpha * *old + beta * mv;
            self.diff2[0] += (new - *old) * (new - *old);
            self.norm2[0] += new * new;
            *old = new;
        }
    }

    /// (‖Δs‖², ‖s‖²).
    fn totals(&self) -> (f64, f64) {
        (self.diff2.iter().sum(), self.norm2.iter().sum())
    }
}

/// Reduced CARE residual Ãᵀ X + X Ã − X G X + Q̃ and its normwise scale.
fn care_residual_reduced(p: &Prepared, x: &Mat) -> (Mat, f64) {
    let atx = p.a_red.transpose() * x;
    let xgx = x * &p.g * x;
    let mut res = &atx + atx.transpose() - &xgx + &p.q_red;
    symmetrize(&mut res);
    let scale = p.q_red.norm() + 2.0 * atx.norm() + xgx.norm();
    (res, scale)
}

/// Newton–Kleinman refinement in correction form: a first step if the reduced residual
/// exceeds 10·n·ε, a second one if it still exceeds [`REFINED`]; a step is kept only if it
/// lowers the residual.
fn care_refine(p: &Prepared, mut x: Mat) -> Result<Mat, LinearError> {
    let accurate = 10.0 * x.nrows() as f64 * f64::EPSILON;
    let (mut res, scale) = care_residual_reduced(p, &x);
    let mut rel = res.norm() / scale.max(f64::MIN_POSITIVE);
    for step in 0..2 {
        if rel <= if step == 0 { accurate } else { REFINED } {
            break;
        }
        let ac = &p.a_red - &p.g * &x;
        let schur = RealSchur::new(&ac.transpose())?;
        if !schur.eigenvalues().iter().all(|l| l.re < 0.0) {
            return Err(LinearError::NoStabilizingSolution {
                reason: "the sign-function solution does not stabilise the closed loop".into(),
            });
        }
        let mut dx = schur.solve_lyap(&res)?;
        symmetrize(&mut dx);
        let x_new = &x + dx;
        let (res_new, scale_new) = care_residual_reduced(p, &x_new);
        let rel_new = res_new.norm() / scale_new.max(f64::MIN_POSITIVE);
        if rel_new < rel {
            x = x_new;
            res = res_new;
            rel = rel_new;
        } else {
            break;
        }
    }
    Ok(x)
}

fn care_finish(
    p: &Prepared,
    a: &Mat,
    b: &Mat,
    n: Option<&Mat>,
    x: Mat,
) -> Result<RiccatiSolution, LinearError> {
    // K = R⁻¹ (BᵀX + Nᵀ); Res = AᵀX + XA − (XB + N) K + Q.
    let mut xb_n = &x * b;
    if let Some(n) = n {
        xb_n += n;
    }
    let k = p.chol_r.solve(&xb_n.transpose());
    let poles = sorted_eigenvalues(&(a - b * &k))?;
    if !poles.iter().all(|l| l.re < 0.0) {
        return Err(LinearError::NoStabilizingSolution {
            reason: "A − BK is not strictly stable for the computed X".into(),
        });
    }
    let atx = a.transpose() * &x;
    let quad = &xb_n * &k;
    let res = &atx + atx.transpose() - &quad + &p.q;
    let scale = p.q.norm() + 2.0 * atx.norm() + quad.norm();
    check_residual(res.norm() / scale.max(f64::MIN_POSITIVE))?;
    Ok(RiccatiSolution { x, k, poles })
}

/// Structure-preserving doubling; returns H_∞ = X (not yet refined).
fn dare_sda(a: &Mat, g: &Mat, h: &Mat) -> Result<Mat, LinearError> {
    let n = a.nrows();
    let id = Mat::identity(n, n);
    let mut ak = a.clone();
    let mut gk = g.clone();
    let mut hk = h.clone();
    let mut rhs = Mat::zeros(n, 2 * n);
    let mut change = f64::INFINITY;
    for _ in 0..MAX_DOUBLING_ITERATIONS {
        let w = &id + &gk * &hk;
        let lu = w.lu();
        rhs.columns_mut(0, n).copy_from(&ak);
        rhs.columns_mut(n, n).copy_from(&gk);
        if !lu.solve_mut(&mut rhs) {
            return Err(LinearError::IllConditioned {
                reason: "doubling: I + G H is singular".into(),
            });
        }
        let w_inv_a = rhs.columns(0, n);
        let w_inv_g = rhs.columns(n, n);
        let a_next = &ak * w_inv_a;
        let mut g_next = &gk + &ak * w_inv_g * ak.transpose();
        let mut h_next = &hk + ak.transpose() * (&hk * w_inv_a);
        symmetrize(&mut g_next);
        symmetrize(&mut h_next);
        let previous = change;
        change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        if !change.is_finite() || !all_finite(&g_next) || !all_finite(&a_next) {
            return Err(LinearError::NoStabilizingSolution {
                reason: "the doubling iteration diverged (an unstable mode cannot be stabilised)".into(),
            });
        }
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if change <= SDA_TOL || (change < 1e-8 && change > 0.5 * previous) {
            return Ok(hk);
        }
    }
    Err(LinearError::NoConvergence {
        iterations: MAX_DOUBLING_ITERATIONS,
        change,
    })
}

/// Reduced DARE residual ÃᵀXÃ − X − ÃᵀXB (R + BᵀXB)⁻¹ BᵀXÃ + Q̃, its normwise scale, the
/// reduced gain K̃ = (R + BᵀXB)⁻¹ BᵀXÃ and the Cholesky factor of R + BᵀXB.
fn dare_residual_reduced(
    p: &Prepared,
    b: &Mat,
    r: &Mat,
    x: &Mat,
) -> Result<(Mat, f64, Mat, Cholesky<f64, nalgebra::Dyn>), LinearError> {
    let xb = x * b;
    let mut rk = r + b.transpose() * &xb;
    symmetrize(&mut rk);
    let chol = rk
        .cholesky()
        .ok_or(LinearError::NotPositiveDefinite { what: "R + BᵀXB" })?;
    let bt_x_a = xb.transpose() * &p.a_red;
    let k = chol.solve(&bt_x_a);
    let atxa = p.a_red.transpose() * x * &p.a_red;
    let quad = bt_x_a.transpose() * &k;
    let mut res = &atxa - x - &quad + &p.q_red;
    symmetrize(&mut res);
    let scale = p.q_red.norm() + x.norm() + atxa.norm() + quad.norm();
    Ok((res, scale, k, chol))
}

/// Newton (Hewer) refinement, only when SDA has not already reached rounding level.
fn dare_refine(p: &Prepared, b: &Mat, r: &Mat, mut x: Mat) -> Result<Mat, LinearError> {
    let (mut res, scale, mut k, _) = dare_residual_reduced(p, b, r, &x)?;
    let mut rel = res.norm() / scale.max(f64::MIN_POSITIVE);
    for _ in 0..2 {
        if rel <= REFINED {
            break;
        }
        let ac = &p.a_red - b * &k;
        let schur = RealSchur::new(&ac.transpose())?;
        if !schur.eigenvalues().iter().all(|l| l.norm() < 1.0) {
            return Err(LinearError::NoStabilizingSolution {
                reason: "the doubling solution does not stabilise the closed loop".into(),
            });
        }
        let mut dx = schur.solve_stein(&res)?;
        symmetrize(&mut dx);
        let x_new = &x + dx;
        let (res_new, scale_new, k_new, _) = dare_residual_reduced(p, b, r, &x_new)?;
        let rel_new = res_new.norm() / scale_new.max(f64::MIN_POSITIVE);
        if rel_new < rel {
            x = x_new;
            res = res_new;
            rel = rel_new;
            k = k_new;
        } else {
            break;
        }
    }
    Ok(x)
}

/// Newton–Hewer iteration for the reduced DARE from the stabilising gain of an auxiliary
/// problem with Q = I (for which SDA converges whenever (A, B) is stabilisable):
/// X_j solves (Ã − BK_j)ᵀ X (Ã − BK_j) − X + Q̃ + K_jᵀ R K_j = 0 and
/// K_{j+1} = (R + BᵀX_jB)⁻¹ BᵀX_jÃ. Only used when SDA's answer is not stabilising.
fn dare_hewer(p: &Prepared, b: &Mat, r: &Mat) -> Result<Mat, LinearError> {
    let n = p.a_red.nrows();
    let x_aux = dare_sda(&p.a_red, &p.g, &Mat::identity(n, n))?;
    let (_, _, mut k, _) = dare_residual_reduced(p, b, r, &x_aux)?;
    let mut x = Mat::zeros(n, n);
    let mut change = f64::INFINITY;
    for _ in 0..MAX_HEWER_ITERATIONS {
        let ac = &p.a_red - b * &k;
        let schur = RealSchur::new(&ac.transpose())?;
        if !schur.eigenvalues().iter().all(|l| l.norm() < 1.0) {
            return Err(LinearError::NoStabilizingSolution {
                reason: "Newton–Hewer iteration lost closed-loop stability".into(),
            });
        }
        let mut x_next = schur.solve_stein(&(&p.q_red + k.transpose() * r * &k))?;
        symmetrize(&mut x_next);
        change = (&x_next - &x).norm() / x_next.norm().max(f64::MIN_POSITIVE);
        x = x_next;
        k = dare_residual_reduced(p, b, r, &x)?.2;
        if change <= SDA_TOL {
            return Ok(x);
        }
    }
    Err(LinearError::NoConvergence {
        iterations: MAX_HEWER_ITERATIONS,
        change,
    })
}

fn dare_finish(
    p: &Prepared,
    a: &Mat,
    b: &Mat,
    r: &Mat,
    n: Option<&Mat>,
    x: Mat,
) -> Result<RiccatiSolution, LinearError> {
    // K = (R + BᵀXB)⁻¹ (BᵀXA + Nᵀ); Res = AᵀXA − X − (AᵀXB + N) K + Q.
    let xb = &x * b;
    let mut rk = r + b.transpose() * &xb;
    symmetrize(&mut rk);
    let chol = rk
        .cholesky()
        .ok_or(LinearError::NotPositiveDefinite { what: "R + BᵀXB" })?;
    let mut at_xb_n = a.transpose() * &xb;
    if let Some(n) = n {
        at_xb_n += n;
    }
    let k = chol.solve(&at_xb_n.transpose());
    let poles = sorted_eigenvalues(&(a - b * &k))?;
    if !poles.iter().all(|l| l.norm() < 1.0) {
        return Err(LinearError::NoStabilizingSolution {
            reason: "A − BK is not Schur stable for the computed X".into(),
        });
    }
    let atxa = a.transpose() * &x * a;
    let quad = &at_xb_n * &k;
    let res = &atxa - &x - &quad + &p.q;
    let scale = p.q.norm() + x.norm() + atxa.norm() + quad.norm();
    check_residual(res.norm() / scale.max(f64::MIN_POSITIVE))?;
    Ok(RiccatiSolution { x, k, poles })
}

fn check_residual(rel: f64) -> Result<(), LinearError> {
    if rel.is_nan() || rel > RICCATI_RESIDUAL_TOL {
        return Err(LinearError::Residual {
            residual: rel,
            tolerance: RICCATI_RESIDUAL_TOL,
        });
    }
    Ok(())
}

/// Replaces a solver failure by [`LinearError::NotStabilizable`] when (A, B) fails the PBH
/// test, so that the caller learns the cause rather than the symptom. Input errors pass
/// through.
fn classify_failure(err: LinearError, a: &Mat, b: &Mat, discrete: bool) -> LinearError {
    match err {
        LinearError::NoConvergence { .. }
        | LinearError::NoStabilizingSolution { .. }
        | LinearError::IllConditioned { .. }
        | LinearError::Residual { .. }
        | LinearError::NotPositiveDefinite { what: "R + BᵀXB" } => {
            if is_stabilizable(a, b, discrete) {
                err
            } else {
                LinearError::NotStabilizable
            }
        }
        other => other,
    }
}

/// PBH test: (A, B) is stabilisable iff rank [A − λI, B] = n for every eigenvalue λ with
/// Re λ ≥ 0 (continuous) or |λ| ≥ 1 (discrete). Modes within √ε of the boundary count as
/// unstable, and a smallest singular value ≤ 10⁻⁹ ‖[A, B]‖ as rank loss. Only used to explain
/// a failure, so it errs on the side of "stabilisable" when in doubt.
pub(crate) fn is_stabilizable(a: &Mat, b: &Mat, discrete: bool) -> bool {
    let n = a.nrows();
    let m = b.ncols();
    let Ok(schur) = RealSchur::new(a) else { return true };
    let margin = f64::EPSILON.sqrt();
    let scale = (a.norm_squared() + b.norm_squared())
        .sqrt()
        .max(f64::MIN_POSITIVE);
    for l in schur.eigenvalues() {
        let unstable = if discrete {
            l.norm() >= 1.0 - margin
        } else {
            l.re >= -margin * l.norm().max(1.0)
        };
        if !unstable || l.im < 0.0 {
            continue;
        }
        let pbh = nalgebra::DMatrix::<Complex>::from_fn(n, n + m, |i, j| {
            if j < n {
                Complex::new(a[(i, j)], 0.0) - if i == j { l } else { Complex::new(0.0, 0.0) }
            } else {
                Complex::new(b[(i, j - n)], 0.0)
            }
        });
        // A decomposition that does not converge decides nothing: in doubt, stabilisable.
        let Ok(svd) = crate::analysis::svd(pbh, false, false) else {
            continue;
        };
        let sigma_min = svd
            .singular_values
            .iter()
            .fold(f64::INFINITY, |acc, &s| acc.min(s));
        if sigma_min <= 1e-9 * scale {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests;
