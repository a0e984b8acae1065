//! Performance measures of §11.2 as pure functions over sampled signals.
//!
//! Signals are (time, value) samples in increasing time; integrals use the
//! trapezoidal rule. Settling times are `None` when the signal is still
//! outside its band at the last sample; one close to the end of the record
//! means the run was too short to tell.

use crate::sim::RunLog;
use serde::Serialize;

/// Largest |x| over samples with t ≥ `from_s` (0 if there are none).
pub fn max_abs_after(t: &[f64], x: &[f64], from_s: f64) -> f64 {
    t.iter()
        .zip(x)
        .filter(|(ti, _)| **ti >= from_s)
        .map(|(_, xi)| xi.abs())
        .fold(0.0, f64::max)
}

/// The value of largest magnitude, with its sign (eq 11.1 as Table 11.2 prints it).
pub fn signed_peak(x: &[f64]) -> f64 {
    x.iter()
        .copied()
        .fold(0.0, |best, v| if v.abs() > best.abs() { v } else { best })
}

/// Eq 11.4: time after `from_s` from which |x| stays within `threshold`
/// (0 if it never leaves the band after `from_s`).
pub fn settling_time(t: &[f64], x: &[f64], from_s: f64, threshold: f64) -> Option<f64> {
    let window: Vec<(f64, f64)> = t
        .iter()
        .copied()
        .zip(x.iter().copied())
        .filter(|(ti, _)| *ti >= from_s)
        .collect();
    match window.iter().rposition(|(_, xi)| xi.abs() > threshold) {
        None => Some(0.0),
        Some(last) if last + 1 == window.len() => None,
        Some(last) => Some(window[last + 1].0 - from_s),
    }
}

/// Eq 11.5: ∫ x² dt over [from_s, to_s].
pub fn energy(t: &[f64], x: &[f64], from_s: f64, to_s: f64) -> f64 {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .copied()
        .zip(x.iter().copied())
        .filter(|(ti, _)| *ti >= from_s && *ti <= to_s)
        .collect();
    pts.windows(2)
        .map(|w| 0.5 * (w[0].1 * w[0].1 + w[1].1 * w[1].1) * (w[1].0 - w[0].0))
        .sum()
}

/// Eq 11.2 in practice: the mean of x over the last `window_s` of the record.
pub fn final_mean(t: &[f64], x: &[f64], window_s: f64) -> f64 {
    let Some(&end) = t.last() else { return 0.0 };
    let tail: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(ti, _)| **ti >= end - window_s)
        .map(|(_, xi)| *xi)
        .collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

/// Trajectory-tracking measures of §11.2.1 (the rows of Table 11.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingMeasures {
    /// θ_ref − θ at the end (mean of the last 0.5 s), per joint (deg).
    pub steady_state_error_deg: [f64; 3],
    /// Signed tracking error of largest magnitude, per joint (deg).
    pub max_tracking_error_deg: [f64; 3],
    /// Largest end-point vibration after the manoeuvre, [y, z] (mm).
    pub max_deflection_mm: [f64; 2],
    /// Time after the manoeuvre until the end point stays within 5 mm
    /// peak-to-peak (±2.5 mm), [y, z] (s).
    pub settling_time_s: [Option<f64>; 2],
}

/// Disturbance-rejection measures of §11.2.2 (the rows of Table 11.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DisturbanceMeasures {
    /// ∫ δ² dt over the 10 s after the impulse, [y, z] (mm²·s).
    pub energy_mm2_s: [f64; 2],
    /// Time after the impulse until |δ| stays below 5 % of its first peak, [y, z] (s).
    pub settling_time_s: [Option<f64>; 2],
    /// The first peak the 5 % refers to, [y, z] (mm).
    pub peak_deflection_mm: [f64; 2],
}

/// One named measure, for tables and machine-readable summaries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NamedMeasure {
    /// Stable key for JSON, e.g. `theta1_ss_deg`.
    pub key: &'static str,
    /// Row label as in Tables 11.2-11.3, with its unit.
    pub label: &'static str,
    /// `None`: not settled within the run.
    pub value: Option<f64>,
}

