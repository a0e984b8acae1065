//! `flexarm compare`: the controller comparison of Chapter 11 — every
//! controller at the nominal and the heavier payload, tracking and
//! disturbance tests, repeated with different noise seeds on all cores —
//! as console tables, `summary.json`, CSV of every number, and an offline
//! HTML report with the figures of Chapter 11.

use crate::limits_arg::{self, LimitsArg};
use crate::output::{write_atomically, write_json, write_run_csv};
use crate::run_folder::RunFolder;
use crate::shaper_arg::StudyShapers;
use crate::{experiment_arg, plots, progress, robot_arg};
use anyhow::{Context, bail};
use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_model::ArmModel;
use flexarm_model::motion::Reference;
use flexarm_report::compare::{self, ComparisonReport, RunFigures, TABLES};
use flexarm_report::{html, shaping_table};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::small_deflection;
use flexarm_study::comparison::{self, Comparison, ComparisonPlan};
use flexarm_study::experiments::Experiment;
use flexarm_study::experiments::{self, StandardTest};
use flexarm_study::shaping_study::{ShapingStudyResult, run_shaping_study};
use flexarm_study::summary::ComparisonSummary;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file: the design model, of three
    /// joints. A reduced-model robot for every controller; an assumed-modes arm
    /// for pd, pd-high, lqr and gs-lqr (designed on its own model, docs/conventions.md §7).
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// The simulated arm when it is not the design model: an embedded robot
    /// (thesis-high-order, …) or a robot file of either kind (docs/robot-file.md);
    /// the controllers and observers are still designed on --robot.
    #[arg(long)]
    plant: Option<String>,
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
    /// A motion file (docs/motion-file.md) run as the tracking test instead of §11.3.1's
    /// manoeuvre, measured after it ends (lasting it + 5 s unless --duration): no thesis
    /// column and no §11.3 claim beside it.
    #[arg(long)]
    motion: Option<PathBuf>,
    /// Input shapers in front of each controller on the tracking test (none by
    /// default): a table of each against the unshaped command beside Tables
    /// 11.2-11.3 (shaping.csv), one run each with the first repeat's seed.
    #[command(flatten)]
    shapers: StudyShapers,
    #[command(flatten)]
    limits: LimitsArg,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let robot = robot_arg::load_design(&args.robot)?;
    let plant = robot_arg::load_plant(args.plant.as_deref())?;
    // Tables 11.2-11.3 and the claims of §11.3 are per base, shoulder and elbow.
    for (what, arm) in [("--robot", Some(&robot.arm)), ("--plant", plant.as_ref())] {
        if let Some(joints) = arm.map(|a| a.dims().joints).filter(|&j| j != 3) {
            bail!(
                "{what}: the comparison of Chapter 11 runs on three-joint arms (base, shoulder, elbow); \
                 {} has {joints}: run `flexarm simulate` on it",
                arm.map_or("", |a| a.name())
            );
        }
    }
    let settings = experiment_arg::load(args.experiment.as_ref())?;
    let controllers = crate::controller_arg::parse_controllers(&args.controllers)?;
    if args.repeats == 0 {
        bail!("--repeats must be at least 1");
    }
    if let Some(bad) = args.payloads.iter().find(|p| !p.is_finite()) {
        bail!("--payloads: {bad} is not a finite number");
    }
    if let Some(d) = args.duration.filter(|d| !(*d > 0.0 && d.is_finite())) {
        bail!("--duration must be a positive number, got {d}");
    }
    let motion = args
        .motion
        .as_deref()
        .map(|p| crate::motion_arg::load(p, &robot))
        .transpose()?;
    if let Some(plan) = &motion {
        // Every point of the motion against the plant's limits, before anything runs.
        let plant_arm = plant.clone().unwrap_or_else(|| robot.arm.clone());
        flexarm_model::motion::check(plan, &*plant_arm)?;
    }
    // Refuse a robot whose joint ranges exclude a test before designing anything.
    let mut warnings = robot.warnings();
    for test in StandardTest::ALL
        .into_iter()
        .filter(|t| motion.is_none() || *t != StandardTest::Tracking)
    {
        let check = experiments::check_limits(&*robot.arm, test);
        args.limits.judge("compare", check, &mut warnings)?;
    }
    let plan = ComparisonPlan {
        controllers,
        payload_deltas_kg: args.payloads.clone(),
        repeats: args.repeats,
        first_seed: args.seed,
        duration_s: args.duration,
        accelerometers: settings.accelerometers,
        allow_outside_limits: args.limits.allow_outside_limits,
        motion,
        ..ComparisonPlan::thesis()
    };
    let designs = robot.designs(settings.controllers);
    for &c in &plan.controllers {
        let check = experiments::check_design_point(&designs, c);
        args.limits.judge("compare", check, &mut warnings)?;
    }

    let started = Instant::now();
    let result = progress::counting("comparison", "runs", |report| {
        comparison::run_on(&designs, plant.as_deref(), &plan, report).map_err(limits_arg::hint)
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    deflection_warnings(&result, plant.as_deref().unwrap_or(&*robot.arm), &mut warnings)?;

    let report = ComparisonReport::of(result, &designs, wall_s)?;
    let (result, claims, costs) = (&report.comparison, &report.claims, &report.costs);
    let title = report.title(&robot.name, plant.as_ref().map(|p| p.name()));
    outln!("{title}\n");
    for test in StandardTest::ALL {
        outln!("{}", compare::console_table(result, test));
    }
    match &args.motion {
        None => outln!("{}", html::claims_text(claims)),
        Some(path) => outln!(
            "tracking test: motion {} (no thesis column; the claims of §11.3 are about its manoeuvre and are not evaluated)\n",
            path.display()
        ),
    }
    outln!("{}", html::cost_text(costs));

    let shaping = match args.shapers.shapers.is_empty() {
        true => None,
        false => Some(shaping_rows(args, &designs, plant.as_deref(), &plan)?),
    };
    if let Some(rows) = &shaping {
        outln!("{}", shaping_table::text(rows, &tracking_reference_name(args)));
    }
    let folder = RunFolder::begin(&args.out, "compare")?;
    let out = folder.dir();
    write_atomically(&out.join("runs.csv"), |w| Ok(compare::write_runs_csv(result, w)?))?;
    if let Some(study) = &shaping {
        write_atomically(&out.join("shaping.csv"), |w| {
            Ok(shaping_table::write_csv(w, &study.rows)?)
        })?;
    }
    for (test, file) in TABLES {
        write_atomically(&out.join(file), |w| {
            Ok(compare::write_table_csv(result, test, w)?)
        })?;
    }
    let figures = compare::run_figures(result)?;
    write_figures(&figures, out)?;
    let mut summary = ComparisonSummary::of(result, &robot.name, claims, costs, wall_s, warnings);
    summary.plant = plant.as_ref().map(|p| p.name().to_string());
    write_json(&out.join("summary.json"), &summary)?;
    let report_path = out.join("report.html");
    let shaping_named = shaping
        .as_ref()
        .map(|study| (tracking_reference_name(args), study));
    let html = report.html(&title, &figures, shaping_named);
    write_atomically(&report_path, |w| {
        use std::io::Write;
        Ok(w.write_all(html.as_bytes())?)
    })?;
    folder.commit()?;
    let out = &args.out;
    outln!(
        "wrote {}, {}, runs.csv, table_11_2.csv, table_11_3.csv{} and the representative runs' CSV and SVG in {}",
        out.join("report.html").display(),
        out.join("summary.json").display(),
        if shaping.is_some() { ", shaping.csv" } else { "" },
        out.display()
    );
    Ok(())
}

/// Warns of every representative run (first repeat of each case) whose
/// deflections leave the small-deflection model; the other repeats differ
/// from it by sensor noise only.
fn deflection_warnings(
    c: &Comparison,
    plant: &dyn ArmModel,
    warnings: &mut Vec<String>,
) -> anyhow::Result<()> {
    for r in &c.results {
        let Some(log) = &r.log else { continue };
        let plant = plant.with_payload_delta(r.case.payload_delta_kg)?;
        if let Err(beyond) = small_deflection::check_run(&*plant, log) {
            let case = format!(
                "{} {} Δm = {} kg",
                r.case.controller.key(),
                r.case.test.key(),
                r.case.payload_delta_kg
            );
            limits_arg::warn(format!("{case}: {beyond}"), warnings);
        }
    }
    Ok(())
}

/// Each representative run's CSV and figures under `dir/runs/NAME/`.
fn write_figures(figures: &[RunFigures], dir: &Path) -> anyhow::Result<()> {
    for f in figures {
        let run_dir = dir.join("runs").join(&f.name);
        std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
        write_run_csv(f.log, &run_dir.join("run.csv"))?;
        for (file, svg) in &f.svgs {
            plots::write_svg(&run_dir.join(file), Ok(svg.clone()))?;
        }
    }
    Ok(())
}

/// What the tracking test follows, as the shaping table names it.
fn tracking_reference_name(args: &Args) -> String {
    args.motion
        .as_ref()
        .map_or("the standard manoeuvre (§11.3.1)".to_string(), |p| {
            format!("motion {}", p.display())
        })
}

/// `--shapers`: each against the unshaped command on the tracking test's
/// reference, with the plan's controllers, payloads, log rate, duration and
/// the first repeat's sensor seed.
fn shaping_rows(
    args: &Args,
    designs: &Designs,
    plant: Option<&dyn ArmModel>,
    plan: &ComparisonPlan,
) -> anyhow::Result<ShapingStudyResult> {
    let study = args
        .shapers
        .study(&[], plan.controllers.clone(), plan.payload_deltas_kg.clone())?;
    let reference = match &plan.motion {
        Some(motion) => Reference::Motion(motion.clone()),
        None => experiments::reference(StandardTest::Tracking, designs.arm().dims().joints).into(),
    };
    let base = Experiment {
        log_period_s: plan.log_period_s,
        duration_s: plan.duration_s,
        accelerometers: Some(AccelerometerConfig {
            seed: plan.first_seed,
            ..plan.accelerometers
        }),
        allow_outside_limits: plan.allow_outside_limits,
        ..Experiment::new(StandardTest::Tracking, ControllerChoice::Pd)
    };
    Ok(progress::counting("shaping", "runs", |report| {
        run_shaping_study(designs, plant, &base, &reference, &study, report)
    })?)
}
