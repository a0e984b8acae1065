//! `flexarm ik`: joint angles that put the rigid arm's tip at a point (Appendix C.3).

use crate::limits_arg::LimitsArg;
use crate::robot_arg;
use clap::ValueEnum;
use flexarm_model::inverse_kinematics::{ElbowPosture, inverse_kinematics};
use flexarm_model::joint_limits::JointLimits;

#[derive(Clone, Copy, ValueEnum)]
enum Elbow {
    /// θ3 ≤ 0: the elbow above the shoulder-tip line.
    Up,
    /// θ3 ≥ 0.
    Down,
}

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// Tip position x,y,z (m) from the shoulder in the base frame, z up.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
    tip: Vec<f64>,
    /// Which of the two solutions: the elbow above or below the shoulder-tip line.
    #[arg(long, value_enum, default_value_t = Elbow::Up)]
    elbow: Elbow,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    limits: LimitsArg,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.tip.len() == 3,
        "--tip needs three coordinates x,y,z in metres"
    );
    let robot = robot_arg::load(&args.robot)?;
    let (model, mut warnings) = (robot.model, robot.warnings);
    let posture = match args.elbow {
        Elbow::Up => ElbowPosture::Up,
        Elbow::Down => ElbowPosture::Down,
    };
    let theta = inverse_kinematics(&model, &[args.tip[0], args.tip[1], args.tip[2]], posture)?;
    let deg = theta.map(f64::to_degrees);
    let limits = JointLimits::of(&model);
    let outside: Vec<String> = limits.violations(&theta).map(|v| v.joint).collect();
    args.limits
        .judge("the joint angles for --tip", limits.check(&theta), &mut warnings)?;
    if args.json {
        let out = serde_json::json!({
            "theta_rad": theta,
            "theta_deg": deg,
            "outside_joint_limits": outside,
            "warnings": warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    outln!(
        "θ = {:.4}°, {:.4}°, {:.4}° (model convention)",
        deg[0],
        deg[1],
        deg[2]
    );
    Ok(())
}
