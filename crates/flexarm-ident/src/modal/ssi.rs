//! Covariance-driven stochastic subspace identification (SSI-cov; Peeters
//! and De Roeck, 1999): modes from the responses alone, when no force was
//! measured (an arm excited by its own motion, by the wind of a fan, by a
//! hand).
//!
//! The responses are first decimated (a Hann-windowed sinc low-pass, then
//! every q-th sample) so that the lags span the slow modes. Their output
//! correlations R_i = E[y_{k+i} y_kᵀ] (unbiased: each lag's sum over its
//! N − i products, as a 1/N estimate would damp R_i by 1 − i/N and add
//! 1/(ωT) to every ζ) fill the block Toeplitz matrix T = [R_{s+p+a−b}]
//! (a, b = 0..p−1), which factors as O A^s Γ: O is the observability matrix
//! of the stochastic state-space model. The first lag s + 1 lies beyond the
//! low-pass's own correlation (s = 16 decimated samples for q > 1, 0
//! without decimation): the broadband part of the responses — the white
//! measurement noise, and the force's direct share of an acceleration —
//! is correlated over lags −s..s by the filter and is not of the modal form
//! C A^{i−1} G there (without decimation it sits at lag 0 only). For each
//! model order n, the SVD's first n singular triplets give O = U_n S_n^½;
//! its shift structure gives the state matrix A = O_↑⁺ O_↓ and the output
//! matrix C = O's first block row; A's eigenvalues μ the poles λ = fs' ln μ,
//! and C times its eigenvectors the mode shapes. The orders form a
//! stabilisation diagram ([`StabilisationDiagram`], the same as LSCF's).
//!
//! The scatter of an output-only estimate is set by the record length: the
//! force is unknown, so each mode is a narrow-band random process whose
//! decay rate ζω is seen through T seconds of it. The Cramér-Rao bound of
//! one such mode (a complex Ornstein-Uhlenbeck process) is var(ζω) = ζω/T,
//! the same for its damped frequency: relative spreads of 1/√(ζωT) on ζ and
//! ζ/√(ζωT) on f. The `ssi_scatter` example measures this estimator's
//! spread over seeds against it: on the sample model (5, 12, 31 Hz; 2, 1.5,
//! 1 %) 1.0-2.0 times the bound on damping at 60 s to 6 h, with means
//! within their standard errors of the truth (no bias to 0.3 % of ζ at
//! 6 h). Starting the lags at 1 instead of s + 1 made no difference there
//! that the seeds could show, at 40 dB and at 0 dB; the later start is
//! kept because it is exact.

use super::lscf::{Pole, StabilisationDiagram, StabilityTolerances, mark_stability};
use crate::Complex64;
use flexarm_linear::Mat;
use flexarm_linear::analysis::try_eigenvalues;
use nalgebra::DMatrix;
use realfft::RealFftPlanner;
use std::f64::consts::PI;
use thiserror::Error;

/// Most block rows (the Toeplitz matrix is p·channels square).
pub const MAX_BLOCK_ROWS: usize = 200;

/// Most decimation.
pub const MAX_DECIMATION: usize = 1000;

/// Sweeps allowed to each SVD (nalgebra's implicit-shift QR) before it is
/// reported as not converging.
const SVD_SWEEPS: usize = 10_000;

/// The half-length of the decimating low-pass in decimated samples: it has
/// 2·8q + 1 taps, so it correlates white content over ±16 decimated lags.
const FILTER_HALF_LENGTH: usize = 8;

/// How the responses are analysed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsiSettings {
    /// q: every q-th sample is kept after the low-pass (1: none).
    pub decimation: usize,
    /// p: block rows of the Toeplitz matrix (2p − 1 lags of the decimated
    /// signals). The lags should span a period of the lowest mode or more:
    /// at 200 Hz, 40 rows span lags 17-95, 0.4-2.4 periods of a 5 Hz mode;
    /// twice as many rows (decimated to 250 Hz, 40 and 80 rows tried at
    /// 240 s and 1200 s) did not narrow the scatter on the sample model.
    pub block_rows: usize,
    /// The model orders of the diagram, LO..=HI (at most p · channels); the even ones are used.
    pub orders: [usize; 2],
    /// The band of the poles kept (Hz).
    pub band_hz: [f64; 2],
}

impl SsiSettings {
    /// The lags the Toeplitz matrix starts after (module docs): 0 without
    /// decimation, the low-pass's reach otherwise.
    pub fn skipped_lags(&self) -> usize {
        if self.decimation == 1 {
            0
        } else {
            2 * FILTER_HALF_LENGTH
        }
    }
}

