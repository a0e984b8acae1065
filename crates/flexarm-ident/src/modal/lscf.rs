//! The least-squares complex-frequency method (LSCF; Guillaume, Verboven,
//! Vanlanduit, Van der Auweraer and Peeters, 2003, the base of PolyMAX), a
//! multi-degree-of-freedom method the thesis did not have: one common
//! denominator for every FRF, fitted at every model order up to a maximum,
//! and the stabilisation diagram that tells physical poles (the same at every
//! order) from mathematical ones.
//!
//! In the z-domain basis Ω_k = e^{−jω_k T} (T = 1 / (2 f_max), so the band
//! maps onto the upper half of the unit circle and the basis is well
//! conditioned), each FRF is H_o(ω_k) ≈ N_o(Ω_k) / d(Ω_k), polynomials of
//! order n. The linearised least squares Σ_o Σ_k |w_o (N_o − H_o d)|² with
//! the numerators eliminated leaves the reduced normal equations
//! M a = 0, M = 2 Σ_o (T_o − S_oᵀ R_o⁻¹ S_o), R_o = Re(X_oᴴX_o),
//! S_o = Re(X_oᴴY_o), T_o = Re(Y_oᴴY_o), all Toeplitz in the basis; with
//! the highest coefficient fixed at 1 (the paper's
//! constraint), the roots Ω_r of d give the poles λ_r = −ln(Ω_r) / T. Each FRF is
//! weighted by the inverse of its RMS over the band, so that every response
//! counts.

use crate::Complex64;
use flexarm_linear::Mat;
use flexarm_linear::analysis::try_eigenvalues;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// Highest model order accepted (each order solves an (n + 1)-square system).
pub const MAX_ORDER: usize = 200;

/// A pole: its natural frequency, damping ratio and the continuous λ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pole {
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// λ = −ζω_n + jω_n√(1 − ζ²) (rad/s).
    pub re: f64,
    pub im: f64,
}

impl Pole {
    pub(crate) fn from_lambda(lambda: Complex64) -> Self {
        let omega_n = lambda.norm();
        Pole {
            frequency_hz: omega_n / TAU,
            damping_ratio: -lambda.re / omega_n,
            re: lambda.re,
            im: lambda.im,
        }
    }

    /// λ as a complex number.
    pub fn lambda(&self) -> Complex64 {
        Complex64::new(self.re, self.im)
    }
}

/// One pole of the diagram at one order, with its stability marks against
/// the next lower order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiagramPole {
    pub pole: Pole,
    /// A pole of the order below lies within the frequency tolerance.
    pub stable_frequency: bool,
    /// … and within the damping tolerance too.
    pub stable_damping: bool,
}

/// The stabilisation diagram: the physical poles of every order in the band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StabilisationDiagram {
    pub band_hz: [f64; 2],
    /// (order, its poles by frequency).
    pub orders: Vec<(usize, Vec<DiagramPole>)>,
}

/// When a pole counts as the same at the next order (PolyMAX's usual 1 % and 5 %).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StabilityTolerances {
    pub frequency: f64,
    pub damping: f64,
}

impl Default for StabilityTolerances {
    fn default() -> Self {
        StabilityTolerances {
            frequency: 0.01,
            damping: 0.05,
        }
    }
}

/// A fit that cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LscfError {
    #[error("model orders {min}..={max}: they must satisfy 1 <= min <= max <= {MAX_ORDER}")]
    Orders { min: usize, max: usize },
    #[error(
        "the band {from_hz}-{to_hz} Hz holds {lines} defined lines, fewer than the {needed} of order {order}"
    )]
    TooFewLines {
        from_hz: f64,
        to_hz: f64,
        lines: usize,
        needed: usize,
        order: usize,
    },
    #[error("the FRFs have {given} lines, their frequencies {expected}")]
    Lengths { given: usize, expected: usize },
    #[error("the normal equations of order {order} are singular")]
    Singular { order: usize },
    #[error("the denominator's roots at order {order}: {reason}")]
    Roots { order: usize, reason: String },
}

