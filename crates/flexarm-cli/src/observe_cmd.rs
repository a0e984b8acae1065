//! `flexarm observe`: a state observer of §8.4 or §8.9 watching the high-gain
//! PD on the trapezoidal trajectory of Figure 8.29; estimated against true states.
//!
//! The trajectory (Figure 8.29 gives its shape, not its numbers): from the
//! observers' linearisation point θ = (0°, 0°, 90°), a 1.5 s hold while the
//! accelerometers' 1 Hz band-pass settles after switch-on, every joint +0.5 rad
//! in 1 s (fifth order), a 2 s hold, back in 1 s, a 1.5 s hold: 7 s. The RMS
//! errors are taken from the start of the motion (1.5 s) to the end.
//!
//! The trapezoid is checked against the robot's joint limits, and on the
//! thesis arm it leaves them: the elbow starts at its 90° limit (Table 3.5)
//! and reaches 118.6°, so `observe` needs `--allow-outside-limits` and
//! records the warning. Turning the elbow's excursion inward (to 61.4°) is
//! not a drop-in fix: there the sliding observer diverges (NaN from
//! t ≈ 2.6 s) and the least-squares δ3y error grows to 30 mm.

use crate::limits_arg::LimitsArg;
use crate::output::write_atomically;
use crate::plots::{XyPanel, XySeries, write_xy_figure};
use crate::progress::DelayedProgress;
use crate::robot_arg;
use crate::run_folder::RunFolder;
use clap::ValueEnum;
use flexarm_control::observers::least_squares::{LeastSquaresConfig, LeastSquaresEstimator};
use flexarm_control::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use flexarm_control::observers::phase_compensation::PhaseCompensation;
use flexarm_control::observers::quasi_linear::{QuasiLinearConfig, QuasiLinearObserver};
use flexarm_control::observers::sliding::{SlidingObserver, THESIS_SWITCHING_GAIN};
use flexarm_control::observers::watch::{ObservedController, TimedEstimate};
use flexarm_control::observers::{Observer, StateEstimate};
use flexarm_control::pd::{PdConfig, PdController};
use flexarm_model::dynamics;
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::model::Model;
use flexarm_model::trajectory::Trajectory;
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::sim::{self, LogRow, RunConfig};
use std::path::PathBuf;
use std::sync::Arc;

/// Start and end of the trapezoid: the observers' linearisation point (rad).
const START: [f64; 3] = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
/// Hold before the motion (s): the sensors' band-pass settles.
const SETTLE_S: f64 = 1.5;
/// Joint excursion of the trapezoid (rad) and its ramp time (s).
const EXCURSION_RAD: f64 = 0.5;
const RAMP_S: f64 = 1.0;
const TOP_HOLD_S: f64 = 2.0;
const END_HOLD_S: f64 = 1.5;

