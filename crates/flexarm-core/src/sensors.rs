//! The tip accelerometers as the controller sees them (§8.4): the specific
//! force of [`crate::accelerometers`] plus bias and white noise from a seeded
//! generator (every run reproducible), sampled at their own rate and passed
//! through the 1-40 Hz band-pass that removes gravity, bias and drift.

use crate::control::filters::BandPass;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

/// Accelerometer channels: [link-2 tip y, z, link-3 tip y, z].
pub const CHANNELS: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerometerConfig {
    /// 4 kHz on the arm (§8.8).
    pub sample_rate_hz: f64,
    /// Standard deviation of the white noise per sample (m/s²).
    pub noise_std_m_s2: f64,
    /// Constant offsets (m/s²).
    pub bias_m_s2: [f64; CHANNELS],
    /// Pass band (Hz); the thesis used 1-40 Hz.
    pub band_hz: [f64; 2],
    pub seed: u64,
}

impl Default for AccelerometerConfig {
    fn default() -> Self {
        AccelerometerConfig {
            sample_rate_hz: 4000.0,
            noise_std_m_s2: 0.02,
            bias_m_s2: [0.05, -0.03, 0.04, -0.02],
            band_hz: [1.0, 40.0],
            seed: 1,
        }
    }
}

/// The four accelerometers with their noise source and filters (mutable state).
#[derive(Debug, Clone)]
pub struct TipAccelerometers {
    config: AccelerometerConfig,
    rng: StdRng,
    noise: Normal<f64>,
    filters: [BandPass; CHANNELS],
}

impl TipAccelerometers {
    /// `None` if the noise level is negative or not finite, or the band does
    /// not fit below the Nyquist frequency.
    pub fn new(config: AccelerometerConfig) -> Option<Self> {
        let [low, high] = config.band_hz;
        let valid = config.noise_std_m_s2 >= 0.0
            && config.noise_std_m_s2.is_finite()
            && low > 0.0
            && high > low
            && high < 0.5 * config.sample_rate_hz;
        if !valid {
            return None;
        }
        let noise = Normal::new(0.0, config.noise_std_m_s2).ok()?;
        Some(TipAccelerometers {
            rng: StdRng::seed_from_u64(config.seed),
            noise,
            filters: [BandPass::new(low, high, config.sample_rate_hz); CHANNELS],
            config,
        })
    }

    pub fn config(&self) -> &AccelerometerConfig {
        &self.config
    }

    /// One sample: the true specific force in, the filtered reading out (m/s²).
    pub fn sample(&mut self, specific_force_m_s2: &[f64; CHANNELS]) -> [f64; CHANNELS] {
        std::array::from_fn(|c| {
            let raw = specific_force_m_s2[c] + self.config.bias_m_s2[c] + self.noise.sample(&mut self.rng);
            self.filters[c].update(raw)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Same seed, same readings; another seed, other readings; and a constant
    /// input (gravity plus bias) is filtered away, leaving noise of about the
    /// filter's noise bandwidth.
    #[test]
    fn readings_are_reproducible_and_lose_their_dc() {
        let config = AccelerometerConfig::default();
        let (mut a, mut b) = (
            TipAccelerometers::new(config).unwrap(),
            TipAccelerometers::new(config).unwrap(),
        );
        let mut c = TipAccelerometers::new(AccelerometerConfig { seed: 2, ..config }).unwrap();
        let gravity = [9.81, 0.0, 9.7, 0.1];
        let mut sum_sq = 0.0;
        let mut differs = false;
        let n = 40_000;
        let mut last = [0.0; CHANNELS];
        for k in 0..n {
            let (ra, rb, rc) = (a.sample(&gravity), b.sample(&gravity), c.sample(&gravity));
            assert_eq!(ra, rb);
            differs |= ra != rc;
            if k > n / 2 {
                sum_sq += ra[0] * ra[0];
            }
            last = ra;
        }
        assert!(differs);
        // White noise of σ through the filter: variance σ² (2/fs) ∫₀^{fs/2} |H(f)|² df,
        // integrated from the filter's frequency response (|H| is negligible past 500 Hz).
        let rms = (sum_sq / (n / 2 - 1) as f64).sqrt();
        let fs = config.sample_rate_hz;
        let filter = BandPass::new(1.0, 40.0, fs);
        let df = 0.005;
        let power: f64 = (0..100_000)
            .map(|i| filter.gain((i as f64 + 0.5) * df, fs).powi(2) * df)
            .sum();
        let expected = config.noise_std_m_s2 * (2.0 / fs * power).sqrt();
        // 20 000 correlated samples (about 200 independent ones): ±5 % on the rms.
        approx::assert_relative_eq!(rms, expected, max_relative = 0.15);
        assert!(
            last.iter().all(|v| v.abs() < 10.0 * expected),
            "DC left: {last:?}"
        );
        assert!(
            TipAccelerometers::new(AccelerometerConfig {
                noise_std_m_s2: -1.0,
                ..config
            })
            .is_none()
        );
    }
}
