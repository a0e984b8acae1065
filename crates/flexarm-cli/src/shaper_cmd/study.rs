//! `flexarm shaper study`: what each shaper buys on the standard manoeuvre
//! or a motion file, with each controller and payload change, against the
//! unshaped command ([`flexarm_study::shaping_study`]): the residual
//! vibration energy after the command, its reduction, the time added, and
//! the deflection and settling after the command; study.csv and study.json.

use crate::output::{json_text, write_atomically, write_json};
use crate::progress;
use crate::run_folder::RunFolder;
use crate::shaper_arg::StudyShapers;
use crate::{controller_arg, experiment_arg, motion_arg, robot_arg};
use flexarm_control::shaping::ShaperKind;
use flexarm_model::motion::Reference;
use flexarm_report::shaping_table::{self, write_csv};
use flexarm_study::experiments::{self, Experiment, StandardTest};
use flexarm_study::shaping_study::run_shaping_study;
use std::path::PathBuf;

/// The shapers a study tries when none is named.
const DEFAULT_SHAPERS: [ShaperKind; 4] = [ShaperKind::Zv, ShaperKind::Zvd, ShaperKind::Ei, ShaperKind::Ei2];

#[derive(clap::Args)]
pub struct StudyArgs {
    /// Embedded robot name or robot TOML file: the design model the controllers and shapers are designed on.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// The simulated arm when it is not the design model (an embedded robot or a robot file).
    #[arg(long)]
    plant: Option<String>,
    /// A motion file (docs/motion-file.md) instead of the standard manoeuvre of §11.3.1.
    #[arg(long)]
    motion: Option<PathBuf>,
    /// Controllers, comma-separated keys (pd, pd-high, lqr, gs-lqr, mrac, inv-gs).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "pd,gs-lqr"
    )]
    controllers: Vec<String>,
    /// Payload changes at the tip (kg), comma-separated: the shapers keep the nominal model's modes.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,0.5"
    )]
    payloads: Vec<f64>,
    /// The shapers (default zv, zvd, ei, ei2) and their design.
    #[command(flatten)]
    shapers: StudyShapers,
    /// Controller and sensor settings over the thesis' (see `flexarm experiment`).
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Output directory (study.csv, study.json).
    #[arg(long, default_value = "out/shaper-study")]
    out: PathBuf,
    /// Print the rows as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    let robot = robot_arg::load_design(&args.robot)?;
    let plant = robot_arg::load_plant(args.plant.as_deref())?;
    let settings = experiment_arg::load(args.experiment.as_ref())?;
    let controllers = controller_arg::parse_controllers(&args.controllers)?;
    if let Some(bad) = args.payloads.iter().find(|p| !p.is_finite()) {
        anyhow::bail!("--payloads: {bad} is not a finite number");
    }
    let designs = robot.designs(settings.controllers);
    let reference = match &args.motion {
        Some(path) => Reference::Motion(motion_arg::load(path, &robot)?),
        None => experiments::reference(StandardTest::Tracking, designs.arm().dims().joints).into(),
    };
    let study = args
        .shapers
        .study(&DEFAULT_SHAPERS, controllers, args.payloads.clone())?;
    let base = Experiment {
        accelerometers: Some(settings.accelerometers),
        ..Experiment::new(
            StandardTest::Tracking,
            flexarm_study::experiments::ControllerChoice::Pd,
        )
    };
    let result = progress::counting("shaper study", "runs", |report| {
        run_shaping_study(&designs, plant.as_deref(), &base, &reference, &study, report)
    })?;
    let folder = RunFolder::begin(&args.out, "shaper-study")?;
    write_json(&folder.dir().join("study.json"), &result)?;
    write_atomically(&folder.dir().join("study.csv"), |w| {
        Ok(write_csv(w, &result.rows)?)
    })?;
    folder.commit()?;
    if args.json {
        outln!("{}", json_text(&result)?);
        return Ok(());
    }
    let what = args
        .motion
        .as_ref()
        .map_or("the standard manoeuvre (§11.3.1)".to_string(), |p| {
            format!("motion {}", p.display())
        });
    out!("{}", shaping_table::text(&result, &what));
    outln!("wrote study.csv and study.json in {}", args.out.display());
    Ok(())
}
