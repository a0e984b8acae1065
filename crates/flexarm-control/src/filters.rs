//! Discrete filters shared by the controllers.

use crate::simd::Lanes;

/// The filtered differentiator s/(τs + 1) of eq 7.2 in discrete time, on N
/// channels with the same τ: the first-order lag x⁺ = a x + (1 − a) e
/// (a = exp(−T/τ), the lag 1/(τs + 1) discretised exactly for a
/// zero-order-held input) and the output (e − x)(1 − a)/T, i.e.
/// y = (1 − a)/T · (1 − z⁻¹)/(1 − a z⁻¹) e: a backward difference through a
/// unit-gain lag, so a ramp of slope v gives exactly v whatever T/τ. (The
/// output (e − x)/τ would overstate every slope by T/((1 − a)τ) ≈ 1 + T/(2τ):
/// 1 % for the PD at 5 kHz, 21 % for a 5 ms filter at 500 Hz.) The channels
/// are updated together, one vector operation per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredDerivative<const N: usize> {
    pole: f64,
    /// 1 − a.
    input_weight: f64,
    /// (1 − a)/T (1/s).
    gain_per_s: f64,
    lagged: [f64; N],
}

impl<const N: usize> FilteredDerivative<N> {
    pub fn new(time_constant_s: f64, sample_period_s: f64) -> Self {
        let pole = (-sample_period_s / time_constant_s).exp();
        FilteredDerivative {
            pole,
            input_weight: 1.0 - pole,
            gain_per_s: (1.0 - pole) / sample_period_s,
            lagged: [0.0; N],
        }
    }

    /// Starts from constant inputs (zero derivatives, no kick).
    pub fn reset(&mut self, inputs: &[f64; N]) {
        self.lagged = *inputs;
    }

    /// Filtered derivatives of the inputs at this sample (input units per second).
    #[inline]
    pub fn update(&mut self, inputs: &[f64; N]) -> [f64; N] {
        let mut output = [0.0; N];
        for i in 0..N {
            output[i] = (inputs[i] - self.lagged[i]) * self.gain_per_s;
            self.lagged[i] = self.pole * self.lagged[i] + self.input_weight * inputs[i];
        }
        output
    }

    /// [`FilteredDerivative::update`] in the lanes `V` of the running
    /// variant (module [`crate::simd`]), four channels at a time.
    #[inline(always)]
    pub(crate) fn update_in<V: Lanes>(&mut self, inputs: &[f64; N]) -> [f64; N] {
        const { assert!(N.is_multiple_of(4), "a bank of whole registers") };
        let (pole, input_weight, gain) = (
            V::splat(self.pole),
            V::splat(self.input_weight),
            V::splat(self.gain_per_s),
        );
        let mut output = [0.0; N];
        let runs = inputs
            .as_chunks::<4>()
            .0
            .iter()
            .zip(self.lagged.as_chunks_mut::<4>().0)
            .zip(output.as_chunks_mut::<4>().0);
        for ((inputs, lagged), output) in runs {
            let (inputs, previous) = (V::load(inputs), V::load(lagged));
            *output = inputs.sub(previous).mul(gain).to_array();
            *lagged = pole.mul(previous).add(input_weight.mul(inputs)).to_array();
        }
        output
    }
}

/// A second-order section y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) u,
/// transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    state: [f64; 2],
}

