//! Data windows for spectral estimation: the analyser's windows for random
//! excitation (Hann; flat-top for amplitudes; rectangular for periodic or
//! transient signals that fit the record) and the two of impact testing, the
//! force window on the hammer channel and the exponential window on the
//! responses (§5.1.4's impacts at the elbow).
//!
//! Hann and flat-top are the periodic ("DFT-even") forms, as SciPy's
//! `get_window` gives them to `welch`: the symmetric window of N + 1 points
//! without its last, so that a segment of N samples is one period of it.

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The five cosine coefficients of the flat-top window (SciPy's `flattop`,
/// after D'Antona and Ferrero): amplitude error under 0.01 dB at any frequency.
pub const FLAT_TOP_COEFFICIENTS: [f64; 5] = [0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368];

/// A window over a segment of N samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Window {
    /// No window (SciPy's `boxcar`).
    Rectangular,
    /// w_k = 0.5 − 0.5 cos(2πk/N).
    Hann,
    /// Σ_j (−1)^j a_j cos(2πjk/N) with [`FLAT_TOP_COEFFICIENTS`].
    FlatTop,
    /// For the responses of an impact: w_k = exp(−k/(N τ')), falling to
    /// `end_fraction` (in (0, 1]) at the end of the record, so that a response
    /// that has not died away by then does not leak. It adds damping: a mode
    /// of decay rate σ is seen with σ + ln(1/end_fraction)/T, T the record
    /// length (s); the modal extraction takes it off.
    Exponential { end_fraction: f64 },
    /// For the force of an impact: 1 over the first `width_fraction` (in
    /// (0, 1]) of the record, where the hammer's pulse is, 0 after, so that
    /// the force channel's noise between impacts does not count.
    Force { width_fraction: f64 },
}

/// A window whose parameter is outside its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the {window} window's {key} must lie in (0, 1], got {value}")]
pub struct WindowError {
    pub window: &'static str,
    pub key: &'static str,
    pub value: f64,
}

impl Window {
    /// Its name in files and reports (`rectangular`, `hann`, `flat-top`, `exponential`, `force`).
    pub fn name(&self) -> &'static str {
        match self {
            Window::Rectangular => "rectangular",
            Window::Hann => "hann",
            Window::FlatTop => "flat-top",
            Window::Exponential { .. } => "exponential",
            Window::Force { .. } => "force",
        }
    }

    /// `Err` when a parameter is outside (0, 1].
    pub fn check(&self) -> Result<(), WindowError> {
        let (key, value) = match *self {
            Window::Exponential { end_fraction } => ("end_fraction", end_fraction),
            Window::Force { width_fraction } => ("width_fraction", width_fraction),
            _ => return Ok(()),
        };
        if value > 0.0 && value <= 1.0 {
            Ok(())
        } else {
            Err(WindowError {
                window: self.name(),
                key,
                value,
            })
        }
    }

    /// The N coefficients (the parameters checked by [`Window::check`]).
    pub fn coefficients(&self, n: usize) -> Vec<f64> {
        let phase = |k: usize| TAU * k as f64 / n as f64;
        (0..n)
            .map(|k| match *self {
                Window::Rectangular => 1.0,
                Window::Hann => 0.5 - 0.5 * phase(k).cos(),
                Window::FlatTop => FLAT_TOP_COEFFICIENTS
                    .iter()
                    .enumerate()
                    .map(|(j, a)| {
                        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                        sign * a * (j as f64 * phase(k)).cos()
                    })
                    .sum(),
                Window::Exponential { end_fraction } => end_fraction.powf(k as f64 / n as f64),
                Window::Force { width_fraction } => {
                    if (k as f64) < width_fraction * n as f64 {
                        1.0
                    } else {
                        0.0
                    }
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// The periodic Hann window's closed forms: zero at k = 0, one at N/2,
    /// Σw = N/2 and Σw² = 3N/8 (its noise bandwidth 1.5 bins).
    #[test]
    fn hann_has_its_closed_form_sums() {
        let n = 256;
        let w = Window::Hann.coefficients(n);
        assert_abs_diff_eq!(w[0], 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(w[n / 2], 1.0, epsilon = 1e-15);
        assert_abs_diff_eq!(w.iter().sum::<f64>(), n as f64 / 2.0, epsilon = 1e-9);
        assert_abs_diff_eq!(
            w.iter().map(|v| v * v).sum::<f64>(),
            3.0 * n as f64 / 8.0,
            epsilon = 1e-9
        );
    }

    /// The flat-top window peaks at a_0 + a_1 + … + a_4 = 1.000000003 in the
    /// middle, and its mean is a_0 (the coherent gain).
    #[test]
    fn flat_top_peaks_at_one_with_mean_a0() {
        let n = 1000;
        let w = Window::FlatTop.coefficients(n);
        assert_abs_diff_eq!(
            w[n / 2],
            FLAT_TOP_COEFFICIENTS.iter().sum::<f64>(),
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(
            w.iter().sum::<f64>() / n as f64,
            FLAT_TOP_COEFFICIENTS[0],
            epsilon = 1e-12
        );
    }

    /// The exponential window ends at its end fraction (one sample short of
    /// the record's end) and is refused outside (0, 1]; the force window is
    /// one over its width and zero after.
    #[test]
    fn impact_windows_have_their_shapes_and_ranges() {
        let n = 1000;
        let w = Window::Exponential { end_fraction: 0.01 }.coefficients(n);
        assert_abs_diff_eq!(w[0], 1.0);
        assert_abs_diff_eq!(w[n - 1] * 0.01f64.powf(1.0 / n as f64), 0.01, epsilon = 1e-12);
        let force = Window::Force { width_fraction: 0.05 }.coefficients(n);
        assert_eq!(force.iter().filter(|&&v| v == 1.0).count(), 50);
        assert_eq!(force[50], 0.0);
        assert!(Window::Exponential { end_fraction: 0.0 }.check().is_err());
        assert!(Window::Force { width_fraction: 1.5 }.check().is_err());
        assert!(Window::Hann.check().is_ok());
    }
}
