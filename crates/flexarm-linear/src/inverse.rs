//! Dense matrix inverse for the sign-function iteration of [`crate::riccati`]:
//! blocked Gauss–Jordan with partial pivoting, returning log|det| as well.
//! nalgebra's LU inverse does the same job about 3× slower on the 28-28
//! Hamiltonians (measured with `cargo bench -p flexarm-linear`); this one is
//! checked against nalgebra below.

use crate::Mat;

/// Panel width of the blocked Gauss–Jordan inverse (the trailing updates go to gemm, which
/// nalgebra hands to `matrixmultiply` above 5×5).
const GJ_PANEL: usize = 7;

/// Workspace for [`invert_in_place`].
pub(crate) struct InverseWork {
    multipliers: Vec<f64>,
    pivots: Vec<usize>,
    /// W = M_K[:, K] − E_K of the current panel (n × panel).
    w: Mat,
    /// The panel's pivot rows of the other columns (panel × n).
    t: Mat,
}

impl InverseWork {
    pub(crate) fn new(n: usize) -> Self {
        let nb = GJ_PANEL.min(n);
        InverseWork {
            multipliers: vec![0.0; n],
            pivots: vec![0; n],
            w: Mat::zeros(n, nb),
            t: Mat::zeros(nb, n),
        }
    }
}

/// ln |∏ xᵢ| without a logarithm per factor: the factors are multiplied into a running
/// product kept within [2⁻⁵⁰⁰, 2⁵⁰⁰] (folded into the logarithm when it leaves that range),
/// so that it can neither overflow nor underflow; factors outside that range go to the
/// logarithm directly.
#[derive(Clone, Copy)]
struct LogAbsProduct {
    log: f64,
    product: f64,
}

impl Default for LogAbsProduct {
    fn default() -> Self {
        LogAbsProduct {
            log: 0.0,
            product: 1.0,
        }
    }
}

impl LogAbsProduct {
    const BOUND: f64 = 3.273390607896142e150; // 2⁵⁰⁰

    fn push(&mut self, x: f64) {
        let x = x.abs();
        if (1.0 / Self::BOUND..=Self::BOUND).contains(&x) {
            self.product *= x;
            if !(1.0 / Self::BOUND..=Self::BOUND).contains(&self.product) {
                self.log += self.product.ln();
                self.product = 1.0;
            }
        } else {
            self.log += x.ln();
        }
    }

    fn value(self) -> f64 {
        self.log + self.product.ln()
    }
}

/// True if no entry is infinite or NaN (x·0 is 0 for finite x, NaN otherwise), summed in
/// four lanes so that the check vectorises.
fn all_finite(a: &[f64]) -> bool {
    let mut lanes = [0.0f64; 4];
    let mut chunks = a.chunks_exact(4);
    for c in &mut chunks {
        for l in 0..4 {
            lanes[l] += c[l] * 0.0;
        }
    }
    for &v in chunks.remainder() {
        lanes[0] += v * 0.0;
    }
    lanes.iter().sum::<f64>() == 0.0
}