impl Biquad {
    /// Second-order Butterworth low-pass by the bilinear transform, with the
    /// cutoff prewarped so the discrete filter is −3 dB exactly there.
    pub fn butterworth_low_pass(cutoff_hz: f64, sample_rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz / sample_rate_hz).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [
                2.0 * (k * k - 1.0) * norm,
                (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
            ],
            state: [0.0; 2],
        }
    }

    /// Second-order Butterworth high-pass, likewise.
    pub fn butterworth_high_pass(cutoff_hz: f64, sample_rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz / sample_rate_hz).tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        Biquad {
            b: [norm, -2.0 * norm, norm],
            a: [
                2.0 * (k * k - 1.0) * norm,
                (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
            ],
            state: [0.0; 2],
        }
    }

    #[inline]
    pub fn update(&mut self, u: f64) -> f64 {
        let y = self.b[0] * u + self.state[0];
        self.state[0] = self.b[1] * u - self.a[0] * y + self.state[1];
        self.state[1] = self.b[2] * u - self.a[1] * y;
        y
    }

    /// Puts the filter in the steady state of a constant input `u` (as if it
    /// had been running on it forever) and returns that steady output H(1) u.
    pub fn settle(&mut self, u: f64) -> f64 {
        let y = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]) * u;
        self.state[1] = self.b[2] * u - self.a[1] * y;
        self.state[0] = self.b[1] * u - self.a[0] * y + self.state[1];
        y
    }

    /// The section as a state-space model s⁺ = A s + B u, y = C s + D u,
    /// returned as (A, B, C, D), so that an observer can carry the filter as
    /// model states. The state is not that of [`Biquad::update`] (direct form
    /// II transposed, whose companion matrix [[−a1, 1], [−a2, 0]] has nearly
    /// parallel eigenvectors when the poles are near z = 1: condition ~2/ω,
    /// 10³ for the 1 Hz high-pass at 5 kHz) but its real modal form,
    /// A = [[σ, ω], [−ω, σ]] for the poles σ ± jω, a normal matrix: the
    /// similarity s_df = T s, T = [[1, 0], [a1/2, ω]], with C = [1, 0]
    /// unchanged. Both Butterworth sections have complex poles at any cutoff
    /// strictly between 0 and Nyquist: ω² = a2 − a1²/4 = 2k²/(1 + √2k + k²)².
    pub fn state_space(&self) -> ([[f64; 2]; 2], [f64; 2], [f64; 2], f64) {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let sigma = -0.5 * a1;
        let omega = (a2 - sigma * sigma).sqrt();
        // Direct-form input column, then T⁻¹ = [[1, 0], [−a1/(2ω), 1/ω]].
        let (d0, d1) = (b1 - a1 * b0, b2 - a2 * b0);
        (
            [[sigma, omega], [-omega, sigma]],
            [d0, (sigma * d0 + d1) / omega],
            [1.0, 0.0],
            b0,
        )
    }

    /// The section that turns the Butterworth high-pass at `from_hz` into the
    /// one at `to_hz` (same rate, same prewarping): C = HP_to/HP_from, so that
    /// HP_from · C = HP_to exactly. Both high-passes have the double zero
    /// (1 − z⁻¹)², which cancels: C's zeros are HP_from's poles and its poles
    /// HP_to's, its gain the ratio of their normalisations. Stable whenever
    /// HP_to is (any corner strictly between 0 and Nyquist); with `to_hz` below
    /// `from_hz` it is a lag-lead that removes the phase lead HP_from has
    /// above its corner down to what HP_to has.
    pub fn high_pass_corner_shift(from_hz: f64, to_hz: f64, sample_rate_hz: f64) -> Self {
        let (from, to) = (
            Self::butterworth_high_pass(from_hz, sample_rate_hz),
            Self::butterworth_high_pass(to_hz, sample_rate_hz),
        );
        let gain = to.b[0] / from.b[0];
        Biquad {
            b: [gain, gain * from.a[0], gain * from.a[1]],
            a: to.a,
            state: [0.0; 2],
        }
    }

    /// H(e^{jωT}) at `frequency_hz`.
    pub fn response(&self, frequency_hz: f64, sample_rate_hz: f64) -> nalgebra::Complex<f64> {
        let w = std::f64::consts::TAU * frequency_hz / sample_rate_hz;
        let z1 = nalgebra::Complex::from_polar(1.0, -w);
        let z2 = z1 * z1;
        let num = z1 * self.b[1] + z2 * self.b[2] + self.b[0];
        let den = z1 * self.a[0] + z2 * self.a[1] + 1.0;
        num / den
    }

    /// |H(e^{jωT})| at `frequency_hz`.
    pub fn gain(&self, frequency_hz: f64, sample_rate_hz: f64) -> f64 {
        self.response(frequency_hz, sample_rate_hz).norm()
    }
}

