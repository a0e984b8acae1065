//! `flexarm modal-map` and `flexarm frf`: how the modes move over the
//! workspace (Figures 5.10-5.12) and frequency responses (Figures 6.2-6.5),
//! as CSV and SVG.

use crate::band_arg::grid;
use crate::limits_arg::LimitsArg;
use crate::linear_cmd::PointArgs;
use crate::output::write_atomically;
use crate::plots::{self, XyPanel, XySeries, write_xy_figure};
use crate::run_folder::RunFolder;
use crate::{progress, robot_arg};
use anyhow::Context;
use clap::ValueEnum;
use flexarm_linear::Mat;
use flexarm_linear::state_space::{StateSpace, log_space};
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::linearize::{LinearizeOptions, Signal, output_row};
use flexarm_report::modal_map::ModalMap;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ModalMapArgs {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// Shoulder angles FROM:TO:STEP (deg).
    #[arg(long, allow_hyphen_values = true)]
    shoulder: String,
    /// Elbow angles FROM:TO:STEP (deg).
    #[arg(long, allow_hyphen_values = true)]
    elbow: String,
    /// Hold the joints: the joint-locked modes.
    #[arg(long)]
    locked: bool,
    /// Leave gravity out of the linearisation.
    #[arg(long)]
    no_gravity: bool,
    /// Leave joint viscous and structural damping out.
    #[arg(long)]
    no_damping: bool,
    /// Output directory (modal_map.csv, modal_map.svg).
    #[arg(long, default_value = "out/modal-map")]
    out: PathBuf,
    #[command(flatten)]
    limits: LimitsArg,
}

