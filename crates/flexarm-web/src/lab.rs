//! What the server runs on: the thesis arm's reduced model (the design
//! model every controller is designed on, and the rigid kinematics a motion's
//! lines and arcs go through), its controller designs for the thesis'
//! settings, and the designs of other settings (an experiment file the page
//! sends) and the plants (other embedded arms) built on demand and kept.

use flexarm_control::controllers::Designs;
use flexarm_model::arm::ArmModel;
use flexarm_model::inverse_kinematics::ElbowArm;
use flexarm_model::model::Model;
use flexarm_study::experiment_file::ExperimentSettings;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// How many experiment files' designs are kept (a gain schedule takes a
/// while to design; the page usually sends the same few files).
const KEPT_DESIGNS: usize = 8;

/// The arm, its designs and the plants a run may use.
pub struct Lab {
    model: Model,
    designs: Arc<Designs>,
    custom: Mutex<HashMap<String, (Arc<Designs>, ExperimentSettings)>>,
    plants: Mutex<HashMap<String, Arc<dyn ArmModel>>>,
    remote_plants: Vec<std::net::SocketAddr>,
}

/// Why a setting the page sent cannot be used: the reason.
pub type SettingError = String;

impl Lab {
    /// The thesis arm (Chapter 6's reduced model, Table 6.1's nominal values).
    pub fn thesis() -> Self {
        let model = flexarm_model::robots::thesis();
        Lab {
            designs: Arc::new(Designs::new(&model)),
            model,
            custom: Mutex::new(HashMap::new()),
            plants: Mutex::new(HashMap::new()),
            remote_plants: Vec::new(),
        }
    }

    /// The same, with the `flexarm plant`s at `addresses` a run may use.
    pub fn with_remote_plants(self, addresses: Vec<std::net::SocketAddr>) -> Self {
        Lab {
            remote_plants: addresses,
            ..self
        }
    }

    /// The remote plants a run may use.
    pub fn remote_plants(&self) -> &[std::net::SocketAddr] {
        &self.remote_plants
    }

    /// The design model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The rigid kinematics of the design model (Appendix C.3).
    pub fn kinematics(&self) -> ElbowArm {
        ElbowArm::of(&self.model)
    }

    /// The designs for the thesis' settings.
    pub fn designs(&self) -> &Arc<Designs> {
        &self.designs
    }

    /// The designs and settings of an experiment file's text (over the
    /// thesis' defaults; `None`: the thesis' own), or why the text cannot be used.
    pub fn designs_for(
        &self,
        experiment_toml: Option<&str>,
    ) -> Result<(Arc<Designs>, ExperimentSettings), SettingError> {
        let Some(text) = experiment_toml else {
            return Ok((Arc::clone(&self.designs), ExperimentSettings::thesis()));
        };
        let mut kept = self.custom.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((designs, settings)) = kept.get(text) {
            return Ok((Arc::clone(designs), settings.clone()));
        }
        let settings = ExperimentSettings::from_toml_str("experiment", text).map_err(|e| e.to_string())?;
        let designs = Arc::new(Designs::with_settings(&self.model, settings.controllers.clone()));
        if kept.len() >= KEPT_DESIGNS {
            kept.clear();
        }
        kept.insert(text.to_string(), (Arc::clone(&designs), settings.clone()));
        Ok((designs, settings))
    }

    /// The embedded arms a run may use as its plant, besides the design model.
    pub fn plant_names() -> Vec<&'static str> {
        flexarm_model::robots::names()
            .chain(flexarm_model::robots::flexible_names())
            .collect()
    }

    /// The simulated arm named `name` (`None`: the design model), or why it cannot be one.
    pub fn plant(&self, name: Option<&str>) -> Result<Arc<dyn ArmModel>, SettingError> {
        let Some(name) = name else {
            return Ok(Arc::clone(self.designs.arm()));
        };
        let mut kept = self.plants.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(arm) = kept.get(name) {
            return Ok(Arc::clone(arm));
        }
        let arm = match flexarm_model::robots::embedded_arm(name) {
            None => {
                return Err(format!(
                    "unknown plant {name:?} (embedded: {})",
                    Self::plant_names().join(", ")
                ));
            }
            Some(built) => built.map_err(|e| format!("plant {name}: {e}"))?,
        };
        let joints = self.designs.arm().dims().joints;
        if arm.dims().joints != joints {
            return Err(format!(
                "{name} has {} joints; the controllers drive the thesis arm's {joints}",
                arm.dims().joints
            ));
        }
        kept.insert(name.to_string(), Arc::clone(&arm));
        Ok(arm)
    }
}
