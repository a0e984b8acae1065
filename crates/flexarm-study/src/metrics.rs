//! Performance measures of §11.2 as pure functions over sampled signals.
//!
//! Signals are (time, value) samples in increasing time; integrals use the
//! trapezoidal rule. The measures of a run are computed from its full-rate
//! [`SignalSample`]s (every plant chunk, at most [`flexarm_sim::sim::MAX_SIGNAL_PERIOD_S`]
//! apart), never from the logged rows, so they do not depend on how much is logged.
//!
//! A measure is a [`Measure`]: a value, a settling time that had not come by
//! the end of the record ([`Measure::NotSettled`]), or no value at all because
//! the record does not contain the window the measure needs
//! ([`Measure::TooShort`]) — never a 0 standing in for "no data".

use flexarm_sim::sim::SignalSample;
use serde::{Serialize, Serializer};
use std::borrow::Cow;
use std::fmt;

/// How long a signal must stay inside its band before the end of the record
/// for a settling time to be reported (s). Longer than one period of the
/// slowest vibration mode of the thesis arm (3.7 Hz unlocked at θ = 40°, 40°, 40°,
/// `flexarm modal`), so a settled signal has shown at least one crest inside
/// the band; without it a signal that crossed into the band a sample before
/// the end would count as settled. Also the shortest record after the
/// manoeuvre or the impulse from which the vibration measures are computed.
pub const SETTLE_HOLD_S: f64 = 0.5;

/// Window at the end of a tracking run over which the steady-state error is
/// averaged (s), eq 11.2 in practice.
pub const STEADY_STATE_WINDOW_S: f64 = 0.5;

/// One measure of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measure {
    /// A measured value, in the unit of its label.
    Value(f64),
    /// A settling time that had not come when the record ended: the signal was
    /// still outside its band, or back in it for less than [`SETTLE_HOLD_S`].
    /// The settling time is longer than `observed_s` − [`SETTLE_HOLD_S`].
    NotSettled { observed_s: f64 },
    /// No data: the record ends at `record_ends_s`, before `needed_until_s`,
    /// the end of the window this measure needs.
    TooShort { needed_until_s: f64, record_ends_s: f64 },
}

impl Measure {
    /// The number, when there is one.
    pub fn value(self) -> Option<f64> {
        match self {
            Measure::Value(v) => Some(v),
            _ => None,
        }
    }

    /// Why there is no number (`None` for a value).
    pub fn reason(self) -> Option<String> {
        match self {
            Measure::Value(_) => None,
            Measure::NotSettled { observed_s } => Some(format!(
                "not settled within the {observed_s:.2} s observed (a settled signal stays in its band for {SETTLE_HOLD_S} s before the end)"
            )),
            Measure::TooShort {
                needed_until_s,
                record_ends_s,
            } => Some(format!(
                "n/a: the run ends at {record_ends_s:.2} s, this measure needs the record until {needed_until_s:.2} s"
            )),
        }
    }

    /// Short text for a table cell: the number with `decimals`, "not settled" or "n/a".
    pub fn cell(self, decimals: usize) -> String {
        match self {
            Measure::Value(v) => format!("{v:.decimals$}"),
            Measure::NotSettled { .. } => "not settled".into(),
            Measure::TooShort { .. } => "n/a".into(),
        }
    }
}

/// A value is a JSON number; no value is `null` (its reason is written beside it).
impl Serialize for Measure {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.value() {
            Some(v) => s.serialize_f64(v),
            None => s.serialize_none(),
        }
    }
}

impl fmt::Display for Measure {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self.reason() {
            None => write!(f, "{}", self.cell(2)),
            Some(reason) => f.write_str(&reason),
        }
    }
}

/// Largest |x| over samples with t ≥ `from_s` (`None` if there are none).
pub fn max_abs_after(t: &[f64], x: &[f64], from_s: f64) -> Option<f64> {
    t.iter()
        .zip(x)
        .filter(|(ti, _)| **ti >= from_s)
        .map(|(_, xi)| xi.abs())
        .reduce(f64::max)
}

/// The value of largest magnitude, with its sign (eq 11.1 as Table 11.2 prints it).
pub fn signed_peak(x: &[f64]) -> f64 {
    x.iter()
        .copied()
        .fold(0.0, |best, v| if v.abs() > best.abs() { v } else { best })
}