/// The diagram of `frfs` (each on `frequencies_hz`) over `band_hz`, orders
/// `min_order..=max_order`, marked with `tolerances`.
pub fn stabilisation_diagram(
    frequencies_hz: &[f64],
    frfs: &[&[Complex64]],
    band_hz: [f64; 2],
    orders: [usize; 2],
    tolerances: StabilityTolerances,
) -> Result<StabilisationDiagram, LscfError> {
    let [min_order, max_order] = orders;
    if !(1 <= min_order && min_order <= max_order && max_order <= MAX_ORDER) {
        return Err(LscfError::Orders {
            min: min_order,
            max: max_order,
        });
    }
    if let Some(frf) = frfs.iter().find(|h| h.len() != frequencies_hz.len()) {
        return Err(LscfError::Lengths {
            given: frf.len(),
            expected: frequencies_hz.len(),
        });
    }
    // The lines in the band where every FRF is defined.
    let lines: Vec<usize> = (0..frequencies_hz.len())
        .filter(|&k| {
            let f = frequencies_hz[k];
            f >= band_hz[0]
                && f <= band_hz[1]
                && frfs.iter().all(|h| h[k].re.is_finite() && h[k].im.is_finite())
        })
        .collect();
    if lines.len() < max_order + 1 {
        return Err(LscfError::TooFewLines {
            from_hz: band_hz[0],
            to_hz: band_hz[1],
            lines: lines.len(),
            needed: max_order + 1,
            order: max_order,
        });
    }
    let period = 1.0 / (2.0 * band_hz[1]);
    let basis: Vec<Complex64> = lines
        .iter()
        .map(|&k| Complex64::from_polar(1.0, -TAU * frequencies_hz[k] * period))
        .collect();
    // Toeplitz sums over lags −n..n: Σ Ω^l, and per FRF Σ Ω^l H and Σ Ω^l |H|², weighted.
    let n = max_order;
    // Ω^l for l = 0..=n, once (Ω on the unit circle: Ω^−l is the conjugate).
    let mut powers = vec![vec![Complex64::new(1.0, 0.0); basis.len()]];
    for l in 1..=n {
        let next = powers[l - 1].iter().zip(&basis).map(|(p, w)| p * w).collect();
        powers.push(next);
    }
    let lag = |l: isize, value: &dyn Fn(usize) -> Complex64| -> Complex64 {
        let row = &powers[l.unsigned_abs()];
        row.iter()
            .enumerate()
            .map(|(i, w)| if l < 0 { w.conj() } else { *w } * value(i))
            .sum()
    };
    let weights: Vec<f64> = frfs
        .iter()
        .map(|h| {
            let power = lines.iter().map(|&k| h[k].norm_sqr()).sum::<f64>() / lines.len() as f64;
            if power > 0.0 { 1.0 / power } else { 0.0 }
        })
        .collect();
    let lags: Vec<isize> = (-(n as isize)..=n as isize).collect();
    let plain: Vec<Complex64> = lags
        .iter()
        .map(|&l| lag(l, &|_| Complex64::new(1.0, 0.0)))
        .collect();
    let with_h: Vec<Vec<Complex64>> = frfs
        .iter()
        .map(|h| lags.iter().map(|&l| lag(l, &|i| h[lines[i]])).collect())
        .collect();
    let with_h2: Vec<Vec<f64>> = frfs
        .iter()
        .map(|h| {
            lags.iter()
                .map(|&l| lag(l, &|i| Complex64::new(h[lines[i]].norm_sqr(), 0.0)).re)
                .collect()
        })
        .collect();
    let at =
        |values: &[Complex64], i: usize, j: usize| values[(j as isize - i as isize + n as isize) as usize];
    let mut diagram = Vec::new();
    let mut previous: Vec<Pole> = Vec::new();
    for order in min_order..=max_order {
        let size = order + 1;
        let r = Mat::from_fn(size, size, |i, j| at(&plain, i, j).re);
        let r_inverse = r.clone().try_inverse().ok_or(LscfError::Singular { order })?;
        let mut m = Mat::zeros(size, size);
        for (o, weight) in weights.iter().enumerate() {
            let s = Mat::from_fn(size, size, |i, j| -at(&with_h[o], i, j).re);
            let t = Mat::from_fn(size, size, |i, j| {
                with_h2[o][(j as isize - i as isize + n as isize) as usize]
            });
            m += (t - s.transpose() * &r_inverse * &s) * *weight;
        }
        // a_n = 1: M[..n, ..n] a = −M[..n, n].
        let block = m.view((0, 0), (order, order)).clone_owned();
        let rhs = -m.view((0, order), (order, 1)).clone_owned();
        let a = block.lu().solve(&rhs).ok_or(LscfError::Singular { order })?;
        // The companion matrix of the monic d(Ω) = Ω^n + a_{n−1}Ω^{n−1} + … + a_0.
        let companion = Mat::from_fn(order, order, |i, j| {
            if i == 0 {
                -a[order - 1 - j]
            } else if j + 1 == i {
                1.0
            } else {
                0.0
            }
        });
        let roots = try_eigenvalues(&companion).map_err(|e| LscfError::Roots {
            order,
            reason: e.to_string(),
        })?;
        let mut poles: Vec<Pole> = roots
            .iter()
            .filter(|root| root.norm() > 0.0)
            .map(|root| Pole::from_lambda(-root.ln() / period))
            .filter(|p| {
                p.im > 0.0
                    && p.damping_ratio > 0.0
                    && p.damping_ratio < 1.0
                    && p.frequency_hz >= band_hz[0]
                    && p.frequency_hz <= band_hz[1]
                    && p.im < PI / period
            })
            .collect();
        poles.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
        let marked = mark_stability(&previous, &poles, tolerances);
        diagram.push((order, marked));
        previous = poles;
    }
    Ok(StabilisationDiagram {
        band_hz,
        orders: diagram,
    })
}

