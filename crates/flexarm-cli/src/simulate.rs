//! `flexarm simulate`: the standard tests of §11.3 on the simulated arm.

use crate::limits_arg::{self, LimitsArg};
use crate::output::{measures_table, write_json, write_run_csv};
use crate::progress::DelayedProgress;
use crate::robot_arg::plant_text;
use crate::run_folder::RunFolder;
use crate::shaper_arg::ShapingArgs;
use crate::{experiment_arg, motion_arg, plots, robot_arg};
use anyhow::Context;
use clap::ValueEnum;
use flexarm_model::motion::Reference;
use flexarm_sim::integrate::Tolerances;
use flexarm_sim::plant::{Integrator, PlantOptions};
use flexarm_sim::sensors::{AccelerometerConfig, Disconnection};
use flexarm_study::experiments::{self, ControllerChoice, Experiment, StandardTest};
use flexarm_study::motion_runs;
use flexarm_study::summary::SimulationSummary;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file: the design model. Any robot for
    /// pd, pd-high, lqr and gs-lqr (an assumed-modes arm gets the joint PD, or an LQR
    /// with a Kalman filter on its encoders, designed on its own model); a
    /// reduced-model robot for the others.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// The simulated arm when it is not the design model: an embedded robot
    /// (thesis-high-order, …) or a robot file of either kind (docs/robot-file.md);
    /// the controllers and observers are still designed on --robot.
    #[arg(long)]
    plant: Option<String>,
    /// The controller under test.
    #[arg(long, value_enum, default_value_t = ControllerArg::Pd)]
    controller: ControllerArg,
    /// The standard test of §11.3.
    #[arg(long, value_enum, default_value_t = TestArg::Tracking)]
    test: TestArg,
    /// Mass added to the plant's tip (kg); the controller keeps the nominal model.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    payload_delta: f64,
    /// Output directory.
    #[arg(long, default_value = "out/simulate")]
    out: PathBuf,
    /// Simulated time (s); default 10 s, or the impulse plus 10 s for the disturbance test.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// How the plant is integrated between controller samples.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    integrator: IntegratorArg,
    /// RK4 step (s).
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    step: f64,
    /// Relative tolerance of the adaptive integrator.
    #[arg(long, default_value_t = 1e-8, allow_negative_numbers = true)]
    rtol: f64,
    /// Rows per second in the CSV log.
    #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
    log_rate: f64,
    /// Controller and sensor settings over the thesis' (see `flexarm experiment`).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Disconnect one tip accelerometer during the run, CHANNEL@SECONDS with CHANNEL
    /// one of a2y, a2z, a3y, a3z (the hazard of §12.2.4), e.g. `a3z@2.0`: the
    /// runtime's sensor monitor detects it and the run falls back to PD.
    #[arg(long)]
    disconnect: Option<String>,
    /// With --disconnect: log the detected fault but keep the controller (the thesis' arm, §12.2.4).
    #[arg(long, requires = "disconnect")]
    no_fallback: bool,
    /// Disturbance impulse at the tip, Y,Z along the forearm's y and z (N·s).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, default_values_t = experiments::DEFAULT_IMPULSE_N_S)]
    impulse: Vec<f64>,
    /// Run this motion file (docs/motion-file.md) instead of a standard test:
    /// the measures are taken after it (and its shaper) ends, and the run lasts
    /// 5 s longer unless --duration says otherwise.
    #[arg(long, conflicts_with_all = ["test", "impulse"])]
    motion: Option<PathBuf>,
    /// Simulate the arm without gravity (the step responses of §7.4 and §8.5);
    /// the controllers' gravity compensation is off too (INV-GS keeps its model's).
    #[arg(long)]
    no_gravity: bool,
    /// Simulate the joints without Coulomb friction and stiction; the
    /// controllers' friction compensation and dither are off too.
    #[arg(long)]
    no_friction: bool,
    #[command(flatten)]
    shaping: ShapingArgs,
    #[command(flatten)]
    limits: LimitsArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum ControllerArg {
    /// Table 7.1 gains with gravity and friction compensation.
    Pd,
    /// The high gains of §7.4.
    PdHigh,
    /// LQR designed at θ2 = 0, θ3 = 90° (§8.5), on the linearised estimator, 1 kHz.
    Lqr,
    /// Gain-scheduled LQR (§8.7-8.8), 1 kHz.
    GsLqr,
    /// Model reference adaptive control, enhanced reference model (§9.8), 1 kHz.
    Mrac,
    /// Adaptive inverse dynamics with the scheduled vibration regulator (eq 10.52), 500 Hz.
    InvGs,
}

