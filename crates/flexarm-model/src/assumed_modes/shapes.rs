//! Shape functions of the flexible links (eqs 4.15, 4.17, 4.18), the roots of
//! their frequency equations, and Gauss-Legendre quadrature.
//!
//! Every bending shape is normalised to ψ(L) = 1, so a bending coordinate is
//! the tip deflection of its mode in metres.

use crate::assumed_modes::spec::ShapeChoice;
use thiserror::Error;

/// Failures of the iterative routines in this file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapeError {
    #[error(
        "root {index} of the frequency equation (tip-mass ratio {mass_ratio}) not found below λ = {limit}"
    )]
    RootNotFound {
        index: usize,
        mass_ratio: f64,
        limit: f64,
    },
    #[error("Gauss-Legendre node {index} of {points} did not converge in {iterations} Newton steps")]
    QuadratureDidNotConverge {
        index: usize,
        points: usize,
        iterations: usize,
    },
}

const NEWTON_ITERATIONS: usize = 100;
const BISECTION_ITERATIONS: usize = 200;

/// Gauss-Legendre nodes and weights on [0, 1] (exact for polynomials of
/// degree 2n − 1): Newton's method on the Legendre polynomial P_n from the
/// Chebyshev-like first guess cos(π (i − ¼)/(n + ½)).
pub fn gauss_legendre_unit(points: usize) -> Result<Vec<(f64, f64)>, ShapeError> {
    let n = points;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut converged = false;
        let mut derivative = 0.0;
        for _ in 0..NEWTON_ITERATIONS {
            let (p, dp) = legendre(n, z);
            derivative = dp;
            let step = p / dp;
            z -= step;
            if step.abs() < 1e-15 {
                converged = true;
                derivative = legendre(n, z).1;
                break;
            }
        }
        if !converged {
            return Err(ShapeError::QuadratureDidNotConverge {
                index: i,
                points: n,
                iterations: NEWTON_ITERATIONS,
            });
        }
        let weight = 2.0 / ((1.0 - z * z) * derivative * derivative);
        out.push((0.5 * (1.0 - z), 0.5 * weight));
    }
    out.reverse();
    Ok(out)
}

/// P_n(z) and P_n′(z) by the three-term recurrence.
fn legendre(n: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
    (p1, dp)
}

/// The clamped-tip-mass frequency equation divided by cosh λ (bounded for large λ):
/// 1/cosh λ + cos λ + α λ (cos λ tanh λ − sin λ) = 0, α = M/(μL).
/// With α = 0 it is the clamped-free equation 1 + cos λ cosh λ = 0 of eq 4.15.
pub fn frequency_equation(lambda: f64, mass_ratio: f64) -> f64 {
    1.0 / lambda.cosh() + lambda.cos() + mass_ratio * lambda * (lambda.cos() * lambda.tanh() - lambda.sin())
}

/// The first `count` positive roots λ_i of [`frequency_equation`]: a scan in
/// steps of 0.05 for sign changes, then bisection to machine precision; both
/// capped (the i-th root lies below iπ for any α ≥ 0).
pub fn frequency_roots(count: usize, mass_ratio: f64) -> Result<Vec<f64>, ShapeError> {
    let limit = (count as f64 + 1.0) * std::f64::consts::PI;
    let step = 0.05;
    let mut roots = Vec::with_capacity(count);
    let mut a = 1e-6;
    let mut fa = frequency_equation(a, mass_ratio);
    while roots.len() < count {
        let b = a + step;
        if b > limit {
            return Err(ShapeError::RootNotFound {
                index: roots.len() + 1,
                mass_ratio,
                limit,
            });
        }
        let fb = frequency_equation(b, mass_ratio);
        if fa * fb <= 0.0 {
            roots.push(bisect(a, b, fa, mass_ratio));
        }
        a = b;
        fa = fb;
    }
    Ok(roots)
}

fn bisect(mut a: f64, mut b: f64, mut fa: f64, mass_ratio: f64) -> f64 {
    for _ in 0..BISECTION_ITERATIONS {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = frequency_equation(m, mass_ratio);
        if fa * fm <= 0.0 {
            b = m;
        } else {
            a = m;
            fa = fm;
        }
    }
    0.5 * (a + b)
}

/// One bending shape ψ on a link of length L, with its derivatives in x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// cosh βx − cos βx − σ (sinh βx − sin βx), σ = (cosh λ + cos λ)/(sinh λ + sin λ)
    /// (eq 4.15; the zero-moment tip condition, with or without a tip mass).
    Eigenfunction {
        lambda: f64,
        one_minus_sigma: f64,
        scale: f64,
    },
    /// (3ξ² − ξ³)/2, ξ = x/L (eq 4.17).
    Cubic,
    /// ξ^power.
    Monomial { power: i32 },
}

