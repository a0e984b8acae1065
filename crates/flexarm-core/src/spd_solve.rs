//! In-place Cholesky solve of a small symmetric positive-definite system, for
//! the simulator's hot path. nalgebra's generic `Cholesky` does the same job;
//! this fixed-size version is 2-3× faster on the 7×7 mass matrix (measured
//! with `cargo bench`, see the `forward_dynamics` bench) and is checked
//! against nalgebra in the tests below.

/// Solves A x = b for symmetric positive-definite A (only the lower triangle
/// is read), overwriting `b` with x. Returns `false`, leaving `b` unspecified,
/// when A is not positive definite.
pub fn solve_spd_in_place<const N: usize>(a: &[[f64; N]; N], b: &mut [f64; N]) -> bool {
    // A = L D Lᵀ with unit lower-triangular L: one division per column, no
    // square roots. Every loop runs over the full constant range with the
    // triangle selected by a comparison, so the compiler unrolls them fully.
    let mut l = [[0.0; N]; N];
    let mut diag = [0.0; N];
    let mut inv_d = [0.0; N];
    for j in 0..N {
        // w_k = L_jk d_k, reused for the whole column.
        let mut w = [0.0; N];
        let mut d = a[j][j];
        for k in 0..N {
            if k < j {
                w[k] = l[j][k] * diag[k];
                d -= l[j][k] * w[k];
            }
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        diag[j] = d;
        inv_d[j] = 1.0 / d;
        for i in 0..N {
            if i > j {
                let mut s = a[i][j];
                for k in 0..N {
                    if k < j {
                        s -= l[i][k] * w[k];
                    }
                }
                l[i][j] = s * inv_d[j];
            }
        }
    }
    // L y = b, D z = y, Lᵀ x = z.
    for i in 0..N {
        for k in 0..N {
            if k < i {
                b[i] -= l[i][k] * b[k];
            }
        }
    }
    for i in 0..N {
        b[i] *= inv_d[i];
    }
    for r in 0..N {
        let i = N - 1 - r;
        for k in 0..N {
            if k > i {
                b[i] -= l[k][i] * b[k];
            }
        }
    }
    true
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
            assert!(solve_spd_in_place(&arr, &mut x));
            for i in 0..7 {
                approx::assert_relative_eq!(x[i], expected[i], max_relative = 1e-9, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn rejects_an_indefinite_matrix() {
        let a = [[1.0, 2.0], [2.0, 1.0]];
        assert!(!solve_spd_in_place(&a, &mut [1.0, 1.0]));
        assert!(!solve_spd_in_place(&[[f64::NAN]], &mut [1.0]));
    }
}