/// In-place inverse by blocked Gauss–Jordan elimination with partial (row) pivoting
/// (E. S. Quintana-Ortí, G. Quintana-Ortí, X. Sun and R. van de Geijn, "A note on parallel
/// matrix inversion", SIAM J. Sci. Comput. 22(5), 2001), returning log|det|, or None if a
/// pivot is zero or the result is not finite.
///
/// Written for the sign iteration, whose cost is one 2n×2n inverse per step. The in-place
/// array holds M·A in the columns not yet used as pivots and M (the inverse so far) in the
/// others. A panel of columns K is eliminated unblocked, which leaves M_K[:, K] = E_K + W in
/// it; the other columns are then row-swapped and updated at once, C ← (I + W E_Kᵀ) C,
/// a rank-|K| gemm (run over all columns, the panel's restored afterwards, because one
/// large gemm costs less than two small ones). The determinant comes free from the pivots (as a logarithm, so it cannot
/// overflow).
pub(crate) fn invert_in_place(m: &mut Mat, work: &mut InverseWork) -> Option<f64> {
    let n = m.nrows();
    let mut log_det = LogAbsProduct::default();
    let mut k0 = 0;
    while k0 < n {
        let kb = GJ_PANEL.min(n - k0);
        let k1 = k0 + kb;
        {
            let a = m.as_mut_slice();
            let f = &mut work.multipliers;
            for k in k0..k1 {
                let mut p = k;
                let mut best = a[k + k * n].abs();
                for i in (k + 1)..n {
                    let v = a[i + k * n].abs();
                    if v > best {
                        best = v;
                        p = i;
                    }
                }
                work.pivots[k] = p;
                if p != k {
                    for j in k0..k1 {
                        a.swap(k + j * n, p + j * n);
                    }
                }
                let pivot = a[k + k * n];
                if !(pivot != 0.0 && pivot.is_finite()) {
                    return None;
                }
                log_det.push(pivot);
                let inv = 1.0 / pivot;
                // Multipliers from column k; column k restarts as e_k and becomes M's.
                f.copy_from_slice(&a[k * n..(k + 1) * n]);
                f[k] = 0.0;
                a[k * n..(k + 1) * n].fill(0.0);
                a[k + k * n] = 1.0;
                for j in k0..k1 {
                    let akj = a[k + j * n] * inv;
                    a[k + j * n] = akj;
                    if akj != 0.0 {
                        for (x, &fi) in a[j * n..(j + 1) * n].iter_mut().zip(f.iter()) {
                            *x -= fi * akj;
                        }
                    }
                }
            }
            // The panel's row interchanges, on the other columns.
            for k in k0..k1 {
                let p = work.pivots[k];
                if p != k {
                    for j in (0..k0).chain(k1..n) {
                        a.swap(k + j * n, p + j * n);
                    }
                }
            }
        }
        if kb < n {
            // C ← C + W T for the columns outside the panel, as one gemm over all columns
            // with the panel's own (final) columns saved and put back.
            let mut w = work.w.columns_mut(0, kb);
            w.copy_from(&m.columns(k0, kb));
            let mut t = work.t.rows_mut(0, kb);
            t.copy_from(&m.rows(k0, kb));
            for k in 0..kb {
                w[(k0 + k, k)] -= 1.0;
            }
            m.gemm(1.0, &w, &t, 1.0);
            // Panel columns: M_K[:, K] = W + E_K.
            m.columns_mut(k0, kb).copy_from(&w);
            for k in 0..kb {
                m[(k0 + k, k0 + k)] += 1.0;
            }
        }
        k0 = k1;
    }
    // Row interchanges of A are column interchanges of A⁻¹, undone in reverse order.
    let a = m.as_mut_slice();
    for k in (0..n).rev() {
        let p = work.pivots[k];
        if p != k {
            for i in 0..n {
                a.swap(i + k * n, i + p * n);
            }
        }
    }
    if all_finite(a) {
        Some(log_det.value())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn random(n: usize, seed: u64) -> Mat {
        let mut rng = StdRng::seed_from_u64(seed);
        Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
    }

    #[test]
    fn blocked_gauss_jordan_inverse() {
        // Sizes below, at and across the panel width; a zero leading diagonal forces pivoting.
        for (n, seed) in [(1, 1), (3, 2), (7, 3), (8, 4), (20, 5), (28, 6), (31, 7)] {
            let mut a = random(n, 200 + seed);
            if n > 1 {
                a[(0, 0)] = 0.0;
            }
            let mut inv = a.clone();
            let log_det = invert_in_place(&mut inv, &mut InverseWork::new(n)).unwrap();
            let err = (&inv * &a - Mat::identity(n, n)).norm();
            assert!(err <= 1e-11, "n = {n}: ‖A⁻¹A − I‖ = {err:e}");
            assert_relative_eq!(log_det, a.determinant().abs().ln(), epsilon = 1e-10);
        }
        // A determinant far outside the range of f64 (10⁻²⁰⁰⁰ from pivots of 10⁻²⁰⁰, and
        // 10³⁰⁰⁰ from 10³⁰⁰): log|det| = Σ ln|dᵢ| exactly.
        for (d, m) in [(-1e-200, 10), (1e300, 10), (3e-5, 28)] {
            let mut diag = Mat::from_diagonal_element(m, m, d);
            let log_det = invert_in_place(&mut diag, &mut InverseWork::new(m)).unwrap();
            assert_relative_eq!(log_det, m as f64 * f64::abs(d).ln(), max_relative = 1e-14);
            assert_relative_eq!(diag[(m - 1, m - 1)], 1.0 / d, max_relative = 1e-15);
        }
        let mut inf = random(8, 9);
        inf[(5, 6)] = f64::INFINITY;
        assert!(invert_in_place(&mut inf, &mut InverseWork::new(8)).is_none());
        let mut zero = Mat::zeros(3, 3);
        assert!(invert_in_place(&mut zero, &mut InverseWork::new(3)).is_none());
    }
}
