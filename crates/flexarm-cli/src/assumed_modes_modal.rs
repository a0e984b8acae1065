//! `flexarm modal` on an assumed-modes robot (Chapter 4): the named modes at
//! the static equilibrium under gravity, and with `--zeros` the poles and the
//! zeros of each joint's angle-to-torque transfer function (§4.5, Table 4.1);
//! and `flexarm linearize` on it (x = [q̇; q − q0], volts in, as for every arm).
//!
//! The named modes are undamped (every pole and zero a pair ±iω, reported by
//! ω/2π). `--locked` holds the drive coordinates (the motor angles where a
//! drive is flexible): the fail-safe brakes of the modal test (§5.1.1),
//! under which the drive modes appear; it adds each mode's damping ratio,
//! −Re λ/|λ| of the damped locked system's eigenvalue nearest in |λ|
//! ([`held_modes`]: joint viscous and structural damping, eqs 4.11 and 5.8),
//! what a modal test of the braked arm would measure.

use crate::limits_arg::LimitsArg;
use crate::linear_cmd::{LinearPrintout, PointArgs};
use anyhow::Context;
use flexarm_model::ArmModel;
use flexarm_model::arm_linear::ArmLinearModel;
use flexarm_model::arm_modal::{Hold, held_modes};
use flexarm_model::assumed_modes::{AssumedModesModel, Clamp, MeasuredAngle, NamedMode};
use flexarm_model::assumed_modes::{modes_at, poles_and_zeros};
use flexarm_model::flexible_robot::{FlexibleRobot, FlexibleRobotSpec, compile_flexible};

/// What `flexarm modal` asks of an assumed-modes robot.
pub struct Request<'a> {
    pub point: &'a PointArgs,
    pub locked: bool,
    /// Poles and zeros per joint instead of one set of modes.
    pub zeros: Option<MeasuredAngle>,
    pub json: bool,
}

/// `flexarm linearize` on an assumed-modes robot: A and B of
/// [`flexarm_model::ArmModel::linear_model`], the states named by the
/// robot's coordinates (`v:` their rates, `q:` their deviations from q0).
pub fn run_linearize(
    mut spec: FlexibleRobotSpec,
    point: &PointArgs,
    locked: bool,
    json: bool,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        !locked,
        "--locked: the joint-locked modes of an assumed-modes robot are `flexarm modal --locked`"
    );
    let (robot, lin, warnings) = linear_model(&mut spec, point)?;
    let names = robot.model().coordinate_names();
    let states: Vec<String> = ["v", "q"]
        .iter()
        .flat_map(|part| names.iter().map(move |n| format!("{part}:{n}")))
        .collect();
    let about = format!(
        "the static equilibrium at θ = {:?} deg, u0 = {:?} V; x = [q̇; q − q0]",
        point.at, lin.u0_v
    );
    let printed = LinearPrintout {
        a: &lin.a,
        b: &lin.b,
        states: &states,
        q0: &lin.q0,
        u0_v: &lin.u0_v,
        warnings: &warnings,
    };
    printed.print(&about, json)
}

/// The robot of `spec` (without gravity if `--no-gravity`) linearised at
/// `--at` (checked against its joint limits, whose warnings come back too).
pub fn linear_model(
    spec: &mut FlexibleRobotSpec,
    point: &PointArgs,
) -> anyhow::Result<(FlexibleRobot, ArmLinearModel, Vec<String>)> {
    if point.no_gravity {
        spec.arm.gravity_m_s2 = 0.0;
    }
    let robot = compile_flexible(spec).with_context(|| format!("robot {}", point.robot))?;
    let theta = joint_angles(point, robot.model().joint_count())?;
    let mut warnings = Vec::new();
    check_limits(spec, &theta, point.limits, &mut warnings)?;
    let lin = robot
        .linear_model(&theta)
        .with_context(|| format!("robot {} at θ = {:?} deg", point.robot, point.at))?;
    Ok((robot, lin, warnings))
}

/// `--at` as one finite angle (rad) per joint of the robot.
fn joint_angles(point: &PointArgs, joints: usize) -> anyhow::Result<Vec<f64>> {
    anyhow::ensure!(
        point.at.len() == joints && point.at.iter().all(|v| v.is_finite()),
        "--at needs {joints} finite joint angles in degrees for robot {} (one per joint)",
        point.robot
    );
    Ok(point.at.iter().map(|d| d.to_radians()).collect())
}

