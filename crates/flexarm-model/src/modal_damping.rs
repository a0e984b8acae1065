//! Modal damping (eq 5.8), shared by the reduced model ([`crate::compile`])
//! and the assumed-modes model ([`crate::assumed_modes::compile`]): the
//! measured ratios handed to the joint-locked modes of the straight arm by
//! their rank within a plane, and the damping matrix that gives each mode its
//! ratio.

use nalgebra::DMatrix;

/// The ratio of the mode of rank `rank` (0 for the lowest) within its plane:
/// the `rank`-th of `ratios`, or the last one for a mode beyond the list (a
/// higher mode than the modal test measured is given the highest measured
/// mode's ratio, not none). An empty list gives 0 (the files refuse one).
pub(crate) fn ratio_by_rank(ratios: &[f64], rank: usize) -> f64 {
    ratios.get(rank).or(ratios.last()).copied().unwrap_or(0.0)
}

/// C = M ψ diag(2 ζ_i ω_i) ψᵀ M (eq 5.8 with ψ⁻¹ = ψᵀ M for mass-normalised
/// ψ), so that ψᵀ C ψ = diag(2 ζ_i ω_i): each mode keeps its shape and
/// frequency and has the ratio ζ_i. `mass` is m × m, `shapes` m × k (one
/// mode a column), `omega` and `zeta` k long. C is summed mode by mode as
/// 2ζω (Mψ_i)(Mψ_i)ᵀ: exactly symmetric, and positive semi-definite for
/// ω, ζ ≥ 0 (each product formed once and mirrored); a row where every
/// (Mψ_i) is zero stays exactly zero.
pub(crate) fn damping_matrix(
    mass: &DMatrix<f64>,
    shapes: &DMatrix<f64>,
    omega: &[f64],
    zeta: &[f64],
) -> DMatrix<f64> {
    let m = mass.nrows();
    let projected = mass * shapes;
    let mut c = DMatrix::zeros(m, m);
    for (i, (w, z)) in omega.iter().zip(zeta).enumerate() {
        let v = projected.column(i);
        let weight = 2.0 * z * w;
        for r in 0..m {
            for s in 0..=r {
                let term = weight * v[r] * v[s];
                c[(r, s)] += term;
                if s != r {
                    c[(s, r)] += term;
                }
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mode_beyond_the_list_takes_the_last_ratio() {
        let ratios = [0.0068, 0.014];
        assert_eq!(ratio_by_rank(&ratios, 0), 0.0068);
        assert_eq!(ratio_by_rank(&ratios, 1), 0.014);
        assert_eq!(ratio_by_rank(&ratios, 5), 0.014);
        assert_eq!(ratio_by_rank(&[], 0), 0.0);
    }

    /// ψᵀ C ψ = diag(2ζω) for mass-normalised ψ of a 2-DOF system.
    #[test]
    fn the_modes_get_their_ratios() {
        let mass = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        // ψᵀ M ψ = I for ψ = M^-1/2 R.
        let (c, s) = (0.6f64, 0.8f64);
        let shapes = DMatrix::from_row_slice(2, 2, &[c / 2f64.sqrt(), -s / 2f64.sqrt(), s, c]);
        let damping = damping_matrix(&mass, &shapes, &[3.0, 7.0], &[0.01, 0.02]);
        let modal = shapes.transpose() * &damping * &shapes;
        assert!((modal[(0, 0)] - 0.06).abs() < 1e-15);
        assert!((modal[(1, 1)] - 0.28).abs() < 1e-15);
        assert!(modal[(0, 1)].abs() < 1e-15);
        assert_eq!(damping[(0, 1)], damping[(1, 0)]);
    }
}