/// `poles` (of one order) marked against `previous` (the order below): a
/// pole is stable in frequency if one below lies within the tolerance, and
/// in damping too if the nearest such one's damping does.
pub(crate) fn mark_stability(
    previous: &[Pole],
    poles: &[Pole],
    tolerances: StabilityTolerances,
) -> Vec<DiagramPole> {
    poles
        .iter()
        .map(|p| {
            let near = previous
                .iter()
                .filter(|q| (q.frequency_hz / p.frequency_hz - 1.0).abs() <= tolerances.frequency)
                .min_by(|x, y| {
                    (x.frequency_hz - p.frequency_hz)
                        .abs()
                        .total_cmp(&(y.frequency_hz - p.frequency_hz).abs())
                });
            DiagramPole {
                pole: *p,
                stable_frequency: near.is_some(),
                stable_damping: near
                    .is_some_and(|q| (q.damping_ratio / p.damping_ratio - 1.0).abs() <= tolerances.damping),
            }
        })
        .collect()
}

impl StabilisationDiagram {
    /// The poles of the highest order that were stable in frequency and
    /// damping at each of the `consecutive` orders before it (a column of the
    /// diagram), one per mode: poles within the frequency tolerance of a
    /// kept one are dropped.
    pub fn stable_poles(&self, consecutive: usize, tolerances: StabilityTolerances) -> Vec<Pole> {
        let Some((_, last)) = self.orders.last() else {
            return Vec::new();
        };
        let start = self.orders.len().saturating_sub(consecutive + 1);
        let column_holds = |p: &Pole| {
            self.orders[start..].iter().all(|(_, poles)| {
                poles.iter().any(|q| {
                    q.stable_damping
                        && (q.pole.frequency_hz / p.frequency_hz - 1.0).abs() <= tolerances.frequency
                        && (q.pole.damping_ratio / p.damping_ratio - 1.0).abs() <= tolerances.damping
                })
            })
        };
        let mut kept: Vec<Pole> = Vec::new();
        for p in last.iter().map(|d| d.pole).filter(|p| column_holds(p)) {
            if !kept
                .iter()
                .any(|k| (k.frequency_hz / p.frequency_hz - 1.0).abs() <= tolerances.frequency)
            {
                kept.push(p);
            }
        }
        kept
    }
}