/// The 1-40 Hz band-pass the thesis put on the accelerometer signals (§8.4):
/// a Butterworth high-pass and low-pass in series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPass {
    high: Biquad,
    low: Biquad,
}

impl BandPass {
    pub fn new(low_hz: f64, high_hz: f64, sample_rate_hz: f64) -> Self {
        BandPass {
            high: Biquad::butterworth_high_pass(low_hz, sample_rate_hz),
            low: Biquad::butterworth_low_pass(high_hz, sample_rate_hz),
        }
    }

    #[inline]
    pub fn update(&mut self, u: f64) -> f64 {
        self.low.update(self.high.update(u))
    }

    /// Steady state of a constant input (the output is then zero).
    pub fn settle(&mut self, u: f64) {
        let through_high = self.high.settle(u);
        self.low.settle(through_high);
    }

    /// The sections in the order the signal passes them: high-pass, low-pass.
    pub fn sections(&self) -> [&Biquad; 2] {
        [&self.high, &self.low]
    }

    /// H(e^{jωT}) of the two sections in series at `frequency_hz`.
    pub fn response(&self, frequency_hz: f64, sample_rate_hz: f64) -> nalgebra::Complex<f64> {
        self.high.response(frequency_hz, sample_rate_hz) * self.low.response(frequency_hz, sample_rate_hz)
    }