#[derive(clap::Args)]
pub struct Args {
    /// The state observer to run.
    #[arg(long, value_enum)]
    observer: ObserverArg,
    /// Mass added to the plant's tip (kg); controller and observer keep the nominal model.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    payload_delta: f64,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// Print the RMS table as JSON.
    #[arg(long)]
    json: bool,
    /// `linear` only: the high-pass corner its deflections see (Hz); below the
    /// accelerometers' 1 Hz, the phase compensation of
    /// `observers::phase_compensation`. Default: the thesis' band-passed estimate.
    #[arg(long)]
    deflection_high_pass_hz: Option<f64>,
    #[command(flatten)]
    limits: LimitsArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum ObserverArg {
    /// Least squares on the integrated accelerometers (eqs 8.11, 8.12 and 8.13).
    Ls,
    /// The linearised estimator (eqs 8.15, 8.16, 8.17, 8.18 and 8.19).
    Linear,
    /// The quasi-linear observer (eqs 8.20, 8.21, 8.22, 8.23 and 8.24).
    QuasiLinear,
    /// The sliding observer, K_s = 25 B (eqs 8.25, 8.26 and 8.27).
    Sliding,
}

/// True and estimated quantities in display units, one array per logged sample.
struct Compared {
    time_s: Vec<f64>,
    truth: Vec<[f64; 11]>,
    estimate: Vec<[f64; 11]>,
}

const QUANTITIES: [(&str, &str); 11] = [
    ("thd1_rad_s", "θ̇1 (rad/s)"),
    ("thd2_rad_s", "θ̇2 (rad/s)"),
    ("thd3_rad_s", "θ̇3 (rad/s)"),
    ("d2y_mm", "δ2y vibration (mm)"),
    ("d2z_mm", "δ2z vibration (mm)"),
    ("d3y_mm", "δ3y vibration (mm)"),
    ("d3z_mm", "δ3z vibration (mm)"),
    ("d2yd_mm_s", "δ̇2y vibration rate (mm/s)"),
    ("d2zd_mm_s", "δ̇2z vibration rate (mm/s)"),
    ("d3yd_mm_s", "δ̇3y vibration rate (mm/s)"),
    ("d3zd_mm_s", "δ̇3z vibration rate (mm/s)"),
];

pub fn run(args: &Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.payload_delta.is_finite(),
        "--payload-delta must be a finite number"
    );
    let robot = robot_arg::load(&args.robot)?;
    let nominal = &robot.model;
    let mut warnings = robot.warnings.clone();
    let check = JointLimits::of(nominal).check_trajectory(&trapezoid(START)?);
    args.limits.judge("the observe trapezoid", check, &mut warnings)?;
    let plant_model = nominal.with_payload_delta(args.payload_delta)?;
    let pd = PdConfig::thesis_high();
    let period = pd.sample_period_s;
    let name = observer_key(args.observer);
    let sensor_band_hz = AccelerometerConfig::default().band_hz;
    if let Some(hz) = args.deflection_high_pass_hz {
        anyhow::ensure!(
            matches!(args.observer, ObserverArg::Linear),
            "--deflection-high-pass-hz applies to the linear observer only"
        );
        anyhow::ensure!(
            hz > 0.0 && hz < sensor_band_hz[0],
            "--deflection-high-pass-hz must lie between 0 and the accelerometers' {} Hz",
            sensor_band_hz[0]
        );
    }
    let (log, estimates) = match args.observer {
        ObserverArg::Ls => {
            let config = LeastSquaresConfig {
                sample_period_s: period,
                ..LeastSquaresConfig::thesis()
            };
            watch(
                LeastSquaresEstimator::new(config, nominal),
                &plant_model,
                nominal,
                name,
            )?
        }
        ObserverArg::Linear => {
            let config = LinearizedEstimatorConfig {
                sample_period_s: period,
                phase_compensation: args.deflection_high_pass_hz.map(|corner_hz| PhaseCompensation {
                    sensor_band_hz,
                    corner_hz,
                }),
                ..LinearizedEstimatorConfig::thesis()
            };
            watch(
                LinearizedEstimator::new(config, nominal),
                &plant_model,
                nominal,
                name,
            )?
        }
        ObserverArg::QuasiLinear => {
            let observer = QuasiLinearObserver::new(&QuasiLinearConfig::thesis(period), nominal)?;
            watch(observer, &plant_model, nominal, name)?
        }
        ObserverArg::Sliding => {
            let config = QuasiLinearConfig::thesis(period);
            let observer = SlidingObserver::new(&config, THESIS_SWITCHING_GAIN, nominal)?;
            watch(observer, &plant_model, nominal, name)?
        }
    };
    let compared = compare(&log, &estimates, &plant_model);
    let end = compared.time_s.last().copied().unwrap_or(0.0);
    let (errors, truths) = rms(&compared, SETTLE_S);
    // A diverged estimate must not be printed as a table of numbers.
    if let Some(((key, _), error)) = QUANTITIES.iter().zip(&errors).find(|(_, v)| !v.is_finite()) {
        anyhow::bail!(
            "observer {name} diverged: the RMS error of its {key} estimate over {SETTLE_S}-{end:.1} s is {error}"
        );
    }