/// Eq 11.4: time after `from_s` from which |x| stays within `threshold`
/// (0 if it never leaves the band after `from_s`), provided it then stays in
/// the band for at least `hold_s` before the record ends; `None` otherwise.
pub fn settling_time(t: &[f64], x: &[f64], from_s: f64, threshold: f64, hold_s: f64) -> Option<f64> {
    let window: Vec<(f64, f64)> = t
        .iter()
        .copied()
        .zip(x.iter().copied())
        .filter(|(ti, _)| *ti >= from_s)
        .collect();
    let (first, end) = (window.first()?.0, window.last()?.0);
    let entered = match window.iter().rposition(|(_, xi)| xi.abs() > threshold) {
        None => first,
        Some(last) if last + 1 == window.len() => return None,
        Some(last) => window[last + 1].0,
    };
    let settled = if entered == first { 0.0 } else { entered - from_s };
    (end - entered >= hold_s).then_some(settled)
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

/// Eq 11.2 in practice: the mean of x over the last `window_s` of the record
/// (`None` for an empty record).
pub fn final_mean(t: &[f64], x: &[f64], window_s: f64) -> Option<f64> {
    let end = *t.last()?;
    let tail: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(ti, _)| **ti >= end - window_s)
        .map(|(_, xi)| *xi)
        .collect();
    Some(tail.iter().sum::<f64>() / tail.len() as f64)
}

/// Trajectory-tracking measures of §11.2.1 (the rows of Table 11.2), per
/// joint of the arm that ran (three for the thesis arm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingMeasures {
    /// θ_ref − θ at the end (mean of the last [`STEADY_STATE_WINDOW_S`]), per
    /// joint (deg); needs that window to lie after the manoeuvre.
    pub steady_state_error_deg: Vec<Measure>,
    /// Signed tracking error of largest magnitude, per joint (deg); needs the
    /// whole manoeuvre in the record.
    pub max_tracking_error_deg: Vec<Measure>,
    /// Largest end-point vibration after the manoeuvre, [y, z] (mm); needs
    /// [`SETTLE_HOLD_S`] of record after it.
    pub max_deflection_mm: [Measure; 2],
    /// Time after the manoeuvre until the end point stays within 5 mm
    /// peak-to-peak (±2.5 mm), [y, z] (s).
    pub settling_time_s: [Measure; 2],
}

/// Disturbance-rejection measures of §11.2.2 (the rows of Table 11.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DisturbanceMeasures {
    /// ∫ δ² dt over the window after the impulse, [y, z] (mm²·s); needs the whole window.
    pub energy_mm2_s: [Measure; 2],
    /// Time after the impulse until |δ| stays below 5 % of its first peak, [y, z] (s).
    pub settling_time_s: [Measure; 2],
    /// The first peak the 5 % refers to, [y, z] (mm).
    pub peak_deflection_mm: [Measure; 2],
}

/// One named measure, for tables and machine-readable summaries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedMeasure {
    /// Stable key for JSON, e.g. `theta1_ss_deg`.
    pub key: Cow<'static, str>,
    /// Row label as in Tables 11.2-11.3, with its unit.
    pub label: Cow<'static, str>,
    pub value: Measure,
}

/// Keys and labels of Table 11.2's rows, in order.
pub const TRACKING_ROWS: [(&str, &str); 10] = [
    ("theta1_ss_deg", "θ1 steady-state error (deg)"),
    ("theta2_ss_deg", "θ2 steady-state error (deg)"),
    ("theta3_ss_deg", "θ3 steady-state error (deg)"),
    ("theta1_max_deg", "θ1 max tracking error (deg)"),
    ("theta2_max_deg", "θ2 max tracking error (deg)"),
    ("theta3_max_deg", "θ3 max tracking error (deg)"),
    ("delta_y_max_mm", "δy max after manoeuvre (mm)"),
    ("delta_z_max_mm", "δz max after manoeuvre (mm)"),
    ("settle_y_s", "T_y settling, 5 mm p-p (s)"),
    ("settle_z_s", "T_z settling, 5 mm p-p (s)"),
];

/// Keys and labels of Table 11.3's rows, in order.
pub const DISTURBANCE_ROWS: [(&str, &str); 6] = [
    ("energy_y_mm2", "E_y vibration energy (mm²·s)"),
    ("energy_z_mm2", "E_z vibration energy (mm²·s)"),
    ("settle_y_s", "T_y settling, 5 % (s)"),
    ("settle_z_s", "T_z settling, 5 % (s)"),
    ("peak_y_mm", "first peak δy (mm)"),
    ("peak_z_mm", "first peak δz (mm)"),
];

