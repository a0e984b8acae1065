//! `flexarm tune`: a robot file's parameters fitted to measured natural
//! frequencies (§6.5), reported like Table 6.1 and Table 6.2, and the tuned
//! robot file written.

use crate::output::{json_text, write_atomically, write_json};
use crate::run_folder::RunFolder;
use crate::{input, robot_arg};
use anyhow::Context;
use clap::Parser;
use flexarm_ident::tune::file::{THESIS_SECTION_6_5, TuneFile};
use flexarm_ident::tune::lm::LmOptions;
use flexarm_ident::tune::{self, FittedParameter, MatchedFrequency, Tuning, model_frequencies, robot_keys};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// The name of the embedded tuning file of §6.5.
const THESIS_TARGETS: &str = "thesis-6.5";

#[derive(Parser, Debug)]
pub struct Args {
    /// The robot to tune: an embedded name or a robot TOML file of either kind.
    #[arg(long, default_value = "thesis-estimated")]
    robot: String,
    /// The tuning file (parameters with bounds, measured frequencies, checks;
    /// docs/data-formats.md §4), or `thesis-6.5`: §6.5's run, Table 6.1's
    /// parameters fitted to Table 6.2, checked on Tables 5.4-5.5.
    #[arg(long, default_value = THESIS_TARGETS)]
    targets: String,
    /// A robot printed beside the fit: its values of the same keys and its
    /// frequencies (e.g. `thesis`, the identified column of Table 6.1).
    #[arg(long)]
    reference: Option<String>,
    /// At most this many model evaluations (1-100 000).
    #[arg(long, default_value_t = 5000, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_evaluations: u32,
    /// Name of the tuned robot (default: the robot's name with `-tuned`).
    #[arg(long)]
    name: Option<String>,
    /// Output directory (tuned.toml, tuning.json, frequencies.csv).
    #[arg(long, default_value = "out/tune")]
    out: PathBuf,
    /// Print JSON instead of tables.
    #[arg(long)]
    json: bool,
}

/// What `--json` prints and tuning.json holds.
#[derive(Serialize)]
struct Summary<'a> {
    robot: &'a str,
    targets: &'a str,
    tuning: &'a Tuning,
    rms_error_percent_start: f64,
    rms_error_percent_fitted: f64,
    reference: Option<Reference>,
}

#[derive(Serialize)]
struct Reference {
    robot: String,
    values: Vec<f64>,
    targets: Vec<MatchedFrequency>,
    checks: Vec<MatchedFrequency>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let (targets_name, targets_text) = if args.targets == THESIS_TARGETS {
        (THESIS_TARGETS.to_string(), THESIS_SECTION_6_5.to_string())
    } else {
        let limit = flexarm_model::bounds::MAX_SETTINGS_FILE_BYTES as u64;
        let text = input::read_text_limited(args.targets.as_ref(), limit, "tuning file")?;
        (args.targets.clone(), text)
    };
    let file = TuneFile::from_toml_str(&targets_name, &targets_text)?;
    let robot_text = robot_arg::robot_text(&args.robot)?;
    let options = LmOptions {
        max_evaluations: args.max_evaluations as usize,
        ..Default::default()
    };
    let mut bar = crate::progress::DelayedProgress::new("tuning");
    let max = options.max_evaluations;
    let tuning = tune::tune(&args.robot, &robot_text, &file, options, &mut |done| {
        bar.update_count(done, max, "model evaluations")
    })
    .with_context(|| format!("tuning robot {:?} to {targets_name:?}", args.robot))?;
    bar.finish();
    let reference = args
        .reference
        .as_deref()
        .map(|name| reference_of(name, &file))
        .transpose()?;
    let summary = Summary {
        robot: &args.robot,
        targets: &targets_name,
        tuning: &tuning,
        rms_error_percent_start: tune::rms_error_percent(&tuning.targets_start),
        rms_error_percent_fitted: tune::rms_error_percent(&tuning.targets_fitted),
        reference,
    };
    let mut tuned = tuning.tuned_robot.clone();
    let base_name = tuned
        .get("name")
        .and_then(|v| v.as_str())
        .unwrap_or("robot")
        .to_string();
    let new_name = args.name.clone().unwrap_or_else(|| format!("{base_name}-tuned"));
    tuned.insert("name".into(), toml::Value::String(new_name));
    let folder = RunFolder::begin(&args.out, "tune")?;
    let robot_path = folder.dir().join("tuned.toml");
    write_atomically(&robot_path, |w| {
        writeln!(
            w,
            "# {base_name} tuned by `flexarm tune` to {targets_name} (§6.5); keys fitted:"
        )?;
        for p in &tuning.parameters {
            writeln!(
                w,
                "#   {} = {:.6} (start {:.6}, resolution {:.3})",
                p.key, p.fitted, p.start, p.resolution
            )?;
        }
        write!(w, "{tuned}")?;
        Ok(())
    })?;
    let json_path = folder.dir().join("tuning.json");
    write_json(&json_path, &summary)?;
    let csv_path = folder.dir().join("frequencies.csv");
    write_atomically(&csv_path, |w| {
        writeln!(
            w,
            "kind,label,theta_deg,plane,rank,measured_hz,start_hz,fitted_hz,fitted_error_percent"
        )?;
        let rows = [
            ("target", &tuning.targets_start, &tuning.targets_fitted),
            ("check", &tuning.checks_start, &tuning.checks_fitted),
        ];
        for (kind, start, fitted) in rows {
            for (s, f) in start.iter().zip(fitted) {
                let theta: Vec<String> = s.theta_deg.iter().map(|a| a.to_string()).collect();
                writeln!(
                    w,
                    "{kind},\"{}\",\"{}\",{},{},{},{:.6},{:.6},{:.4}",
                    s.label.replace('"', "'"),
                    theta.join(" "),
                    plane_name(s),
                    s.rank,
                    s.measured_hz,
                    s.model_hz,
                    f.model_hz,
                    f.error_percent
                )?;
            }
        }
        Ok(())
    })?;
    let written: Vec<PathBuf> = [robot_path, json_path, csv_path]
        .iter()
        .map(|p| folder.final_path(p))
        .collect();
    folder.commit()?;
    if args.json {
        outln!("{}", json_text(&summary)?);
        return Ok(());
    }
    print_tables(&summary);
    for path in written {
        outln!("wrote {}", path.display());
    }
    Ok(())
}

