//! The tip accelerometers as the controller sees them (§8.4): the specific
//! force of [`flexarm_model::accelerometers`] plus bias and white noise from a seeded
//! generator (every run reproducible), sampled at their own rate and passed
//! through the 1-40 Hz band-pass that removes gravity, bias and drift.

use flexarm_control::filters::BandPass;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

pub use flexarm_model::accelerometers::CHANNELS;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AccelerometerConfig {
    /// 4 kHz on the arm (§8.8).
    pub sample_rate_hz: f64,
    /// Standard deviation of the white noise per sample (m/s²).
    pub noise_std_m_s2: f64,
    /// Constant offsets (m/s²) of the thesis' four channels [a2y, a2z, a3y,
    /// a3z]; on an arm with more sensed links the further channels have none.
    pub bias_m_s2: [f64; CHANNELS],
    /// Pass band (Hz); the thesis used 1-40 Hz.
    pub band_hz: [f64; 2],
    pub seed: u64,
    /// A sensor that goes dead during the run (the hazard of §12.2.4).
    pub disconnection: Option<Disconnection>,
}

/// From `at_time_s` on, channel `channel` ([a2y, a2z, a3y, a3z] order) reads
/// zero volts: no signal, no bias, no noise; the band-pass still filters it,
/// so the controller sees the drop of the gravity reading as a transient.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Disconnection {
    pub channel: usize,
    pub at_time_s: f64,
}

impl Default for AccelerometerConfig {
    fn default() -> Self {
        AccelerometerConfig {
            sample_rate_hz: 4000.0,
            noise_std_m_s2: 0.02,
            bias_m_s2: [0.05, -0.03, 0.04, -0.02],
            band_hz: [1.0, 40.0],
            seed: 1,
            disconnection: None,
        }
    }
}

/// The tip accelerometers, one channel per sensed direction (y and z of each
/// sensed link tip), with their noise source and filters (mutable state).
#[derive(Debug, Clone)]
pub struct TipAccelerometers {
    config: AccelerometerConfig,
    rng: StdRng,
    noise: Normal<f64>,
    filters: Vec<BandPass>,
}