    if args.json {
        let table = |values: &[f64; 11]| {
            QUANTITIES
                .iter()
                .zip(values)
                .map(|((key, _), v)| (key.to_string(), serde_json::json!(v)))
                .collect::<serde_json::Map<_, _>>()
        };
        let out = serde_json::json!({
            "observer": name,
            "controller": pd.name,
            "payload_delta_kg": args.payload_delta,
            "window_s": [SETTLE_S, end],
            "rms_error": table(&errors),
            "rms_true": table(&truths),
            "warnings": warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        outln!(
            "observer {name} watching {} on the trapezoid (Δm = {} kg), RMS over {SETTLE_S}-{end:.1} s",
            pd.name,
            args.payload_delta
        );
        outln!("{:<28}{:>12}{:>12}", "quantity", "RMS error", "RMS true");
        outln!("{}", "-".repeat(52));
        for (i, (_, label)) in QUANTITIES.iter().enumerate() {
            let pad = 28usize.saturating_sub(label.chars().count());
            outln!("{label}{}{:>12.4}{:>12.4}", " ".repeat(pad), errors[i], truths[i]);
        }
    }

    let folder = RunFolder::begin(&args.out, "observe")?;
    let csv_path = folder.dir().join("observe.csv");
    write_csv(&compared, &csv_path)?;
    let title = format!("{name} observer, pd-high, Δm = {} kg", args.payload_delta);
    let plots = write_plots(&compared, folder.dir(), &title)?;
    let written: Vec<PathBuf> = std::iter::once(&csv_path)
        .chain(&plots)
        .map(|p| folder.final_path(p))
        .collect();
    folder.commit()?;
    if !args.json {
        outln!("\nwrote {}", written[0].display());
        for p in &written[1..] {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}

fn observer_key(o: ObserverArg) -> &'static str {
    match o {
        ObserverArg::Ls => "ls",
        ObserverArg::Linear => "linear",
        ObserverArg::QuasiLinear => "quasi-linear",
        ObserverArg::Sliding => "sliding",
    }
}

/// The trapezoid of Figure 8.29 (module docs) from `start`.
fn trapezoid(start: [f64; 3]) -> anyhow::Result<Trajectory> {
    let top = start.map(|a| a + EXCURSION_RAD);
    Ok(Trajectory::hold(start)
        .then_hold(SETTLE_S)?
        .then_step(top, RAMP_S)?
        .then_hold(TOP_HOLD_S)?
        .then_step(start, RAMP_S)?
        .then_hold(END_HOLD_S)?)
}

/// Runs the high-gain PD with `observer` watching, logging every controller sample.
fn watch<O: Observer>(
    observer: O,
    plant_model: &Model,
    nominal: &Model,
    name: &str,
) -> anyhow::Result<(sim::RunLog, Vec<TimedEstimate>)> {
    let trajectory = trapezoid(START)?;
    let duration = trajectory.end_time_s();
    let pd = PdController::new(PdConfig::thesis_high(), nominal);
    let period = PdConfig::thesis_high().sample_period_s;
    let mut watched = ObservedController::new(pd, observer, nominal, duration);
    let config = RunConfig {
        duration_s: duration,
        log_period_s: period,
        initial_state: PlantState::at_rest(plant_model, &START),
        trajectory,
        impulse: None,
        accelerometers: Some(AccelerometerConfig::default()),
    };
    let plant = Plant::new(
        Arc::new(plant_model.clone()),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let mut progress = DelayedProgress::new(&format!("observe ({name})"));
    let log = sim::run(plant, &mut watched, &config, &mut |f| progress.update(f))?;
    progress.finish();
    Ok((log, watched.estimates().to_vec()))
}

/// True and estimated quantities (display units) at the logged samples that
/// have an estimate. The true vibration is δ minus the plant's static
/// deflection at the true angles; its rate the central difference of that.
fn compare(log: &sim::RunLog, estimates: &[TimedEstimate], plant: &Model) -> Compared {
    let rows: Vec<&LogRow> = log.rows.iter().take(estimates.len()).collect();
    let vibration: Vec<[f64; 4]> = rows
        .iter()
        .map(|r| {
            let sag = dynamics::static_deflection(plant, &r.joint_angles_rad).unwrap_or([0.0; 4]);
            std::array::from_fn(|i| r.deflections_m[i] - sag[i])
        })
        .collect();
    let n = rows.len();
    let rate = |k: usize, i: usize| {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (vibration[b][i] - vibration[a][i]) / (rows[b].time_s - rows[a].time_s)
    };
    let pack = |w: [f64; 3], d: [f64; 4], dd: [f64; 4]| -> [f64; 11] {
        std::array::from_fn(|i| match i {
            0..3 => w[i],
            3..7 => 1e3 * d[i - 3],
            _ => 1e3 * dd[i - 7],
        })
    };
    let truth = (0..n)
        .map(|k| {
            pack(
                rows[k].joint_velocities_rad_s,
                vibration[k],
                std::array::from_fn(|i| rate(k, i)),
            )
        })
        .collect();
    let estimate = estimates[..n]
        .iter()
        .map(|e| {
            let StateEstimate {
                joint_velocities_rad_s,
                vibration_m,
                vibration_rates_m_s,
                ..
            } = e.estimate;
            pack(joint_velocities_rad_s, vibration_m, vibration_rates_m_s)
        })
        .collect();
    Compared {
        time_s: rows.iter().map(|r| r.time_s).collect(),
        truth,
        estimate,
    }
}

/// RMS of the estimation error and of the true values from `from_s` on.
fn rms(c: &Compared, from_s: f64) -> ([f64; 11], [f64; 11]) {
    let window: Vec<usize> = (0..c.time_s.len()).filter(|&k| c.time_s[k] >= from_s).collect();
    let count = window.len().max(1) as f64;
    let mean_square = |f: &dyn Fn(usize, usize) -> f64, i: usize| {
        (window.iter().map(|&k| f(k, i).powi(2)).sum::<f64>() / count).sqrt()
    };
    let error = |k: usize, i: usize| c.estimate[k][i] - c.truth[k][i];
    let truth = |k: usize, i: usize| c.truth[k][i];
    (
        std::array::from_fn(|i| mean_square(&error, i)),
        std::array::from_fn(|i| mean_square(&truth, i)),
    )
}

fn write_csv(c: &Compared, path: &std::path::Path) -> anyhow::Result<()> {
    write_atomically(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let mut header = vec!["time_s".to_string()];
        for (key, _) in QUANTITIES {
            header.push(format!("{key}_true"));
            header.push(format!("{key}_estimated"));
        }
        csv.write_record(&header)?;
        for k in 0..c.time_s.len() {
            let mut record = vec![c.time_s[k]];
            for i in 0..QUANTITIES.len() {
                record.extend([c.truth[k][i], c.estimate[k][i]]);
            }
            csv.write_record(record.iter().map(|v| format!("{v:.9e}")))?;
        }
        csv.flush()?;
        Ok(())
    })
}

/// `observe_velocities.svg` (joint velocities) and `observe_deflections.svg`
/// (vibration), true solid and estimated dashed.
fn write_plots(c: &Compared, dir: &std::path::Path, title: &str) -> anyhow::Result<Vec<PathBuf>> {
    let panel = |i: usize, y_desc: &str| {
        let series = |name: &str, dashed: bool, values: &Vec<[f64; 11]>| XySeries {
            name: name.into(),
            points: c.time_s.iter().zip(values).map(|(t, v)| (*t, v[i])).collect(),
            dashed,
        };
        XyPanel {
            caption: QUANTITIES[i].1.to_string(),
            x_desc: "time (s)".into(),
            y_desc: y_desc.into(),
            log_x: false,
            series: vec![
                series("true", false, &c.truth),
                series("estimated", true, &c.estimate),
            ],
        }
    };
    let velocities: Vec<XyPanel> = (0..3).map(|i| panel(i, "rad/s")).collect();
    let deflections: Vec<XyPanel> = (3..7).map(|i| panel(i, "mm")).collect();
    Ok(vec![
        write_xy_figure(
            &dir.join("observe_velocities.svg"),
            &format!("Joint velocities, true vs estimated: {title}"),
            &velocities,
        )?,
        write_xy_figure(
            &dir.join("observe_deflections.svg"),
            &format!("Tip vibration, true vs estimated: {title}"),
            &deflections,
        )?,
    ])
}
