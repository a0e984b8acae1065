//! Lyapunov (`lyap`) and Stein (`dlyap`) equations by the Bartels–Stewart method.
//!
//! - [`lyap`] solves A X + X Aᵀ + Q = 0 (python-control / MATLAB convention). The thesis'
//!   eq B.13, AᵀP + PA = −Q, the Lyapunov equation behind the MRAC adaptation law, is
//!   `lyap(&a.transpose(), &q)`.
//! - [`dlyap`] solves the discrete (Stein) equation A X Aᵀ − X + Q = 0.
//!
//! # Algorithm
//!
//! R. H. Bartels and G. W. Stewart, "Algorithm 432: Solution of the matrix equation
//! AX + XB = C", Comm. ACM 15(9), 1972; for the Stein equation the same reduction as
//! A. Y. Barraud, "A numerical algorithm to solve AᵀXA − X = Q", IEEE Trans. Automat. Control
//! 22(5), 1977 (also SLICOT SB03MD):
//!
//! 1. real Schur form A = U T Uᵀ (nalgebra's Francis double-shift QR), T quasi-upper-triangular
//!    with 1×1 blocks (real eigenvalues) and 2×2 blocks (complex pairs);
//! 2. F = Uᵀ Q U, so that T Y + Y Tᵀ + F = 0 (or T Y Tᵀ − Y + F = 0) for Y = Uᵀ X U;
//! 3. back-substitution over the block rows of Y from the bottom up, and within a block row
//!    over the block columns from the right: every block Y_kl is a linear system of order
//!    ≤ 4 (a Kronecker sum T_kk ⊕ T_ll, or T_ll ⊗ T_kk − I for Stein), solved by Gaussian
//!    elimination with complete pivoting;
//! 4. X = U Y Uᵀ, symmetrised when Q is symmetric.
//!
//! The cost is O(n³): one Schur decomposition and a handful of matrix products.
//!
//! A block system whose largest pivot falls below 100 ε ‖T‖ means λi + λj ≈ 0 (λi λj ≈ 1
//! for Stein): the equation has no unique solution and [`LinearError::IllConditioned`] is
//! returned.
//!
//! # Residual check
//!
//! Every answer is checked: the normwise relative residual
//!
//! - ρ = ‖A X + X Aᵀ + Q‖_F / (‖Q‖_F + 2 ‖A‖_F ‖X‖_F) for `lyap`,
//! - ρ = ‖A X Aᵀ − X + Q‖_F / (‖Q‖_F + ‖X‖_F + ‖A‖_F² ‖X‖_F) for `dlyap`
//!
//! must not exceed [`LYAPUNOV_RESIDUAL_TOL`]. The denominator is the size of the terms the
//! residual is the rounding error of (cf. Higham, *Accuracy and Stability of Numerical
//! Algorithms*, 2nd ed., §16.2), so ρ ≈ n ε for a correctly computed X. Normalising by ‖Q‖
//! alone would reject correct solutions of flexible-arm models in physical coordinates:
//! with modes [[0, 1], [−ω², −2ζω]] up to 50 Hz and ζ = 0.5 %, ‖A‖ ‖X‖ / ‖Q‖ ≈ 10⁹, and
//! even an exact-arithmetic-rounded X leaves ‖A X + X Aᵀ + Q‖ / ‖Q‖ ≈ 10⁻⁷.

use crate::{Complex, LinearError, Mat};

/// Largest accepted normwise relative residual of [`lyap`] and [`dlyap`] (see the module
/// documentation for its definition).
pub const LYAPUNOV_RESIDUAL_TOL: f64 = 1e-10;

/// Solves the continuous Lyapunov equation A X + X Aᵀ + Q = 0 (Bartels–Stewart).
///
/// Q need not be symmetric; when it is (to rounding), X is returned exactly symmetric.
/// A unique solution exists iff λi(A) + λj(A) ≠ 0 for all i, j — in particular whenever A
/// is stable, in which case X = ∫₀^∞ e^{At} Q e^{Aᵀt} dt.
///
/// For the thesis' eq B.13 (AᵀP + PA = −Q, the MRAC Lyapunov equation) call
/// `lyap(&a.transpose(), &q)`.
///
/// # Errors
/// - [`LinearError::DimensionMismatch`] if A is not square or Q is not the size of A;
/// - [`LinearError::IllConditioned`] if λi + λj ≈ 0 for some pair of eigenvalues, or the
///   input is not finite;
/// - [`LinearError::Residual`] if the normwise relative residual ‖A X + X Aᵀ + Q‖_F /
///   (‖Q‖_F + 2 ‖A‖_F ‖X‖_F) exceeds [`LYAPUNOV_RESIDUAL_TOL`].
pub fn lyap(a: &Mat, q: &Mat) -> Result<Mat, LinearError> {
    check_inputs(a, q, "lyap")?;
    if a.nrows() == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let x = RealSchur::new(a)?.solve_lyap(q)?;
    let residual = a * &x + &x * a.transpose() + q;
    check_residual(&residual, q.norm() + 2.0 * a.norm() * x.norm())?;
    Ok(x)
}