pub fn run_modal_map(args: &ModalMapArgs) -> anyhow::Result<()> {
    let shoulder = grid("--shoulder", &args.shoulder)?;
    let elbow = grid("--elbow", &args.elbow)?;
    let robot = robot_arg::load(&args.robot)?;
    let (model, mut warnings) = (robot.model, robot.warnings);
    let options = LinearizeOptions {
        gravity: !args.no_gravity,
        damping: !args.no_damping,
        joints_locked: args.locked,
    };
    let rad = |v: &[f64]| v.iter().map(|d| d.to_radians()).collect::<Vec<_>>();
    let check = JointLimits::of(&model).check_grid(&rad(&shoulder), &rad(&elbow));
    // The map writes no JSON: the warnings go to stderr only.
    args.limits
        .judge("--shoulder × --elbow grid", check, &mut warnings)?;
    let map = progress::counting("modal map", "configurations", |report| {
        ModalMap::compute(&model, shoulder, elbow, options, report)
            .with_context(|| format!("modal map of robot {:?}", args.robot))
    })?;
    let folder = RunFolder::begin(&args.out, "modal-map")?;
    let csv = folder.dir().join("modal_map.csv");
    write_atomically(&csv, |w| Ok(w.write_all(map.csv().as_bytes())?))?;
    let svg = plots::write_svg(&folder.dir().join("modal_map.svg"), map.svg())?;
    let (csv, svg) = (folder.final_path(&csv), folder.final_path(&svg));
    folder.commit()?;
    outln!(
        "{} configurations; wrote {}, {}",
        map.points.len(),
        csv.display(),
        svg.display()
    );
    Ok(())
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Joint {
    /// θ1, about the vertical.
    Base,
    /// θ2.
    Shoulder,
    /// θ3.
    Elbow,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum OutputSignal {
    /// Base angle θ1.
    Theta1,
    /// Shoulder angle θ2.
    Theta2,
    /// Elbow angle θ3.
    Theta3,
    /// Tip acceleration along the forearm's y axis (in the arm's plane).
    TipAccY,
    /// Tip acceleration along z (out of the plane).
    TipAccZ,
}

#[derive(clap::Args)]
pub struct FrfArgs {
    #[command(flatten)]
    point: PointArgs,
    /// Driving joint (its amplifier voltage is the input).
    #[arg(long, value_enum)]
    input: Joint,
    /// Measured signal (the output of the response).
    #[arg(long, value_enum)]
    output: OutputSignal,
    /// Frequency range FROM:TO in Hz (log grid), at most 30 decades.
    #[arg(long, default_value = "0.1:50", allow_hyphen_values = true)]
    range: String,
    /// Number of frequencies on the log grid.
    #[arg(long, default_value_t = 400)]
    points: usize,
    /// Output directory (frf.csv and frf.svg).
    #[arg(long, default_value = "out/frf")]
    out: PathBuf,
}

pub fn run_frf(args: &FrfArgs) -> anyhow::Result<()> {
    let (from, to) = args
        .range
        .split_once(':')
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)))
        // At most 30 decades: the plot's log axis loops forever when TO/FROM overflows.
        .filter(|(a, b)| *a > 0.0 && b > a && b / a <= 1e30)
        .with_context(|| {
            format!(
                "--range {:?}: expected FROM:TO in Hz with 0 < FROM < TO, spanning at most 30 decades",
                args.range
            )
        })?;
    anyhow::ensure!(
        (2..=100_000).contains(&args.points),
        "--points must be between 2 and 100000"
    );
    let point = args.point.point()?;
    let (model, lin) = (&point.model, args.point.linear_model(&point, false)?);
    let signal = match args.output {
        OutputSignal::Theta1 => Signal::JointAngle(0),
        OutputSignal::Theta2 => Signal::JointAngle(1),
        OutputSignal::Theta3 => Signal::JointAngle(2),
        OutputSignal::TipAccY => Signal::TipAcceleration { out_of_plane: false },
        OutputSignal::TipAccZ => Signal::TipAcceleration { out_of_plane: true },
    };
    let input = args.input as usize;
    let (c, d) = output_row(model, &lin, signal);
    let system = StateSpace::new(
        lin.a.clone(),
        lin.b.columns(input, 1).into_owned(),
        Mat::from_row_slice(1, c.len(), &c),
        Mat::from_element(1, 1, d[input]),
    )?;
    let hz = log_space(from, to, args.points);
    let omegas: Vec<f64> = hz.iter().map(|f| f * std::f64::consts::TAU).collect();
    let response: Vec<(f64, f64)> = system
        .frequency_response(&omegas)
        .iter()
        .map(|g| (20.0 * g[(0, 0)].norm().log10(), g[(0, 0)].arg().to_degrees()))
        .collect();
    let folder = RunFolder::begin(&args.out, "frf")?;
    let csv = folder.dir().join("frf.csv");
    write_atomically(&csv, |w| {
        writeln!(w, "frequency_hz,magnitude_db,phase_deg")?;
        for (f, (m, p)) in hz.iter().zip(&response) {
            writeln!(w, "{f:.6},{m:.6},{p:.6}")?;
        }
        Ok(())
    })?;
    let unit = match signal {
        Signal::JointAngle(_) => "rad/V",
        Signal::TipAcceleration { .. } => "m/s² per V",
    };
    let panel = |caption: &str, y_desc: &str, pick: fn(&(f64, f64)) -> f64| XyPanel {
        caption: caption.into(),
        x_desc: "frequency (Hz)".into(),
        y_desc: y_desc.into(),
        log_x: true,
        x_range: None,
        y_range: None,
        series: vec![XySeries {
            name: caption.into(),
            points: hz.iter().copied().zip(response.iter().map(pick)).collect(),
            dashed: false,
            markers: false,
        }],
    };
    let panels = [
        panel("magnitude", &format!("dB ({unit})"), |r| r.0),
        panel("phase", "phase (deg)", |r| r.1),
    ];
    let svg = write_xy_figure(&folder.dir().join("frf.svg"), "Frequency response", &panels)?;
    let (csv, svg) = (folder.final_path(&csv), folder.final_path(&svg));
    folder.commit()?;
    outln!("wrote {}, {}", csv.display(), svg.display());
    Ok(())
}
