//! Two sets of stored runs side by side (issue 15 §3, the statistics of
//! Chapter 11): per measure, each set's mean, standard deviation and the
//! runs that entered (a run without a value — not settled, too short — is
//! counted as excluded, never as 0), and Welch's t-test of equal means
//! (`flexarm_study::statistics`), n/a with the reason where it is undefined.

use crate::store::StoredRun;
use flexarm_study::statistics::{MeanStd, welch_t_test};
use serde::Serialize;

/// One measure compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasureComparison {
    pub key: String,
    pub label: String,
    pub a: Side,
    pub b: Side,
    /// Welch's t-test, when both sides have two values and one varies.
    pub welch: Option<flexarm_study::statistics::WelchTest>,
    /// Why there is no test, where there is none.
    pub note: Option<String>,
}

/// One set's values of a measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Side {
    /// Mean and sample standard deviation of the values; `None` without any.
    pub stats: Option<MeanStd>,
    /// Runs with a value, and runs without one.
    pub entered: usize,
    pub excluded: usize,
}

/// Measure `key` of `run`: its value, or why it has none (the run's note;
/// "not measured" when the run has no such measure).
pub(crate) fn measure(run: &StoredRun, key: &str) -> Result<f64, String> {
    let found = run
        .measures
        .as_array()
        .and_then(|ms| ms.iter().find(|m| m["key"] == key));
    match found {
        None => Err("not measured".to_string()),
        Some(m) => m["value"]
            .as_f64()
            .ok_or_else(|| m["note"].as_str().unwrap_or("no value").to_string()),
    }
}

fn values(runs: &[StoredRun], key: &str) -> (Vec<f64>, usize) {
    let mut values = Vec::new();
    let mut excluded = 0;
    for run in runs {
        match measure(run, key) {
            Ok(v) => values.push(v),
            Err(_) => excluded += 1,
        }
    }
    (values, excluded)
}

/// Every measure's key and label among `runs`, in the order they first appear.
pub(crate) fn measure_keys<'a>(runs: impl IntoIterator<Item = &'a StoredRun>) -> Vec<(String, String)> {
    runs.into_iter()
        .filter_map(|r| r.measures.as_array())
        .flatten()
        .filter_map(|m| Some((m["key"].as_str()?.to_string(), m["label"].as_str()?.to_string())))
        .fold(Vec::new(), |mut keys, k| {
            if !keys.iter().any(|(key, _)| *key == k.0) {
                keys.push(k);
            }
            keys
        })
}

/// Every measure of the runs of `a`, compared with `b`'s.
pub fn compare(a: &[StoredRun], b: &[StoredRun]) -> Vec<MeasureComparison> {
    let keys = measure_keys(a.iter().chain(b));
    keys.into_iter()
        .map(|(key, label)| {
            let ((va, xa), (vb, xb)) = (values(a, &key), values(b, &key));
            let welch = welch_t_test(&va, &vb);
            let note = match welch {
                Some(_) => None,
                None if va.len() < 2 || vb.len() < 2 => {
                    Some("n/a: fewer than two values on a side".to_string())
                }
                None => Some(
                    "n/a: neither side varies (the same runs repeated: give them other seeds)".to_string(),
                ),
            };
            MeasureComparison {
                key,
                label,
                a: Side {
                    stats: MeanStd::of(&va),
                    entered: va.len(),
                    excluded: xa,
                },
                b: Side {
                    stats: MeanStd::of(&vb),
                    entered: vb.len(),
                    excluded: xb,
                },
                welch,
                note,
            }
        })
        .collect()
}
