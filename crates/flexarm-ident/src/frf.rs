//! The frequency response function of each response to the input, from the
//! averaged spectra ([`crate::spectra`]), by the three estimators of modal
//! testing, with the ordinary coherence (Figure 5.4):
//!
//! - H1 = G_xy / G_xx: unbiased by noise on the response, biased low by
//!   noise on the force (the usual choice, and the analyser's);
//! - H2 = G_yy / G_yx (G_yx = G_xy*): unbiased by noise on the force, biased
//!   high by noise on the response; better at resonances, where the response
//!   is large and the force small;
//! - Hv: the total-least-squares estimate for equal noise on both, the root
//!   of G_yx H² − (G_yy − G_xx) H − G_xy = 0 between H1 and H2,
//!   H = [G_yy − G_xx + √((G_yy − G_xx)² + 4|G_xy|²)] / (2 G_yx).
//!
//! γ² = |G_xy|² / (G_xx G_yy) = H1 / H2 in [0, 1]: 1 where the response is
//! linear in the force and free of noise. Where the input has no power (or a
//! response none) the FRF and the coherence are undefined: NaN, which
//! reports show as "n/a"; so is the 0 Hz line of segments whose means were
//! removed, which carries only round-off or leakage.

use crate::Complex64;
use crate::spectra::{CrossSpectra, Detrend};
use serde::{Deserialize, Serialize};

/// Which estimator of the FRF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrfEstimator {
    H1,
    H2,
    Hv,
}

impl FrfEstimator {
    /// Its name in files and reports (`h1`, `h2`, `hv`).
    pub fn key(self) -> &'static str {
        match self {
            FrfEstimator::H1 => "h1",
            FrfEstimator::H2 => "h2",
            FrfEstimator::Hv => "hv",
        }
    }

    /// H at one line from G_xx, G_yy and G_xy.
    pub fn estimate(self, gxx: f64, gyy: f64, gxy: Complex64) -> Complex64 {
        let undefined = Complex64::new(f64::NAN, f64::NAN);
        if !(gxx > 0.0 && gyy > 0.0) {
            return undefined;
        }
        match self {
            FrfEstimator::H1 => gxy / gxx,
            FrfEstimator::H2 if gxy.norm_sqr() > 0.0 => gyy / gxy.conj(),
            FrfEstimator::Hv if gxy.norm_sqr() > 0.0 => {
                let difference = gyy - gxx;
                let root = (difference * difference + 4.0 * gxy.norm_sqr()).sqrt();
                (difference + root) / (2.0 * gxy.conj())
            }
            _ => undefined,
        }
    }
}

/// The FRF of one response to the input, with its coherence.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    pub estimator: FrfEstimator,
    /// Segments averaged.
    pub averages: usize,
    pub frequencies_hz: Vec<f64>,
    /// H (response unit per input unit), NaN where undefined.
    pub values: Vec<Complex64>,
    /// γ², NaN where undefined.
    pub coherence: Vec<f64>,
}

impl Frf {
    /// Response `channel`'s FRF from `spectra` by `estimator`.
    pub fn from_spectra(spectra: &CrossSpectra, channel: usize, estimator: FrfEstimator) -> Frf {
        let (gxx, gyy, gxy) = (&spectra.input, &spectra.outputs[channel], &spectra.cross[channel]);
        let defined =
            |k: usize| gxx[k] > 0.0 && gyy[k] > 0.0 && !(k == 0 && spectra.detrend == Detrend::Mean);
        let undefined = Complex64::new(f64::NAN, f64::NAN);
        Frf {
            estimator,
            averages: spectra.averages,
            frequencies_hz: spectra.frequencies_hz.clone(),
            values: (0..gxx.len())
                .map(|k| match defined(k) {
                    true => estimator.estimate(gxx[k], gyy[k], gxy[k]),
                    false => undefined,
                })
                .collect(),
            coherence: (0..gxx.len())
                .map(|k| match defined(k) {
                    true => gxy[k].norm_sqr() / (gxx[k] * gyy[k]),
                    false => f64::NAN,
                })
                .collect(),
        }
    }

