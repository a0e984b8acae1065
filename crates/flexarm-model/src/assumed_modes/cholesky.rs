//! The Cholesky factorisation D = L Lᵀ of the mass matrix (or of K), in place,
//! for the modal analysis, the compile-time check and the static tracker.

use nalgebra::DMatrix;

/// In-place Cholesky factor L (lower triangle) of a symmetric positive
/// definite matrix; `Err(k)` names the first pivot that is not positive.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), usize> {
    let n = a.nrows();
    let s = a.as_mut_slice();
    let scale = (0..n).map(|i| s[i + i * n].abs()).fold(0.0, f64::max);
    // Column-major, left-looking: column j of L is A's column j less
    // L(j, k) times column k of L for every k < j, scaled by the pivot.
    for j in 0..n {
        let (before, rest) = s.split_at_mut(j * n);
        let column_j = &mut rest[..n];
        for k in 0..j {
            let column_k = &before[k * n..(k + 1) * n];
            let ljk = column_k[j];
            // D is sparse where coordinates do not couple (motor angles).
            if ljk != 0.0 {
                for (x, l) in column_j[j..].iter_mut().zip(&column_k[j..]) {
                    *x -= l * ljk;
                }
            }
        }
        let diagonal = column_j[j];
        if diagonal <= 1e-13 * scale || !diagonal.is_finite() {
            return Err(j);
        }
        let pivot = diagonal.sqrt();
        column_j[j] = pivot;
        let inverse = 1.0 / pivot;
        for x in &mut column_j[j + 1..] {
            *x *= inverse;
        }
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place (L from [`cholesky_in_place`]): L y = b by
/// columns of L, then Lᵀ x = y by its rows, so both passes are independent
/// updates rather than chains of dependent additions, and the pivots'
/// reciprocals, which do not wait for b, keep divisions off the chain from
/// one unknown to the next.
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    for k in 0..n {
        let column = &s[k * n..(k + 1) * n];
        let (head, tail) = b.split_at_mut(k + 1);
        let bk = head[k] * (1.0 / column[k]);
        head[k] = bk;
        if bk != 0.0 {
            for (x, l) in tail.iter_mut().zip(&column[k + 1..]) {
                *x -= l * bk;
            }
        }
    }
    for i in (0..n).rev() {
        let x = b[i] * (1.0 / s[i + i * n]);
        b[i] = x;
        // Row i of L, left of the diagonal: L(i, k) = s[i + k n].
        for (k, bk) in b[..i].iter_mut().enumerate() {
            *bk -= s[i + k * n] * x;
        }
    }
}
