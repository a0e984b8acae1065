//! `--experiment FILE.toml`: controller and sensor settings over the thesis'
//! defaults (docs/experiment-file.md), and `flexarm experiment`, which prints
//! them as a complete file to start from.

use flexarm_study::experiment_file::ExperimentSettings;
use std::path::PathBuf;

/// The thesis' settings, or those of the file a user named.
pub fn load(path: Option<&PathBuf>) -> anyhow::Result<ExperimentSettings> {
    let Some(path) = path else {
        return Ok(ExperimentSettings::thesis());
    };
    let name = path.display().to_string();
    let limit = flexarm_model::bounds::MAX_SETTINGS_FILE_BYTES as u64;
    let text = crate::input::read_text_limited(path, limit, "experiment file")?;
    Ok(ExperimentSettings::from_toml_str(&name, &text)?)
}

#[derive(clap::Args)]
pub struct Args {
    /// An experiment file to check and print completed; the thesis' settings without one.
    #[arg(long)]
    file: Option<PathBuf>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let settings = load(args.file.as_ref())?;
    out!(
        "# flexarm experiment file: controller and sensor settings (docs/experiment-file.md).\n\
         # Every key is optional; a missing one keeps the thesis' value shown here.\n\n{}",
        settings.to_toml_string()
    );
    Ok(())
}