impl Shape {
    /// The `count` shapes of a choice for a link of mass μL.
    pub fn family(choice: ShapeChoice, count: usize, link_mass_kg: f64) -> Result<Vec<Shape>, ShapeError> {
        Ok(match choice {
            ShapeChoice::Cubic => vec![Shape::Cubic; count],
            ShapeChoice::Polynomial => (0..count)
                .map(|i| Shape::Monomial { power: i as i32 + 2 })
                .collect(),
            ShapeChoice::ClampedFree => eigenfunctions(count, 0.0)?,
            ShapeChoice::ClampedMass { tip_mass_kg } => eigenfunctions(count, tip_mass_kg / link_mass_kg)?,
        })
    }

    /// ψ, ψ′, ψ″ at x on a link of length L (m, 1, 1/m).
    pub fn evaluate(&self, x: f64, length: f64) -> [f64; 3] {
        let xi = x / length;
        match *self {
            Shape::Cubic => [
                0.5 * (3.0 * xi * xi - xi * xi * xi),
                0.5 * (6.0 * xi - 3.0 * xi * xi) / length,
                0.5 * (6.0 - 6.0 * xi) / (length * length),
            ],
            Shape::Monomial { power } => {
                let p = power as f64;
                [
                    xi.powi(power),
                    p * xi.powi(power - 1) / length,
                    p * (p - 1.0) * xi.powi(power - 2) / (length * length),
                ]
            }
            Shape::Eigenfunction {
                lambda,
                one_minus_sigma,
                scale,
            } => {
                let [f, df, ddf] = eigenfunction_unscaled(one_minus_sigma, lambda * xi);
                let beta = lambda / length;
                [f * scale, df * beta * scale, ddf * beta * beta * scale]
            }
        }
    }
}

fn eigenfunctions(count: usize, mass_ratio: f64) -> Result<Vec<Shape>, ShapeError> {
    frequency_roots(count, mass_ratio)?
        .into_iter()
        .map(|lambda| {
            // 1 − σ without cancellation: cosh − sinh = e^{−λ}.
            let one_minus_sigma =
                (lambda.sin() - lambda.cos() - (-lambda).exp()) / (lambda.sinh() + lambda.sin());
            let tip = eigenfunction_unscaled(one_minus_sigma, lambda)[0];
            Ok(Shape::Eigenfunction {
                lambda,
                one_minus_sigma,
                scale: 1.0 / tip,
            })
        })
        .collect()
}

/// The eigenfunction and its derivatives in z = βx, written with exponentials
/// so that large λ lose no digits: cosh z − σ sinh z = ½(1+σ)e^{−z} + ½(1−σ)e^{z}.
fn eigenfunction_unscaled(one_minus_sigma: f64, z: f64) -> [f64; 3] {
    let sigma = 1.0 - one_minus_sigma;
    let decaying = 0.5 * (1.0 + sigma) * (-z).exp();
    let growing = 0.5 * one_minus_sigma * z.exp();
    let (s, c) = z.sin_cos();
    [
        decaying + growing - c + sigma * s,
        -decaying + growing + s + sigma * c,
        decaying + growing + c - sigma * s,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauss-Legendre with n points integrates x^(2n−1) exactly.
    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..12 {
            let rule = gauss_legendre_unit(n).unwrap();
            let integral: f64 = rule.iter().map(|(x, w)| w * x.powi(2 * n as i32 - 1)).sum();
            assert!((integral - 1.0 / (2 * n) as f64).abs() < 1e-14, "{n}");
        }
    }

    /// The roots of 1 + cos λ cosh λ = 0 quoted under eq 4.16.
    #[test]
    fn clamped_free_roots_match_eq_4_16() {
        let roots = frequency_roots(3, 0.0).unwrap();
        for (r, expected) in roots.iter().zip([1.8751, 4.694, 7.855]) {
            assert!((r - expected).abs() < 5e-4, "{r}");
        }
    }

    /// Eq 4.15 meets its boundary conditions ψ(0) = ψ′(0) = 0, ψ″(L) = 0.
    #[test]
    fn eigenfunctions_meet_the_boundary_conditions() {
        for shape in Shape::family(ShapeChoice::ClampedFree, 6, 1.0).unwrap() {
            let root = shape.evaluate(0.0, 2.0);
            let tip = shape.evaluate(2.0, 2.0);
            assert!(root[0].abs() < 1e-12 && root[1].abs() < 1e-12);
            assert!((tip[0] - 1.0).abs() < 1e-12 && tip[2].abs() < 1e-9, "{tip:?}");
        }
    }
}
