//! Covariance-driven stochastic subspace identification (SSI-cov; Peeters
//! and De Roeck, 1999): modes from the responses alone, when no force was
//! measured (an arm excited by its own motion, by the wind of a fan, by a
//! hand).
//!
//! The responses are first decimated (a Hann-windowed sinc low-pass, then
//! every q-th sample) so that the lags span the slow modes. Their output
//! correlations R_i = E[y_{k+i} y_kᵀ] fill the block Toeplitz matrix
//! T = [R_{p+a−b}] (a, b = 0..p−1), which factors as O Γ: the observability
//! matrix of the stochastic state-space model. For each model order n, the
//! SVD's first n singular triplets give O = U_n S_n^½; its shift structure
//! gives the state matrix A = O_↑⁺ O_↓ and the output matrix C = O's first
//! block row; A's eigenvalues μ the poles λ = fs' ln μ, and C times its
//! eigenvectors the mode shapes. The orders form a stabilisation diagram
//! ([`StabilisationDiagram`], the same as LSCF's).

use super::lscf::{Pole, StabilisationDiagram, StabilityTolerances, mark_stability};
use crate::Complex64;
use flexarm_linear::Mat;
use flexarm_linear::analysis::try_eigenvalues;
use nalgebra::DMatrix;
use std::f64::consts::PI;
use thiserror::Error;

/// Most block rows (the Toeplitz matrix is p·channels square).
pub const MAX_BLOCK_ROWS: usize = 200;

/// How the responses are analysed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsiSettings {
    /// q: every q-th sample is kept after the low-pass (1: none).
    pub decimation: usize,
    /// p: block rows of the Toeplitz matrix (lags 1..2p−1 of the decimated signals).
    pub block_rows: usize,
    /// The model orders of the diagram, LO..=HI (at most p · channels).
    pub orders: [usize; 2],
    /// The band of the poles kept (Hz).
    pub band_hz: [f64; 2],
}

/// The diagram and the shapes of the highest order's poles.
#[derive(Debug, Clone, PartialEq)]
pub struct SsiResult {
    pub diagram: StabilisationDiagram,
    /// The highest order's poles in the band with their shapes over the channels.
    pub modes: Vec<(Pole, Vec<Complex64>)>,
}

/// An identification that cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SsiError {
    #[error("{0} responses: SSI needs one at least")]
    NoResponses(usize),
    #[error("the responses have {given} and {expected} samples")]
    Lengths { given: usize, expected: usize },
    #[error(
        "decimation {decimation} and {block_rows} block rows: they must be at least 1 and 2, and at most 1000 and {MAX_BLOCK_ROWS}"
    )]
    Settings { decimation: usize, block_rows: usize },
    #[error("model orders {min}..={max}: they must satisfy 2 <= min <= max <= {limit} (block rows × channels)")]
    Orders { min: usize, max: usize, limit: usize },
    #[error("{samples} samples after decimation are too few for lags up to {lags}")]
    TooShort { samples: usize, lags: usize },
    #[error("the sample rate must be positive and finite, got {0} Hz")]
    SampleRate(f64),
    #[error("the state matrix of order {order}: {reason}")]
    StateMatrix { order: usize, reason: String },
}

/// Low-pass below 0.8 of the new Nyquist frequency, then every q-th sample.
fn decimate(signal: &[f64], q: usize) -> Vec<f64> {
    if q == 1 {
        return signal.to_vec();
    }
    let half = 8 * q;
    let cutoff = 0.8 / q as f64; // of the old Nyquist frequency
    let taps: Vec<f64> = (0..=2 * half)
        .map(|i| {
            let x = i as f64 - half as f64;
            let sinc = if x == 0.0 { cutoff } else { (PI * cutoff * x).sin() / (PI * x) };
            sinc * (0.5 + 0.5 * (PI * x / (half as f64 + 1.0)).cos())
        })
        .collect();
    let gain: f64 = taps.iter().sum();
    (half..signal.len().saturating_sub(half))
        .step_by(q)
        .map(|k| taps.iter().enumerate().map(|(i, t)| t * signal[k + i - half]).sum::<f64>() / gain)
        .collect()
}

