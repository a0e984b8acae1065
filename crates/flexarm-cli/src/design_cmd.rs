//! `flexarm lqr`, `flexarm poles`, `flexarm ctrb`: design and analysis on the
//! arm linearised at a configuration (§8.1, §8.3, Table 7.2).

use crate::linear_cmd::{Point, PointArgs};
use clap::ValueEnum;
use flexarm_control::arm_design::{self, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use flexarm_control::pd::PdGains;
use flexarm_linear::{Complex, analysis};

#[derive(clap::Args)]
pub struct LqrArgs {
    #[command(flatten)]
    point: PointArgs,
    /// State weights R_xx over x = [q̇; q] (14 numbers; default eq 8.8).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    rxx: Option<Vec<f64>>,
    /// Input weights R_uu (3 numbers; default eq 8.9).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    ruu: Option<Vec<f64>>,
    /// Sample time (s): design the discrete equivalent (Appendix B.2.1).
    #[arg(long)]
    ts: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn lqr(
    args: &PointArgs,
    point: &Point,
    rxx: &Option<Vec<f64>>,
    ruu: &Option<Vec<f64>>,
    ts: Option<f64>,
) -> anyhow::Result<arm_design::ArmRegulator> {
    if let Some(ts) = ts {
        anyhow::ensure!(
            ts > 0.0 && ts.is_finite(),
            "--ts must be a positive sample time in seconds"
        );
    }
    let rxx = rxx.clone().unwrap_or(THESIS_STATE_WEIGHTS.to_vec());
    let ruu = ruu.clone().unwrap_or(THESIS_INPUT_WEIGHTS.to_vec());
    args.named(arm_design::lqr_at(
        &point.model,
        point.theta,
        args.options(false),
        &rxx,
        &ruu,
        ts,
    ))
}

fn pairs(poles: &[Complex]) -> Vec<[f64; 2]> {
    poles.iter().map(|p| [p.re, p.im]).collect()
}

pub fn run_lqr(args: &LqrArgs) -> anyhow::Result<()> {
    let point = args.point.point()?;
    let d = lqr(&args.point, &point, &args.rxx, &args.ruu, args.ts)?;
    let gain: Vec<Vec<f64>> = (0..3)
        .map(|r| d.regulator.gain.row(r).iter().copied().collect())
        .collect();
    if args.json {
        let out = serde_json::json!({
            "gain": gain,
            "closed_loop_poles": pairs(&d.regulator.closed_loop_poles),
            "sample_time_s": d.sample_time_s,
            "state": flexarm_model::linearize::STATE_NAMES,
            "warnings": point.warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    outln!(
        "u = −K x (V), x = [q̇; q] deviations{}",
        d.sample_time_s
            .map_or(String::new(), |t| format!(", discrete at {t} s"))
    );
    outln!(
        "{:>4}{}",
        "",
        flexarm_model::linearize::STATE_NAMES
            .iter()
            .map(|s| format!("{s:>10}"))
            .collect::<String>()
    );
    for (j, row) in gain.iter().enumerate() {
        outln!(
            "{:>4}{}",
            format!("u{}", j + 1),
            row.iter().map(|v| format!("{v:>10.3}")).collect::<String>()
        );
    }
    print_poles(&d.regulator.closed_loop_poles, d.sample_time_s);
    Ok(())
}

#[derive(Clone, Copy, ValueEnum)]
pub enum PolesController {
    /// The Table 7.1 PD gains with their derivative filters.
    Pd,
    /// The high PD gains of §7.4.
    PdHigh,
    /// The continuous LQR with the eqs 8.8 and 8.9 weights, designed at `--at`.
    Lqr,
}

#[derive(clap::Args)]
pub struct PolesArgs {
    #[command(flatten)]
    point: PointArgs,
    /// The loop to close.
    #[arg(long, value_enum, default_value_t = PolesController::Pd)]
    controller: PolesController,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run_poles(args: &PolesArgs) -> anyhow::Result<()> {
    let point = args.point.point()?;
    let poles = match args.controller {
        PolesController::Pd | PolesController::PdHigh => {
            let gains = match args.controller {
                PolesController::Pd => PdGains::thesis(),
                _ => PdGains::thesis_high(),
            };
            let poles = arm_design::pd_closed_loop_poles(
                &point.model,
                point.theta,
                &gains,
                args.point.options(false),
            );
            args.point.named(poles)?
        }
        PolesController::Lqr => {
            lqr(&args.point, &point, &None, &None, None)?
                .regulator
                .closed_loop_poles
        }
    };
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "poles": pairs(&poles), "warnings": point.warnings })
            )?
        );
        return Ok(());
    }
    print_poles(&poles, None);
    Ok(())
}

fn print_poles(poles: &[Complex], sample_time_s: Option<f64>) {
    outln!("\n{:>14}{:>14}{:>14}{:>12}", "real", "imag", "ωn (rad/s)", "ζ");
    for p in poles {
        // Discrete poles are shown with their continuous equivalent s = ln(z)/T.
        let s = sample_time_s.map_or(*p, |t| p.ln() / t);
        let (w, zeta) = arm_design::frequency_and_damping(s);
        outln!("{:>14.4}{:>14.4}{w:>14.3}{zeta:>12.4}", p.re, p.im);
    }
}

#[derive(clap::Args)]
pub struct CtrbArgs {
    #[command(flatten)]
    point: PointArgs,
    /// Print JSON instead of a sentence.
    #[arg(long)]
    json: bool,
}

pub fn run_ctrb(args: &CtrbArgs) -> anyhow::Result<()> {
    let (a, b, warnings) = args.point.any_linear_model()?;
    let modes = args.point.named(analysis::uncontrollable_modes(&a, &b, None))?;
    let mut hz: Vec<f64> = modes
        .iter()
        .filter(|m| m.im >= 0.0)
        .map(|m| m.norm() / std::f64::consts::TAU)
        .collect();
    hz.sort_by(f64::total_cmp);
    if args.json {
        let out = serde_json::json!({ "controllable": modes.is_empty(), "uncontrollable_modes_hz": hz, "warnings": warnings });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    if modes.is_empty() {
        outln!("controllable: every mode can be moved by the joint torques (PBH test)");
    } else {
        outln!("not controllable: modes at {hz:.3?} Hz cannot be moved by the joint torques (PBH test)");
    }
    Ok(())
}
