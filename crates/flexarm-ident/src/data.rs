//! Measured data in and out (docs/data-formats.md): time series of a modal
//! test as CSV, and FRFs as CSV (here) or as Universal File Format dataset 58
//! ([`crate::uff`]).
//!
//! A time series: a header row, then one row per sample. The first column is
//! `time_s` (uniformly spaced); each other column is one channel, its name
//! ending in its unit (`force_N`, `a3y_m_s2`, `v_m_s`, `d_m`). One of them
//! is the input (the force), the others the responses.
//!
//! An FRF file: `frequency_hz`, then three columns per response,
//! `{response}_per_{input}_re`, `…_im` and `…_coherence` (H in response
//! units per input unit; NaN where undefined).

use crate::Complex64;
use crate::frf::Frf;
use crate::modal::FrfKind;
use thiserror::Error;

/// Most bytes of a data file read (a minute of 16 channels at 10 kHz as text is about 200 MB).
pub const MAX_DATA_FILE_BYTES: u64 = 512 << 20;
/// Highest sample rate accepted (Hz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;
/// How far a time stamp may sit from the uniform grid, in sample periods.
pub const TIME_GRID_TOLERANCE: f64 = 1e-3;

/// A data file that cannot be read (or written) as documented; every message
/// names the file, and the row and column (CSV) or the line (UFF) where there is one.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DataError {
    #[error("{file}: {reason}")]
    Layout { file: String, reason: String },
    #[error("{file}, row {row}, column {column:?}: {reason}")]
    Value {
        file: String,
        row: usize,
        column: String,
        reason: String,
    },
    /// A line of a line-oriented file (UFF, [`crate::uff`]), counted from 1.
    #[error("{file}, line {line}: {reason}")]
    Line {
        file: String,
        line: usize,
        reason: String,
    },
}

/// A time series: the sample rate and the named channels.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    pub sample_rate_hz: f64,
    /// (column name, samples), in file order, `time_s` excluded.
    pub channels: Vec<(String, Vec<f64>)>,
}

/// A reader of the CSV text of `file` (fields trimmed) and its header row.
pub(crate) fn csv_with_header<'t>(
    file: &str,
    text: &'t str,
) -> Result<(csv::Reader<&'t [u8]>, Vec<String>), DataError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| DataError::Layout {
            file: file.to_string(),
            reason: format!("no header row ({e})"),
        })?
        .iter()
        .map(str::to_string)
        .collect();
    Ok((reader, header))
}

/// The rows of a CSV text: its header and its numbers, checked.
fn numeric_table(file: &str, text: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), DataError> {
    let layout = |reason: String| DataError::Layout {
        file: file.to_string(),
        reason,
    };
    let (mut reader, header) = csv_with_header(file, text)?;
    let mut columns = vec![Vec::new(); header.len()];
    for (r, record) in reader.records().enumerate() {
        let row = r + 2;
        let record = record.map_err(|e| layout(format!("row {row}: {e}")))?;
        for (c, field) in record.iter().enumerate() {
            let value: f64 = field.parse().map_err(|_| DataError::Value {
                file: file.to_string(),
                row,
                column: header[c].clone(),
                reason: format!("{field:?} is not a number"),
            })?;
            columns[c].push(value);
        }
    }
    Ok((header, columns))
}

