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

mod dynamics_cmd;
mod linear_cmd;
mod output;
mod plots;
mod progress;
mod robot_arg;
mod robot_cmd;
mod simulate;
mod stdout;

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
    /// Evaluate the equations of motion at one state (for checking robot files).
    Dynamics(dynamics_cmd::Args),
    /// List the embedded robots or print one as a robot file.
    Robot(robot_cmd::Args),
    /// The arm linearised about its static equilibrium: A, B with x = [q̇; q].
    Linearize(linear_cmd::LinearizeArgs),
    /// Natural frequencies, damping and mode shapes, unlocked or joint-locked.
    Modal(linear_cmd::ModalArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Dynamics(args) => dynamics_cmd::run(&args),
        Command::Robot(args) => robot_cmd::run(&args),
        Command::Linearize(args) => linear_cmd::run_linearize(&args),
        Command::Modal(args) => linear_cmd::run_modal(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
