//! What the page may ask of the reports: a comparison's options within
//! bounds, and a modal map's grid; each refusal names its field.

use crate::runs::{RequestError, refuse};
use flexarm_control::controllers::ControllerChoice;
use flexarm_report::modal_map::parse_grid;
use flexarm_study::comparison::ComparisonPlan;
use serde::{Deserialize, Serialize};

/// Most repeats of each case a page's comparison runs.
pub const MAX_REPEATS: usize = 20;
/// Largest payload change (kg) either way: the arm's tip mass is 1.5 kg
/// of aluminium and motor; ±5 kg keeps the model's small deflections.
pub const MAX_PAYLOAD_KG: f64 = 5.0;
/// Most payload changes in one comparison.
pub const MAX_PAYLOADS: usize = 5;
/// Longest simulated run (s) of a page's comparison.
pub const MAX_DURATION_S: f64 = 60.0;
/// Most points (shoulder × elbow) of a modal map from the page.
pub const MAX_MAP_POINTS: usize = 2000;

/// `POST /api/reports/compare`: the comparison of Chapter 11 on the thesis
/// arm, with `flexarm compare`'s main options and its defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareRequest {
    /// Runs per case, each with its own accelerometer noise seed (1-20).
    #[serde(default = "default_repeats")]
    pub repeats: usize,
    /// Controller keys (pd, pd-high, lqr, gs-lqr, mrac, inv-gs), each once.
    #[serde(default = "default_controllers")]
    pub controllers: Vec<String>,
    /// Payload changes at the tip (kg), each within ±5 kg, each once.
    #[serde(default = "default_payloads")]
    pub payloads_kg: Vec<f64>,
    /// Simulated time per run (s, up to 60); the tests' own when absent
    /// (10 s, or the impulse plus 10 s).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Noise seed of the first repeat (repeat i uses seed + i).
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_repeats() -> usize {
    ComparisonPlan::thesis().repeats
}

fn default_controllers() -> Vec<String> {
    let plan = ComparisonPlan::thesis();
    plan.controllers.iter().map(|c| c.key().to_string()).collect()
}

fn default_payloads() -> Vec<f64> {
    ComparisonPlan::thesis().payload_deltas_kg
}

fn default_seed() -> u64 {
    ComparisonPlan::thesis().first_seed
}

impl CompareRequest {
    /// The plan this request asks for, or why not (naming the field).
    pub fn plan(&self) -> Result<ComparisonPlan, RequestError> {
        if !(1..=MAX_REPEATS).contains(&self.repeats) {
            let reason = format!("{}: it must be in 1..={MAX_REPEATS}", self.repeats);
            return Err(refuse("repeats", reason));
        }
        if self.controllers.is_empty() {
            return Err(refuse("controllers", "name at least one controller"));
        }
        let mut controllers = Vec::new();
        for key in &self.controllers {
            let choice = ControllerChoice::from_key(key).ok_or_else(|| {
                let known: Vec<_> = ControllerChoice::ALL.iter().map(|c| c.key()).collect();
                let known = known.join(", ");
                refuse(
                    "controllers",
                    format!("unknown controller {key:?} (known: {known})"),
                )
            })?;
            if controllers.contains(&choice) {
                return Err(refuse("controllers", format!("{key:?} is named twice")));
            }
            controllers.push(choice);
        }
        if self.payloads_kg.is_empty() || self.payloads_kg.len() > MAX_PAYLOADS {
            let reason = format!("{} payloads: give 1 to {MAX_PAYLOADS}", self.payloads_kg.len());
            return Err(refuse("payloads_kg", reason));
        }
        for (i, &p) in self.payloads_kg.iter().enumerate() {
            if !(p.is_finite() && p.abs() <= MAX_PAYLOAD_KG) {
                let reason = format!("{p} kg: each must be within ±{MAX_PAYLOAD_KG} kg");
                return Err(refuse("payloads_kg", reason));
            }
            if self.payloads_kg[..i].contains(&p) {
                return Err(refuse("payloads_kg", format!("{p} kg is given twice")));
            }
        }
        if let Some(d) = self.duration_s.filter(|d| !(*d > 0.0 && *d <= MAX_DURATION_S)) {
            let reason = format!("{d} s: it must be positive and at most {MAX_DURATION_S} s");
            return Err(refuse("duration_s", reason));
        }
        Ok(ComparisonPlan {
            controllers,
            payload_deltas_kg: self.payloads_kg.clone(),
            repeats: self.repeats,
            first_seed: self.seed,
            duration_s: self.duration_s,
            ..ComparisonPlan::thesis()
        })
    }
}