/// Solves the discrete Lyapunov (Stein) equation A X Aᵀ − X + Q = 0 (Bartels–Stewart /
/// Barraud on the real Schur form).
///
/// A unique solution exists iff λi(A) λj(A) ≠ 1 for all i, j — in particular whenever A is
/// Schur stable, in which case X = Σ_k A^k Q (Aᵀ)^k.
///
/// # Errors
/// As [`lyap`], with λi λj ≈ 1 as the ill-conditioned case.
pub fn dlyap(a: &Mat, q: &Mat) -> Result<Mat, LinearError> {
    check_inputs(a, q, "dlyap")?;
    if a.nrows() == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let x = RealSchur::new(a)?.solve_stein(q)?;
    let residual = a * &x * a.transpose() - &x + q;
    let a_norm = a.norm();
    check_residual(&residual, q.norm() + (1.0 + a_norm * a_norm) * x.norm())?;
    Ok(x)
}

fn check_inputs(a: &Mat, q: &Mat, name: &str) -> Result<(), LinearError> {
    if !a.is_square() {
        return Err(LinearError::DimensionMismatch {
            what: format!("{name}: A must be square, got {}x{}", a.nrows(), a.ncols()),
        });
    }
    if q.shape() != a.shape() {
        return Err(LinearError::DimensionMismatch {
            what: format!(
                "{name}: Q must be {}x{} like A, got {}x{}",
                a.nrows(),
                a.ncols(),
                q.nrows(),
                q.ncols()
            ),
        });
    }
    if !all_finite(a) || !all_finite(q) {
        return Err(LinearError::IllConditioned {
            reason: format!("{name}: A or Q has a non-finite entry"),
        });
    }
    Ok(())
}

fn check_residual(residual: &Mat, scale: f64) -> Result<(), LinearError> {
    let rel = residual.norm() / scale.max(f64::MIN_POSITIVE);
    if rel.is_nan() || rel > LYAPUNOV_RESIDUAL_TOL {
        return Err(LinearError::Residual {
            residual: rel,
            tolerance: LYAPUNOV_RESIDUAL_TOL,
        });
    }
    Ok(())
}

pub(crate) fn all_finite(m: &Mat) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// True if `m` is symmetric to a few rounding errors of its largest entry.
pub(crate) fn is_symmetric(m: &Mat, rel_tol: f64) -> bool {
    if !m.is_square() {
        return false;
    }
    let scale = m.amax();
    let n = m.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            if (m[(i, j)] - m[(j, i)]).abs() > rel_tol * scale {
                return false;
            }
        }
    }
    true
}

