//! `flexarm compare`: the controller comparison of Chapter 11 — every
//! controller at the nominal and the heavier payload, tracking and
//! disturbance tests, repeated with different noise seeds on all cores —
//! as console tables, `summary.json`, CSV of every number, and an offline
//! HTML report with the figures of Chapter 11.

use crate::output::{write_atomically, write_run_csv};
use crate::progress::DelayedProgress;
use crate::report::{self, CostRow, Figure};
use crate::{experiment_arg, plots, robot_arg, step_cost};
use anyhow::{Context, bail};
use flexarm_core::comparison::{self, Comparison, ComparisonPlan};
use flexarm_core::controllers::{ControllerChoice, Designs};
use flexarm_core::experiments::{self, StandardTest};
use flexarm_core::metrics::NamedMeasure;
use flexarm_core::sim::RunLog;
use flexarm_core::statistics::MeanStd;
use flexarm_core::thesis_claims;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// Output directory (report.html, summary.json, CSV, plots).
    #[arg(long, default_value = "out/compare")]
    out: PathBuf,
    /// Runs per case, each with its own accelerometer noise seed.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Controllers to compare, comma-separated keys: pd, pd-high, lqr,
    /// gs-lqr, mrac, inv-gs (see `flexarm simulate --help`).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "pd,pd-high,gs-lqr,mrac,inv-gs"
    )]
    controllers: Vec<String>,
    /// Payload changes at the tip (kg), comma-separated, e.g. `-0.2,0,0.5`.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.0,0.5",
        allow_hyphen_values = true
    )]
    payloads: Vec<f64>,
    /// Simulated time per run (s); default 10 s, or the impulse plus 10 s.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Noise seed of the first repeat (repeat i uses seed + i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Controller and sensor settings over the thesis' (see `flexarm experiment`).
    #[arg(long)]
    experiment: Option<PathBuf>,
}

/// The test's measure keys and labels in table order.
pub fn measure_rows(test: StandardTest) -> Vec<NamedMeasure> {
    use flexarm_core::metrics::{DisturbanceMeasures, TrackingMeasures};
    match test {
        StandardTest::Tracking => TrackingMeasures {
            steady_state_error_deg: [0.0; 3],
            max_tracking_error_deg: [0.0; 3],
            max_deflection_mm: [0.0; 2],
            settling_time_s: [None; 2],
        }
        .named(),
        StandardTest::Disturbance => DisturbanceMeasures {
            energy_mm2_s: [0.0; 2],
            settling_time_s: [None; 2],
            peak_deflection_mm: [0.0; 2],
        }
        .named(),
    }
}

pub fn test_key(test: StandardTest) -> &'static str {
    match test {
        StandardTest::Tracking => "tracking",
        StandardTest::Disturbance => "disturbance",
    }
}

