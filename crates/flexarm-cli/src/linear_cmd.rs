//! `flexarm linearize` and `flexarm modal`: the arm linearised about its static
//! equilibrium at given joint angles (docs/conventions.md §8: x = [q̇; q], volts in).

use crate::limits_arg::LimitsArg;
use crate::{assumed_modes_modal, robot_arg};
use anyhow::Context;
use flexarm_model::assumed_modes::MeasuredAngle;
use flexarm_model::joint_limits::JointLimits;
use flexarm_model::linearize::{self, LinearModel, LinearizeOptions, OperatingPoint, STATE_NAMES};
use flexarm_model::modal;

/// Where and how to linearise; shared by the linear-analysis commands.
#[derive(clap::Args)]
pub struct PointArgs {
    /// Embedded robot name or robot TOML file.
    #[arg(long, default_value = "thesis")]
    pub(crate) robot: String,
    /// Joint angles θ1,θ2,θ3 in degrees (model convention); the links sit at
    /// their static deflection there. Checked against the robot's joint limits.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
    pub(crate) at: Vec<f64>,
    /// Leave gravity out (as the thesis' Chapter 7-8 design models do, §7.4).
    #[arg(long)]
    pub(crate) no_gravity: bool,
    /// Leave joint viscous and structural damping out.
    #[arg(long)]
    no_damping: bool,
    #[command(flatten)]
    pub(crate) limits: LimitsArg,
}

/// The robot and the joint angles a linear-analysis command works at.
pub struct Point {
    pub model: flexarm_model::Model,
    /// `--at` in radians, inside the joint limits unless allowed otherwise.
    pub theta: [f64; 3],
    /// The robot's and the limits' warnings, for the JSON output.
    pub warnings: Vec<String>,
}

impl PointArgs {
    /// Loads the robot and checks `--at` against its joint limits.
    pub fn point(&self) -> anyhow::Result<Point> {
        anyhow::ensure!(
            self.at.len() == 3 && self.at.iter().all(|v| v.is_finite()),
            "--at needs three joint angles in degrees, e.g. --at 0,40,-40"
        );
        let theta = [
            self.at[0].to_radians(),
            self.at[1].to_radians(),
            self.at[2].to_radians(),
        ];
        let robot = robot_arg::load(&self.robot)?;
        let mut warnings = robot.warnings;
        let check = JointLimits::of(&robot.model).check(&theta);
        self.limits.judge("--at", check, &mut warnings)?;
        Ok(Point {
            model: robot.model,
            theta,
            warnings,
        })
    }

    pub fn options(&self, joints_locked: bool) -> LinearizeOptions {
        LinearizeOptions {
            gravity: !self.no_gravity,
            damping: !self.no_damping,
            joints_locked,
        }
    }

    pub fn linear_model(&self, point: &Point, joints_locked: bool) -> anyhow::Result<LinearModel> {
        let at = OperatingPoint::StaticEquilibrium { theta: point.theta };
        self.named(linearize::linearize(
            &point.model,
            at,
            self.options(joints_locked),
        ))
    }

    /// A and B (x = [q̇; q − q0], volts in) of the robot of either kind at
    /// `--at` ([`LinearizeOptions`] on a reduced robot; the model's own
    /// damping and, unless `--no-gravity`, gravity on an assumed-modes one),
    /// with the warnings to report.
    pub fn any_linear_model(
        &self,
    ) -> anyhow::Result<(nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>, Vec<String>)> {
        if let Some(mut spec) = robot_arg::load_flexible(&self.robot)? {
            let (_, lin, warnings) = assumed_modes_modal::linear_model(&mut spec, self)?;
            return Ok((lin.a, lin.b, warnings));
        }
        let point = self.point()?;
        let lin = self.linear_model(&point, false)?;
        Ok((lin.a, lin.b, point.warnings))
    }

    /// A model-level result with the robot (file or embedded name) named:
    /// the library's error says where and why, not for which robot.
    pub fn named<T, E>(&self, result: Result<T, E>) -> anyhow::Result<T>
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        result.with_context(|| format!("robot {}", self.robot))
    }
}

/// Where to linearise, and whether to hold the joints.
#[derive(clap::Args)]
pub struct LinearArgs {
    #[command(flatten)]
    point: PointArgs,
    /// Hold the joints: the joint-locked system (the zeros of §4.5).
    #[arg(long)]
    locked: bool,
}

impl LinearArgs {
    /// The linearisation and the warnings to report with it.
    fn linear_model(&self) -> anyhow::Result<(LinearModel, Vec<String>)> {
        let point = self.point.point()?;
        Ok((self.point.linear_model(&point, self.locked)?, point.warnings))
    }
}

#[derive(clap::Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    linear: LinearArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run_linearize(args: &LinearizeArgs) -> anyhow::Result<()> {
    if let Some(spec) = robot_arg::load_flexible(&args.linear.point.robot)? {
        return assumed_modes_modal::run_linearize(spec, &args.linear.point, args.linear.locked, args.json);
    }
    let (lin, warnings) = args.linear.linear_model()?;
    let states: Vec<String> = STATE_NAMES.iter().map(|s| s.to_string()).collect();
    let about = format!("q0 = {:?}, u0 = {:?} V; x = [q̇; q]", lin.q0, lin.u0);
    let printed = LinearPrintout {
        a: &lin.a,
        b: &lin.b,
        states: &states,
        q0: &lin.q0,
        u0_v: &lin.u0,
        warnings: &warnings,
    };
    printed.print(&about, args.json)
}