/// Replaces `m` by (m + mᵀ)/2.
pub(crate) fn symmetrize(m: &mut Mat) {
    let n = m.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Real Schur decomposition A = U T Uᵀ with the block structure of T.
pub(crate) struct RealSchur {
    u: Mat,
    t: Mat,
    /// Diagonal blocks of T as (first row, size), size 1 or 2, top to bottom.
    blocks: Vec<(usize, usize)>,
}

impl RealSchur {
    /// Schur form by nalgebra's implicit double-shift QR. nalgebra sets deflated
    /// subdiagonal entries to exactly zero and splits 2×2 blocks with real eigenvalues, so a
    /// non-zero T[i+1, i] marks a 2×2 block holding a complex pair.
    pub(crate) fn new(a: &Mat) -> Result<Self, LinearError> {
        let n = a.nrows();
        let max_iter = 30 * n + 100;
        let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, max_iter).ok_or_else(|| {
            LinearError::IllConditioned {
                reason: format!("real Schur form: QR iteration did not converge in {max_iter} iterations"),
            }
        })?;
        let (u, t) = schur.unpack();
        let mut blocks = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            if i + 1 < n && t[(i + 1, i)] != 0.0 {
                blocks.push((i, 2));
                i += 2;
            } else {
                blocks.push((i, 1));
                i += 1;
            }
        }
        Ok(RealSchur { u, t, blocks })
    }

    /// Eigenvalues of A, in the order of the diagonal blocks of T.
    pub(crate) fn eigenvalues(&self) -> Vec<Complex> {
        let t = &self.t;
        let mut out = Vec::with_capacity(t.nrows());
        for &(k, size) in &self.blocks {
            if size == 1 {
                out.push(Complex::new(t[(k, k)], 0.0));
            } else {
                let (a, b, c, d) = (t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
                let half_trace = 0.5 * (a + d);
                let half_diff = 0.5 * (a - d);
                let discr = b * c + half_diff * half_diff;
                if discr < 0.0 {
                    let im = (-discr).sqrt();
                    out.push(Complex::new(half_trace, im));
                    out.push(Complex::new(half_trace, -im));
                } else {
                    let s = discr.sqrt();
                    out.push(Complex::new(half_trace + s, 0.0));
                    out.push(Complex::new(half_trace - s, 0.0));
                }
            }
        }
        out
    }

    /// Solves A X + X Aᵀ + Q = 0 without a residual check.
    pub(crate) fn solve_lyap(&self, q: &Mat) -> Result<Mat, LinearError> {
        let f = self.u.transpose() * q * &self.u;
        let y = self.solve_transformed(&f, false)?;
        Ok(self.back_transform(&y, q))
    }

    /// Solves A X Aᵀ − X + Q = 0 without a residual check.
    pub(crate) fn solve_stein(&self, q: &Mat) -> Result<Mat, LinearError> {
        let f = self.u.transpose() * q * &self.u;
        let y = self.solve_transformed(&f, true)?;
        Ok(self.back_transform(&y, q))
    }

    fn back_transform(&self, y: &Mat, q: &Mat) -> Mat {
        let mut x = &self.u * y * self.u.transpose();
        if is_symmetric(q, 64.0 * f64::EPSILON) {
            symmetrize(&mut x);
        }
        x
    }

    /// Block back-substitution for T Y + Y Tᵀ + F = 0 (`stein == false`) or
    /// T Y Tᵀ − Y + F = 0 (`stein == true`).
    ///
    /// Continuous, block (k, l): T_kk Y_kl + Y_kl T_llᵀ = −F_kl − Σ_{m>k} T_km Y_ml
    /// − Σ_{p>l} Y_kp T_lpᵀ.
    ///
    /// Stein, with Z = Y Tᵀ (rows known once the block row of Y is): T_kk Y_kl T_llᵀ − Y_kl
    /// = −F_kl − Σ_{m>k} T_km Z_ml − T_kk Σ_{p>l} Y_kp T_lpᵀ.
    ///
    /// The first sum is one small gemm per block row. The second is accumulated while the
    /// row is solved right to left: once Y_kl is known, its columns times the columns of T
    /// above block l (contiguous in column-major storage) are added to a running row
    /// Σ_{p>l(j)} Y_kp T_jp for every j left of block l, so each block only reads its entries.
    fn solve_transformed(&self, f: &Mat, stein: bool) -> Result<Mat, LinearError> {
        let t = &self.t;
        let n = t.nrows();
        let ts = t.as_slice();
        let tmax = t.amax();
        let tiny = if stein {
            100.0 * f64::EPSILON * (tmax * tmax).max(1.0)
        } else {
            100.0 * f64::EPSILON * tmax
        };
        let mut y = Mat::zeros(n, n);
        // Rows of Z = Y Tᵀ for finished block rows (Stein only).
        let mut z = if stein { Mat::zeros(n, n) } else { Mat::zeros(0, 0) };
        let t_tr = if stein { t.transpose() } else { Mat::zeros(0, 0) };
        let mut c = Mat::zeros(2, n);
        // acc[i][j] = Σ_{p right of j's block, solved} Y[k0 + i, p] T[j, p].
        let mut acc = [vec![0.0; n], vec![0.0; n]];

        for &(k0, bk) in self.blocks.iter().rev() {
            let k1 = k0 + bk;
            // C = F[k, :] + T[k, k1..] · (Y or Z)[k1.., :]
            let mut cv = c.rows_mut(0, bk);
            cv.copy_from(&f.rows(k0, bk));
            if k1 < n {
                let known = if stein {
                    z.rows(k1, n - k1)
                } else {
                    y.rows(k1, n - k1)
                };
                cv.gemm(1.0, &t.view((k0, k1), (bk, n - k1)), &known, 1.0);
            }
            for row in &mut acc {
                row.fill(0.0);
            }
            let tkk = [
                [t[(k0, k0)], t[(k0, k1 - 1)]],
                [t[(k1 - 1, k0)], t[(k1 - 1, k1 - 1)]],
            ];

            for &(l0, bl) in self.blocks.iter().rev() {
                let l1 = l0 + bl;
                // D = Σ_{p ≥ l1} Y[k, p] T[l, p]  (bk × bl)
                let mut d = [[0.0f64; 2]; 2];
                for i in 0..bk {
                    for j in 0..bl {
                        d[i][j] = acc[i][l0 + j];
                    }
                }
                let tll = [
                    [t[(l0, l0)], t[(l0, l1 - 1)]],
                    [t[(l1 - 1, l0)], t[(l1 - 1, l1 - 1)]],
                ];
                let dim = bk * bl;
                let mut m = [[0.0f64; 4]; 4];
                let mut rhs = [0.0f64; 4];
                for j in 0..bl {
                    for i in 0..bk {
                        let row = i + bk * j;
                        rhs[row] = if stein {
                            let mut td = 0.0;
                            for ii in 0..bk {
                                td += tkk[i][ii] * d[ii][j];
                            }
                            -(c[(i, l0 + j)] + td)
                        } else {
                            -(c[(i, l0 + j)] + d[i][j])
                        };
                        for jj in 0..bl {
                            for ii in 0..bk {
                                let col = ii + bk * jj;
                                m[row][col] = if stein {
                                    tll[j][jj] * tkk[i][ii] - if row == col { 1.0 } else { 0.0 }
                                } else {
                                    (if j == jj { tkk[i][ii] } else { 0.0 })
                                        + if i == ii { tll[j][jj] } else { 0.0 }
                                };
                            }
                        }
                    }
                }
                if !solve_small(dim, &mut m, &mut rhs, tiny) {
                    return Err(singular_blocks(stein, k0, l0));
                }
                for j in 0..bl {
                    let column = &ts[(l0 + j) * n..(l0 + j) * n + l0];
                    for i in 0..bk {
                        let v = rhs[i + bk * j];
                        y[(k0 + i, l0 + j)] = v;
                        for (a, &tv) in acc[i][..l0].iter_mut().zip(column) {
                            *a += v * tv;
                        }
                    }
                }
            }
            if stein {
                z.rows_mut(k0, bk).gemm(1.0, &y.rows(k0, bk), &t_tr, 0.0);
            }
        }
        Ok(y)
    }
}

