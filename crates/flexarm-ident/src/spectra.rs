//! Welch-averaged auto and cross spectral densities of an input (the force)
//! and any number of responses (the accelerometers), as a spectrum analyser
//! gives them for a modal test (§5.1.2), and the analyser's settings there
//! as a preset ([`AnalyserPreset::thesis`]).
//!
//! The record is cut into segments of N samples, each `overlap_samples`
//! into the last; each segment has its mean removed (optionally), is
//! windowed and transformed (realfft); the products X*·Y are averaged over
//! the segments. Scaling as SciPy's `welch`/`csd` with `scaling="density"`:
//! G = 2 E[X* Y] / (fs Σw²) for 0 < f < fs/2, without the 2 at 0 and at
//! fs/2, so that ∫ G_xx df is the variance of x (Parseval).

use crate::Complex64;
use crate::window::{Window, WindowError};
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Most samples in one segment (2^22: over an hour at 1 kHz).
pub const MAX_SEGMENT_SAMPLES: usize = 1 << 22;

/// What each segment has removed before it is windowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Detrend {
    None,
    /// The segment's mean (SciPy's `detrend="constant"`, its default).
    Mean,
}

/// How a record is cut and weighted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchSettings {
    /// N, samples per segment: the resolution is fs/N.
    pub segment_samples: usize,
    /// Samples each segment shares with the one before (below N).
    pub overlap_samples: usize,
    pub window: Window,
    pub detrend: Detrend,
}

impl WelchSettings {
    /// SciPy's defaults for a segment of `segment_samples`: Hann, half overlap, mean removed.
    pub fn hann(segment_samples: usize) -> Self {
        WelchSettings {
            segment_samples,
            overlap_samples: segment_samples / 2,
            window: Window::Hann,
            detrend: Detrend::Mean,
        }
    }
}

/// Spectra that cannot be estimated as asked.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpectralError {
    #[error("the sample rate must be positive and finite, got {0} Hz")]
    SampleRate(f64),
    #[error("a segment of {0} samples: it must have from 2 to {MAX_SEGMENT_SAMPLES}")]
    SegmentSize(usize),
    #[error("an overlap of {overlap} samples must be below the segment's {segment}")]
    Overlap { overlap: usize, segment: usize },
    #[error("response {channel} has {given} samples, the input {expected}")]
    LengthMismatch {
        channel: usize,
        given: usize,
        expected: usize,
    },
    #[error("the record of {samples} samples is shorter than one segment of {segment}")]
    RecordTooShort { samples: usize, segment: usize },
    #[error("{channel}: sample {index} is not finite ({value})")]
    NotFinite {
        channel: String,
        index: usize,
        value: f64,
    },
    #[error("{channel}: its spectral density overflows (samples too large to square in f64)")]
    Overflow { channel: String },
    #[error("the span of {span_hz} Hz is above the Nyquist frequency of {nyquist_hz} Hz")]
    SpanAboveNyquist { span_hz: f64, nyquist_hz: f64 },
    #[error(transparent)]
    Window(#[from] WindowError),
}

/// One-sided spectral densities of an input x and responses y_c (unit²/Hz),
/// at `frequencies_hz`.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    pub sample_rate_hz: f64,
    /// 0, fs/N, …, up to fs/2.
    pub frequencies_hz: Vec<f64>,
    /// Segments averaged.
    pub averages: usize,
    /// What each segment had removed: with its mean, the 0 Hz line holds
    /// only round-off (or leakage from the lines beside it).
    pub detrend: Detrend,
    /// G_xx.
    pub input: Vec<f64>,
    /// G_yy per response.
    pub outputs: Vec<Vec<f64>>,
    /// G_xy = E[X* Y] per response (scaled as the densities).
    pub cross: Vec<Vec<Complex64>>,
}