impl TimeSeries {
    /// Parses the CSV text of `file` (the module's layout).
    pub fn from_csv_str(file: &str, text: &str) -> Result<Self, DataError> {
        let layout = |reason: String| DataError::Layout {
            file: file.to_string(),
            reason,
        };
        let (header, mut columns) = numeric_table(file, text)?;
        if header.first().map(String::as_str) != Some("time_s") || header.len() < 3 {
            return Err(layout(format!(
                "the header must be time_s, then two channels at least (the force and a response), got {header:?}"
            )));
        }
        if let Some(c) = (1..header.len()).find(|&c| header[..c].contains(&header[c])) {
            return Err(layout(format!("the column {:?} appears twice", header[c])));
        }
        let time = columns.remove(0);
        if time.len() < 2 {
            return Err(layout(format!("{} samples: two at least", time.len())));
        }
        let period = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
        let sample_rate_hz = 1.0 / period;
        if !(period > 0.0 && sample_rate_hz <= MAX_SAMPLE_RATE_HZ) {
            return Err(layout(format!(
                "time_s runs from {} to {} s over {} samples: a sample rate of {sample_rate_hz} Hz, outside (0, {MAX_SAMPLE_RATE_HZ}] Hz",
                time[0],
                time[time.len() - 1],
                time.len()
            )));
        }
        if let Some(k) = (0..time.len())
            .find(|&k| (time[k] - (time[0] + k as f64 * period)).abs() > TIME_GRID_TOLERANCE * period)
        {
            return Err(DataError::Value {
                file: file.to_string(),
                row: k + 2,
                column: "time_s".into(),
                reason: format!(
                    "{} s is off the uniform grid of {period} s from {} s (samples must be equally spaced)",
                    time[k], time[0]
                ),
            });
        }
        for (name, values) in header[1..].iter().zip(&columns) {
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(DataError::Value {
                    file: file.to_string(),
                    row: k + 2,
                    column: name.clone(),
                    reason: format!("{} is not finite", values[k]),
                });
            }
        }
        Ok(TimeSeries {
            sample_rate_hz,
            channels: header[1..].iter().cloned().zip(columns).collect(),
        })
    }

    /// Writes the series in the module's layout (`time_s` from 0, then the
    /// channels; 10 significant digits), which [`TimeSeries::from_csv_str`] reads.
    pub fn write_csv(&self, out: impl std::io::Write) -> std::io::Result<()> {
        use std::io::Write;
        let mut out = std::io::BufWriter::new(out);
        write!(out, "time_s")?;
        for (name, _) in &self.channels {
            write!(out, ",{name}")?;
        }
        writeln!(out)?;
        let samples = self.channels.first().map_or(0, |(_, s)| s.len());
        for k in 0..samples {
            write!(out, "{:.9e}", k as f64 / self.sample_rate_hz)?;
            for (_, series) in &self.channels {
                write!(out, ",{:.9e}", series[k])?;
            }
            writeln!(out)?;
        }
        out.flush()
    }

    /// The channel named `name`.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

/// What an FRF from a force to a response of this unit suffix is.
pub fn kind_of_response(name: &str) -> Option<FrfKind> {
    if name.ends_with("_m_s2") {
        Some(FrfKind::Accelerance)
    } else if name.ends_with("_m_s") {
        Some(FrfKind::Mobility)
    } else if name.ends_with("_m") {
        Some(FrfKind::Receptance)
    } else {
        None
    }
}

/// A set of FRFs to one input, as an FRF file holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfSet {
    pub input: String,
    pub frequencies_hz: Vec<f64>,
    /// (response name, H, γ²).
    pub responses: Vec<(String, Vec<Complex64>, Vec<f64>)>,
}

impl FrfSet {
    /// The FRFs `frfs` of the responses `names` to `input` (all on the same lines).
    pub fn new(input: &str, names: &[String], frfs: &[Frf]) -> Self {
        FrfSet {
            input: input.to_string(),
            frequencies_hz: frfs.first().map_or_else(Vec::new, |f| f.frequencies_hz.clone()),
            responses: names
                .iter()
                .zip(frfs)
                .map(|(n, f)| (n.clone(), f.values.clone(), f.coherence.clone()))
                .collect(),
        }
    }

    /// As CSV text (the module's layout).
    pub fn to_csv_string(&self) -> String {
        let mut out = String::from("frequency_hz");
        for (name, ..) in &self.responses {
            for part in ["re", "im", "coherence"] {
                out.push_str(&format!(",{name}_per_{}_{part}", self.input));
            }
        }
        out.push('\n');
        for (k, f) in self.frequencies_hz.iter().enumerate() {
            out.push_str(&format!("{f:.9e}"));
            for (_, h, coherence) in &self.responses {
                out.push_str(&format!(",{:.9e},{:.9e},{:.9e}", h[k].re, h[k].im, coherence[k]));
            }
            out.push('\n');
        }
        out
    }

