//! The vocabulary the comparison's outputs share: each test's measure rows
//! (key and label, in the order of Tables 11.2-11.3), the payload keys, and
//! the status of a measure in runs.csv. The CLI's tables, CSV files, report
//! and summary.json, and any other front end, name things with these, so a
//! file written by one is read by another ([`MeasureStatus::from_key`] is
//! what `flexarm welch` reads runs.csv with).

use crate::experiments::StandardTest;
use crate::metrics::{self, Measure};
use serde::{Deserialize, Serialize};

/// A row of Tables 11.2-11.3: the measure's key and label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct MeasureRow {
    /// Stable key for JSON and CSV, e.g. `theta1_ss_deg`.
    pub key: &'static str,
    /// Row label as in the tables, with its unit.
    pub label: &'static str,
}

/// The test's measure keys and labels in table order (the order of
/// [`crate::experiments::Measures::named`]).
pub fn measure_rows(test: StandardTest) -> Vec<MeasureRow> {
    let rows: &[(&'static str, &'static str)] = match test {
        StandardTest::Tracking => &metrics::TRACKING_ROWS,
        StandardTest::Disturbance => &metrics::DISTURBANCE_ROWS,
    };
    rows.iter()
        .map(|&(key, label)| MeasureRow { key, label })
        .collect()
}

/// A payload change as summary.json and runs.csv key it: "0.0", "0.5", "-0.2".
pub fn payload_key(delta_kg: f64) -> String {
    format!("{delta_kg:.1}")
}

/// Whether a run's measure has a value, and if not why: the `status` column
/// of runs.csv, beside an empty `value`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeasureStatus {
    /// [`Measure::Value`].
    Measured,
    /// [`Measure::NotSettled`].
    NotSettled,
    /// [`Measure::TooShort`].
    TooShort,
}

impl MeasureStatus {
    /// Every status, in the order a message lists them.
    pub const ALL: [MeasureStatus; 3] = [
        MeasureStatus::Measured,
        MeasureStatus::NotSettled,
        MeasureStatus::TooShort,
    ];

    /// The status whose [`MeasureStatus::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.key() == key)
    }

    /// As runs.csv writes it (`measured`, `not-settled`, `too-short`); also its serde name.
    pub fn key(self) -> &'static str {
        match self {
            MeasureStatus::Measured => "measured",
            MeasureStatus::NotSettled => "not-settled",
            MeasureStatus::TooShort => "too-short",
        }
    }
}

impl Measure {
    /// The measure's [`MeasureStatus`].
    pub fn status(self) -> MeasureStatus {
        match self {
            Measure::Value(_) => MeasureStatus::Measured,
            Measure::NotSettled { .. } => MeasureStatus::NotSettled,
            Measure::TooShort { .. } => MeasureStatus::TooShort,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{DisturbanceMeasures, TrackingMeasures};

    /// The rows name the measures in the order `named()` lists them, so a
    /// table's row i is the run's measure i.
    #[test]
    fn rows_follow_the_named_measures() {
        let m = Measure::Value(1.0);
        let tracking = TrackingMeasures {
            steady_state_error_deg: vec![m; 3],
            max_tracking_error_deg: vec![m; 3],
            max_deflection_mm: [m; 2],
            settling_time_s: [m; 2],
        };
        let disturbance = DisturbanceMeasures {
            energy_mm2_s: [m; 2],
            settling_time_s: [m; 2],
            peak_deflection_mm: [m; 2],
        };
        for (test, named) in [
            (StandardTest::Tracking, tracking.named()),
            (StandardTest::Disturbance, disturbance.named()),
        ] {
            let rows: Vec<_> = measure_rows(test).iter().map(|r| (r.key, r.label)).collect();
            let named: Vec<_> = named.iter().map(|n| (n.key.as_ref(), n.label.as_ref())).collect();
            assert_eq!(rows, named, "{test:?}");
        }
    }

    /// Keys round-trip through `from_key` and equal the serde names, so the
    /// CSV, JSON and command-line spellings are one.
    #[test]
    fn keys_round_trip_and_are_the_serde_names() {
        for s in MeasureStatus::ALL {
            assert_eq!(MeasureStatus::from_key(s.key()), Some(s));
            assert_eq!(serde_json::to_value(s).unwrap(), s.key());
        }
        for t in StandardTest::ALL {
            assert_eq!(StandardTest::from_key(t.key()), Some(t));
            assert_eq!(serde_json::to_value(t).unwrap(), t.key());
        }
        assert_eq!(MeasureStatus::from_key("settled"), None);
        assert_eq!(
            Measure::NotSettled { observed_s: 1.0 }.status(),
            MeasureStatus::NotSettled
        );
        assert_eq!([0.0, 0.5, -0.2].map(payload_key), ["0.0", "0.5", "-0.2"]);
    }
}