fn singular_blocks(stein: bool, k0: usize, l0: usize) -> LinearError {
    let (name, condition, equation) = if stein {
        ("dlyap", "λi·λj ≈ 1", "Stein")
    } else {
        ("lyap", "λi + λj ≈ 0", "Lyapunov")
    };
    LinearError::IllConditioned {
        reason: format!(
            "{name}: eigenvalues of A with {condition} (Schur blocks at rows {k0} and {l0}); \
             the {equation} equation has no unique solution"
        ),
    }
}

/// Solves the `dim`×`dim` (≤ 4) system m·x = rhs in place (x returned in `rhs`) by Gaussian
/// elimination with complete pivoting. Returns false if a pivot is ≤ `tiny` in magnitude.
fn solve_small(dim: usize, m: &mut [[f64; 4]; 4], rhs: &mut [f64; 4], tiny: f64) -> bool {
    let mut col_perm = [0usize, 1, 2, 3];
    for k in 0..dim {
        // Complete pivoting: largest entry of the trailing submatrix.
        let (mut pi, mut pj, mut best) = (k, k, -1.0f64);
        for i in k..dim {
            for j in k..dim {
                let v = m[i][j].abs();
                if v > best {
                    best = v;
                    pi = i;
                    pj = j;
                }
            }
        }
        if best.is_nan() || best <= tiny {
            return false;
        }
        m.swap(k, pi);
        rhs.swap(k, pi);
        if pj != k {
            for row in m.iter_mut() {
                row.swap(k, pj);
            }
            col_perm.swap(k, pj);
        }
        let pivot = m[k][k];
        for i in (k + 1)..dim {
            let factor = m[i][k] / pivot;
            if factor != 0.0 {
                for j in k..dim {
                    m[i][j] -= factor * m[k][j];
                }
                rhs[i] -= factor * rhs[k];
            }
        }
    }
    let mut sol = [0.0f64; 4];
    for k in (0..dim).rev() {
        let mut s = rhs[k];
        for j in (k + 1)..dim {
            s -= m[k][j] * sol[j];
        }
        sol[k] = s / m[k][k];
    }
    for k in 0..dim {
        rhs[col_perm[k]] = sol[k];
    }
    true
}

