//! `flexarm robot`: the embedded robots, and a starting point for your own file.

use crate::robot_arg;
use flexarm_model::robots;

#[derive(clap::Args)]
pub struct Args {
    /// Print this robot as a robot file (embedded name or file); lists the
    /// embedded robots when omitted.
    #[arg(long)]
    show: Option<String>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.show {
        Some(name) => {
            let text = match robots::embedded_text(name) {
                Some(t) => t.to_string(),
                None => match robot_arg::load_flexible(name)? {
                    Some(spec) => spec.to_toml_string(),
                    None => robot_arg::load(name)?.spec.to_toml_string(),
                },
            };
            out!("{text}");
        }
        None => {
            outln!("reduced models (Chapter 6; --robot or --plant):");
            for name in robots::names() {
                let spec = robots::embedded_spec(name).expect("listed")?;
                outln!("  {name:<20}{}", spec.description);
            }
            outln!("assumed-modes arms (Chapter 4; --plant):");
            for name in robots::flexible_names() {
                let spec = robots::embedded_flexible_spec(name).expect("listed");
                outln!("  {name:<20}{}", spec.description);
            }
        }
    }
    Ok(())
}