fn named(rows: &[(&'static str, &'static str)], values: &[Measure]) -> Vec<NamedMeasure> {
    rows.iter()
        .zip(values)
        .map(|(&(key, label), &value)| NamedMeasure {
            key: key.into(),
            label: label.into(),
            value,
        })
        .collect()
}

impl TrackingMeasures {
    /// The measures in the row order of Table 11.2: its keys and labels for
    /// three joints ([`TRACKING_ROWS`]), the same pattern per joint for
    /// another number.
    pub fn named(&self) -> Vec<NamedMeasure> {
        let joints = self.steady_state_error_deg.len();
        let mut values = Vec::with_capacity(2 * joints + 4);
        values.extend(&self.steady_state_error_deg);
        values.extend(&self.max_tracking_error_deg);
        values.extend(self.max_deflection_mm);
        values.extend(self.settling_time_s);
        if joints == 3 {
            return named(&TRACKING_ROWS, &values);
        }
        let per_joint = |key: &'static str, label: &'static str| {
            (1..=joints).map(move |j| (format!("theta{j}_{key}"), format!("θ{j} {label}")))
        };
        let rows = per_joint("ss_deg", "steady-state error (deg)")
            .chain(per_joint("max_deg", "max tracking error (deg)"))
            .chain(
                TRACKING_ROWS[6..]
                    .iter()
                    .map(|&(k, l)| (k.to_string(), l.to_string())),
            );
        rows.zip(values)
            .map(|((key, label), value)| NamedMeasure {
                key: key.into(),
                label: label.into(),
                value,
            })
            .collect()
    }
}

impl DisturbanceMeasures {
    /// The measures in the row order of Table 11.3.
    pub fn named(&self) -> Vec<NamedMeasure> {
        let mut values = Vec::with_capacity(DISTURBANCE_ROWS.len());
        values.extend(self.energy_mm2_s);
        values.extend(self.settling_time_s);
        values.extend(self.peak_deflection_mm);
        named(&DISTURBANCE_ROWS, &values)
    }
}

/// Half of the 5 mm peak-to-peak band of eq 11.4 (m).
pub const TRACKING_SETTLE_BAND_M: f64 = 2.5e-3;

/// A record "reaches" a time when it ends at most this much before it (s):
/// sample times are sums of periods and carry round-off.
const TIME_TOLERANCE_S: f64 = 1e-6;

/// The record of a run as time and value columns.
struct Columns {
    t: Vec<f64>,
    ends_s: f64,
}

impl Columns {
    fn of(signals: &[SignalSample]) -> Self {
        let t: Vec<f64> = signals.iter().map(|s| s.time_s).collect();
        let ends_s = t.last().copied().unwrap_or(f64::NEG_INFINITY);
        Columns { t, ends_s }
    }

    /// `measure()` if the record reaches `needed_until_s`, else [`Measure::TooShort`]
    /// (an empty record reaches no time).
    fn needs(&self, needed_until_s: f64, measure: impl FnOnce() -> Measure) -> Measure {
        if self.ends_s >= needed_until_s - TIME_TOLERANCE_S {
            measure()
        } else {
            self.too_short(needed_until_s)
        }
    }

    fn too_short(&self, needed_until_s: f64) -> Measure {
        Measure::TooShort {
            needed_until_s,
            record_ends_s: self.ends_s.max(0.0),
        }
    }

    /// Settling after `from_s` into ±`threshold`, or how long it was watched.
    fn settling(&self, x: &[f64], from_s: f64, threshold: f64) -> Measure {
        self.needs(from_s + SETTLE_HOLD_S, || {
            match settling_time(&self.t, x, from_s, threshold, SETTLE_HOLD_S) {
                Some(v) => Measure::Value(v),
                None => Measure::NotSettled {
                    observed_s: self.ends_s - from_s,
                },
            }
        })
    }
}

