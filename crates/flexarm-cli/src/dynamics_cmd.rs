//! `flexarm dynamics`: D(q), C(q, q̇) q̇, ∂V/∂q and the mass positions at one state.

use crate::limits_arg::LimitsArg;
use crate::robot_arg;
use flexarm_model::dynamics;
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::kinematics::{self, DOF};

#[derive(clap::Args)]
pub struct Args {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    robot: String,
    /// q = θ1,θ2,θ3 (rad, model convention; checked against the joint
    /// limits), δ2y,δ2z,δ3y,δ3z (m).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
    q: Vec<f64>,
    /// q̇ in rad/s and m/s (default zero).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    qdot: Option<Vec<f64>>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    limits: LimitsArg,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let robot = robot_arg::load(&args.robot)?;
    let q = seven("--q", &args.q)?;
    let qd = match &args.qdot {
        Some(v) => seven("--qdot", v)?,
        None => [0.0; DOF],
    };
    let mut warnings = robot.warnings.clone();
    let check = JointLimits::of(&robot.model).check(&[q[0], q[1], q[2]]);
    args.limits.judge("--q", check, &mut warnings)?;
    let terms = dynamics::terms(&robot.model, &q, &qd);
    let (elbow, tip) = kinematics::mass_positions(&robot.model, &q);
    if args.json {
        let out = serde_json::json!({
            "mass_matrix": terms.mass_matrix,
            "coriolis": terms.velocity_product,
            "gravity_stiffness": terms.potential_gradient,
            "tip_position": tip,
            "elbow_position": elbow,
            "warnings": warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    outln!(
        "robot {:?}, q = {q:?}, q̇ = {qd:?}\n\nmass matrix D(q):",
        robot.spec.name
    );
    for row in terms.mass_matrix {
        outln!("  {}", row.map(|v| format!("{v:>12.5}")).join(""));
    }
    let line = |name: &str, v: &[f64]| {
        outln!(
            "{name:<28}{}",
            v.iter().map(|x| format!("{x:>12.5}")).collect::<String>()
        )
    };
    outln!();
    line("C(q, q̇) q̇:", &terms.velocity_product);
    line("∂V/∂q = G(q) + K q:", &terms.potential_gradient);
    line("elbow position (m):", &elbow);
    line("tip position (m):", &tip);
    Ok(())
}

fn seven(flag: &str, values: &[f64]) -> anyhow::Result<[f64; DOF]> {
    anyhow::ensure!(
        values.len() == DOF,
        "{flag} needs 7 comma-separated numbers, got {}",
        values.len()
    );
    anyhow::ensure!(
        values.iter().all(|v| v.is_finite()),
        "{flag} values must be finite numbers"
    );
    Ok(std::array::from_fn(|i| values[i]))
}