/// The spectra of `input` and `responses` sampled at `sample_rate_hz`.
pub fn cross_spectra(
    sample_rate_hz: f64,
    input: &[f64],
    responses: &[&[f64]],
    settings: &WelchSettings,
) -> Result<CrossSpectra, SpectralError> {
    let n = settings.segment_samples;
    check(sample_rate_hz, input, responses, settings)?;
    let step = n - settings.overlap_samples;
    let window = settings.window.coefficients(n);
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let bins = n / 2 + 1;
    let mut segment = fft.make_input_vec();
    let mut scratch = fft.make_scratch_vec();
    let mut x_spectrum = fft.make_output_vec();
    let mut y_spectrum = fft.make_output_vec();
    let mut transform = |signal: &[f64], out: &mut Vec<Complex64>| {
        segment.copy_from_slice(signal);
        if settings.detrend == Detrend::Mean {
            let mean = segment.iter().sum::<f64>() / n as f64;
            segment.iter_mut().for_each(|v| *v -= mean);
        }
        for (v, w) in segment.iter_mut().zip(&window) {
            *v *= w;
        }
        fft.process_with_scratch(&mut segment, out, &mut scratch)
            .expect("the buffers are the plan's own");
    };
    let mut gxx = vec![0.0; bins];
    let mut gyy = vec![vec![0.0; bins]; responses.len()];
    let mut gxy = vec![vec![Complex64::new(0.0, 0.0); bins]; responses.len()];
    let averages = (input.len() - n) / step + 1;
    for start in (0..averages).map(|k| k * step) {
        transform(&input[start..start + n], &mut x_spectrum);
        for (g, x) in gxx.iter_mut().zip(&x_spectrum) {
            *g += x.norm_sqr();
        }
        for (c, response) in responses.iter().enumerate() {
            transform(&response[start..start + n], &mut y_spectrum);
            for k in 0..bins {
                let (x, y) = (x_spectrum[k], y_spectrum[k]);
                gyy[c][k] += y.norm_sqr();
                gxy[c][k] += x.conj() * y;
            }
        }
    }
    // Density scaling, the one-sided doubling, and the mean over segments.
    let power: f64 = window.iter().map(|w| w * w).sum();
    let scale = |k: usize| {
        let one_sided = if k == 0 || (n.is_multiple_of(2) && k == bins - 1) {
            1.0
        } else {
            2.0
        };
        one_sided / (sample_rate_hz * power * averages as f64)
    };
    for k in 0..bins {
        let s = scale(k);
        gxx[k] *= s;
        for c in 0..responses.len() {
            gyy[c][k] *= s;
            gxy[c][k] *= s;
        }
    }
    // Finite samples can still square beyond f64 (|x| above about 1e154).
    let channels = std::iter::once(("the input".to_string(), &gxx))
        .chain(gyy.iter().enumerate().map(|(c, g)| (format!("response {c}"), g)));
    for (channel, g) in channels {
        if g.iter().any(|v| !v.is_finite()) {
            return Err(SpectralError::Overflow { channel });
        }
    }
    Ok(CrossSpectra {
        sample_rate_hz,
        frequencies_hz: (0..bins).map(|k| k as f64 * sample_rate_hz / n as f64).collect(),
        averages,
        detrend: settings.detrend,
        input: gxx,
        outputs: gyy,
        cross: gxy,
    })
}

/// The power spectral density of one signal: [`cross_spectra`] without responses.
pub fn welch(
    sample_rate_hz: f64,
    signal: &[f64],
    settings: &WelchSettings,
) -> Result<(Vec<f64>, Vec<f64>), SpectralError> {
    let spectra = cross_spectra(sample_rate_hz, signal, &[], settings)?;
    Ok((spectra.frequencies_hz, spectra.input))
}

fn check(
    sample_rate_hz: f64,
    input: &[f64],
    responses: &[&[f64]],
    settings: &WelchSettings,
) -> Result<(), SpectralError> {
    let n = settings.segment_samples;
    if !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
        return Err(SpectralError::SampleRate(sample_rate_hz));
    }
    if !(2..=MAX_SEGMENT_SAMPLES).contains(&n) {
        return Err(SpectralError::SegmentSize(n));
    }
    if settings.overlap_samples >= n {
        return Err(SpectralError::Overlap {
            overlap: settings.overlap_samples,
            segment: n,
        });
    }
    settings.window.check()?;
    if input.len() < n {
        return Err(SpectralError::RecordTooShort {
            samples: input.len(),
            segment: n,
        });
    }
    for (c, response) in responses.iter().enumerate() {
        if response.len() != input.len() {
            return Err(SpectralError::LengthMismatch {
                channel: c,
                given: response.len(),
                expected: input.len(),
            });
        }
    }
    let channels = std::iter::once(("the input".to_string(), input)).chain(
        responses
            .iter()
            .enumerate()
            .map(|(c, r)| (format!("response {c}"), *r)),
    );
    for (channel, signal) in channels {
        if let Some((index, &value)) = signal.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SpectralError::NotFinite {
                channel,
                index,
                value,
            });
        }
    }
    Ok(())
}

/// A spectrum analyser's settings in its own terms: lines over a span, a
/// number of averages (records without overlap), a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnalyserPreset {
    /// Frequency lines shown over the span (the resolution is span / lines).
    pub lines: usize,
    pub span_hz: f64,
    /// Records averaged.
    pub averages: usize,
    pub window: Window,
}

impl AnalyserPreset {
    /// The HP 35665 of §5.1.2: 400 lines over 0-100 Hz, a resolution of
    /// 0.25 Hz over 4 s records; Hann for the random excitation; 32
    /// averages, the most the thesis took (10 sufficed near the end-effector).
    pub const fn thesis() -> Self {
        AnalyserPreset {
            lines: 400,
            span_hz: 100.0,
            averages: 32,
            window: Window::Hann,
        }
    }