/// Payload keys as in summary.json: "0.0", "0.5".
pub fn payload_key(delta_kg: f64) -> String {
    format!("{delta_kg:.1}")
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let robot = robot_arg::load(&args.robot)?;
    let settings = experiment_arg::load(args.experiment.as_ref())?;
    let controllers = args
        .controllers
        .iter()
        .map(|k| {
            ControllerChoice::from_key(k).with_context(|| {
                let known: Vec<_> = ControllerChoice::ALL.iter().map(|c| c.key()).collect();
                format!(
                    "--controllers: unknown controller {k:?} (known: {})",
                    known.join(", ")
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if args.repeats == 0 {
        bail!("--repeats must be at least 1");
    }
    if let Some(bad) = args.payloads.iter().find(|p| !p.is_finite()) {
        bail!("--payloads: {bad} is not a finite number");
    }
    if let Some(d) = args.duration.filter(|d| !(*d > 0.0 && d.is_finite())) {
        bail!("--duration must be a positive number, got {d}");
    }
    let plan = ComparisonPlan {
        controllers,
        payload_deltas_kg: args.payloads.clone(),
        repeats: args.repeats,
        first_seed: args.seed,
        duration_s: args.duration,
        accelerometers: settings.accelerometers,
        ..ComparisonPlan::thesis()
    };
    let designs = Designs::with_settings(&robot.model, settings.controllers);

    let started = Instant::now();
    let progress = Mutex::new(DelayedProgress::new("comparison"));
    let result = comparison::run(&designs, &plan, &|done, total| {
        if let Ok(mut p) = progress.lock() {
            p.update(done as f64 / total as f64);
        }
    })?;
    progress.into_inner().map(DelayedProgress::finish).ok();
    let wall_s = started.elapsed().as_secs_f64();

    let costs = plan
        .controllers
        .iter()
        .map(|&c| {
            let (update_ns, period) = step_cost::median_update_ns(c, &designs)?;
            Ok(CostRow {
                controller: c,
                sample_rate_hz: 1.0 / period,
                update_ns,
                thesis_max_rate_hz: experiments::thesis_table_11_1_max_rate_hz(c),
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let claims = thesis_claims::evaluate(&result);

    let title = format!(
        "Controller comparison on robot {:?}: {} runs ({} repeats) in {wall_s:.1} s",
        robot.spec.name,
        result.results.len(),
        plan.repeats
    );
    outln!("{title}\n");
    for test in [StandardTest::Tracking, StandardTest::Disturbance] {
        outln!("{}", console_table(&result, test));
    }
    outln!("{}", report::claims_text(&claims));
    outln!("{}", report::cost_text(&costs));

    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_runs_csv(&result, &out.join("runs.csv"))?;
    write_tables_csv(&result, out)?;
    let figures = write_figures(&result, out)?;
    let summary = summary_json(&result, &robot.spec.name, wall_s, &claims, &costs);
    let summary_path = out.join("summary.json");
    write_atomically(&summary_path, |w| {
        Ok(serde_json::to_writer_pretty(&mut *w, &summary)?)
    })?;
    let report_path = out.join("report.html");
    let html = report::html(&report::Report {
        title: &title,
        comparison: &result,
        claims: &claims,
        costs: &costs,
        figures: &figures,
    })?;
    write_atomically(&report_path, |w| {
        use std::io::Write;
        Ok(w.write_all(html.as_bytes())?)
    })?;
    outln!(
        "wrote {}, {}, runs.csv, table_11_2.csv, table_11_3.csv and the representative runs' CSV and SVG in {}",
        report_path.display(),
        summary_path.display(),
        out.display()
    );
    Ok(())
}

/// Mean ± std per controller and payload, one row per measure.
fn console_table(c: &Comparison, test: StandardTest) -> String {
    let rows = measure_rows(test);
    let width = rows.iter().map(|m| m.label.chars().count()).max().unwrap_or(10) + 2;
    let heading = match test {
        StandardTest::Tracking => "Table 11.2 analogue: trajectory tracking (mean ± std)",
        StandardTest::Disturbance => "Table 11.3 analogue: disturbance rejection (mean ± std)",
    };
    let mut out = format!("{heading}\n{:<width$}", "measure");
    let columns = c.plan.columns();
    for (k, p) in &columns {
        out += &format!("{:>16}", format!("{} {}", k.key(), payload_key(*p)));
    }
    out += "\n";
    for m in &rows {
        out += &format!("{}{}", m.label, " ".repeat(width - m.label.chars().count()));
        for &(k, p) in &columns {
            out += &format!("{:>16}", report::mean_std_text(c.statistics(k, p, test, m.key)));
        }
        out += "\n";
    }
    out
}

fn stats_json(s: Option<MeanStd>) -> Value {
    match s {
        Some(s) => json!({"mean": s.mean, "std": s.std, "n": s.n}),
        None => json!({"mean": null, "std": null, "n": 0}),
    }
}

fn summary_json(
    c: &Comparison,
    robot: &str,
    wall_s: f64,
    claims: &[thesis_claims::Claim],
    costs: &[CostRow],
) -> Value {
    let by_test = |test: StandardTest| -> Value {
        let mut controllers = Map::new();
        for &k in &c.plan.controllers {
            let mut payloads = Map::new();
            for &p in &c.plan.payload_deltas_kg {
                let measures: Map<String, Value> = measure_rows(test)
                    .iter()
                    .map(|m| (m.key.to_string(), stats_json(c.statistics(k, p, test, m.key))))
                    .collect();
                payloads.insert(payload_key(p), Value::Object(measures));
            }
            controllers.insert(k.key().into(), Value::Object(payloads));
        }
        Value::Object(controllers)
    };
    let mut thesis = Map::new();
    for &k in &c.plan.controllers {
        let mut payloads = Map::new();
        for &p in &c.plan.payload_deltas_kg {
            if let Some(column) = experiments::thesis_table_11_2(k, p) {
                let m: Map<String, Value> = measure_rows(StandardTest::Tracking)
                    .iter()
                    .zip(column)
                    .map(|(m, v)| (m.key.to_string(), json!(v)))
                    .collect();
                payloads.insert(payload_key(p), Value::Object(m));
            }
        }
        if !payloads.is_empty() {
            thesis.insert(k.key().into(), Value::Object(payloads));
        }
    }
    let cost: Map<String, Value> = costs
        .iter()
        .map(|r| {
            let v = json!({
                "sample_rate_hz": r.sample_rate_hz,
                "update_ns": r.update_ns,
                "max_rate_hz": 1e9 / r.update_ns,
                "thesis_max_rate_hz": r.thesis_max_rate_hz,
            });
            (r.controller.key().to_string(), v)
        })
        .collect();
    json!({
        "robot": robot,
        "repeats": c.plan.repeats,
        "first_seed": c.plan.first_seed,
        "wall_time_s": wall_s,
        "tracking": by_test(StandardTest::Tracking),
        "disturbance": by_test(StandardTest::Disturbance),
        "thesis_table_11_2": thesis,
        "claims": claims,
        "step_cost": cost,
    })
}

/// Every run's every measure, long format (one row per run and measure).
fn write_runs_csv(c: &Comparison, path: &Path) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record([
            "controller",
            "payload_delta_kg",
            "test",
            "repeat",
            "seed",
            "measure",
            "value",
        ])?;
        for r in &c.results {
            for m in r.measures.named() {
                csv.write_record([
                    r.case.controller.key().to_string(),
                    payload_key(r.case.payload_delta_kg),
                    test_key(r.case.test).into(),
                    r.case.repeat.to_string(),
                    r.seed.to_string(),
                    m.key.into(),
                    m.value.map_or(String::new(), |v| format!("{v:.9e}")),
                ])?;
            }
        }
        csv.flush()?;
        Ok(())
    })
}

/// The two tables' statistics as CSV, with Table 11.2's published values.
fn write_tables_csv(c: &Comparison, dir: &Path) -> anyhow::Result<()> {
    for (test, file) in [
        (StandardTest::Tracking, "table_11_2.csv"),
        (StandardTest::Disturbance, "table_11_3.csv"),
    ] {
        write_atomically(&dir.join(file), |w| {
            let mut csv = csv::Writer::from_writer(w);
            csv.write_record([
                "measure",
                "controller",
                "payload_delta_kg",
                "mean",
                "std",
                "n",
                "thesis",
            ])?;
            for (i, m) in measure_rows(test).iter().enumerate() {
                for &k in &c.plan.controllers {
                    for &p in &c.plan.payload_deltas_kg {
                        let s = c.statistics(k, p, test, m.key);
                        let thesis = experiments::thesis_value(test, k, p, i);
                        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
                        csv.write_record([
                            m.key.to_string(),
                            k.key().into(),
                            payload_key(p),
                            num(s.map(|s| s.mean)),
                            num(s.map(|s| s.std)),
                            s.map_or(0, |s| s.n).to_string(),
                            num(thesis),
                        ])?;
                    }
                }
            }
            csv.flush()?;
            Ok(())
        })?;
    }
    Ok(())
}

/// Logged rows per plotted point in the report's figures.
const PLOT_EVERY: usize = 10;

/// Plots and CSV of each case's first repeat under `dir/runs/`.
fn write_figures(c: &Comparison, dir: &Path) -> anyhow::Result<Vec<Figure>> {
    let mut figures = Vec::new();
    for r in c.results.iter().filter(|r| r.log.is_some()) {
        let log = r.log.as_ref().expect("filtered on the log");
        let name = format!(
            "{}_{}_{}",
            r.case.controller.key(),
            payload_key(r.case.payload_delta_kg),
            test_key(r.case.test)
        );
        let run_dir = dir.join("runs").join(&name);
        std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
        write_run_csv(log, &run_dir.join("run.csv"))?;
        let label = format!(
            "{} {} (Δm = {} kg)",
            r.case.controller.key(),
            test_key(r.case.test),
            r.case.payload_delta_kg
        );
        // Every 10th row is plenty for a figure and keeps the report light.
        let thinned = RunLog {
            controller: log.controller.clone(),
            rows: log.rows.iter().step_by(PLOT_EVERY).copied().collect(),
        };
        let svgs: Vec<PathBuf> = plots::write_run_plots(&thinned, &run_dir, &label)?;
        figures.push(Figure {
            case: r.case,
            svg_paths: svgs,
        });
    }
    Ok(figures)
}