/// A linear model as `flexarm linearize` prints it, for either kind of robot.
pub struct LinearPrintout<'a> {
    pub a: &'a nalgebra::DMatrix<f64>,
    pub b: &'a nalgebra::DMatrix<f64>,
    /// One name per state (row and column of A).
    pub states: &'a [String],
    pub q0: &'a [f64],
    pub u0_v: &'a [f64],
    pub warnings: &'a [String],
}

impl LinearPrintout<'_> {
    /// JSON (`a`, `b`, `state`, `q0`, `u0_v`, `warnings`) or a table of A and
    /// B under the line "ẋ = A x + B u about {about}".
    pub fn print(&self, about: &str, json: bool) -> anyhow::Result<()> {
        let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|r| m.row(r).iter().copied().collect())
                .collect()
        };
        if json {
            let out = serde_json::json!({
                "a": rows(self.a),
                "b": rows(self.b),
                "state": self.states,
                "q0": self.q0,
                "u0_v": self.u0_v,
                "warnings": self.warnings,
            });
            outln!("{}", serde_json::to_string_pretty(&out)?);
            return Ok(());
        }
        outln!("ẋ = A x + B u about {about}\n");
        let width = self
            .states
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(0)
            .max(6);
        if width <= 10 {
            let header: String = self.states.iter().map(|s| format!("{s:>11}")).collect();
            outln!("{:>width$}{header}", "");
        } else {
            outln!("(columns: the states in the order of the rows)");
        }
        let inputs = (1..=self.b.ncols())
            .map(|j| format!("u{j}"))
            .collect::<Vec<_>>()
            .join(", ");
        for (m, heading) in [
            (self.a, None),
            (self.b, Some(format!("\nB (per volt: {inputs}):"))),
        ] {
            if let Some(heading) = heading {
                outln!("{heading}");
            }
            for (r, name) in self.states.iter().enumerate() {
                let row: String = m.row(r).iter().map(|v| format!("{:>11.3e}", v + 0.0)).collect();
                outln!("{name:>width$}{row}");
            }
        }
        Ok(())
    }
}

#[derive(clap::Args)]
pub struct ModalArgs {
    #[command(flatten)]
    linear: LinearArgs,
    /// Assumed-modes robots: the poles and the zeros of each joint's
    /// angle-to-torque transfer function (§4.5, Table 4.1), the angle read on
    /// the motor (the encoder) unless --link-side.
    #[arg(long)]
    zeros: bool,
    /// With --zeros: the zeros of the link-side joint angle instead of the motor's.
    #[arg(long, requires = "zeros")]
    link_side: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run_modal(args: &ModalArgs) -> anyhow::Result<()> {
    let point = &args.linear.point;
    if let Some(spec) = robot_arg::load_flexible(&point.robot)? {
        let zeros = args.zeros.then_some(if args.link_side {
            MeasuredAngle::LinkSide
        } else {
            MeasuredAngle::Motor
        });
        let request = assumed_modes_modal::Request {
            point,
            locked: args.linear.locked,
            zeros,
            json: args.json,
        };
        return assumed_modes_modal::run(spec, &request);
    }
    anyhow::ensure!(
        !args.zeros,
        "--zeros is for assumed-modes robots (flexarm robot lists them); the reduced \
         model's joint-locked modes (--locked) are the zeros of §4.5 with every joint held"
    );
    let (lin, warnings) = args.linear.linear_model()?;
    let modes = modal::modes(&lin)
        .with_context(|| format!("modes of robot {:?} at θ = {:?} deg", point.robot, point.at))?;
    if args.json {
        let out = serde_json::json!({
            "frequencies_hz": modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(),
            "damping": modes.iter().map(|m| m.damping_ratio).collect::<Vec<_>>(),
            "modes": modes,
            "warnings": warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let kind = if args.linear.locked {
        "joint-locked"
    } else {
        "unlocked"
    };
    outln!("{kind} modes at θ = {:?} deg", args.linear.point.at);
    outln!(
        "{:>4}{:>14}{:>12}{:>15}{:>8}",
        "mode",
        "frequency Hz",
        "damping %",
        "plane",
        "link"
    );
    for (i, m) in modes.iter().enumerate() {
        let plane = match m.plane {
            modal::Plane::InPlane => "in-plane",
            modal::Plane::OutOfPlane => "out-of-plane",
        };
        let link = match m.link {
            modal::Link::Link2 => "2",
            modal::Link::Link3 => "3",
        };
        outln!(
            "{:>4}{:>14.4}{:>12.3}{plane:>15}{link:>8}",
            i + 1,
            m.frequency_hz,
            100.0 * m.damping_ratio
        );
    }
    Ok(())
}
