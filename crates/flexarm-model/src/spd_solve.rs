//! In-place solves of symmetric positive-definite mass-matrix systems, for
//! the simulator's hot path: the reduced model's 7×7 and any n × n (the
//! arm interface's locked-joint solve and the assumed-modes forward
//! dynamics). nalgebra's generic `Cholesky` does the same job; the
//! straight-line 7×7 LDLᵀ took the `forward_dynamics` bench from 0.97 µs to
//! under half of that (with the other changes of that commit). Both are
//! checked against nalgebra in the tests below. The 7×7 one is generic over
//! the scalar so dual numbers pass through it for exact linearisations.

use crate::kinematics::Scalar;

/// Subtracts Σ_k l[i][k]·w[k] over the listed k from `acc`.
macro_rules! subtract_products {
    ($acc:ident, $l:ident, $w:ident, $i:literal, [$($k:literal)*]) => {
        $( $acc -= $l[$i][$k] * $w[$k]; )*
    };
}

/// Column j of A = L D Lᵀ: d_j and L_ij for the rows below, from the columns before
/// (`$before` lists k < j, `$below` lists i > j).
macro_rules! ldl_column {
    ($a:ident, $l:ident, $diag:ident, $inv:ident, $j:literal, $before:tt, [$($i:literal)*]) => {{
        // w_k = L_jk d_k, shared by the whole column.
        let mut w = [T::zero(); 7];
        ldl_column!(@weights w, $l, $diag, $j, $before);
        let mut d = $a[$j][$j];
        subtract_products!(d, $l, w, $j, $before);
        if d.re().is_nan() || d.re() <= 0.0 {
            return false;
        }
        $diag[$j] = d;
        $inv[$j] = d.recip();
        $(
                let mut s = $a[$i][$j];
            subtract_products!(s, $l, w, $i, $before);
            $l[$i][$j] = s * $inv[$j];
        )*
    }};
    (@weights $w:ident, $l:ident, $diag:ident, $j:literal, [$($k:literal)*]) => {
        $( $w[$k] = $l[$j][$k] * $diag[$k]; )*
    };
}

/// Solves A x = b for the 7×7 symmetric positive-definite A of the model (only
/// the lower triangle is read), overwriting `b` with x: A = L D Lᵀ with unit
/// lower-triangular L, one division per column and no square roots, written
/// out as straight-line code. Returns `false`, leaving `b` unspecified, when A
/// is not positive definite.
// The unrolled first and last columns leave some temporaries unused.
#[allow(unused_mut, unused_variables, unused_assignments)]
pub fn solve_spd7_in_place<T: Scalar>(a: &[[T; 7]; 7], b: &mut [T; 7]) -> bool {
    let mut l = [[T::zero(); 7]; 7];
    let mut diag = [T::zero(); 7];
    let mut inv = [T::zero(); 7];
    ldl_column!(a, l, diag, inv, 0, [], [1 2 3 4 5 6]);
    ldl_column!(a, l, diag, inv, 1, [0], [2 3 4 5 6]);
    ldl_column!(a, l, diag, inv, 2, [0 1], [3 4 5 6]);
    ldl_column!(a, l, diag, inv, 3, [0 1 2], [4 5 6]);
    ldl_column!(a, l, diag, inv, 4, [0 1 2 3], [5 6]);
    ldl_column!(a, l, diag, inv, 5, [0 1 2 3 4], [6]);
    ldl_column!(a, l, diag, inv, 6, [0 1 2 3 4 5], []);
    // L y = b, D z = y, Lᵀ x = z.
    for i in 1..7 {
        for k in 0..i {
            let bk = b[k];
            b[i] -= l[i][k] * bk;
        }
    }
    for i in 0..7 {
        let scaled = b[i] * inv[i];
        b[i] = scaled;
    }
    for i in (0..6).rev() {
        for k in i + 1..7 {
            let bk = b[k];
            b[i] -= l[k][i] * bk;
        }
    }
    true
}