#[cfg(test)]
pub(crate) mod test_systems {
    //! Seeded random systems shaped like a flexible arm, shared by the solver tests.

    use crate::Mat;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    pub(crate) use crate::sample_systems::{flexible_arm, flexible_arm_with};

    /// Zero-order-hold discretisation: Ad = e^{AT}, Bd = ∫₀ᵀ e^{As} ds B, both read off
    /// exp([[A, B], [0, 0]] T).
    pub(crate) fn zoh(a: &Mat, b: &Mat, dt: f64) -> (Mat, Mat) {
        let n = a.nrows();
        let m = b.ncols();
        let mut big = Mat::zeros(n + m, n + m);
        big.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
        big.view_mut((0, n), (n, m)).copy_from(&(b * dt));
        let e = big.exp();
        (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, m)).into_owned(),
        )
    }

    /// A random symmetric positive definite matrix M Mᵀ + I.
    pub(crate) fn random_spd(n: usize, seed: u64) -> Mat {
        let mut rng = StdRng::seed_from_u64(seed);
        let m = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &m * m.transpose() + Mat::identity(n, n)
    }

    /// A random matrix with U(−1, 1) entries.
    pub(crate) fn random(rows: usize, cols: usize, seed: u64) -> Mat {
        let mut rng = StdRng::seed_from_u64(seed);
        Mat::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
    }

    /// Eigenvalues by nalgebra's Schur routine (not ours), with an iteration cap:
    /// nalgebra's own `complex_eigenvalues()` has none and can loop forever.
    pub(crate) fn reference_eigenvalues(m: &Mat) -> Vec<crate::Complex> {
        let cap = 30 * m.nrows() + 100;
        nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, cap)
            .expect("reference eigenvalues converge")
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect()
    }

    /// Largest real part of the eigenvalues (nalgebra's eigenvalue routine, not ours).
    pub(crate) fn max_real_part(m: &Mat) -> f64 {
        reference_eigenvalues(m)
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Spectral radius (nalgebra's eigenvalue routine, not ours).
    pub(crate) fn spectral_radius(m: &Mat) -> f64 {
        reference_eigenvalues(m)
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::test_systems::*;
    use super::*;
    use approx::assert_relative_eq;

    /// Kronecker reference: solves (I ⊗ A + A ⊗ I) vec X = −vec Q (continuous) or
    /// (I − A ⊗ A) vec X = vec Q (Stein) by a dense LU — an independent O(n⁶) method.
    fn kronecker_reference(a: &Mat, q: &Mat, stein: bool) -> Mat {
        let n = a.nrows();
        let id = Mat::identity(n, n);
        let big = if stein {
            Mat::identity(n * n, n * n) - a.kronecker(a)
        } else {
            id.kronecker(a) + a.kronecker(&id)
        };
        let rhs = if stein {
            nalgebra::DVector::from_column_slice(q.as_slice())
        } else {
            -nalgebra::DVector::from_column_slice(q.as_slice())
        };
        let v = big.lu().solve(&rhs).expect("reference system solvable");
        Mat::from_column_slice(n, n, v.as_slice())
    }

    fn rel_err(x: &Mat, x0: &Mat) -> f64 {
        (x - x0).norm() / x0.norm()
    }

    #[test]
    fn scalar_lyap_and_dlyap() {
        // 2 a x + q = 0 → x = −q / 2a.
        let x = lyap(&Mat::from_element(1, 1, -2.0), &Mat::from_element(1, 1, 3.0)).unwrap();
        assert_relative_eq!(x[(0, 0)], 0.75, max_relative = 1e-15);
        // a² x − x + q = 0 → x = q / (1 − a²).
        let x = dlyap(&Mat::from_element(1, 1, 0.5), &Mat::from_element(1, 1, 1.0)).unwrap();
        assert_relative_eq!(x[(0, 0)], 4.0 / 3.0, max_relative = 1e-15);
    }

    #[test]
    fn lyap_recovers_a_known_solution() {
        for (n, seed) in [(3, 1), (6, 2), (9, 3)] {
            // Stable A: random minus a shift beyond its spectral abscissa.
            let m = random(n, n, seed);
            let shift = max_real_part(&m) + 0.5;
            let a = m - Mat::identity(n, n) * shift;
            let x0 = random_spd(n, seed + 100);
            let q = -(&a * &x0 + &x0 * a.transpose());
            let x = lyap(&a, &q).unwrap();
            assert!(rel_err(&x, &x0) < 1e-12, "n = {n}: error {:e}", rel_err(&x, &x0));
            assert_eq!(x, x.transpose());
        }
    }

    #[test]
    fn dlyap_recovers_a_known_solution() {
        for (n, seed) in [(3, 4), (6, 5), (9, 6)] {
            let m = random(n, n, seed);
            let a = &m * (0.9 / spectral_radius(&m));
            let x0 = random_spd(n, seed + 100);
            let q = &x0 - &a * &x0 * a.transpose();
            let x = dlyap(&a, &q).unwrap();
            assert!(rel_err(&x, &x0) < 1e-12, "n = {n}: error {:e}", rel_err(&x, &x0));
            assert_eq!(x, x.transpose());
        }
    }

    #[test]
    fn complex_eigenvalues_use_2x2_schur_blocks() {
        // Eigenvalues −1 ± i√6: one 2×2 Schur block.
        let a = Mat::from_row_slice(2, 2, &[-1.0, 2.0, -3.0, -1.0]);
        let schur = RealSchur::new(&a).unwrap();
        assert_eq!(schur.blocks, vec![(0, 2)]);
        let x0 = Mat::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let q = -(&a * &x0 + &x0 * a.transpose());
        assert!(rel_err(&lyap(&a, &q).unwrap(), &x0) < 1e-14);
        // Discrete: eigenvalues 0.5 (cos 1 ± i sin 1).
        let ad = Mat::from_row_slice(
            2,
            2,
            &[
                0.5 * 1f64.cos(),
                -0.5 * 1f64.sin(),
                0.5 * 1f64.sin(),
                0.5 * 1f64.cos(),
            ],
        );
        let q = &x0 - &ad * &x0 * ad.transpose();
        assert!(rel_err(&dlyap(&ad, &q).unwrap(), &x0) < 1e-14);
    }

    #[test]
    fn mixed_blocks_and_nonsymmetric_q_match_kronecker_reference() {
        // Two complex pairs and two real eigenvalues, non-symmetric Q: every block-pair shape
        // (1×1, 1×2, 2×1, 2×2) of the back-substitution is exercised.
        let mut modal = Mat::zeros(6, 6);
        modal
            .view_mut((0, 0), (2, 2))
            .copy_from(&Mat::from_row_slice(2, 2, &[-0.3, 4.0, -4.0, -0.3]));
        modal
            .view_mut((2, 2), (2, 2))
            .copy_from(&Mat::from_row_slice(2, 2, &[-1.0, 1.5, -2.0, -1.0]));
        modal[(4, 4)] = -2.0;
        modal[(5, 5)] = -0.1;
        let t = Mat::identity(6, 6) + random(6, 6, 7) * 0.4;
        let a = &t * modal * t.clone().try_inverse().unwrap();
        let schur = RealSchur::new(&a).unwrap();
        assert_eq!(schur.blocks.iter().filter(|b| b.1 == 2).count(), 2);
        let q = random(6, 6, 8);
        let x = lyap(&a, &q).unwrap();
        assert!(rel_err(&x, &kronecker_reference(&a, &q, false)) < 1e-12);

        let ad = &a * (0.95 / spectral_radius(&a));
        let x = dlyap(&ad, &q).unwrap();
        assert!(rel_err(&x, &kronecker_reference(&ad, &q, true)) < 1e-12);
    }

    #[test]
    fn flexible_arm_residuals() {
        // ‖Res‖/‖Q‖ ≤ 1e-9 needs ε ‖A‖² ‖X‖ / ‖Q‖ well below 1e-9: for the Stein equation,
        // whose ‖X‖/‖Q‖ grows as 1/(ζωT), that holds at T = 5 ms but not at 1 ms, where the
        // normwise residual (the solver's own measure) is checked instead.
        for (n, seed) in [(14, 11), (28, 12)] {
            let (a, b) = flexible_arm(n, 3, seed);
            for q in [Mat::identity(n, n), &b * b.transpose()] {
                let x = lyap(&a, &q).unwrap();
                let rel = (&a * &x + &x * a.transpose() + &q).norm() / q.norm();
                eprintln!("lyap n = {n}: ‖Res‖/‖Q‖ = {rel:e}");
                assert!(rel <= 1e-9, "lyap n = {n}: relative residual {rel:e}");
                assert_eq!(x, x.transpose());
                assert!(
                    x.clone().cholesky().is_some(),
                    "X of a stable A with Q ≥ 0 is positive definite"
                );

                for dt in [5e-3, 1e-3] {
                    let (ad, _) = zoh(&a, &b, dt);
                    let x = dlyap(&ad, &q).unwrap();
                    let res = (&ad * &x * ad.transpose() - &x + &q).norm();
                    let rel = res / q.norm();
                    let normwise = res / (q.norm() + (1.0 + ad.norm().powi(2)) * x.norm());
                    eprintln!("dlyap n = {n}, T = {dt}: ‖Res‖/‖Q‖ = {rel:e}, normwise {normwise:e}");
                    assert!(normwise <= 1e-14, "dlyap n = {n}: normwise residual {normwise:e}");
                    if dt == 5e-3 {
                        assert!(rel <= 1e-9, "dlyap n = {n}: relative residual {rel:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn physical_coordinates_pass_the_normwise_residual_check() {
        // Modes [[0, 1], [−ω², −2ζω]]: ‖A‖ ‖X‖ / ‖Q‖ ≈ 10⁹, so only the normwise residual
        // (the solvers' acceptance measure) can be at rounding level.
        for (n, seed) in [(14, 21), (28, 22)] {
            let (a, b) = flexible_arm_with(n, 3, seed, true);
            let q = Mat::identity(n, n);
            let x = lyap(&a, &q).unwrap();
            let res = (&a * &x + &x * a.transpose() + &q).norm();
            let rel = res / (q.norm() + 2.0 * a.norm() * x.norm());
            eprintln!(
                "lyap physical n = {n}: normwise residual {rel:e}, vs ‖Q‖ {:e}",
                res / q.norm()
            );
            assert!(rel <= 1e-14, "n = {n}: {rel:e}");

            let (ad, _) = zoh(&a, &b, 1e-3);
            let x = dlyap(&ad, &q).unwrap();
            let res = (&ad * &x * ad.transpose() - &x + &q).norm();
            let rel = res / (q.norm() + (1.0 + ad.norm().powi(2)) * x.norm());
            eprintln!(
                "dlyap physical n = {n}: normwise residual {rel:e}, vs ‖Q‖ {:e}",
                res / q.norm()
            );
            assert!(rel <= 1e-14, "n = {n}: {rel:e}");
        }
    }

    #[test]
    fn singular_equations_are_rejected() {
        // λ1 + λ2 = 0.
        let a = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, -1.0]));
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
        // A zero eigenvalue: λ + λ = 0.
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -1.0]);
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
        // Undamped oscillator: λ = ±iω, λ + λ̄ = 0.
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
        // λ1 λ2 = 1.
        let a = Mat::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, 0.5]));
        assert!(matches!(
            dlyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
        // Eigenvalues on the unit circle: e^{±i}.
        let a = Mat::from_row_slice(2, 2, &[1f64.cos(), -1f64.sin(), 1f64.sin(), 1f64.cos()]);
        assert!(matches!(
            dlyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
    }

    #[test]
    fn dimension_mismatch_is_rejected() {
        let a = Mat::zeros(2, 3);
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::DimensionMismatch { .. })
        ));
        let a = -Mat::identity(3, 3);
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            dlyap(&(a * 0.5), &Mat::identity(2, 2)),
            Err(LinearError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn non_finite_input_is_rejected() {
        let mut a = -Mat::identity(2, 2);
        a[(0, 1)] = f64::NAN;
        assert!(matches!(
            lyap(&a, &Mat::identity(2, 2)),
            Err(LinearError::IllConditioned { .. })
        ));
    }
}
