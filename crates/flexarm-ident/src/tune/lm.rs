//! Levenberg-Marquardt least squares with box bounds, for the model tuning
//! of §6.5 (the thesis' "gradient approach", Fig 6.1).
//!
//! Written here rather than taken from the `levenberg-marquardt` crate: that
//! crate is MINPACK's algorithm on nalgebra 0.34 (a second copy of nalgebra
//! beside the workspace's 0.35, rust-deps.md §3), and the tuning problem is
//! usually underdetermined (Table 6.1 fits nine parameters to the four
//! frequencies of Table 6.2). Each step here is the damped minimum-norm
//! solution through the SVD of the Jacobian, δ = −V diag(σ/(σ² + λ)) Uᵀ r, so
//! a direction the data cannot see is never moved, and the damping λ follows
//! Nielsen's rule (Madsen, Nielsen & Tingleff, *Methods for non-linear least
//! squares problems*, 2004, §3.2). Bounds are kept by an active set: a
//! parameter on a bound whose step points out of the box is held for that
//! step.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Why the minimisation stopped without a result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LmError<E> {
    /// The residuals could not be evaluated at the start or beside an
    /// accepted point (the caller's error); a trial step where they cannot
    /// be evaluated is rejected instead.
    #[error(transparent)]
    Residuals(E),
    #[error("the residuals at the start are not finite")]
    NonFiniteStart,
    #[error("a cap of {given} evaluations is below the {needed} that the start and its Jacobian take")]
    CapTooSmall { given: usize, needed: usize },
}

/// How a minimisation ended (all with a usable result).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Termination {
    /// The gradient ‖Jᵀr‖∞ fell below its tolerance.
    Gradient,
    /// The step became negligible relative to the parameters.
    Step,
    /// The cap on residual evaluations was reached first.
    EvaluationCap,
}

/// Tolerances and the evaluation cap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Stop when ‖Jᵀr‖∞ ≤ this.
    pub gradient_tolerance: f64,
    /// Stop when ‖δ‖ ≤ this · (‖x‖ + this).
    pub step_tolerance: f64,
    /// At most this many evaluations of the residual vector (Jacobian
    /// columns by central differences count two each).
    pub max_evaluations: usize,
    /// Central-difference step for the Jacobian.
    pub difference_step: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            gradient_tolerance: 1e-10,
            step_tolerance: 1e-9,
            max_evaluations: 2000,
            difference_step: 1e-5,
        }
    }
}

/// The minimiser and what is known about it.
#[derive(Debug, Clone, PartialEq)]
pub struct LmSolution {
    pub x: DVector<f64>,
    pub residuals: DVector<f64>,
    /// The Jacobian at `x` (central differences).
    pub jacobian: DMatrix<f64>,
    pub evaluations: usize,
    pub iterations: usize,
    pub termination: Termination,
}

