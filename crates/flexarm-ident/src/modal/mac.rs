//! The modal assurance criterion between two sets of mode shapes:
//! MAC(φ, ψ) = |φᴴψ|² / ((φᴴφ)(ψᴴψ)), 1 for shapes equal up to scale (and
//! sign), 0 for orthogonal ones (Allemang and Brown). Compares measured
//! shapes with a model's (Figure 5.2's test-analysis model), or two tests'.

use crate::Complex64;

/// MAC of two shapes (complex, at the same stations); NaN when either is zero.
pub fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let cross: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let norm = |v: &[Complex64]| v.iter().map(|x| x.norm_sqr()).sum::<f64>();
    let denominator = norm(a) * norm(b);
    if denominator > 0.0 {
        cross.norm_sqr() / denominator
    } else {
        f64::NAN
    }
}

/// The MAC matrix, `a` shapes by rows, `b` by columns.
pub fn mac_matrix(a: &[Vec<Complex64>], b: &[Vec<Complex64>]) -> Vec<Vec<f64>> {
    a.iter().map(|x| b.iter().map(|y| mac(x, y)).collect()).collect()
}

/// Real shapes as complex ones (a model's).
pub fn complex_shape(real: &[f64]) -> Vec<Complex64> {
    real.iter().map(|&v| Complex64::new(v, 0.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shape against itself scaled by any complex number: 1; against an
    /// orthogonal one: 0; a closed-form case: (1, 0) against (1, 1) is 1/2.
    #[test]
    fn mac_is_one_for_scaled_copies_and_zero_for_orthogonal_shapes() {
        let a = complex_shape(&[1.0, -2.0, 0.5]);
        let scaled: Vec<Complex64> = a.iter().map(|x| x * Complex64::new(-3.0, 4.0)).collect();
        approx::assert_abs_diff_eq!(mac(&a, &scaled), 1.0, epsilon = 1e-14);
        let orthogonal = complex_shape(&[2.0, 1.0, 0.0]);
        approx::assert_abs_diff_eq!(mac(&a, &orthogonal), 0.0, epsilon = 1e-14);
        let m = mac_matrix(&[complex_shape(&[1.0, 0.0])], &[complex_shape(&[1.0, 1.0])]);
        approx::assert_abs_diff_eq!(m[0][0], 0.5, epsilon = 1e-15);
        assert!(mac(&a, &complex_shape(&[0.0; 3])).is_nan());
    }
}