    /// Δf = span / lines (Hz).
    pub fn resolution_hz(&self) -> f64 {
        self.span_hz / self.lines as f64
    }

    /// One record, 1/Δf (s).
    pub fn record_s(&self) -> f64 {
        1.0 / self.resolution_hz()
    }

    /// The Welch settings at `sample_rate_hz`: one record per segment, no
    /// overlap, the mean removed; `Err` when the span is above Nyquist.
    pub fn settings(&self, sample_rate_hz: f64) -> Result<WelchSettings, SpectralError> {
        if !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
            return Err(SpectralError::SampleRate(sample_rate_hz));
        }
        if self.span_hz > sample_rate_hz / 2.0 {
            return Err(SpectralError::SpanAboveNyquist {
                span_hz: self.span_hz,
                nyquist_hz: sample_rate_hz / 2.0,
            });
        }
        Ok(WelchSettings {
            segment_samples: (sample_rate_hz * self.record_s()).round() as usize,
            overlap_samples: 0,
            window: self.window,
            detrend: Detrend::Mean,
        })
    }

    /// Samples of the whole measurement at `sample_rate_hz`: `averages` records.
    pub fn samples(&self, sample_rate_hz: f64) -> usize {
        (sample_rate_hz * self.record_s()).round() as usize * self.averages
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parseval: for any window and segment length, ∫ G_xx df over 0..fs/2 of
    /// a signal whose segments hold whole periods of a tone equals its mean
    /// square; for a tone of amplitude A at a bin centre the rectangular
    /// window puts A²/2 / Δf into that bin alone.
    #[test]
    fn a_tone_at_a_bin_centre_has_its_power_in_that_bin() {
        let (fs, n) = (256.0, 256);
        let amplitude = 3.0;
        let signal: Vec<f64> = (0..4 * n)
            .map(|k| amplitude * (std::f64::consts::TAU * 20.0 * k as f64 / fs).sin())
            .collect();
        let settings = WelchSettings {
            segment_samples: n,
            overlap_samples: 0,
            window: Window::Rectangular,
            detrend: Detrend::None,
        };
        let (f, psd) = welch(fs, &signal, &settings).unwrap();
        let df = f[1] - f[0];
        approx::assert_relative_eq!(psd[20] * df, amplitude * amplitude / 2.0, max_relative = 1e-12);
        let elsewhere: f64 = psd
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != 20)
            .map(|(_, p)| p)
            .sum();
        assert!(elsewhere * df < 1e-20, "{elsewhere}");
        let hann = welch(fs, &signal, &WelchSettings::hann(n)).unwrap().1;
        approx::assert_relative_eq!(
            hann.iter().sum::<f64>() * df,
            amplitude * amplitude / 2.0,
            max_relative = 1e-12
        );
    }

    /// The preset of §5.1.2 at the analyser's own 2.56 × span: 1024-sample
    /// records of 4 s, 0.25 Hz apart; at 1 kHz, 4000 samples; refused when
    /// the span is above Nyquist; every bad input is refused with its reason.
    #[test]
    fn the_thesis_preset_and_the_checks() {
        let preset = AnalyserPreset::thesis();
        assert_eq!(preset.settings(256.0).unwrap().segment_samples, 1024);
        assert_eq!(preset.settings(1000.0).unwrap().segment_samples, 4000);
        assert_eq!(preset.samples(1000.0), 128_000);
        assert!(matches!(
            preset.settings(150.0),
            Err(SpectralError::SpanAboveNyquist { .. })
        ));
        let settings = WelchSettings::hann(8);
        let short = [0.0; 4];
        assert!(matches!(
            cross_spectra(10.0, &short, &[], &settings),
            Err(SpectralError::RecordTooShort { .. })
        ));
        let x = [1.0; 16];
        let bad = [
            1.0,
            f64::NAN,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
        ];
        let err = cross_spectra(10.0, &x, &[&bad], &settings).unwrap_err();
        assert_eq!(err.to_string(), "response 0: sample 1 is not finite (NaN)");
        assert!(matches!(
            cross_spectra(10.0, &x, &[&short], &settings),
            Err(SpectralError::LengthMismatch { .. })
        ));
        let overlap = WelchSettings {
            overlap_samples: 8,
            ..settings
        };
        assert!(matches!(
            cross_spectra(10.0, &x, &[], &overlap),
            Err(SpectralError::Overlap { .. })
        ));
        assert!(matches!(
            cross_spectra(0.0, &x, &[], &settings),
            Err(SpectralError::SampleRate(_))
        ));
        let mut huge = [1.0; 16];
        huge[3] = 1e300;
        let err = cross_spectra(10.0, &x, &[&huge], &settings).unwrap_err();
        assert_eq!(
            err.to_string(),
            "response 0: its spectral density overflows (samples too large to square in f64)"
        );
    }
}