impl TrackingMeasures {
    /// The measures in the row order of Table 11.2.
    pub fn named(&self) -> Vec<NamedMeasure> {
        let m = |key, label, value: f64| NamedMeasure {
            key,
            label,
            value: Some(value),
        };
        let (ss, max) = (self.steady_state_error_deg, self.max_tracking_error_deg);
        vec![
            m("theta1_ss_deg", "θ1 steady-state error (deg)", ss[0]),
            m("theta2_ss_deg", "θ2 steady-state error (deg)", ss[1]),
            m("theta3_ss_deg", "θ3 steady-state error (deg)", ss[2]),
            m("theta1_max_deg", "θ1 max tracking error (deg)", max[0]),
            m("theta2_max_deg", "θ2 max tracking error (deg)", max[1]),
            m("theta3_max_deg", "θ3 max tracking error (deg)", max[2]),
            m(
                "delta_y_max_mm",
                "δy max after manoeuvre (mm)",
                self.max_deflection_mm[0],
            ),
            m(
                "delta_z_max_mm",
                "δz max after manoeuvre (mm)",
                self.max_deflection_mm[1],
            ),
            NamedMeasure {
                key: "settle_y_s",
                label: "T_y settling, 5 mm p-p (s)",
                value: self.settling_time_s[0],
            },
            NamedMeasure {
                key: "settle_z_s",
                label: "T_z settling, 5 mm p-p (s)",
                value: self.settling_time_s[1],
            },
        ]
    }
}

impl DisturbanceMeasures {
    /// The measures in the row order of Table 11.3.
    pub fn named(&self) -> Vec<NamedMeasure> {
        let m = |key, label, value: Option<f64>| NamedMeasure { key, label, value };
        vec![
            m(
                "energy_y_mm2",
                "E_y vibration energy (mm²·s)",
                Some(self.energy_mm2_s[0]),
            ),
            m(
                "energy_z_mm2",
                "E_z vibration energy (mm²·s)",
                Some(self.energy_mm2_s[1]),
            ),
            m("settle_y_s", "T_y settling, 5 % (s)", self.settling_time_s[0]),
            m("settle_z_s", "T_z settling, 5 % (s)", self.settling_time_s[1]),
            m(
                "peak_y_mm",
                "first peak δy (mm)",
                Some(self.peak_deflection_mm[0]),
            ),
            m(
                "peak_z_mm",
                "first peak δz (mm)",
                Some(self.peak_deflection_mm[1]),
            ),
        ]
    }
}

/// Half of the 5 mm peak-to-peak band of eq 11.4 (m).
pub const TRACKING_SETTLE_BAND_M: f64 = 2.5e-3;

/// Table 11.2's measures from a tracking run whose manoeuvre ends at `manoeuvre_end_s`.
pub fn tracking_measures(log: &RunLog, manoeuvre_end_s: f64) -> TrackingMeasures {
    let t = log.times();
    let error = |j: usize| -> Vec<f64> {
        log.rows
            .iter()
            .map(|r| (r.reference_rad[j] - r.joint_angles_rad[j]).to_degrees())
            .collect()
    };
    let vibration = |a: usize| -> Vec<f64> { log.rows.iter().map(|r| r.tip_vibration_m[a]).collect() };
    let (vy, vz) = (vibration(0), vibration(1));
    TrackingMeasures {
        steady_state_error_deg: std::array::from_fn(|j| final_mean(&t, &error(j), 0.5)),
        max_tracking_error_deg: std::array::from_fn(|j| signed_peak(&error(j))),
        max_deflection_mm: [
            1e3 * max_abs_after(&t, &vy, manoeuvre_end_s),
            1e3 * max_abs_after(&t, &vz, manoeuvre_end_s),
        ],
        settling_time_s: [
            settling_time(&t, &vy, manoeuvre_end_s, TRACKING_SETTLE_BAND_M),
            settling_time(&t, &vz, manoeuvre_end_s, TRACKING_SETTLE_BAND_M),
        ],
    }
}

