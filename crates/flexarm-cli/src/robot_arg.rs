//! `--robot NAME|FILE.toml`: an embedded robot by name, or a robot file.

use crate::limits_arg;
use anyhow::Context;
use flexarm_model::{Model, RobotSpec, robots};
use flexarm_sim::small_deflection;
use std::path::Path;

/// The robot a user named, parsed and built.
pub struct LoadedRobot {
    pub spec: RobotSpec,
    pub model: Model,
    /// Doubts about the robot itself (a static sag beyond the small-deflection
    /// model), already printed to stderr; commands add them to their JSON.
    pub warnings: Vec<String>,
}

/// Loads an embedded robot (`thesis`, `thesis-estimated`) or a TOML file,
/// and warns when its static deflection is beyond the small-deflection model.
pub fn load(arg: &str) -> anyhow::Result<LoadedRobot> {
    let spec = match robots::embedded_spec(arg) {
        Some(parsed) => parsed?,
        None => {
            let path = Path::new(arg);
            if !path.exists() {
                let names: Vec<_> = robots::names().collect();
                anyhow::bail!(
                    "no robot file {arg:?} and no embedded robot of that name (embedded: {})",
                    names.join(", ")
                );
            }
            let limit = flexarm_model::bounds::MAX_SETTINGS_FILE_BYTES as u64;
            let text = crate::input::read_text_limited(path, limit, "robot file")?;
            RobotSpec::from_toml_str(arg, &text)?
        }
    };
    let model = flexarm_model::compile(&spec).with_context(|| format!("robot {arg}"))?;
    let mut warnings = Vec::new();
    if let Err(beyond) = small_deflection::check_static(&model) {
        limits_arg::warn(format!("{arg}: {beyond}"), &mut warnings);
    }
    Ok(LoadedRobot {
        spec,
        model,
        warnings,
    })
}