#[derive(Clone, Copy, ValueEnum)]
enum TestArg {
    /// §11.3.1: 40° fifth-order steps in 1 s, ending elbow up.
    Tracking,
    /// §11.3.2: an impulse at the tip at the regulated end posture.
    Disturbance,
}

#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    /// Classical Runge-Kutta at the fixed `--step`.
    Rk4,
    /// Adaptive Dormand-Prince 5(4) at the tolerance `--rtol`.
    Dopri5,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let robot = robot_arg::load_design(&args.robot)?;
    let plant = robot_arg::load_plant(args.plant.as_deref())?;
    let mut settings = experiment_arg::load(args.experiment.as_ref())?;
    let plant_options = PlantOptions {
        gravity: !args.no_gravity,
        joint_friction: !args.no_friction,
        ..PlantOptions::default()
    };
    experiments::match_compensation_to_plant(&mut settings.controllers, plant_options);
    let positive = |name: &str, v: f64| {
        anyhow::ensure!(
            v > 0.0 && v.is_finite(),
            "--{name} must be a positive number, got {v}"
        );
        Ok(())
    };
    positive("step", args.step)?;
    positive("rtol", args.rtol)?;
    positive("log-rate", args.log_rate)?;
    anyhow::ensure!(
        args.payload_delta.is_finite(),
        "--payload-delta must be a finite number"
    );
    anyhow::ensure!(
        args.impulse.len() == 2 && args.impulse.iter().all(|v| v.is_finite()),
        "--impulse needs two finite numbers Y,Z (N·s)"
    );
    if let Some(d) = args.duration {
        positive("duration", d)?;
    }
    let controller = match args.controller {
        ControllerArg::Pd => ControllerChoice::Pd,
        ControllerArg::PdHigh => ControllerChoice::PdHigh,
        ControllerArg::Lqr => ControllerChoice::Lqr,
        ControllerArg::GsLqr => ControllerChoice::GsLqr,
        ControllerArg::Mrac => ControllerChoice::Mrac,
        ControllerArg::InvGs => ControllerChoice::InvGs,
    };
    let test = match args.test {
        TestArg::Tracking => StandardTest::Tracking,
        TestArg::Disturbance => StandardTest::Disturbance,
    };
    let mut experiment = Experiment::new(test, controller);
    experiment.payload_delta_kg = args.payload_delta;
    experiment.duration_s = args.duration;
    experiment.log_period_s = 1.0 / args.log_rate;
    experiment.impulse_n_s = [args.impulse[0], args.impulse[1]];
    experiment.allow_outside_limits = args.limits.allow_outside_limits;
    experiment.plant_options = plant_options;
    experiment.sensor_fallback = args.disconnect.is_some() && !args.no_fallback;
    if experiment.accelerometers.is_some() {
        let disconnection = args.disconnect.as_deref().map(parse_disconnection).transpose()?;
        experiment.accelerometers = Some(AccelerometerConfig {
            disconnection,
            ..settings.accelerometers
        });
    } else if args.disconnect.is_some() {
        anyhow::bail!(
            "--disconnect: controller {} reads no accelerometer",
            controller.key()
        );
    }
    let designs = robot.designs(settings.controllers);
    experiment.integrator = match args.integrator {
        IntegratorArg::Rk4 => Integrator::Rk4 { step_s: args.step },
        IntegratorArg::Dopri5 => Integrator::DormandPrince(Tolerances {
            relative: args.rtol,
            ..Default::default()
        }),
    };

    let request = args.shaping.request()?;
    let motion = args
        .motion
        .as_deref()
        .map(|p| motion_arg::load(p, &robot))
        .transpose()?;
    let what = match &args.motion {
        Some(path) => format!("motion {}", path.display()),
        None => test.key().to_string(),
    };
    let label = format!(
        "{}{} {what} (Δm = {} kg)",
        controller.key(),
        request
            .as_ref()
            .map_or(String::new(), |r| format!(" + {}", r.kind.key())),
        args.payload_delta
    );
    let mut progress = DelayedProgress::new(&label);
    let started = Instant::now();
    let result = if motion.is_none() && request.is_none() {
        experiments::run_on(&designs, plant.as_deref(), &experiment, &mut |f| {
            progress.update(f)
        })
        .map_err(limits_arg::hint)?
    } else {
        let reference = match motion {
            Some(plan) => Reference::Motion(plan),
            None => experiments::reference(test, designs.arm().dims().joints).into(),
        };
        let shaping = match &request {
            Some(r) => motion_runs::design_shaping(&designs, &reference, r)?,
            None => Default::default(),
        };
        motion_runs::run_motion(
            &designs,
            plant.as_deref(),
            &experiment,
            reference,
            shaping,
            &mut |f| progress.update(f),
        )?
        .map_measures(experiments::Measures::Motion)
    };
    let wall_s = started.elapsed().as_secs_f64();
    progress.finish();
    let mut warnings = robot.warnings();
    for w in &result.warnings {
        limits_arg::warn(w.clone(), &mut warnings);
    }
    for fault in &result.faults {
        limits_arg::warn(
            format!(
                "{} detected at {:.4} s: the run fell back to PD with gravity and friction compensation",
                fault.cause.describe(),
                fault.time_s
            ),
            &mut warnings,
        );
    }
    if experiment.sensor_fallback && result.faults.is_empty() {
        limits_arg::warn("the sensor monitor detected no fault".to_string(), &mut warnings);
    }

    let measures = result.measures.named();
    let reference = experiments::thesis_reference(&experiment, &result.measures);
    let title = format!(
        "{label} on robot {:?}{}, {:.1} s simulated in {wall_s:.2} s",
        robot.name,
        plant_text(plant.as_deref()),
        result.log.rows.last().map_or(0.0, |r| r.time_s)
    );
    out!(
        "{}",
        measures_table(
            &title,
            &measures,
            reference.as_ref().map(|r| ("thesis Table 11.2", &r[..]))
        )
    );

    let folder = RunFolder::begin(&args.out, "simulate")?;
    let csv_path = folder.dir().join("run.csv");
    write_run_csv(&result.log, &csv_path)?;
    let plot_paths = plots::write_run_plots(&result.log, folder.dir(), &label)?;
    let mut summary = SimulationSummary::of(&robot.name, &experiment, &result, wall_s, warnings);
    summary.plant = plant.as_ref().map(|p| p.name().to_string());
    summary.motion = args.motion.as_ref().map(|p| p.display().to_string());
    summary.shaper = request.as_ref().map(|r| r.kind.key().to_string());
    let summary_path = folder.dir().join("summary.json");
    write_json(&summary_path, &summary)?;
    let written: Vec<PathBuf> = [csv_path, summary_path]
        .iter()
        .chain(&plot_paths)
        .map(|p| folder.final_path(p))
        .collect();
    folder.commit()?;
    outln!("\nwrote {}, {}", written[0].display(), written[1].display());
    for p in &written[2..] {
        outln!("wrote {}", p.display());
    }
    Ok(())
}

/// `a3z@2.0` → channel 3 from 2 s.
fn parse_disconnection(text: &str) -> anyhow::Result<Disconnection> {
    let (name, time) = text
        .split_once('@')
        .with_context(|| format!("--disconnect {text:?}: expected CHANNEL@SECONDS, e.g. a3z@2.0"))?;
    let channel = ["a2y", "a2z", "a3y", "a3z"]
        .iter()
        .position(|c| *c == name)
        .with_context(|| format!("--disconnect: unknown channel {name:?} (a2y, a2z, a3y, a3z)"))?;
    let at_time_s: f64 = time
        .parse()
        .ok()
        .filter(|t: &f64| t.is_finite() && *t >= 0.0)
        .with_context(|| format!("--disconnect: {time:?} is not a time in seconds"))?;
    Ok(Disconnection { channel, at_time_s })
}
