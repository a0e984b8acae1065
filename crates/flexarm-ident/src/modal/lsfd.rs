//! Least-squares frequency-domain mode shapes (LSFD): with the poles fixed
//! (from [`super::lscf`]), each FRF's residues by linear least squares,
//! with a lower and an upper residual for the modes outside the band.
//!
//! On the receptance (an FRF of another [`FrfKind`] is converted),
//! α_o(ω) ≈ Σ_r [A_or / (jω − λ_r) + A_or* / (jω − λ_r*)] + U_o − L_o / ω²,
//! real U_o (the stiffness of the modes above) and L_o (the mass of those
//! below), real and imaginary parts of every line stacked. For a real mode
//! of mass-normalised shape φ and the input at station j,
//! A_or = φ_o φ_j / (2jω_d): the residues over the outputs are the shape.

use super::FrfKind;
use super::lscf::Pole;
use crate::Complex64;
use flexarm_linear::Mat;
use std::f64::consts::TAU;
use thiserror::Error;

/// Residues and the fit's quality, per output.
#[derive(Debug, Clone, PartialEq)]
pub struct Residues {
    /// A_or: [pole][output].
    pub residues: Vec<Vec<Complex64>>,
    /// RMS of the fit's error over the band, relative to the FRF's RMS, per output.
    pub relative_error: Vec<f64>,
}

/// Residues that cannot be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LsfdError {
    #[error("the band holds {lines} defined lines at positive frequency; {needed} unknowns need more")]
    TooFewLines { lines: usize, needed: usize },
    #[error("the least squares of output {output} did not solve")]
    Unsolved { output: usize },
}

/// The residues of `poles` in each of `frfs` (of `kind`) over `band_hz`.
pub fn residues(
    frequencies_hz: &[f64],
    frfs: &[&[Complex64]],
    kind: FrfKind,
    band_hz: [f64; 2],
    poles: &[Pole],
) -> Result<Residues, LsfdError> {
    let unknowns = 2 * poles.len() + 2;
    let mut residues = vec![vec![Complex64::new(0.0, 0.0); frfs.len()]; poles.len()];
    let mut relative_error = Vec::with_capacity(frfs.len());
    for (o, h) in frfs.iter().enumerate() {
        let lines: Vec<usize> = (0..frequencies_hz.len())
            .filter(|&k| {
                let f = frequencies_hz[k];
                f > 0.0 && f >= band_hz[0] && f <= band_hz[1] && h[k].re.is_finite() && h[k].im.is_finite()
            })
            .collect();
        if 2 * lines.len() < unknowns + 1 {
            return Err(LsfdError::TooFewLines {
                lines: lines.len(),
                needed: unknowns,
            });
        }
        let mut basis = Mat::zeros(2 * lines.len(), unknowns);
        let mut target = Mat::zeros(2 * lines.len(), 1);
        for (row, &k) in lines.iter().enumerate() {
            let omega = TAU * frequencies_hz[k];
            let jw = Complex64::new(0.0, omega);
            let receptance = h[k] / kind.from_receptance(omega);
            let mut columns: Vec<Complex64> = Vec::with_capacity(unknowns);
            for p in poles {
                let (a, b) = (1.0 / (jw - p.lambda()), 1.0 / (jw - p.lambda().conj()));
                columns.push(a + b);
                columns.push(Complex64::new(0.0, 1.0) * (a - b));
            }
            columns.push(Complex64::new(1.0, 0.0));
            columns.push(Complex64::new(-1.0 / (omega * omega), 0.0));
            for (c, value) in columns.iter().enumerate() {
                basis[(2 * row, c)] = value.re;
                basis[(2 * row + 1, c)] = value.im;
            }
            target[(2 * row, 0)] = receptance.re;
            target[(2 * row + 1, 0)] = receptance.im;
        }
        // Column scaling keeps the residual terms (of very different sizes) conditioned.
        let scales: Vec<f64> = (0..unknowns)
            .map(|c| basis.column(c).norm().max(f64::MIN_POSITIVE))
            .collect();
        for (c, s) in scales.iter().enumerate() {
            basis.column_mut(c).unscale_mut(*s);
        }
        let solution = basis
            .clone()
            .svd(true, true)
            .solve(&target, 1e-12)
            .map_err(|_| LsfdError::Unsolved { output: o })?;
        for r in 0..poles.len() {
            residues[r][o] = Complex64::new(
                solution[(2 * r, 0)] / scales[2 * r],
                solution[(2 * r + 1, 0)] / scales[2 * r + 1],
            );
        }
        let error = (&basis * &solution - &target).norm();
        relative_error.push(error / target.norm().max(f64::MIN_POSITIVE));
    }
    Ok(Residues {
        residues,
        relative_error,
    })
}