    /// Parses the CSV text of `file` (the module's layout).
    pub fn from_csv_str(file: &str, text: &str) -> Result<Self, DataError> {
        let layout = |reason: String| DataError::Layout {
            file: file.to_string(),
            reason,
        };
        let (header, columns) = numeric_table(file, text)?;
        if header.first().map(String::as_str) != Some("frequency_hz")
            || header.len() < 4
            || (header.len() - 1) % 3 != 0
        {
            return Err(layout(
                "the header must be frequency_hz, then {response}_per_{input}_re, _im and _coherence per response".into(),
            ));
        }
        let mut input = None;
        let mut responses = Vec::new();
        for (i, triple) in header[1..].chunks(3).enumerate() {
            let stem = triple[0].strip_suffix("_re").unwrap_or_default();
            let (response, this_input) = stem.split_once("_per_").ok_or_else(|| {
                layout(format!(
                    "column {:?} is not {{response}}_per_{{input}}_re",
                    triple[0]
                ))
            })?;
            if triple[1] != format!("{stem}_im") || triple[2] != format!("{stem}_coherence") {
                return Err(layout(format!(
                    "columns {triple:?} are not {stem}_re, _im, _coherence"
                )));
            }
            if input.get_or_insert_with(|| this_input.to_string()) != this_input {
                return Err(layout(format!(
                    "every response must be to one input; {triple:?} is not"
                )));
            }
            let (re, im, coherence) = (&columns[1 + 3 * i], &columns[2 + 3 * i], &columns[3 + 3 * i]);
            let h = re.iter().zip(im).map(|(r, m)| Complex64::new(*r, *m)).collect();
            responses.push((response.to_string(), h, coherence.clone()));
        }
        Ok(FrfSet {
            input: input.unwrap_or_default(),
            frequencies_hz: columns[0].clone(),
            responses,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A time series is read with its sample rate from the time column; a
    /// gap in the time column, a word for a number, a missing force and a
    /// column named twice are refused, naming the file, the row and the column.
    /// A written series reads back with its rate and channels to the
    /// written 10 digits.
    #[test]
    fn time_series_round_trip() {
        let series = TimeSeries {
            sample_rate_hz: 250.0,
            channels: vec![
                ("force_N".into(), vec![1.0, -0.5, 1.0 / 3.0]),
                ("a1y_m_s2".into(), vec![2e-3, 7.0, -1e5]),
            ],
        };
        let mut text = Vec::new();
        series.write_csv(&mut text).unwrap();
        let back = TimeSeries::from_csv_str("back.csv", std::str::from_utf8(&text).unwrap()).unwrap();
        assert!((back.sample_rate_hz / 250.0 - 1.0).abs() < 1e-9);
        for ((name, a), (other, b)) in series.channels.iter().zip(&back.channels) {
            assert_eq!(name, other);
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 5e-10 * x.abs(), "{x} {y}");
            }
        }
    }

    #[test]
    fn time_series_are_read_and_bad_ones_located() {
        let text = "time_s,force_N,a3y_m_s2\n0.000,1.0,0.5\n0.001,-1.0,0.25\n0.002,0.5,-0.5\n";
        let series = TimeSeries::from_csv_str("test.csv", text).unwrap();
        approx::assert_relative_eq!(series.sample_rate_hz, 1000.0, max_relative = 1e-12);
        assert_eq!(series.channel("a3y_m_s2").unwrap(), &[0.5, 0.25, -0.5]);
        let gap = "time_s,force_N,a_m_s2\n0,1,1\n0.001,1,1\n0.0025,1,1\n0.003,1,1\n";
        let err = TimeSeries::from_csv_str("gap.csv", gap).unwrap_err().to_string();
        assert!(err.starts_with("gap.csv, row 4, column \"time_s\""), "{err}");
        let word = "time_s,force_N,a_m_s2\n0,1,1\n0.001,one,1\n";
        let err = TimeSeries::from_csv_str("word.csv", word)
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "word.csv, row 3, column \"force_N\": \"one\" is not a number"
        );
        assert!(TimeSeries::from_csv_str("one.csv", "time_s,force_N\n0,1\n0.1,2\n").is_err());
        let twice =
            TimeSeries::from_csv_str("twice.csv", "time_s,force_N,force_N\n0,1,1\n0.1,2,2\n").unwrap_err();
        assert_eq!(
            twice.to_string(),
            "twice.csv: the column \"force_N\" appears twice"
        );
    }

    /// An FRF set written and read back is the same, NaN lines included; the
    /// response kinds follow the unit suffixes.
    #[test]
    fn frf_files_round_trip() {
        let set = FrfSet {
            input: "force_N".into(),
            frequencies_hz: vec![0.0, 0.25],
            responses: vec![(
                "a3y_m_s2".into(),
                vec![Complex64::new(f64::NAN, f64::NAN), Complex64::new(1.5, -2.0)],
                vec![f64::NAN, 0.98],
            )],
        };
        let text = set.to_csv_string();
        assert!(text.starts_with(
            "frequency_hz,a3y_m_s2_per_force_N_re,a3y_m_s2_per_force_N_im,a3y_m_s2_per_force_N_coherence\n"
        ));
        let back = FrfSet::from_csv_str("frf.csv", &text).unwrap();
        assert_eq!(back.input, "force_N");
        assert_eq!(back.responses[0].0, "a3y_m_s2");
        assert!(back.responses[0].1[0].re.is_nan() && back.responses[0].2[0].is_nan());
        assert_eq!(back.responses[0].1[1], Complex64::new(1.5, -2.0));
        assert_eq!(kind_of_response("a3y_m_s2"), Some(FrfKind::Accelerance));
        assert_eq!(kind_of_response("v_m_s"), Some(FrfKind::Mobility));
        assert_eq!(kind_of_response("force_N"), None);
    }
}