pub fn run(mut spec: FlexibleRobotSpec, request: &Request) -> anyhow::Result<()> {
    let point = request.point;
    if point.no_gravity {
        spec.arm.gravity_m_s2 = 0.0;
    }
    let robot = compile_flexible(&spec).with_context(|| format!("robot {}", point.robot))?;
    let model = robot.model();
    let theta = joint_angles(point, model.joint_count())?;
    let mut warnings = Vec::new();
    check_limits(&spec, &theta, point.limits, &mut warnings)?;
    let context = || format!("modes of robot {:?} at θ = {:?} deg", point.robot, point.at);
    if let Some(angle) = request.zeros {
        let pz = poles_and_zeros(model, &theta, angle).with_context(context)?;
        if request.json {
            let out = serde_json::json!({ "poles_zeros": pz, "warnings": warnings });
            outln!("{}", serde_json::to_string_pretty(&out)?);
            return Ok(());
        }
        let read = match angle {
            MeasuredAngle::Motor => "motor angle (encoder)",
            MeasuredAngle::LinkSide => "link-side angle",
        };
        outln!("poles (undamped, torques free) at θ = {:?} deg", point.at);
        print_modes(&pz.poles);
        for joint in &pz.joints {
            outln!("\nzeros of {} {read} / torque (that angle held)", joint.joint);
            print_modes(&joint.zeros);
        }
        return Ok(());
    }
    let clamp = if request.locked {
        Clamp::Brakes
    } else {
        Clamp::None
    };
    let modes = modes_at(model, &theta, clamp).with_context(context)?;
    let damping = if request.locked {
        Some(locked_damping(&robot, &theta, &modes).with_context(context)?)
    } else {
        None
    };
    if request.json {
        let out = serde_json::json!({
            "frequencies_hz": modes.iter().map(|m| m.frequency_hz).collect::<Vec<_>>(),
            "damping": damping,
            "modes": modes,
            "coordinates": model.coordinate_names(),
            "warnings": warnings,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let kind = if request.locked {
        "locked (drive coordinates held: the brakes)"
    } else {
        "unlocked"
    };
    let damped = if request.locked {
        "undamped frequencies, damping of the damped system"
    } else {
        "undamped"
    };
    outln!(
        "{kind} modes of {} at θ = {:?} deg, {damped}; {} coordinates ({})",
        spec.name,
        point.at,
        model.coordinate_count(),
        coordinate_summary(model)
    );
    match damping {
        Some(damping) => print_damped_modes(&modes, &damping),
        None => print_modes(&modes),
    }
    Ok(())
}

/// The damping ratio of each named locked mode: that of the damped locked
/// system's mode ([`held_modes`], the same drive coordinates held) nearest in
/// frequency; NaN for a mode with no oscillatory counterpart (an unstable or
/// overdamped one).
fn locked_damping(robot: &FlexibleRobot, theta: &[f64], modes: &[NamedMode]) -> anyhow::Result<Vec<f64>> {
    let held = held_modes(robot, theta, &Hold::Locked)?;
    Ok(modes
        .iter()
        .map(|m| {
            held.iter()
                .min_by(|a, b| {
                    (a.frequency_hz - m.frequency_hz)
                        .abs()
                        .total_cmp(&(b.frequency_hz - m.frequency_hz).abs())
                })
                .filter(|h| (h.frequency_hz - m.frequency_hz).abs() <= 0.01 * m.frequency_hz.abs())
                .map_or(f64::NAN, |h| h.damping_ratio)
        })
        .collect())
}

fn print_damped_modes(modes: &[NamedMode], damping: &[f64]) {
    outln!(
        "{:>4}{:>14}{:>12}  {:<36}{:>8}",
        "mode",
        "frequency Hz",
        "damping %",
        "kind",
        "share %"
    );
    for (i, (m, z)) in modes.iter().zip(damping).enumerate() {
        outln!(
            "{:>4}{:>14.4}{:>12.3}  {:<36}{:>8.1}",
            i + 1,
            m.frequency_hz,
            100.0 * z,
            m.label,
            100.0 * m.share
        );
    }
}

fn print_modes(modes: &[NamedMode]) {
    outln!(
        "{:>4}{:>14}  {:<36}{:>8}",
        "mode",
        "frequency Hz",
        "kind",
        "share %"
    );
    for (i, m) in modes.iter().enumerate() {
        outln!(
            "{:>4}{:>14.4}  {:<36}{:>8.1}",
            i + 1,
            m.frequency_hz,
            m.label,
            100.0 * m.share
        );
    }
}

/// "3 joint, 3 motor, 6 bending, 2 torsion".
fn coordinate_summary(model: &AssumedModesModel) -> String {
    let names = model.coordinate_names();
    let count = |part: &str| names.iter().filter(|n| n.contains(part)).count();
    let motors = (0..model.joint_count())
        .filter(|&j| model.motor_coordinate(j).is_some())
        .count();
    format!(
        "{} joint, {motors} motor, {} bending, {} torsion",
        model.joint_count(),
        count(".bending_"),
        count(".torsion")
    )
}

/// `--at` against the actuators' ranges (model convention, degrees).
fn check_limits(
    spec: &FlexibleRobotSpec,
    theta_rad: &[f64],
    limits: LimitsArg,
    warnings: &mut Vec<String>,
) -> anyhow::Result<()> {
    for (j, (actuator, &angle)) in spec.actuators.iter().zip(theta_rad).enumerate() {
        let deg = angle.to_degrees();
        let outside = if deg < actuator.lower_limit_deg - 1e-9 {
            Some(("below", "lower_limit_deg", actuator.lower_limit_deg))
        } else if deg > actuator.upper_limit_deg + 1e-9 {
            Some(("above", "upper_limit_deg", actuator.upper_limit_deg))
        } else {
            None
        };
        let check = outside.map_or(Ok(()), |(relation, key, limit)| {
            Err(format!(
                "{} angle {deg:.3}° is {relation} its limit {limit:.3}° (model convention, \
                 docs/conventions.md §2; robot file key actuators[{j}].{key})",
                spec.arm.joints[j].name
            ))
        });
        limits.judge("--at", check, warnings)?;
    }
    Ok(())
}
