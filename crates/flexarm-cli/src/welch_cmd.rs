//! `flexarm welch`: Welch's t-test between two controllers on one measure,
//! over the repeats that `flexarm compare` stored in `runs.csv` (the
//! statistical comparison the thesis' operator program offered).

use anyhow::{Context, bail};
use flexarm_core::statistics::{MeanStd, welch_t_test};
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
    #[arg(long, default_value = "tracking")]
    test: String,
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let path = &args.runs;
    let what = "runs file (written by `flexarm compare`)";
    let bytes = crate::input::read_limited(path, flexarm_core::bounds::MAX_RUNS_CSV_BYTES, what)?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers()?.clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name:?}", path.display()))
    };
    let (c, p, t, m, v) = (
        column("controller")?,
        column("payload_delta_kg")?,
        column("test")?,
        column("measure")?,
        column("value")?,
    );
    let payload: f64 = args
        .payload
        .parse()
        .with_context(|| format!("--payload: {:?} is not a number", args.payload))?;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (line, record) in reader.records().enumerate() {
        let record = record.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        let same_payload = record[p].parse::<f64>().is_ok_and(|x| (x - payload).abs() < 1e-9);
        if !same_payload || record[t] != *args.test || record[m] != *args.measure {
            continue;
        }
        // An empty value is a run that never settled: not a number, left out.
        let value = record[v].parse::<f64>().unwrap_or(f64::NAN);
        if record[c] == *args.a {
            a.push(value);
        } else if record[c] == *args.b {
            b.push(value);
        }
    }
    for (who, samples) in [(&args.a, &a), (&args.b, &b)] {
        if samples.is_empty() {
            bail!(
                "{}: no runs of {who:?} for measure {:?}, test {:?}, payload {}",
                path.display(),
                args.measure,
                args.test,
                args.payload
            );
        }
    }
    let (sa, sb) = (MeanStd::of(&a), MeanStd::of(&b));
    let test = welch_t_test(&a, &b);
    if args.json {
        outln!(
            "{}",
            serde_json::json!({"a": sa, "b": sb, "welch": test, "measure": args.measure})
        );
        return Ok(());
    }
    let describe = |s: Option<MeanStd>| {
        s.map_or("no finite value".into(), |s| {
            format!("{:.4} ± {:.4} (n = {})", s.mean, s.std, s.n)
        })
    };
    outln!("{} {}: {}", args.measure, args.a, describe(sa));
    outln!("{} {}: {}", args.measure, args.b, describe(sb));
    match test {
        Some(w) => outln!(
            "Welch t = {:.3}, {:.1} degrees of freedom, two-sided p = {:.4}",
            w.t,
            w.degrees_of_freedom,
            w.p_value
        ),
        None => outln!("Welch's test is undefined: fewer than two finite values on a side, or no spread"),
    }
    Ok(())
}