    /// The lines up to `max_hz` (an analyser's span).
    pub fn up_to(mut self, max_hz: f64) -> Frf {
        let keep = self
            .frequencies_hz
            .iter()
            .take_while(|&&f| f <= max_hz * (1.0 + 1e-12))
            .count();
        self.frequencies_hz.truncate(keep);
        self.values.truncate(keep);
        self.coherence.truncate(keep);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectra::{WelchSettings, cross_spectra};
    use rand::SeedableRng;
    use rand::rngs::StdRng;
    use rand_distr::{Distribution, Normal};

    /// A response that is the force times a gain g, with white noise on the
    /// force (m, variance σm²) or on the response (n, σn²), both unknown to
    /// the estimators. With σx² the force's variance, the closed forms are:
    /// noise on the response, H1 = g, H2 = g (1 + σn²/(g²σx²)), γ² = g²σx²/(g²σx² + σn²);
    /// noise on the force, H1 = g σx²/(σx² + σm²), H2 = g, γ² = σx²/(σx² + σm²);
    /// Hv lies between H1 and H2. Averaged over 2000 segments of 64 lines:
    /// each holds to 3 % (the estimate's relative scatter, 1/√(2 · 2000 · 64 · 0.375)).
    #[test]
    fn the_estimators_have_their_noise_biases() {
        let (gain, samples) = (2.0, 256 * 1000);
        let mut rng = StdRng::seed_from_u64(5);
        let unit = Normal::new(0.0, 1.0).unwrap();
        let mut draw =
            |sigma: f64| -> Vec<f64> { (0..samples).map(|_| sigma * unit.sample(&mut rng)).collect() };
        let force = draw(1.0);
        let noise = draw(1.0);
        let settings = WelchSettings::hann(128);
        let mean = |frf: &Frf| -> f64 {
            frf.values[1..].iter().map(|h| h.re).sum::<f64>() / (frf.values.len() - 1) as f64
        };
        let mean_coherence =
            |frf: &Frf| -> f64 { frf.coherence[1..].iter().sum::<f64>() / (frf.coherence.len() - 1) as f64 };
        let close = |value: f64, expected: f64, what: &str| {
            assert!(
                (value / expected - 1.0).abs() < 0.03,
                "{what}: {value} against {expected}"
            );
        };
        // Noise on the response.
        let response: Vec<f64> = force.iter().zip(&noise).map(|(x, n)| gain * x + n).collect();
        let spectra = cross_spectra(100.0, &force, &[&response], &settings).unwrap();
        let [h1, h2, hv] =
            [FrfEstimator::H1, FrfEstimator::H2, FrfEstimator::Hv].map(|e| Frf::from_spectra(&spectra, 0, e));
        close(mean(&h1), gain, "H1, noise on the response");
        close(
            mean(&h2),
            gain * (1.0 + 1.0 / (gain * gain)),
            "H2, noise on the response",
        );
        close(
            mean_coherence(&h1),
            gain * gain / (gain * gain + 1.0),
            "γ², noise on the response",
        );
        assert!(mean(&hv) > mean(&h1) && mean(&hv) < mean(&h2));
        // Noise on the force: the measured force is x + m, the response g x.
        let measured: Vec<f64> = force.iter().zip(&noise).map(|(x, m)| x + m).collect();
        let response: Vec<f64> = force.iter().map(|x| gain * x).collect();
        let spectra = cross_spectra(100.0, &measured, &[&response], &settings).unwrap();
        let [h1, h2, hv] =
            [FrfEstimator::H1, FrfEstimator::H2, FrfEstimator::Hv].map(|e| Frf::from_spectra(&spectra, 0, e));
        close(mean(&h1), gain / 2.0, "H1, noise on the force");
        close(mean(&h2), gain, "H2, noise on the force");
        close(mean_coherence(&h2), 0.5, "γ², noise on the force");
        assert!(mean(&hv) > mean(&h1) && mean(&hv) < mean(&h2));
    }

    /// Without noise every estimator gives the response's own transfer
    /// function, and Hv solves its quadratic; where the input has no power
    /// the FRF and the coherence are NaN, not zero.
    #[test]
    fn without_noise_the_estimators_agree_and_no_input_is_undefined() {
        let h = Complex64::new(0.3, -1.7);
        let gxx = 2.5;
        let (gxy, gyy) = (h * gxx, h.norm_sqr() * gxx);
        for estimator in [FrfEstimator::H1, FrfEstimator::H2, FrfEstimator::Hv] {
            let estimate = estimator.estimate(gxx, gyy, gxy);
            assert!((estimate - h).norm() < 1e-14, "{estimator:?}: {estimate}");
        }
        assert!(FrfEstimator::H1.estimate(0.0, 1.0, gxy).re.is_nan());
        let spectra = CrossSpectra {
            sample_rate_hz: 1.0,
            frequencies_hz: vec![0.0],
            averages: 1,
            detrend: Detrend::None,
            input: vec![0.0],
            outputs: vec![vec![1.0]],
            cross: vec![vec![Complex64::new(0.0, 0.0)]],
        };
        assert!(Frf::from_spectra(&spectra, 0, FrfEstimator::H1).coherence[0].is_nan());
    }
}