/// SSI-cov of `responses` sampled at `sample_rate_hz`.
pub fn ssi_cov(
    sample_rate_hz: f64,
    responses: &[&[f64]],
    settings: &SsiSettings,
    tolerances: StabilityTolerances,
) -> Result<SsiResult, SsiError> {
    let l = responses.len();
    if l == 0 {
        return Err(SsiError::NoResponses(l));
    }
    if let Some(r) = responses.iter().find(|r| r.len() != responses[0].len()) {
        return Err(SsiError::Lengths {
            given: r.len(),
            expected: responses[0].len(),
        });
    }
    if !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
        return Err(SsiError::SampleRate(sample_rate_hz));
    }
    let (q, p) = (settings.decimation, settings.block_rows);
    if !(1..=1000).contains(&q) || !(2..=MAX_BLOCK_ROWS).contains(&p) {
        return Err(SsiError::Settings {
            decimation: q,
            block_rows: p,
        });
    }
    let [min_order, max_order] = settings.orders;
    if !(2 <= min_order && min_order <= max_order && max_order <= p * l) {
        return Err(SsiError::Orders {
            min: min_order,
            max: max_order,
            limit: p * l,
        });
    }
    let signals: Vec<Vec<f64>> = responses.iter().map(|r| decimate(r, q)).collect();
    let fs = sample_rate_hz / q as f64;
    let samples = signals[0].len();
    let lags = 2 * p;
    if samples < 4 * lags {
        return Err(SsiError::TooShort { samples, lags });
    }
    // R_i for i = 1..2p−1 (l × l each).
    let correlation = |i: usize| {
        let count = samples - i;
        Mat::from_fn(l, l, |a, b| {
            signals[a][i..].iter().zip(&signals[b][..count]).map(|(x, y)| x * y).sum::<f64>() / count as f64
        })
    };
    let r: Vec<Mat> = (0..lags).map(correlation).collect();
    let mut toeplitz = Mat::zeros(p * l, p * l);
    for a in 0..p {
        for b in 0..p {
            toeplitz.view_mut((a * l, b * l), (l, l)).copy_from(&r[p + a - b]);
        }
    }
    let svd = toeplitz.svd(true, false);
    let u = svd.u.expect("asked for U");
    let singular = svd.singular_values;
    let mut orders = Vec::new();
    let mut previous: Vec<Pole> = Vec::new();
    let mut modes = Vec::new();
    for order in (min_order..=max_order).filter(|n| n % 2 == 0) {
        let observability = Mat::from_fn(p * l, order, |i, j| u[(i, j)] * singular[j].sqrt());
        let upper = observability.rows(0, (p - 1) * l).clone_owned();
        let lower = observability.rows(l, (p - 1) * l).clone_owned();
        let a = upper
            .svd(true, true)
            .solve(&lower, 1e-12)
            .map_err(|e| SsiError::StateMatrix {
                order,
                reason: e.to_string(),
            })?;
        let c = observability.rows(0, l).clone_owned();
        let eigen = try_eigenvalues(&a).map_err(|e| SsiError::StateMatrix {
            order,
            reason: e.to_string(),
        })?;
        let mut found: Vec<(Pole, Complex64)> = eigen
            .iter()
            .filter(|mu| mu.norm() > 0.0)
            .map(|mu| (Pole::from_lambda(mu.ln() * fs), *mu))
            .filter(|(pole, _)| {
                pole.im > 0.0
                    && pole.damping_ratio > 0.0
                    && pole.damping_ratio < 1.0
                    && pole.frequency_hz >= settings.band_hz[0]
                    && pole.frequency_hz <= settings.band_hz[1]
                    && pole.frequency_hz < fs / 2.0
            })
            .collect();
        found.sort_by(|x, y| x.0.frequency_hz.total_cmp(&y.0.frequency_hz));
        let poles: Vec<Pole> = found.iter().map(|(pole, _)| *pole).collect();
        orders.push((order, mark_stability(&previous, &poles, tolerances)));
        if order + 1 >= max_order {
            modes = found
                .iter()
                .map(|(pole, mu)| (*pole, shape(&a, &c, *mu)))
                .collect();
        }
        previous = poles;
    }
    Ok(SsiResult {
        diagram: StabilisationDiagram {
            band_hz: settings.band_hz,
            orders,
        },
        modes,
    })
}

/// C v for the eigenvector v of `a` at `mu`, by inverse iteration.
fn shape(a: &Mat, c: &Mat, mu: Complex64) -> Vec<Complex64> {
    let n = a.nrows();
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        let diagonal = if i == j { mu * (1.0 + 1e-10) } else { Complex64::new(0.0, 0.0) };
        Complex64::new(a[(i, j)], 0.0) - diagonal
    });
    let lu = shifted.lu();
    let mut v = DMatrix::from_element(n, 1, Complex64::new(1.0, 0.0));
    for _ in 0..3 {
        if let Some(next) = lu.solve(&v) {
            let norm = next.norm();
            if norm > 0.0 && norm.is_finite() {
                v = next.unscale(norm);
            }
        }
    }
    (0..c.nrows())
        .map(|i| (0..n).map(|j| v[(j, 0)] * c[(i, j)]).sum())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The decimating low-pass passes a tone well below the new Nyquist
    /// frequency unchanged (amplitude to 0.5 %) and removes one above it
    /// (below 1 %).
    #[test]
    fn decimation_passes_the_band_and_stops_what_would_alias() {
        let fs = 1000.0;
        let tone = |f: f64| -> Vec<f64> { (0..20_000).map(|k| (TAU * f * k as f64 / fs).sin()).collect() };
        let amplitude = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let kept = decimate(&tone(20.0), 4);
        assert!((amplitude(&kept) - 1.0).abs() < 5e-3, "{}", amplitude(&kept));
        let removed = decimate(&tone(160.0), 4);
        assert!(amplitude(&removed) < 0.01, "{}", amplitude(&removed));
    }
}
