//! `flexarm`: the command-line front end. A thin adapter over the library crates (ARCHITECTURE.md):
//! it parses arguments, loads robot files, runs the library and writes files.

/// `print!`/`println!` that stop printing quietly when stdout is closed
/// (output piped into `head`), instead of panicking; the command goes on.
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write(format_args!($($arg)*)) };
}
macro_rules! outln {
    () => { out!("\n") };
    ($($arg:tt)*) => { out!("{}\n", format_args!($($arg)*)) };
}

mod assumed_modes_modal;
mod band_arg;
mod compare_cmd;
mod controller_arg;
mod design_cmd;
mod dynamics_cmd;
mod experiment_arg;
mod identify_cmd;
mod ik_cmd;
mod input;
mod interrupt;
mod limits_arg;
mod linear_cmd;
mod maps_cmd;
mod motion_arg;
mod motion_cmd;
mod observe_cmd;
mod output;
mod plant_cmd;
mod plots;
mod progress;
mod robot_arg;
mod robot_cmd;
mod run_cmd;
mod run_folder;
mod scenario_cmd;
mod schedule_cmd;
mod serve_cmd;
mod shaper_arg;
mod shaper_cmd;
mod simulate;
mod stdout;
mod tune_cmd;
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
    /// Natural frequencies, damping and mode shapes, unlocked or joint-locked;
    /// named modes, poles and zeros of an assumed-modes robot.
    Modal(linear_cmd::ModalArgs),
    /// LQR of §8.3 at a configuration (eqs 8.8 and 8.9 weights), continuous or discrete.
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
    /// Identification from measurements (§5.1.2): FRFs from time series, modes from FRFs.
    Identify(identify_cmd::Args),
    /// Model tuning (§6.5): a robot file's parameters fitted to measured natural frequencies; Table 6.1-like report, tuned robot file.
    Tune(tune_cmd::Args),
    /// The modal test of §5.1 on a simulated arm (brakes or PD, shaker or hammer): the record, the modes found, the plant's own and Tables 5.2-5.5.
    ModalTest(identify_cmd::modal_test::Args),
    /// Input shapers (ZV, ZVD, ZVDD, EI, two- and three-hump EI, SI): design one, or plot their residual vibration.
    Shaper(shaper_cmd::Args),
    /// Motion files (docs/motion-file.md): check one against the plant, or plot it (SVG and CSV).
    Motion(motion_cmd::Args),
    /// The thesis' other experiments by name (§7.4, §8.5, §9.6, §11.3.3): list them, or run one beside what the thesis says.
    Scenario(scenario_cmd::Args),
    /// Serve the simulated arm over the remote plant protocol (UDP, docs/runtime.md) to a controller in another process.
    Plant(plant_cmd::Args),
    /// Drive an arm through the runtime (docs/runtime.md): the fixed-rate loop, the safety chain and the sensor
    /// fallback on the in-process simulated arm, a remote plant or a recorded run; frames, faults and timing recorded.
    Run(run_cmd::Args),
    /// The operator's page in the browser and its HTTP/JSON API (loopback), every run kept in a history.
    Serve(serve_cmd::Args),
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
        Command::Identify(args) => identify_cmd::run(&args),
        Command::Tune(args) => tune_cmd::run(&args),
        Command::ModalTest(args) => identify_cmd::modal_test::run(&args),
        Command::Shaper(args) => shaper_cmd::run(&args),
        Command::Motion(args) => motion_cmd::run(&args),
        Command::Scenario(args) => scenario_cmd::run(&args),
        Command::Plant(args) => plant_cmd::run(&args),
        Command::Run(args) => run_cmd::run(&args),
        Command::Serve(args) => serve_cmd::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::{CommandFactory, Parser};

    /// Every option of every command has a help line, and every value of an
    /// enumerated option has a description (what `--help` shows).
    #[test]
    fn every_option_and_value_has_help() {
        let mut missing = Vec::new();
        for command in Cli::command().get_subcommands() {
            for arg in command.get_arguments() {
                let long = arg.get_long().unwrap_or(arg.get_id().as_str());
                let name = format!("{} --{long}", command.get_name());
                if ["help", "version"].contains(&arg.get_id().as_str()) {
                    continue;
                }
                if arg.get_help().is_none() {
                    missing.push(name.clone());
                }
                let values = if arg.get_action().takes_values() {
                    arg.get_possible_values()
                } else {
                    Vec::new() // a flag's hidden true/false
                };
                for value in values {
                    if value.get_help().is_none() {
                        missing.push(format!("{name} {}", value.get_name()));
                    }
                }
            }
        }
        assert!(missing.is_empty(), "no help line: {missing:?}");
    }

    /// Lists and ranges may start with a negative number, as the README's
    /// tour writes them (`--at -30,45,0`, `--shoulder -30:90:10`); a
    /// negative frequency then gets the command's own message.
    #[test]
    fn lists_and_ranges_may_start_with_a_negative_number() {
        let commands: [&[&str]; 13] = [
            &[
                "frf", "--at", "0,0,0", "--input", "base", "--output", "theta1", "--range", "-1:5",
            ],
            &["modal", "--at", "-30,45,0", "--locked"],
            &["linearize", "--at", "-30,45,0"],
            &["lqr", "--at", "-30,45,0", "--rxx", "-1,1"],
            &["lqr", "--at", "0,0,90", "--ruu", "-1,1,1"],
            &["poles", "--at", "-1e-3,0,0"],
            &["frf", "--at", "-30,0,0", "--input", "base", "--output", "theta1"],
            &["dynamics", "--q", "-0.1,0,0,0,0,0,0", "--qdot", "-1,0,0,0,0,0,0"],
            &["ik", "--tip", "-1.2,0.3,0.6"],
            &["simulate", "--impulse", "-0.5,0.5"],
            &["compare", "--payloads", "-0.2,0"],
            &["modal-map", "--shoulder", "-30:90:10", "--elbow", "-90:90:10"],
            &["ctrb", "--at", "-90,-30,-90"],
        ];
        for args in commands {
            let line = [&["flexarm"], args].concat();
            if let Err(e) = Cli::try_parse_from(&line) {
                panic!("{line:?}: {e}");
            }
        }
    }

    /// Structurally: every comma list accepts a leading `-` (clap otherwise
    /// takes `-30,45,0` for a short option).
    #[test]
    fn every_comma_list_allows_a_leading_minus() {
        for command in Cli::command().get_subcommands() {
            for arg in command.get_arguments() {
                if arg.get_value_delimiter() == Some(',') {
                    assert!(
                        arg.is_allow_hyphen_values_set(),
                        "{} --{}",
                        command.get_name(),
                        arg.get_id()
                    );
                }
            }
        }
    }
}