/// The diagram and the shapes of the highest order's poles.
#[derive(Debug, Clone, PartialEq)]
pub struct SsiResult {
    pub diagram: StabilisationDiagram,
    /// The highest order's poles in the band with their shapes over the channels.
    pub modes: Vec<(Pole, Vec<Complex64>)>,
}

impl SsiResult {
    /// The highest order's poles that were stable at the `consecutive`
    /// orders below it ([`StabilisationDiagram::stable_poles`]), with their shapes.
    pub fn stable_modes(
        &self,
        consecutive: usize,
        tolerances: StabilityTolerances,
    ) -> Vec<(Pole, Vec<Complex64>)> {
        let stable = self.diagram.stable_poles(consecutive, tolerances);
        self.modes
            .iter()
            .filter(|(pole, _)| stable.contains(pole))
            .cloned()
            .collect()
    }
}

/// An identification that cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SsiError {
    #[error("{0} responses: SSI needs one at least")]
    NoResponses(usize),
    #[error("the responses have {given} and {expected} samples")]
    Lengths { given: usize, expected: usize },
    #[error("response {channel} has a non-finite sample")]
    NonFinite { channel: usize },
    #[error(
        "decimation {decimation} and {block_rows} block rows: they must be at least 1 and 2, and at most {MAX_DECIMATION} and {MAX_BLOCK_ROWS}"
    )]
    Settings { decimation: usize, block_rows: usize },
    #[error(
        "model orders {min}..={max}: they must satisfy 2 <= min <= max <= {limit} (block rows × channels)"
    )]
    Orders { min: usize, max: usize, limit: usize },
    #[error("the band {0:?} Hz must be finite and ascending")]
    Band([f64; 2]),
    #[error(
        "{samples} samples after decimation are too few for lags up to {lags} (four times as many needed)"
    )]
    TooShort { samples: usize, lags: usize },
    #[error("the sample rate must be positive and finite, got {0} Hz")]
    SampleRate(f64),
    #[error("the SVD of the {what} did not converge within {SVD_SWEEPS} sweeps")]
    Svd { what: String },
    #[error("the state matrix of order {order}: {reason}")]
    StateMatrix { order: usize, reason: String },
}

/// Low-pass, then every q-th sample: a Hann-windowed sinc of 2·8q + 1 taps
/// with unit gain at 0 Hz, half the amplitude at 0.8 of the new Nyquist
/// frequency, flat to 0.2 % up to 0.6 of it (0.3 fs/q) and below 1 % from
/// the new Nyquist frequency on. Its phase is zero (the taps are symmetric
/// and the output is centred), and being one filter on every channel it
/// moves no pole.
fn decimate(signal: &[f64], q: usize) -> Vec<f64> {
    if q == 1 {
        return signal.to_vec();
    }
    let half = FILTER_HALF_LENGTH * q;
    let cutoff = 0.8 / q as f64; // of the old Nyquist frequency
    let taps: Vec<f64> = (0..=2 * half)
        .map(|i| {
            let x = i as f64 - half as f64;
            let sinc = if x == 0.0 {
                cutoff
            } else {
                (PI * cutoff * x).sin() / (PI * x)
            };
            sinc * (0.5 + 0.5 * (PI * x / (half as f64 + 1.0)).cos())
        })
        .collect();
    let gain: f64 = taps.iter().sum();
    let taps: Vec<f64> = taps.iter().map(|t| t / gain).collect();
    (half..signal.len().saturating_sub(half))
        .step_by(q)
        .map(|k| {
            taps.iter()
                .zip(&signal[k - half..=k + half])
                .map(|(t, x)| t * x)
                .sum::<f64>()
        })
        .collect()
}

