//! `flexarm schedule`: the gain schedule of §8.7, computed on all cores and
//! stored as a versioned JSON file for the GS-LQR.

use crate::output::write_atomically;
use crate::{progress, robot_arg};
use anyhow::Context;
use flexarm_control::gain_schedule::{AngleGrid, GainSchedule, ScheduleDesign};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// Output file (JSON).
    #[arg(long, default_value = "out/gain_schedule.json")]
    out: PathBuf,
    /// Sample time of the discrete design (s); 1 kHz as the GS-LQR ran (Table 11.1).
    #[arg(long, default_value_t = 1e-3)]
    ts: f64,
    /// Grid step in both angles (rad); the thesis used 0.1.
    #[arg(long, default_value_t = 0.1)]
    step: f64,
    /// Leave gravity out of the design models.
    #[arg(long)]
    no_gravity: bool,
    /// Leave joint viscous and structural damping out of the design models.
    #[arg(long)]
    no_damping: bool,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.ts > 0.0 && args.ts.is_finite(),
        "--ts must be a positive sample time in seconds"
    );
    anyhow::ensure!(
        args.step > 0.0 && args.step.is_finite(),
        "--step must be a positive angle step in radians"
    );
    let model = robot_arg::load(&args.robot)?.model;
    let mut design = ScheduleDesign::thesis(&model);
    design.sample_time_s = args.ts;
    let grid = |j: usize| {
        let joint = &model.joints[j];
        AngleGrid::covering(joint.lower_limit_rad, joint.upper_limit_rad, args.step)
    };
    design.shoulder = grid(1);
    design.elbow = grid(2);
    design.options.gravity = !args.no_gravity;
    design.options.damping = !args.no_damping;
    let started = Instant::now();
    let schedule = progress::counting("gain schedule", "configurations", |report| {
        GainSchedule::build_reporting(&model, &design, report)
    })?;
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    write_atomically(&args.out, |w| {
        serde_json::to_writer(&mut *w, &schedule)?;
        Ok(())
    })?;
    outln!(
        "{} × {} configurations (shoulder × elbow), discrete LQR at {} s, in {elapsed:.2} s; wrote {}",
        design.shoulder.points,
        design.elbow.points,
        args.ts,
        args.out.display()
    );
    Ok(())
}