/// Table 11.3's measures from a run with an impulse at `impulse_s`.
pub fn disturbance_measures(log: &RunLog, impulse_s: f64, window_s: f64) -> DisturbanceMeasures {
    let t = log.times();
    let mut out = DisturbanceMeasures {
        energy_mm2_s: [0.0; 2],
        settling_time_s: [None; 2],
        peak_deflection_mm: [0.0; 2],
    };
    for a in 0..2 {
        let x: Vec<f64> = log.rows.iter().map(|r| r.tip_vibration_m[a] * 1e3).collect();
        let peak = max_abs_after(&t, &x, impulse_s);
        out.peak_deflection_mm[a] = peak;
        out.energy_mm2_s[a] = energy(&t, &x, impulse_s, impulse_s + window_s);
        out.settling_time_s[a] = settling_time(&t, &x, impulse_s, 0.05 * peak);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(dt: f64, end: f64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let n = (end / dt).round() as usize;
        let t: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
        let x = t.iter().map(|&ti| f(ti)).collect();
        (t, x)
    }

    /// ∫₀^T A² e^{−2σt} sin²(ωt) dt in closed form.
    fn decaying_sine_energy(a: f64, sigma: f64, omega: f64, end: f64) -> f64 {
        let s2 = 2.0 * sigma;
        let plain = (1.0 - (-s2 * end).exp()) / s2;
        // ∫ e^{−s t} cos(2ωt) dt from 0 to T.
        let w2 = 2.0 * omega;
        let cos_part =
            (s2 + (-s2 * end).exp() * (w2 * (w2 * end).sin() - s2 * (w2 * end).cos())) / (s2 * s2 + w2 * w2);
        0.5 * a * a * (plain - cos_part)
    }

    #[test]
    fn energy_of_a_decaying_sinusoid_matches_the_closed_form() {
        let (a, sigma, omega) = (12.0, 0.4, 2.0 * std::f64::consts::PI * 2.5);
        let (t, x) = samples(1e-3, 10.0, |t| a * (-sigma * t).exp() * (omega * t).sin());
        let exact = decaying_sine_energy(a, sigma, omega, 10.0);
        approx::assert_relative_eq!(energy(&t, &x, 0.0, 10.0), exact, max_relative = 1e-5);
    }

    #[test]
    fn settling_time_of_an_exponential_is_ln_ratio_over_rate() {
        let (a, sigma, band) = (10.0, 0.5, 0.25);
        let (t, x) = samples(1e-4, 20.0, |t| {
            if t < 1.0 {
                0.0
            } else {
                a * (-sigma * (t - 1.0)).exp()
            }
        });
        let expected = (a / band).ln() / sigma;
        let got = settling_time(&t, &x, 1.0, band).unwrap();
        approx::assert_abs_diff_eq!(got, expected, epsilon = 2e-4);
    }

    /// For a decaying sinusoid the band is left for the last time at the last
    /// crest above it: the crest times of e^{−σt} sin ωt are known in closed form.
    #[test]
    fn settling_time_of_a_decaying_sinusoid_is_after_its_last_crest_above_the_band() {
        let (a, sigma, omega) = (10.0, 0.3, 2.0 * std::f64::consts::PI);
        let band = 1.0;
        let (t, x) = samples(1e-5, 15.0, |t| a * (-sigma * t).exp() * (omega * t).sin());
        let got = settling_time(&t, &x, 0.0, band).unwrap();
        // Extremes at ωt = atan(ω/σ) + kπ; the band is crossed for the last time
        // between the last extreme above it and the next zero.
        let phase = (omega / sigma).atan();
        let crest = |k: f64| (phase + k * std::f64::consts::PI) / omega;
        let last = (0..40)
            .map(|k| crest(k as f64))
            .rfind(|&tc| (a * (-sigma * tc).exp() * (omega * tc).sin()).abs() > band)
            .unwrap();
        let next_zero = ((omega * last / std::f64::consts::PI).floor() + 1.0) * std::f64::consts::PI / omega;
        assert!(
            got > last && got < next_zero,
            "settled at {got}, last crest {last}"
        );
        // And the signal there is on the band.
        let i = t.partition_point(|ti| *ti < got);
        approx::assert_abs_diff_eq!(x[i - 1].abs(), band, epsilon = 1e-3);
    }

    #[test]
    fn unsettled_signal_has_no_settling_time() {
        // Ends on a crest outside the band.
        let (t, x) = samples(1e-3, 5.0, |t| (2.0 * std::f64::consts::PI * t).cos());
        assert_eq!(settling_time(&t, &x, 0.0, 0.5), None);
        assert_eq!(settling_time(&t, &[0.1; 5001], 0.0, 0.5), Some(0.0));
    }

    #[test]
    fn peaks_and_means() {
        assert_eq!(signed_peak(&[0.5, -2.0, 1.5]), -2.0);
        let (t, x) = samples(1e-3, 4.0, |t| if t > 3.0 { 2.0 } else { 0.0 });
        approx::assert_abs_diff_eq!(final_mean(&t, &x, 0.5), 2.0, epsilon = 1e-12);
        assert_eq!(max_abs_after(&t, &x, 3.5), 2.0);
    }
}