/// Solves A x = b in place for a symmetric positive definite n × n A given
/// by rows (by columns is the same), overwriting b with x and A's upper
/// triangle with the factors of A = Uᵀ D U (U unit upper triangular above
/// the diagonal, 1/D on it). Right-looking, so every inner loop updates one
/// contiguous row by another rather than summing a chain of dependent
/// products; a zero multiplier skips its row, so coordinates that do not
/// couple (a drive's motor angle, a held joint) cost nothing; one division
/// per pivot and no square roots. `Err(j)` names the first pivot that is not
/// above `floor` or not finite.
pub(crate) fn ldl_solve_in_place(a: &mut [f64], n: usize, b: &mut [f64], floor: f64) -> Result<(), usize> {
    for j in 0..n {
        let (head, tail) = a.split_at_mut((j + 1) * n);
        let row_j = &mut head[j * n + j..(j + 1) * n];
        let d = row_j[0];
        if !(d > floor && d.is_finite()) {
            return Err(j);
        }
        let inverse = 1.0 / d;
        for (i, row_i) in tail.chunks_exact_mut(n).enumerate() {
            let u = row_j[1 + i] * inverse;
            if u != 0.0 {
                for (x, y) in row_i[j + 1 + i..].iter_mut().zip(&row_j[1 + i..]) {
                    *x -= u * y;
                }
            }
        }
        row_j[0] = inverse;
        for x in &mut row_j[1..] {
            *x *= inverse;
        }
    }
    // Uᵀ y = b, z = D⁻¹ y, U x = z, each by rows of U (independent updates).
    for (j, row) in a.chunks_exact(n).enumerate() {
        let x = b[j];
        if x != 0.0 {
            for (bk, u) in b[j + 1..n].iter_mut().zip(&row[j + 1..]) {
                *bk -= u * x;
            }
        }
    }
    for (j, x) in b[..n].iter_mut().enumerate() {
        *x *= a[j * n + j];
    }
    for i in (0..n).rev() {
        let x = b[i];
        for k in 0..i {
            b[k] -= a[k * n + i] * x;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};
    use rand::{Rng, SeedableRng, rngs::StdRng};

    #[test]
    fn agrees_with_nalgebra_on_random_spd_systems() {
        let mut rng = StdRng::seed_from_u64(11);
        for _ in 0..200 {
            let m = SMatrix::<f64, 7, 7>::from_fn(|_, _| rng.random_range(-1.0..1.0));
            // Badly scaled like a mass matrix: rows in kg·m² next to rows in kg.
            let scale =
                SMatrix::<f64, 7, 7>::from_diagonal(&SVector::from_fn(|i, _| 10f64.powi(i as i32 % 3)));
            let a = scale * (m * m.transpose() + SMatrix::identity() * 0.1) * scale;
            let b = SVector::<f64, 7>::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let expected = a.cholesky().unwrap().solve(&b);
            let arr: [[f64; 7]; 7] = std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)]));
            let mut x: [f64; 7] = std::array::from_fn(|i| b[i]);
            assert!(solve_spd7_in_place(&arr, &mut x));
            for i in 0..7 {
                approx::assert_relative_eq!(x[i], expected[i], max_relative = 1e-9, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn rejects_an_indefinite_matrix() {
        let mut a = [[0.0; 7]; 7];
        for i in 0..7 {
            a[i][i] = 1.0;
        }
        a[4][3] = 2.0;
        a[3][4] = 2.0;
        assert!(!solve_spd7_in_place(&a, &mut [1.0; 7]));
        a[4][3] = 0.0;
        a[6][6] = f64::NAN;
        assert!(!solve_spd7_in_place(&a, &mut [1.0; 7]));
    }

    /// Any size, badly scaled like a mass matrix, with uncoupled rows (only
    /// their diagonal) among the coupled ones.
    #[test]
    fn ldl_solve_agrees_with_nalgebra() {
        let mut rng = StdRng::seed_from_u64(12);
        for n in [1, 2, 5, 12, 24] {
            for _ in 0..50 {
                let m = nalgebra::DMatrix::<f64>::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
                let scale =
                    nalgebra::DMatrix::<f64>::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| {
                        10f64.powi(i as i32 % 3)
                    }));
                let mut a = &scale * (&m * m.transpose() + nalgebra::DMatrix::identity(n, n) * 0.1) * &scale;
                for i in (0..n).filter(|i| i % 4 == 3) {
                    for k in (0..n).filter(|&k| k != i) {
                        a[(i, k)] = 0.0;
                        a[(k, i)] = 0.0;
                    }
                }
                let b = nalgebra::DVector::<f64>::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
                let expected = a.clone().cholesky().unwrap().solve(&b);
                let mut factor = a.as_slice().to_vec();
                let mut x = b.as_slice().to_vec();
                ldl_solve_in_place(&mut factor, n, &mut x, 0.0).unwrap();
                for i in 0..n {
                    approx::assert_relative_eq!(x[i], expected[i], max_relative = 1e-9, epsilon = 1e-12);
                }
            }
        }
    }

    /// The first pivot at or below the floor, or not finite, is named.
    #[test]
    fn ldl_solve_names_the_failing_pivot() {
        let n = 4;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 1.0;
        }
        a[2 * n + 1] = 2.0;
        a[n + 2] = 2.0;
        assert_eq!(ldl_solve_in_place(&mut a.clone(), n, &mut [1.0; 4], 0.0), Err(2));
        a[2 * n + 1] = 0.0;
        a[n + 2] = 0.0;
        a[3 * n + 3] = 1e-14;
        assert_eq!(
            ldl_solve_in_place(&mut a.clone(), n, &mut [1.0; 4], 1e-13),
            Err(3)
        );
        a[3 * n + 3] = f64::NAN;
        assert_eq!(ldl_solve_in_place(&mut a.clone(), n, &mut [1.0; 4], 0.0), Err(3));
    }
}