    pub fn gain(&self, frequency_hz: f64, sample_rate_hz: f64) -> f64 {
        self.response(frequency_hz, sample_rate_hz).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Settled on a constant, a section outputs its DC gain times it from the
    /// first sample on (high-pass 0, low-pass the input), and so the band-pass 0.
    #[test]
    fn settled_filters_hold_their_steady_state() {
        let (fs, u) = (4000.0, 9.81);
        let mut low = Biquad::butterworth_low_pass(40.0, fs);
        let mut high = Biquad::butterworth_high_pass(1.0, fs);
        let mut band = BandPass::new(1.0, 40.0, fs);
        approx::assert_abs_diff_eq!(low.settle(u), u, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(high.settle(u), 0.0, epsilon = 1e-12);
        band.settle(u);
        for _ in 0..1000 {
            approx::assert_abs_diff_eq!(low.update(u), u, epsilon = 1e-11);
            approx::assert_abs_diff_eq!(high.update(u), 0.0, epsilon = 1e-11);
            approx::assert_abs_diff_eq!(band.update(u), 0.0, epsilon = 1e-11);
        }
    }

    /// On a ramp of slope v the output settles at v exactly, even with the
    /// sample period a sizeable fraction of τ (the 500 Hz loops).
    #[test]
    fn ramp_gives_its_slope() {
        for (tau, dt) in [(0.01, 2e-4), (5e-3, 2e-3)] {
            let v = 0.37;
            let mut f = FilteredDerivative::new(tau, dt);
            f.reset(&[0.0, 1.0]);
            let mut out = [0.0; 2];
            for k in 0..2000 {
                let t = k as f64 * dt;
                out = f.update(&[v * t, 1.0 - 2.0 * v * t]);
            }
            approx::assert_abs_diff_eq!(out[0], v, epsilon = 1e-12);
            approx::assert_abs_diff_eq!(out[1], -2.0 * v, epsilon = 1e-12);
        }
    }

    /// A unit step gives (1 − a)/T ≈ 1/τ at once, decaying as e^(−t/τ) sample
    /// by sample; its sum over all samples, times T, is the step (a unit area).
    #[test]
    fn step_response_decays_with_the_time_constant() {
        let (tau, dt) = (0.01, 1e-3);
        let mut f = FilteredDerivative::new(tau, dt);
        f.reset(&[0.0]);
        let a: f64 = (-dt / tau).exp();
        let mut area = 0.0;
        for k in 0..2000 {
            let [y] = f.update(&[1.0]);
            if k < 20 {
                approx::assert_abs_diff_eq!(y, (1.0 - a) / dt * a.powi(k), epsilon = 1e-10);
            }
            area += y * dt;
        }
        approx::assert_abs_diff_eq!(area, 1.0, epsilon = 1e-12);
    }

    /// Butterworth: −3 dB exactly at the (prewarped) cutoffs, 1 in the pass
    /// band; and the filter run on a sampled sine settles to that gain.
    #[test]
    fn band_pass_has_butterworth_corners() {
        let fs = 4000.0;
        let bp = BandPass::new(1.0, 40.0, fs);
        let low = Biquad::butterworth_low_pass(40.0, fs);
        let high = Biquad::butterworth_high_pass(1.0, fs);
        approx::assert_relative_eq!(
            low.gain(40.0, fs),
            std::f64::consts::FRAC_1_SQRT_2,
            max_relative = 1e-12
        );
        // A 1 Hz corner at 4 kHz puts the poles 8e-4 from z = 1: evaluating H there
        // loses about 1/k² · ε ≈ 4e-10 to rounding.
        approx::assert_relative_eq!(
            high.gain(1.0, fs),
            std::f64::consts::FRAC_1_SQRT_2,
            max_relative = 1e-9
        );
        approx::assert_relative_eq!(low.gain(0.0, fs), 1.0, max_relative = 1e-12);
        assert!(high.gain(0.0, fs) < 1e-12);
        approx::assert_relative_eq!(bp.gain(6.3, fs), 1.0, max_relative = 0.01);
        // A 20 Hz sine through the filter: steady amplitude equals |H|.
        let mut f = bp;
        let mut peak: f64 = 0.0;
        for k in 0..40_000 {
            let y = f.update((std::f64::consts::TAU * 20.0 * k as f64 / fs).sin());
            if k > 30_000 {
                peak = peak.max(y.abs());
            }
        }
        approx::assert_relative_eq!(peak, bp.gain(20.0, fs), max_relative = 1e-3);
    }

    /// The corner shift times the 1 Hz high-pass is the 0.2 Hz high-pass:
    /// against the analog Butterworth s²/(s² + √2ω_c s + ω_c²) at the
    /// prewarped frequency (the bilinear map's s = 2f_s tan(ωT/2)), in
    /// magnitude and phase; run on a sampled sine it settles to the same
    /// phase; and it has no gain at DC to recover (a constant stays rejected).
    #[test]
    fn corner_shift_turns_one_high_pass_into_another() {
        let fs = 1000.0;
        let shift = Biquad::high_pass_corner_shift(1.0, 0.2, fs);
        let high = Biquad::butterworth_high_pass(1.0, fs);
        let analog = |f: f64, corner: f64| {
            let warp = |x: f64| (std::f64::consts::PI * x / fs).tan();
            let s = nalgebra::Complex::new(0.0, warp(f) / warp(corner));
            s * s / (s * s + s * std::f64::consts::SQRT_2 + 1.0)
        };
        for f in [0.05, 0.2, 2.0, 3.0, 5.0, 9.0, 100.0] {
            let chain = high.response(f, fs) * shift.response(f, fs);
            let err = (chain - analog(f, 0.2)).norm() / analog(f, 0.2).norm();
            assert!(err < 1e-8, "{f} Hz: {err}");
        }
        // The 1 Hz high-pass leads by 27.9° at 3 Hz (180° − atan2(3√2, −8)); the chain by 5.4°.
        let lead = |h: nalgebra::Complex<f64>| h.arg().to_degrees();
        approx::assert_abs_diff_eq!(lead(high.response(3.0, fs)), 27.94, epsilon = 0.01);
        approx::assert_abs_diff_eq!(
            lead(high.response(3.0, fs) * shift.response(3.0, fs)),
            5.41,
            epsilon = 0.01
        );
        // Through the filters in series, a 3 Hz cosine comes out as |H| cos(ωt + arg H).
        let (mut a, mut b) = (high, shift);
        let h = analog(3.0, 0.2);
        let omega = std::f64::consts::TAU * 3.0;
        for k in 0..20_000 {
            let t = k as f64 / fs;
            let y = b.update(a.update((omega * t).cos()));
            if k > 15_000 {
                approx::assert_abs_diff_eq!(y, h.norm() * (omega * t + h.arg()).cos(), epsilon = 1e-6);
            }
        }
        assert!((high.response(0.0, fs) * shift.response(0.0, fs)).norm() < 1e-12);
    }
}