impl TipAccelerometers {
    /// `channels` accelerometers (the arm's [`flexarm_model::arm::Dims::tip_channels`]);
    /// `None` if the noise level is negative or not finite, the band does
    /// not fit below the Nyquist frequency, or the disconnected channel does not exist.
    pub fn new(config: AccelerometerConfig, channels: usize) -> Option<Self> {
        let [low, high] = config.band_hz;
        let valid = config.disconnection.is_none_or(|d| d.channel < channels)
            && config.noise_std_m_s2 >= 0.0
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
            filters: vec![BandPass::new(low, high, config.sample_rate_hz); channels],
            config,
        })
    }

    pub fn config(&self) -> &AccelerometerConfig {
        &self.config
    }

    /// Puts the filters in the steady state of the sensors at rest under
    /// `specific_force_m_s2` (bias included, no noise): the sensors have been on
    /// long before the controller starts, so there is no start-up transient.
    pub fn settle(&mut self, specific_force_m_s2: &[f64]) {
        let mut rest = vec![0.0; self.filters.len()];
        self.rest_reading_into(specific_force_m_s2, &mut rest);
        for (filter, rest) in self.filters.iter_mut().zip(rest) {
            filter.settle(rest);
        }
    }

    /// One sample at `time_s`: the true specific force in, the sensors' raw
    /// output (bias and noise added, m/s²) into `raw_m_s2` and the filtered
    /// reading into `reading_m_s2` (m/s², one per channel); no allocation.
    pub fn sample_into(
        &mut self,
        time_s: f64,
        specific_force_m_s2: &[f64],
        raw_m_s2: &mut [f64],
        reading_m_s2: &mut [f64],
    ) {
        let dead = self
            .config
            .disconnection
            .filter(|d| time_s >= d.at_time_s)
            .map(|d| d.channel);
        for c in 0..self.filters.len() {
            let noise = self.noise.sample(&mut self.rng);
            raw_m_s2[c] = if dead == Some(c) {
                0.0
            } else {
                specific_force_m_s2[c] + self.bias_m_s2(c) + noise
            };
            reading_m_s2[c] = self.filters[c].update(raw_m_s2[c]);
        }
    }

    /// What the sensors read at rest under `specific_force_m_s2` (bias
    /// included, no noise): the value [`TipAccelerometers::settle`] settles
    /// the filters on, into `rest_m_s2`.
    pub fn rest_reading_into(&self, specific_force_m_s2: &[f64], rest_m_s2: &mut [f64]) {
        for (c, rest) in rest_m_s2.iter_mut().enumerate() {
            *rest = specific_force_m_s2[c] + self.bias_m_s2(c);
        }
    }

    /// Channel `c`'s bias: the configured one on the first four channels.
    fn bias_m_s2(&self, c: usize) -> f64 {
        self.config.bias_m_s2.get(c).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis' four channels at once.
    fn sample(sensors: &mut TipAccelerometers, time_s: f64, force: &[f64; CHANNELS]) -> [f64; CHANNELS] {
        let (mut raw, mut out) = ([0.0; CHANNELS], [0.0; CHANNELS]);
        sensors.sample_into(time_s, force, &mut raw, &mut out);
        out
    }

    /// Same seed, same readings; another seed, other readings; and a constant
    /// input (gravity plus bias) is filtered away, leaving noise of about the
    /// filter's noise bandwidth.
    #[test]
    fn readings_are_reproducible_and_lose_their_dc() {
        let config = AccelerometerConfig::default();
        let (mut a, mut b) = (
            TipAccelerometers::new(config, CHANNELS).unwrap(),
            TipAccelerometers::new(config, CHANNELS).unwrap(),
        );
        let mut c = TipAccelerometers::new(AccelerometerConfig { seed: 2, ..config }, CHANNELS).unwrap();
        let gravity = [9.81, 0.0, 9.7, 0.1];
        let mut sum_sq = 0.0;
        let mut differs = false;
        let n = 40_000;
        let mut last = [0.0; CHANNELS];
        for k in 0..n {
            let (ra, rb, rc) = (
                sample(&mut a, 0.0, &gravity),
                sample(&mut b, 0.0, &gravity),
                sample(&mut c, 0.0, &gravity),
            );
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
            TipAccelerometers::new(
                AccelerometerConfig {
                    noise_std_m_s2: -1.0,
                    ..config
                },
                CHANNELS
            )
            .is_none()
        );
    }

    /// A disconnected channel falls from its reading to zero through the
    /// band-pass (a decaying transient, as a controller would see it) while
    /// the others keep reading; before the disconnection nothing changes.
    #[test]
    fn a_disconnected_channel_decays_to_zero_and_the_others_carry_on() {
        let quiet = AccelerometerConfig {
            noise_std_m_s2: 0.0,
            bias_m_s2: [0.0; CHANNELS],
            ..AccelerometerConfig::default()
        };
        let cut = AccelerometerConfig {
            disconnection: Some(Disconnection {
                channel: 3,
                at_time_s: 1.0,
            }),
            ..quiet
        };
        let (mut intact, mut broken) = (
            TipAccelerometers::new(quiet, CHANNELS).unwrap(),
            TipAccelerometers::new(cut, CHANNELS).unwrap(),
        );
        let dt = 1.0 / quiet.sample_rate_hz;
        let force = |t: f64| [9.81, 0.2 * (9.0 * t).sin(), 9.7, 0.3 * (17.0 * t).sin()];
        let mut peak_after_cut: f64 = 0.0;
        let mut filter = BandPass::new(1.0, 40.0, quiet.sample_rate_hz);
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let (a, b) = (
                sample(&mut intact, t, &force(t)),
                sample(&mut broken, t, &force(t)),
            );
            assert_eq!(&a[..3], &b[..3]);
            // The broken channel is the band-pass of the signal switched to zero at 1 s.
            let expected = filter.update(if t >= 1.0 { 0.0 } else { force(t)[3] });
            assert_eq!(b[3], expected);
            if t < 1.0 {
                assert_eq!(a[3], b[3]);
            } else {
                peak_after_cut = peak_after_cut.max(b[3].abs());
            }
        }
        assert!(peak_after_cut > 0.0);
        assert!(
            TipAccelerometers::new(
                AccelerometerConfig {
                    disconnection: Some(Disconnection {
                        channel: 4,
                        at_time_s: 0.0
                    }),
                    ..quiet
                },
                CHANNELS
            )
            .is_none()
        );
    }
}