fn plane_name(m: &MatchedFrequency) -> &'static str {
    match m.plane {
        flexarm_model::modal::Plane::InPlane => "in-plane",
        flexarm_model::modal::Plane::OutOfPlane => "out-of-plane",
    }
}

/// The reference robot's values of the fitted keys and its frequencies.
fn reference_of(name: &str, file: &TuneFile) -> anyhow::Result<Reference> {
    let table: toml::Table = robot_arg::robot_text(name)?
        .parse()
        .with_context(|| format!("reference robot {name:?}"))?;
    let values = file
        .parameter
        .iter()
        .map(|p| robot_keys::get(&table, &p.key))
        .collect::<Result<Vec<f64>, _>>()
        .with_context(|| format!("reference robot {name:?}"))?;
    let hold = file.hold();
    let frequencies = |targets| {
        model_frequencies(name, &table, &hold, targets).with_context(|| format!("reference robot {name:?}"))
    };
    Ok(Reference {
        robot: name.to_string(),
        values,
        targets: frequencies(&file.target)?,
        checks: frequencies(&file.check)?,
    })
}

fn standard_error(p: &FittedParameter, dof: isize) -> String {
    match p.standard_error_percent {
        Some(se) => format!("{se:.2} %"),
        None if p.resolution < 1.0 - tune::RESOLVED => "n/a (not determined alone)".into(),
        None => format!("n/a ({dof} degrees of freedom)"),
    }
}

fn print_tables(summary: &Summary) {
    let t = summary.tuning;
    let reference = summary.reference.as_ref();
    outln!(
        "tuned {} to {}: {} targets, {} parameters, {} combinations determined (singular values {}); {:?} after {} evaluations",
        summary.robot,
        summary.targets,
        t.targets_fitted.len(),
        t.parameters.len(),
        t.determined_combinations,
        t.singular_values
            .iter()
            .map(|s| format!("{s:.2e}"))
            .collect::<Vec<_>>()
            .join(", "),
        t.termination,
        t.evaluations
    );
    if t.termination == flexarm_ident::tune::lm::Termination::EvaluationCap {
        outln!(
            "NOT CONVERGED: the cap of model evaluations was reached; the values below are the last accepted point (raise --max-evaluations)"
        );
    }
    outln!();
    let ref_head = reference.map_or(String::new(), |r| format!("{:>14}", r.robot));
    outln!(
        "{:<40}{:>12}{:>12}{ref_head}{:>12}  {:<28}bounds",
        "parameter",
        "start",
        "fitted",
        "resolution",
        "std error"
    );
    for (k, p) in t.parameters.iter().enumerate() {
        let r = reference.map_or(String::new(), |r| format!("{:>14.4}", r.values[k]));
        outln!(
            "{:<40}{:>12.4}{:>12.4}{r}{:>12.3}  {:<28}[{}, {}]{}",
            p.key,
            p.start,
            p.fitted,
            p.resolution,
            standard_error(p, t.degrees_of_freedom),
            p.lower,
            p.upper,
            if p.at_bound { " at a bound" } else { "" }
        );
    }
    for (title, start, fitted, refs) in [
        (
            "fitted",
            &t.targets_start,
            &t.targets_fitted,
            reference.map(|r| &r.targets),
        ),
        (
            "checked (not fitted)",
            &t.checks_start,
            &t.checks_fitted,
            reference.map(|r| &r.checks),
        ),
    ] {
        if start.is_empty() {
            continue;
        }
        outln!();
        let ref_head = reference.map_or(String::new(), |r| format!("{:>22}", r.robot));
        outln!(
            "{title:<40}{:>12}{:>20}{:>20}{ref_head}",
            "measured Hz",
            "start Hz (err %)",
            "fitted Hz (err %)"
        );
        for (i, (s, f)) in start.iter().zip(fitted.iter()).enumerate() {
            let r = refs.map_or(String::new(), |r| {
                format!("{:>12.3} ({:+6.1})", r[i].model_hz, r[i].error_percent)
            });
            outln!(
                "{:<40}{:>12.3}{:>12.3} ({:+6.1}){:>12.3} ({:+6.1}){r}",
                s.label,
                s.measured_hz,
                s.model_hz,
                s.error_percent,
                f.model_hz,
                f.error_percent
            );
        }
        outln!(
            "{:<40}{:>12}{:>20}{:>20}",
            "rms error %",
            "",
            format!("{:.2}", tune::rms_error_percent(start)),
            format!("{:.2}", tune::rms_error_percent(fitted))
        );
    }
}