/// Minimises ½‖r(x)‖² over lower ≤ x ≤ upper from `start` (clamped into
/// the box). `residuals` returns the same number of residuals at every point.
pub fn minimise<E>(
    mut residuals: impl FnMut(&DVector<f64>) -> Result<DVector<f64>, E>,
    start: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    options: LmOptions,
) -> Result<LmSolution, LmError<E>> {
    let n = start.len();
    if options.max_evaluations < 1 + 2 * n {
        return Err(LmError::CapTooSmall {
            given: options.max_evaluations,
            needed: 1 + 2 * n,
        });
    }
    let clamp = |x: &DVector<f64>| DVector::from_fn(n, |i, _| x[i].clamp(lower[i], upper[i]));
    let mut evaluations = 0;
    let mut evaluate = |x: &DVector<f64>, evaluations: &mut usize| {
        *evaluations += 1;
        residuals(x).map_err(LmError::Residuals)
    };
    let mut x = clamp(start);
    let mut r = evaluate(&x, &mut evaluations)?;
    if r.iter().any(|v| !v.is_finite()) {
        return Err(LmError::NonFiniteStart);
    }
    let mut j = central_jacobian(
        &mut evaluate,
        &x,
        r.len(),
        lower,
        upper,
        options.difference_step,
        &mut evaluations,
    )?;
    let mut lambda = 1e-3 * (j.transpose() * &j).diagonal().max().max(f64::MIN_POSITIVE);
    let mut nu = 2.0;
    let mut iterations = 0;
    let termination = loop {
        let gradient = j.transpose() * &r;
        if gradient.amax() <= options.gradient_tolerance {
            break Termination::Gradient;
        }
        if evaluations + 1 + 2 * n > options.max_evaluations {
            break Termination::EvaluationCap;
        }
        iterations += 1;
        // Hold a parameter on a bound that the descent direction pushes out.
        let held: Vec<bool> = (0..n)
            .map(|k| (x[k] <= lower[k] && gradient[k] > 0.0) || (x[k] >= upper[k] && gradient[k] < 0.0))
            .collect();
        let mut free_j = j.clone();
        for k in (0..n).filter(|&k| held[k]) {
            free_j.column_mut(k).fill(0.0);
        }
        let step = damped_step(&free_j, &r, lambda);
        let candidate = clamp(&(&x + &step));
        let actual_step = &candidate - &x;
        if actual_step.norm() <= options.step_tolerance * (x.norm() + options.step_tolerance) {
            break Termination::Step;
        }
        // A point where the residuals cannot be evaluated (a model that does
        // not build there) is a rejected step, like one that costs more.
        let trial = evaluate(&candidate, &mut evaluations).ok();
        let old_cost = r.norm_squared();
        let new_cost = match &trial {
            Some(t) if t.iter().all(|v| v.is_finite()) => t.norm_squared(),
            _ => f64::INFINITY,
        };
        // Gain ratio: actual over the linear model's predicted decrease.
        let predicted = old_cost - (&r + &j * &actual_step).norm_squared();
        let rho = if predicted > 0.0 {
            (old_cost - new_cost) / predicted
        } else {
            -1.0
        };
        if let (true, Some(trial)) = (rho > 0.0, trial) {
            x = candidate;
            r = trial;
            j = central_jacobian(
                &mut evaluate,
                &x,
                r.len(),
                lower,
                upper,
                options.difference_step,
                &mut evaluations,
            )?;
            lambda *= (1.0_f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
            nu = 2.0;
        } else {
            lambda *= nu;
            nu *= 2.0;
        }
    };
    Ok(LmSolution {
        x,
        residuals: r,
        jacobian: j,
        evaluations,
        iterations,
        termination,
    })
}

/// The Jacobian of the residuals at `x` by central differences (one-sided
/// at a bound, so every point stays in the box).
fn central_jacobian<E>(
    evaluate: &mut impl FnMut(&DVector<f64>, &mut usize) -> Result<DVector<f64>, LmError<E>>,
    x: &DVector<f64>,
    m: usize,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    relative_step: f64,
    evaluations: &mut usize,
) -> Result<DMatrix<f64>, LmError<E>> {
    let n = x.len();
    let mut j = DMatrix::zeros(m, n);
    for k in 0..n {
        let h = relative_step * (1.0 + x[k].abs());
        let (hi, lo) = ((x[k] + h).min(upper[k]), (x[k] - h).max(lower[k]));
        let mut at = x.clone();
        at[k] = hi;
        let plus = evaluate(&at, evaluations)?;
        at[k] = lo;
        let minus = evaluate(&at, evaluations)?;
        if hi > lo {
            j.set_column(k, &((plus - minus) / (hi - lo)));
        }
    }
    Ok(j)
}

/// δ = −V diag(σ/(σ² + λ)) Uᵀ r: the minimiser of ‖r + J δ‖² + λ‖δ‖², which
/// has no component in J's null space.
fn damped_step(j: &DMatrix<f64>, r: &DVector<f64>, lambda: f64) -> DVector<f64> {
    let svd = j.clone().svd(true, true);
    let (u, v_t) = (svd.u.as_ref().unwrap(), svd.v_t.as_ref().unwrap());
    let projected = u.transpose() * r;
    let scaled = DVector::from_fn(svd.singular_values.len(), |i, _| {
        let s = svd.singular_values[i];
        -s / (s * s + lambda) * projected[i]
    });
    v_t.transpose() * scaled
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn unbounded(n: usize) -> (DVector<f64>, DVector<f64>) {
        (
            DVector::from_element(n, f64::NEG_INFINITY),
            DVector::from_element(n, f64::INFINITY),
        )
    }

    /// Rosenbrock's valley as residuals [10(y − x²), 1 − x]: the minimum is
    /// (1, 1) with zero residual, from the classical start (−1.2, 1).
    #[test]
    fn finds_the_rosenbrock_minimum() {
        let (lo, hi) = unbounded(2);
        let f = |p: &DVector<f64>| {
            Ok::<_, Infallible>(DVector::from_vec(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]))
        };
        let s = minimise(
            f,
            &DVector::from_vec(vec![-1.2, 1.0]),
            &lo,
            &hi,
            LmOptions::default(),
        )
        .unwrap();
        approx::assert_abs_diff_eq!(s.x[0], 1.0, epsilon = 1e-8);
        approx::assert_abs_diff_eq!(s.x[1], 1.0, epsilon = 1e-8);
        assert!(s.termination != Termination::EvaluationCap);
    }

    /// An underdetermined linear problem r = A x − b (one equation, three
    /// unknowns): the solution from x0 is x0 plus the minimum-norm
    /// correction, x0 + A⁺(b − A x0) (the pseudo-inverse's closed form for a
    /// single row: Aᵀ/‖A‖²).
    #[test]
    fn leaves_what_the_data_cannot_see_where_it_started() {
        let a = DVector::from_vec(vec![1.0, 2.0, -2.0]);
        let b = 3.0;
        let (lo, hi) = unbounded(3);
        let f = |x: &DVector<f64>| Ok::<_, Infallible>(DVector::from_element(1, a.dot(x) - b));
        let x0 = DVector::from_vec(vec![0.5, -1.0, 2.0]);
        let s = minimise(f, &x0, &lo, &hi, LmOptions::default()).unwrap();
        let expected = &x0 + &a * ((b - a.dot(&x0)) / a.norm_squared());
        for i in 0..3 {
            approx::assert_abs_diff_eq!(s.x[i], expected[i], epsilon = 1e-9);
        }
    }

    /// min (x − 3)² on [0, 2] is at the bound 2 (KKT: the gradient points out).
    #[test]
    fn stops_at_an_active_bound() {
        let f = |x: &DVector<f64>| Ok::<_, Infallible>(DVector::from_vec(vec![x[0] - 3.0, x[1] + 0.5]));
        let lo = DVector::from_vec(vec![0.0, -1.0]);
        let hi = DVector::from_vec(vec![2.0, 1.0]);
        let s = minimise(
            f,
            &DVector::from_vec(vec![1.0, 0.0]),
            &lo,
            &hi,
            LmOptions::default(),
        )
        .unwrap();
        approx::assert_abs_diff_eq!(s.x[0], 2.0, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(s.x[1], -0.5, epsilon = 1e-8);
    }

    #[test]
    fn the_evaluation_cap_stops_it() {
        let (lo, hi) = unbounded(2);
        let mut calls = 0;
        let f = |p: &DVector<f64>| {
            calls += 1;
            Ok::<_, Infallible>(DVector::from_vec(vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]))
        };
        let options = LmOptions {
            max_evaluations: 12,
            ..Default::default()
        };
        let s = minimise(f, &DVector::from_vec(vec![-1.2, 1.0]), &lo, &hi, options).unwrap();
        assert_eq!(s.termination, Termination::EvaluationCap);
        assert!(s.evaluations <= 12 && calls == s.evaluations);
        let options = LmOptions {
            max_evaluations: 4,
            ..Default::default()
        };
        let f = |_: &DVector<f64>| Ok::<_, Infallible>(DVector::from_element(1, 1.0));
        assert_eq!(
            minimise(f, &DVector::from_element(2, 0.0), &lo, &hi, options),
            Err(LmError::CapTooSmall { given: 4, needed: 5 })
        );
    }

    #[test]
    fn a_failing_evaluation_is_returned() {
        let (lo, hi) = unbounded(1);
        let f = |_: &DVector<f64>| Err::<DVector<f64>, _>("no model here");
        assert_eq!(
            minimise(f, &DVector::from_element(1, 0.0), &lo, &hi, LmOptions::default()),
            Err(LmError::Residuals("no model here"))
        );
    }
}