/// `GET /api/modal-map.svg` and `.csv`: the grids as `FROM:TO:STEP` in
/// degrees and whether the joints are held. Fields are read as text so
/// that each refusal can name its field.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalMapQuery {
    pub shoulder: Option<String>,
    pub elbow: Option<String>,
    pub locked: Option<String>,
}

/// A checked modal-map query: the angles (deg) and whether the joints are held.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalMapGrid {
    pub shoulder_deg: Vec<f64>,
    pub elbow_deg: Vec<f64>,
    pub locked: bool,
}

impl ModalMapQuery {
    /// The grid asked for, at most [`MAX_MAP_POINTS`] points, or why not.
    pub fn grid(&self) -> Result<ModalMapGrid, RequestError> {
        let axis = |field: &'static str, text: &Option<String>| {
            let text = text
                .as_deref()
                .ok_or_else(|| refuse(field, "missing: give FROM:TO:STEP in degrees"))?;
            parse_grid(text).map_err(|e| refuse(field, e.to_string()))
        };
        let (shoulder_deg, elbow_deg) = (axis("shoulder", &self.shoulder)?, axis("elbow", &self.elbow)?);
        let points = shoulder_deg.len() * elbow_deg.len();
        if points > MAX_MAP_POINTS {
            // The longer axis is the one to coarsen.
            let field = if shoulder_deg.len() > elbow_deg.len() {
                "shoulder"
            } else {
                "elbow"
            };
            let reason = format!(
                "{} × {} = {points} points: a map has at most {MAX_MAP_POINTS} (a larger step)",
                shoulder_deg.len(),
                elbow_deg.len()
            );
            return Err(refuse(field, reason));
        }
        let locked = match self.locked.as_deref() {
            None | Some("false") => false,
            Some("true") => true,
            Some(other) => return Err(refuse("locked", format!("{other:?}: true or false"))),
        };
        Ok(ModalMapGrid {
            shoulder_deg,
            elbow_deg,
            locked,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(json: &str) -> Result<ComparisonPlan, RequestError> {
        serde_json::from_str::<CompareRequest>(json).unwrap().plan()
    }

    /// An empty request is `flexarm compare`'s default plan.
    #[test]
    fn defaults_are_the_thesis_plan() {
        assert_eq!(request("{}").unwrap(), ComparisonPlan::thesis());
    }

    #[test]
    fn each_refusal_names_its_field() {
        for (json, field) in [
            (r#"{"repeats": 0}"#, "repeats"),
            (r#"{"repeats": 21}"#, "repeats"),
            (r#"{"controllers": []}"#, "controllers"),
            (r#"{"controllers": ["pd", "bang-bang"]}"#, "controllers"),
            (r#"{"controllers": ["pd", "pd"]}"#, "controllers"),
            (r#"{"payloads_kg": []}"#, "payloads_kg"),
            (r#"{"payloads_kg": [5.5]}"#, "payloads_kg"),
            (r#"{"payloads_kg": [0, 0]}"#, "payloads_kg"),
            (r#"{"payloads_kg": [0, 1, 2, 3, 4, -1]}"#, "payloads_kg"),
            (r#"{"duration_s": 0}"#, "duration_s"),
            (r#"{"duration_s": 61}"#, "duration_s"),
        ] {
            assert_eq!(request(json).unwrap_err().field, field, "{json}");
        }
        assert!(request(r#"{"payloads_kg": [-5, 5], "duration_s": 60, "repeats": 20}"#).is_ok());
    }

    #[test]
    fn map_grids_are_bounded_and_named() {
        let query = |s: &str, e: &str, l: Option<&str>| ModalMapQuery {
            shoulder: Some(s.into()),
            elbow: Some(e.into()),
            locked: l.map(Into::into),
        };
        let grid = query("0:90:30", "-90:90:45", Some("true")).grid().unwrap();
        assert_eq!(
            (grid.shoulder_deg.len(), grid.elbow_deg.len(), grid.locked),
            (4, 5, true)
        );
        for (q, field) in [
            (query("0:90", "0:1:1", None), "shoulder"),
            (query("0:90:1", "x", None), "elbow"),
            (query("0:90:1", "-90:90:1", None), "elbow"),
            (query("0:1:1", "0:1:1", Some("yes")), "locked"),
            (ModalMapQuery::default(), "shoulder"),
        ] {
            assert_eq!(q.grid().unwrap_err().field, field, "{q:?}");
        }
        // 40 × 50 = 2000 points is the most.
        assert!(query("0:39:1", "0:49:1", None).grid().is_ok());
    }
}