/// The unbiased correlations R_i[a][b] = Σ_k x_a[k+i] x_b[k] / (N − i),
/// i = 0..lags, of equally long `signals`: by FFT over blocks (each block's
/// x_b zero-padded against x_a over the block and the next `lags` samples,
/// so the circular products are the linear ones), the cross-spectra summed
/// over the blocks and transformed back once per pair.
fn correlations(signals: &[Vec<f64>], lags: usize) -> Vec<Mat> {
    let l = signals.len();
    let samples = signals[0].len();
    let block = (4 * lags).next_power_of_two().max(256);
    let length = 2 * block; // > block + lags: no product wraps around

    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(length);
    let inverse = planner.plan_fft_inverse(length);
    let bins = length / 2 + 1;
    let zero = Complex64::new(0.0, 0.0);
    let mut sums = vec![vec![zero; bins]; l * l];
    let mut buffer = forward.make_input_vec();
    let mut scratch = forward.make_scratch_vec();
    let mut heads = vec![vec![zero; bins]; l];
    let mut spans = vec![vec![zero; bins]; l];
    for start in (0..samples).step_by(block) {
        for (c, signal) in signals.iter().enumerate() {
            // The block alone (x_b) and the block with the lags after it (x_a).
            for (span, out) in [(block, &mut heads[c]), (block + lags, &mut spans[c])] {
                let end = (start + span).min(samples);
                buffer.fill(0.0);
                buffer[..end - start].copy_from_slice(&signal[start..end]);
                forward
                    .process_with_scratch(&mut buffer, out, &mut scratch)
                    .expect("the buffers are the plan's own");
            }
        }
        for a in 0..l {
            for b in 0..l {
                for ((s, x), y) in sums[a * l + b].iter_mut().zip(&spans[a]).zip(&heads[b]) {
                    *s += x * y.conj();
                }
            }
        }
    }
    let mut scratch = inverse.make_scratch_vec();
    let mut values = vec![vec![0.0; lags + 1]; l * l];
    for (sum, value) in sums.iter_mut().zip(&mut values) {
        // The DC and Nyquist bins of a real signal's spectrum are real.
        sum[0].im = 0.0;
        sum[bins - 1].im = 0.0;
        inverse
            .process_with_scratch(sum, &mut buffer, &mut scratch)
            .expect("the buffers are the plan's own");
        for (i, v) in value.iter_mut().enumerate() {
            *v = buffer[i] / (length * (samples - i)) as f64;
        }
    }
    (0..=lags)
        .map(|i| Mat::from_fn(l, l, |a, b| values[a * l + b][i]))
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
    if let Some(channel) = responses.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
        return Err(SsiError::NonFinite { channel });
    }
    if !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
        return Err(SsiError::SampleRate(sample_rate_hz));
    }
    let (q, p) = (settings.decimation, settings.block_rows);
    if !(1..=MAX_DECIMATION).contains(&q) || !(2..=MAX_BLOCK_ROWS).contains(&p) {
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
    let band = settings.band_hz;
    if !(band[0].is_finite() && band[1].is_finite() && band[0] < band[1]) {
        return Err(SsiError::Band(band));
    }
    let signals: Vec<Vec<f64>> = responses.iter().map(|r| decimate(r, q)).collect();
    let fs = sample_rate_hz / q as f64;
    let samples = signals[0].len();
    let skip = settings.skipped_lags();
    let lags = skip + 2 * p - 1;
    if samples < 4 * lags {
        return Err(SsiError::TooShort { samples, lags });
    }
    let r = correlations(&signals, lags);
    let mut toeplitz = Mat::zeros(p * l, p * l);
    for a in 0..p {
        for b in 0..p {
            toeplitz
                .view_mut((a * l, b * l), (l, l))
                .copy_from(&r[skip + p + a - b]);
        }
    }
    let svd = toeplitz
        .try_svd(true, false, f64::EPSILON, SVD_SWEEPS)
        .ok_or_else(|| SsiError::Svd {
            what: "block Toeplitz matrix".into(),
        })?;
    let u = svd.u.expect("asked for U");
    let singular = svd.singular_values;
    let mut orders = Vec::new();
    let mut previous: Vec<Pole> = Vec::new();
    let mut modes = Vec::new();
    let even_orders: Vec<usize> = (min_order..=max_order).filter(|n| n % 2 == 0).collect();
    for &order in &even_orders {
        let observability = Mat::from_fn(p * l, order, |i, j| u[(i, j)] * singular[j].sqrt());
        let upper = observability.rows(0, (p - 1) * l).clone_owned();
        let lower = observability.rows(l, (p - 1) * l).clone_owned();
        let a = upper
            .try_svd(true, true, f64::EPSILON, SVD_SWEEPS)
            .ok_or_else(|| SsiError::Svd {
                what: format!("observability matrix of order {order}"),
            })?
            .solve(&lower, 1e-12)
            .map_err(|e| SsiError::StateMatrix {
                order,
                reason: e.to_string(),
            })?;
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
                    && pole.frequency_hz >= band[0]
                    && pole.frequency_hz <= band[1]
                    && pole.frequency_hz < fs / 2.0
            })
            .collect();
        found.sort_by(|x, y| x.0.frequency_hz.total_cmp(&y.0.frequency_hz));
        let poles: Vec<Pole> = found.iter().map(|(pole, _)| *pole).collect();
        orders.push((order, mark_stability(&previous, &poles, tolerances)));
        if Some(&order) == even_orders.last() {
            let c = observability.rows(0, l).clone_owned();
            modes = found
                .iter()
                .map(|(pole, mu)| (*pole, shape(&a, &c, *mu)))
                .collect();
        }
        previous = poles;
    }
    Ok(SsiResult {
        diagram: StabilisationDiagram {
            band_hz: band,
            orders,
        },
        modes,
    })
}