/// Table 11.2's measures from a tracking run's signals whose manoeuvre ends at `manoeuvre_end_s`.
pub fn tracking_measures(signals: &[SignalSample], manoeuvre_end_s: f64) -> TrackingMeasures {
    let r = Columns::of(signals);
    let joints = signals.first().map_or(0, |s| s.tracking_error_rad.len());
    let error = |j: usize| -> Vec<f64> {
        signals
            .iter()
            .map(|s| s.tracking_error_rad[j].to_degrees())
            .collect()
    };
    let vibration_mm =
        |a: usize| -> Vec<f64> { signals.iter().map(|s| 1e3 * s.tip_vibration_m[a]).collect() };
    let (vy, vz) = (vibration_mm(0), vibration_mm(1));
    let steady_until = manoeuvre_end_s + STEADY_STATE_WINDOW_S;
    let steady = |j: usize| {
        r.needs(steady_until, || {
            final_mean(&r.t, &error(j), STEADY_STATE_WINDOW_S)
                .map_or(r.too_short(steady_until), Measure::Value)
        })
    };
    let peak_error = |j: usize| r.needs(manoeuvre_end_s, || Measure::Value(signed_peak(&error(j))));
    let vibration_until = manoeuvre_end_s + SETTLE_HOLD_S;
    let max_after = |x: &[f64]| {
        r.needs(vibration_until, || {
            max_abs_after(&r.t, x, manoeuvre_end_s).map_or(r.too_short(vibration_until), Measure::Value)
        })
    };
    let band_mm = 1e3 * TRACKING_SETTLE_BAND_M;
    TrackingMeasures {
        steady_state_error_deg: (0..joints).map(steady).collect(),
        max_tracking_error_deg: (0..joints).map(peak_error).collect(),
        max_deflection_mm: [max_after(&vy), max_after(&vz)],
        settling_time_s: [
            r.settling(&vy, manoeuvre_end_s, band_mm),
            r.settling(&vz, manoeuvre_end_s, band_mm),
        ],
    }
}

