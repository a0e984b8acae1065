//! `--allow-outside-limits`, the one switch of every command that takes or
//! produces joint angles: angles outside the robot file's joint ranges are an
//! error by default; with the switch they are a warning, printed to stderr
//! and recorded in the command's JSON output (`"warnings"`).

use flexarm_study::experiments::ExperimentError;
use std::fmt::Display;

/// The switch, flattened into each command's arguments.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct LimitsArg {
    /// Accept joint angles outside the robot file's joint limits with a
    /// warning (stderr and the JSON "warnings") instead of an error.
    #[arg(long)]
    pub allow_outside_limits: bool,
}

/// The flag as users type it, for error messages.
pub const FLAG: &str = "--allow-outside-limits";

impl LimitsArg {
    /// Passes a limit check's outcome on: an error naming `what` (e.g.
    /// "--at") unless the switch is on, then a warning added to `warnings`.
    pub fn judge<E: Display>(
        &self,
        what: &str,
        check: Result<(), E>,
        warnings: &mut Vec<String>,
    ) -> anyhow::Result<()> {
        if let Err(outside) = check {
            let text = format!("{what}: {outside}");
            anyhow::ensure!(self.allow_outside_limits, "{text}; {FLAG} runs it anyway");
            warn(text, warnings);
        }
        Ok(())
    }
}

/// Prints `text` as a warning to stderr and keeps it for the JSON output.
pub fn warn(text: String, warnings: &mut Vec<String>) {
    eprintln!("warning: {text}");
    warnings.push(text);
}

/// An experiment's error, with the switch named when it is the joint limits
/// that refused the run (the library does not know the CLI's flags).
pub fn hint(err: ExperimentError) -> anyhow::Error {
    match err {
        ExperimentError::OutsideLimits { .. } | ExperimentError::DesignPointOutsideLimits { .. } => {
            anyhow::anyhow!("{err}; {FLAG} runs it anyway")
        }
        other => other.into(),
    }
}
