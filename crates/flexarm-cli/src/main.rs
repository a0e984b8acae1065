//! `flexarm`: the command-line front end. A thin adapter over flexarm-core:
//! it parses arguments, loads robot files, runs the library and writes files.

/// `print!`/`println!` that end the program quietly when stdout is closed
/// (output piped into `head`), instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write(format_args!($($arg)*)) };
}
macro_rules! outln {
    () => { out!("\n") };
    ($($arg:tt)*) => { out!("{}\n", format_args!($($arg)*)) };
}

mod compare_cmd;
mod design_cmd;
mod dynamics_cmd;
mod experiment_arg;
mod ik_cmd;
mod input;
mod linear_cmd;
mod maps_cmd;
mod observe_cmd;
mod output;
mod plots;
mod progress;
mod report;
mod robot_arg;
mod robot_cmd;
mod schedule_cmd;
mod simulate;
mod stdout;
mod step_cost;
mod welch_cmd;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "flexarm",
    version,
    about = "Model, simulate and control flexible-link manipulators"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a standard test of Chapter 11 on the simulated arm; prints the
    /// measures and writes CSV, JSON and SVG plots.
    Simulate(simulate::Args),
    /// The controller comparison of Chapter 11: every controller, both payloads,
    /// both standard tests, repeated over noise seeds; tables, JSON, CSV, HTML report.
    Compare(compare_cmd::Args),
    /// Welch's t-test between two controllers on one measure, from compare's runs.csv.
    Welch(welch_cmd::Args),
    /// Print the controller and sensor settings (the thesis' or a file's) as an experiment file.
    Experiment(experiment_arg::Args),
    /// Evaluate the equations of motion at one state (for checking robot files).
    Dynamics(dynamics_cmd::Args),
    /// List the embedded robots or print one as a robot file.
    Robot(robot_cmd::Args),
    /// Joint angles for a tip position (inverse kinematics, Appendix C.3).
    Ik(ik_cmd::Args),
    /// The arm linearised about its static equilibrium: A, B with x = [q̇; q].
    Linearize(linear_cmd::LinearizeArgs),
    /// Natural frequencies, damping and mode shapes, unlocked or joint-locked.
    Modal(linear_cmd::ModalArgs),
    /// LQR of §8.3 at a configuration (eq 8.8-8.9 weights), continuous or discrete.
    Lqr(design_cmd::LqrArgs),
    /// Closed-loop poles under PD (with its filters), high-gain PD or LQR.
    Poles(design_cmd::PolesArgs),
    /// Controllability (PBH): which modes the joint torques cannot move.
    Ctrb(design_cmd::CtrbArgs),
    /// The dominant modes over a shoulder × elbow grid, as CSV and SVG.
    ModalMap(maps_cmd::ModalMapArgs),
    /// Frequency response from a joint's voltage to a joint angle or tip acceleration.
    Frf(maps_cmd::FrfArgs),
    /// Discrete LQR gains over the shoulder × elbow range (§8.7), as a JSON file.
    Schedule(schedule_cmd::Args),
    /// A state observer of §8.4/§8.9 watching the high-gain PD on a trapezoid:
    /// RMS estimation errors, CSV and SVG plots of estimated vs true states.
    Observe(observe_cmd::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Compare(args) => compare_cmd::run(&args),
        Command::Welch(args) => welch_cmd::run(&args),
        Command::Experiment(args) => experiment_arg::run(&args),
        Command::Dynamics(args) => dynamics_cmd::run(&args),
        Command::Robot(args) => robot_cmd::run(&args),
        Command::Ik(args) => ik_cmd::run(&args),
        Command::Linearize(args) => linear_cmd::run_linearize(&args),
        Command::Modal(args) => linear_cmd::run_modal(&args),
        Command::Lqr(args) => design_cmd::run_lqr(&args),
        Command::Poles(args) => design_cmd::run_poles(&args),
        Command::Ctrb(args) => design_cmd::run_ctrb(&args),
        Command::ModalMap(args) => maps_cmd::run_modal_map(&args),
        Command::Frf(args) => maps_cmd::run_frf(&args),
        Command::Schedule(args) => schedule_cmd::run(&args),
        Command::Observe(args) => observe_cmd::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