/// Table 11.3's measures from a run's signals with an impulse at `impulse_s`
/// and a recovery window of `window_s`.
pub fn disturbance_measures(signals: &[SignalSample], impulse_s: f64, window_s: f64) -> DisturbanceMeasures {
    let r = Columns::of(signals);
    let mut out = DisturbanceMeasures {
        energy_mm2_s: [Measure::Value(0.0); 2],
        settling_time_s: [Measure::Value(0.0); 2],
        peak_deflection_mm: [Measure::Value(0.0); 2],
    };
    for a in 0..2 {
        let x: Vec<f64> = signals.iter().map(|s| s.tip_vibration_m[a] * 1e3).collect();
        let peak_until = impulse_s + SETTLE_HOLD_S;
        let peak = max_abs_after(&r.t, &x, impulse_s);
        out.peak_deflection_mm[a] = r.needs(peak_until, || {
            peak.map_or(r.too_short(peak_until), Measure::Value)
        });
        out.energy_mm2_s[a] = r.needs(impulse_s + window_s, || {
            Measure::Value(energy(&r.t, &x, impulse_s, impulse_s + window_s))
        });
        out.settling_time_s[a] = r.settling(&x, impulse_s, 0.05 * peak.unwrap_or(0.0));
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
        let got = settling_time(&t, &x, 1.0, band, 0.0).unwrap();
        approx::assert_abs_diff_eq!(got, expected, epsilon = 2e-4);
    }

    /// For a decaying sinusoid the band is left for the last time at the last
    /// crest above it: the crest times of e^{−σt} sin ωt are known in closed form.
    #[test]
    fn settling_time_of_a_decaying_sinusoid_is_after_its_last_crest_above_the_band() {
        let (a, sigma, omega) = (10.0, 0.3, 2.0 * std::f64::consts::PI);
        let band = 1.0;
        let (t, x) = samples(1e-5, 15.0, |t| a * (-sigma * t).exp() * (omega * t).sin());
        let got = settling_time(&t, &x, 0.0, band, SETTLE_HOLD_S).unwrap();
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
        assert_eq!(settling_time(&t, &x, 0.0, 0.5, 0.0), None);
        assert_eq!(settling_time(&t, &[0.1; 5001], 0.0, 0.5, 0.0), Some(0.0));
    }

    /// A signal that enters its band 0.2 s before the record ends has not shown
    /// that it stays there: settled with no hold, not settled with a 0.5 s hold;
    /// the same signal watched 0.4 s longer has settled at the same time.
    #[test]
    fn settling_needs_the_hold_before_the_end() {
        let ramp = |t: f64| 1.0 - t / 4.8; // enters |x| ≤ 0.5 at t = 2.4 s
        let (t, x) = samples(1e-3, 2.6, ramp);
        let entered = settling_time(&t, &x, 0.0, 0.5, 0.0).unwrap();
        approx::assert_abs_diff_eq!(entered, 2.4, epsilon = 1.5e-3);
        assert_eq!(settling_time(&t, &x, 0.0, 0.5, SETTLE_HOLD_S), None);
        let (t, x) = samples(1e-3, 3.0, ramp);
        assert_eq!(settling_time(&t, &x, 0.0, 0.5, SETTLE_HOLD_S), Some(entered));
    }

    fn signals(dt: f64, end: f64, error_rad: f64, vibration_m: impl Fn(f64) -> f64) -> Vec<SignalSample> {
        let (t, _) = samples(dt, end, |_| 0.0);
        t.iter()
            .map(|&time_s| SignalSample {
                time_s,
                tracking_error_rad: vec![error_rad; 3],
                tip_vibration_m: [vibration_m(time_s); 2],
            })
            .collect()
    }

    /// A record that ends inside the manoeuvre has no steady state, no full
    /// tracking error, no vibration after the manoeuvre: every measure is
    /// "too short", none is a 0 — and the same signals, long enough, give numbers.
    #[test]
    fn a_record_too_short_for_a_window_has_no_value() {
        let short = signals(1e-3, 0.8, 0.01, |_| 0.0);
        let m = tracking_measures(&short, 1.0);
        for n in m.named() {
            assert!(
                matches!(n.value, Measure::TooShort { record_ends_s, .. } if (record_ends_s - 0.8).abs() < 1e-9),
                "{}: {:?}",
                n.key,
                n.value
            );
            assert!(n.value.reason().unwrap().starts_with("n/a"));
        }
        // Past the manoeuvre but not by the steady-state window: only the peak error is known.
        let m = tracking_measures(&signals(1e-3, 1.2, 0.01, |_| 0.0), 1.0);
        assert_eq!(m.max_tracking_error_deg[0], Measure::Value(0.01f64.to_degrees()));
        assert!(
            matches!(m.steady_state_error_deg[0], Measure::TooShort { needed_until_s, .. } if needed_until_s == 1.5)
        );
        let long = tracking_measures(&signals(1e-3, 3.0, 0.01, |_| 0.0), 1.0);
        approx::assert_abs_diff_eq!(
            long.steady_state_error_deg[2].value().unwrap(),
            0.01f64.to_degrees(),
            epsilon = 1e-12
        );
        assert_eq!(long.settling_time_s[0], Measure::Value(0.0));
        let d = disturbance_measures(&signals(1e-3, 5.0, 0.0, |t| 1e-3 * t), 0.5, 10.0);
        assert!(
            matches!(d.energy_mm2_s[0], Measure::TooShort { needed_until_s, .. } if needed_until_s == 10.5)
        );
        assert!(d.peak_deflection_mm[0].value().is_some());
    }

    /// A vibration that never decays is "not settled", with the time it was watched.
    #[test]
    fn a_vibration_that_never_decays_is_not_settled() {
        let s = signals(1e-3, 6.0, 0.0, |t| 5e-3 * (std::f64::consts::TAU * 2.0 * t).cos());
        let m = tracking_measures(&s, 1.0);
        match m.settling_time_s[1] {
            Measure::NotSettled { observed_s } => {
                approx::assert_abs_diff_eq!(observed_s, 5.0, epsilon = 1e-9)
            }
            other => panic!("{other:?}"),
        }
        approx::assert_abs_diff_eq!(m.max_deflection_mm[1].value().unwrap(), 5.0, epsilon = 1e-9);
        assert_eq!(serde_json::to_string(&m.settling_time_s[1]).unwrap(), "null");
    }

    #[test]
    fn peaks_and_means() {
        assert_eq!(signed_peak(&[0.5, -2.0, 1.5]), -2.0);
        let (t, x) = samples(1e-3, 4.0, |t| if t > 3.0 { 2.0 } else { 0.0 });
        approx::assert_abs_diff_eq!(final_mean(&t, &x, 0.5).unwrap(), 2.0, epsilon = 1e-12);
        assert_eq!(max_abs_after(&t, &x, 3.5), Some(2.0));
        assert_eq!(max_abs_after(&t, &x, 4.5), None);
        assert_eq!(final_mean(&[], &[], 0.5), None);
    }
}