/// C v for the eigenvector v of `a` at `mu`: three steps of inverse
/// iteration from a flat start (the shift a relative 1e-10 off μ keeps the
/// system solvable; each step multiplies v's error by that ratio).
fn shape(a: &Mat, c: &Mat, mu: Complex64) -> Vec<Complex64> {
    let n = a.nrows();
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        let diagonal = if i == j {
            mu * (1.0 + 1e-10)
        } else {
            Complex64::new(0.0, 0.0)
        };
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

    /// The decimating low-pass (1 kHz, q = 4: 250 Hz) passes tones up to
    /// 0.3 of the new rate (20 and 75 Hz) unchanged to 0.2 % and removes
    /// one above the new Nyquist frequency (160 Hz) below 1 %.
    #[test]
    fn decimation_passes_the_band_and_stops_what_would_alias() {
        let fs = 1000.0;
        let tone = |f: f64| -> Vec<f64> { (0..20_000).map(|k| (TAU * f * k as f64 / fs).sin()).collect() };
        // The amplitude at f of a record at 250 Hz: 2/N |Σ x_k e^{−jωk}|.
        let amplitude = |v: &[f64], f: f64| {
            let phase = |k: usize| Complex64::from_polar(1.0, -TAU * f * k as f64 / 250.0);
            2.0 * v
                .iter()
                .enumerate()
                .map(|(k, x)| phase(k) * x)
                .sum::<Complex64>()
                .norm()
                / v.len() as f64
        };
        for f in [20.0, 75.0] {
            let kept = amplitude(&decimate(&tone(f), 4), f);
            assert!((kept - 1.0).abs() < 2e-3, "{f} Hz: {kept}");
        }
        // 160 Hz would alias to 90 Hz.
        let removed = amplitude(&decimate(&tone(160.0), 4), 90.0);
        assert!(removed < 0.01, "{removed}");
    }

    /// Bad input is refused with its typed error, not a panic.
    #[test]
    fn bad_input_is_refused() {
        let settings = SsiSettings {
            decimation: 1,
            block_rows: 10,
            orders: [2, 10],
            band_hz: [1.0, 40.0],
        };
        let tolerances = StabilityTolerances::default();
        let signal: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.3).sin()).collect();
        let run =
            |responses: &[&[f64]], settings: &SsiSettings| ssi_cov(100.0, responses, settings, tolerances);
        assert_eq!(run(&[], &settings), Err(SsiError::NoResponses(0)));
        assert!(matches!(
            run(&[&signal, &signal[1..]], &settings),
            Err(SsiError::Lengths { .. })
        ));
        let mut nan = signal.clone();
        nan[7] = f64::NAN;
        assert_eq!(
            run(&[&signal, &nan], &settings),
            Err(SsiError::NonFinite { channel: 1 })
        );
        let orders = SsiSettings {
            orders: [2, 11],
            ..settings
        };
        assert!(matches!(
            run(&[&signal], &orders),
            Err(SsiError::Orders { limit: 10, .. })
        ));
        let rows = SsiSettings {
            block_rows: 1,
            ..settings
        };
        assert!(matches!(run(&[&signal], &rows), Err(SsiError::Settings { .. })));
        let band = SsiSettings {
            band_hz: [40.0, f64::NAN],
            ..settings
        };
        assert!(matches!(run(&[&signal], &band), Err(SsiError::Band(_))));
        assert!(matches!(
            run(&[&signal[..50]], &settings),
            Err(SsiError::TooShort { .. })
        ));
        assert_eq!(
            ssi_cov(0.0, &[&signal], &settings, tolerances),
            Err(SsiError::SampleRate(0.0))
        );
    }

    /// The FFT correlations are the direct sums Σ x_a[k+i] x_b[k] / (N − i)
    /// (to 1e-12 of the signals' power), over several blocks and a short last one.
    #[test]
    fn fft_correlations_are_the_direct_unbiased_sums() {
        let n = 3000;
        let signals: Vec<Vec<f64>> = (0..2)
            .map(|c| {
                (0..n)
                    .map(|k| ((k * (c + 3)) as f64 * 0.37).sin() + (k % (7 + c)) as f64 * 0.1)
                    .collect()
            })
            .collect();
        let lags = 70;
        let r = correlations(&signals, lags);
        for i in [0, 1, 33, lags] {
            for a in 0..2 {
                for b in 0..2 {
                    let direct = signals[a][i..]
                        .iter()
                        .zip(&signals[b])
                        .map(|(x, y)| x * y)
                        .sum::<f64>()
                        / (n - i) as f64;
                    assert!(
                        (r[i][(a, b)] - direct).abs() < 1e-12,
                        "lag {i} ({a}, {b}): {} vs {direct}",
                        r[i][(a, b)]
                    );
                }
            }
        }
    }
}
