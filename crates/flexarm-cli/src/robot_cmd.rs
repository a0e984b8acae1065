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
            let text = robots::embedded_text(name).map(str::to_string);
            let text = match text {
                Some(t) => t,
                None => robot_arg::load(name)?.spec.to_toml_string(),
            };
            out!("{text}");
        }
        None => {
            for name in robots::names() {
                let spec = robots::embedded_spec(name).expect("listed")?;
                outln!("{name:<20}{}", spec.description);
            }
        }
    }
    Ok(())
}
