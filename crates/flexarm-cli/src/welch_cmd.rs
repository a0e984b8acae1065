//! `flexarm welch`: Welch's t-test between two controllers on one measure,
//! over the repeats that `flexarm compare` stored in `runs.csv` (the
//! statistical comparison the thesis' operator program offered).

use anyhow::{Context, bail};
use flexarm_study::measures::MeasureStatus;
use flexarm_study::statistics::{MeanStd, welch_t_test};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// `runs.csv` written by `flexarm compare`.
    #[arg(long, default_value = "out/compare/runs.csv")]
    runs: PathBuf,
    /// First controller key (e.g. gs-lqr).
    #[arg(long)]
    a: String,
    /// Second controller key (e.g. mrac).
    #[arg(long)]
    b: String,
    /// Measure key, as in summary.json (e.g. energy_z_mm2, theta2_max_deg).
    #[arg(long)]
    measure: String,
    /// Payload change (kg), as written in runs.csv.
    #[arg(long, default_value = "0.0", allow_negative_numbers = true)]
    payload: String,
    /// Standard test, as written in runs.csv: tracking or disturbance.
    #[arg(long, default_value = "tracking")]
    test: String,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

/// One controller's runs of the measure: the values, and the runs without one.
#[derive(Default)]
struct Side {
    values: Vec<f64>,
    not_settled: usize,
    too_short: usize,
}

impl Side {
    fn runs(&self) -> usize {
        self.values.len() + self.not_settled + self.too_short
    }

    /// "(n = 4 of 5 runs; 1 not settled, left out)"
    fn count_text(&self) -> String {
        let mut text = format!("n = {}", self.values.len());
        if self.values.len() < self.runs() {
            text += &format!(" of {} runs;", self.runs());
            if self.not_settled > 0 {
                text += &format!(" {} not settled", self.not_settled);
            }
            if self.too_short > 0 {
                text += &format!(" {} too short for the measure", self.too_short);
            }
            text += ", left out";
        }
        text
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let path = &args.runs;
    let what = "runs file (written by `flexarm compare`)";
    let bytes = crate::input::read_limited(path, flexarm_model::bounds::MAX_RUNS_CSV_BYTES, what)?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers()?.clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name:?}", path.display()))
    };
    let (c, p, t, m, v, st) = (
        column("controller")?,
        column("payload_delta_kg")?,
        column("test")?,
        column("measure")?,
        column("value")?,
        column("status")?,
    );
    let payload: f64 = args
        .payload
        .parse()
        .with_context(|| format!("--payload: {:?} is not a number", args.payload))?;
    let (mut a, mut b) = (Side::default(), Side::default());
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        // The csv error names the line itself.
        let record = record.with_context(|| path.display().to_string())?;
        let row_payload: f64 = record[p]
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite())
            .with_context(|| {
                format!(
                    "{}:{line}: payload_delta_kg {:?} is not a number",
                    path.display(),
                    &record[p]
                )
            })?;
        if (row_payload - payload).abs() >= 1e-9 || record[t] != *args.test || record[m] != *args.measure {
            continue;
        }
        let side = if record[c] == *args.a {
            &mut a
        } else if record[c] == *args.b {
            &mut b
        } else {
            continue;
        };
        match MeasureStatus::from_key(&record[st]) {
            Some(MeasureStatus::Measured) => {
                let value = record[v]
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .with_context(|| {
                        format!(
                            "{}:{line}: value {:?} is not a finite number",
                            path.display(),
                            &record[v]
                        )
                    })?;
                side.values.push(value);
            }
            Some(MeasureStatus::NotSettled) => side.not_settled += 1,
            Some(MeasureStatus::TooShort) => side.too_short += 1,
            None => {
                let known: Vec<_> = MeasureStatus::ALL.iter().map(|s| s.key()).collect();
                bail!(
                    "{}:{line}: status {:?} is not one of {}",
                    path.display(),
                    &record[st],
                    known.join(", ")
                )
            }
        }
    }
    for (who, side) in [(&args.a, &a), (&args.b, &b)] {
        if side.runs() == 0 {
            bail!(
                "{}: no runs of {who:?} for measure {:?}, test {:?}, payload {}",
                path.display(),
                args.measure,
                args.test,
                args.payload
            );
        }
    }
    let (sa, sb) = (MeanStd::of(&a.values), MeanStd::of(&b.values));
    let test = welch_t_test(&a.values, &b.values);
    let counts = |s: &Side| serde_json::json!({"runs": s.runs(), "not_settled": s.not_settled, "too_short": s.too_short});
    if args.json {
        outln!(
            "{}",
            serde_json::json!({"a": sa, "b": sb, "a_runs": counts(&a), "b_runs": counts(&b), "welch": test, "measure": args.measure})
        );
        return Ok(());
    }
    let describe = |s: Option<MeanStd>, side: &Side| match s {
        None => format!("no value ({})", side.count_text()),
        Some(s) => format!("{:.4} ± {:.4} ({})", s.mean, s.std, side.count_text()),
    };
    outln!("{} {}: {}", args.measure, args.a, describe(sa, &a));
    outln!("{} {}: {}", args.measure, args.b, describe(sb, &b));
    match test {
        Some(w) => outln!(
            "Welch t = {:.3}, {:.1} degrees of freedom, two-sided p = {:.4}",
            w.t,
            w.degrees_of_freedom,
            w.p_value
        ),
        None => outln!("Welch's test is undefined: fewer than two values on a side, or no spread"),
    }
    if a.not_settled + b.not_settled > 0 {
        outln!(
            "note: runs that did not settle are left out; their settling times are longer than the record allowed, so the test is of the settled runs only"
        );
    }
    Ok(())
}
