//! The tuning file (docs/data-formats.md §4): which numbers of a robot file
//! may move, within which bounds, and the measured frequencies the model's
//! held modes must match; the checks are reported, not fitted.

use flexarm_model::arm_modal::Hold;
use flexarm_model::modal::Plane;
use flexarm_model::toml_file::{self, FileError};
use serde::{Deserialize, Serialize};

/// At most this many parameters and this many targets (plus checks).
pub const MAX_PARAMETERS: usize = 64;
pub const MAX_TARGETS: usize = 256;

/// How the joints are held during the modal test the frequencies came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HoldKind {
    /// The brakes (Tables 5.2-5.5, 6.2).
    #[default]
    Locked,
    /// A joint PD with `pd_kp_v_per_rad` and `pd_kd_v_s_per_rad` (Fig 5.1).
    Pd,
}

/// A number of the robot file that the fit may move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Its dotted key in the robot file, e.g. `link2.bending_rigidity_n_m2`.
    pub key: String,
    /// Bounds in the key's own unit.
    pub lower: f64,
    pub upper: f64,
}

/// A measured natural frequency and the model mode it is matched to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// What it is, e.g. "Table 6.2 mode 1 (vertical)".
    pub label: String,
    /// The joint angles of the test, model convention (degrees).
    pub theta_deg: Vec<f64>,
    /// The plane the end point moves in.
    pub plane: Plane,
    /// 1 for the lowest mode in that plane, 2 for the next, …
    pub rank: usize,
    pub measured_hz: f64,
    /// Weight of its relative error in the fit (default 1).
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// A tuning file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneFile {
    #[serde(default)]
    pub hold: HoldKind,
    /// With `hold = "pd"`: per-joint gains (V/rad, V·s/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pd_kp_v_per_rad: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pd_kd_v_s_per_rad: Option<Vec<f64>>,
    pub parameter: Vec<ParameterSpec>,
    pub target: Vec<TargetSpec>,
    /// Frequencies the fitted model is compared with but not fitted to.
    #[serde(default)]
    pub check: Vec<TargetSpec>,
}

impl TuneFile {
    /// The hold the file describes.
    pub fn hold(&self) -> Hold {
        match self.hold {
            HoldKind::Locked => Hold::Locked,
            HoldKind::Pd => Hold::Pd {
                kp_v_per_rad: self.pd_kp_v_per_rad.clone().unwrap_or_default(),
                kd_v_s_per_rad: self.pd_kd_v_s_per_rad.clone().unwrap_or_default(),
            },
        }
    }

    /// Parses and checks a tuning file; errors name the file, the key and the reason.
    pub fn from_toml_str(source_name: &str, text: &str) -> Result<Self, FileError> {
        let file: TuneFile = toml_file::parse(source_name, text)?;
        let error = |key: String, reason: String| FileError::at_key(source_name, text, key, reason);
        if file.parameter.is_empty() || file.parameter.len() > MAX_PARAMETERS {
            return Err(error(
                "parameter".into(),
                format!("{} parameters: give 1 to {MAX_PARAMETERS}", file.parameter.len()),
            ));
        }
        if file.target.is_empty() || file.target.len() + file.check.len() > MAX_TARGETS {
            return Err(error(
                "target".into(),
                format!(
                    "{} targets and {} checks: give at least one target and at most {MAX_TARGETS} in all",
                    file.target.len(),
                    file.check.len()
                ),
            ));
        }
        for (i, p) in file.parameter.iter().enumerate() {
            if !(p.lower.is_finite() && p.upper.is_finite() && p.lower < p.upper) {
                return Err(error(
                    format!("parameter[{i}]"),
                    format!(
                        "{}: the bounds must be finite with lower < upper, not [{}, {}]",
                        p.key, p.lower, p.upper
                    ),
                ));
            }
            if file.parameter[..i].iter().any(|q| q.key == p.key) {
                return Err(error(
                    format!("parameter[{i}].key"),
                    format!("{} is listed twice", p.key),
                ));
            }
        }
        for (list, targets) in [("target", &file.target), ("check", &file.check)] {
            for (i, t) in targets.iter().enumerate() {
                let at = |field: &str| format!("{list}[{i}].{field}");
                if !(t.measured_hz.is_finite() && t.measured_hz > 0.0 && t.measured_hz <= 1e4) {
                    return Err(error(
                        at("measured_hz"),
                        format!("{}: must be in (0, 10 000] Hz", t.measured_hz),
                    ));
                }
                if !(t.weight.is_finite() && t.weight > 0.0) {
                    return Err(error(
                        at("weight"),
                        format!("{}: must be finite and > 0", t.weight),
                    ));
                }
                if t.rank == 0 {
                    return Err(error(
                        at("rank"),
                        "ranks start at 1 (the lowest mode in the plane)".into(),
                    ));
                }
                if let Some(bad) = t.theta_deg.iter().find(|a| !(a.is_finite() && a.abs() <= 360.0)) {
                    return Err(error(
                        at("theta_deg"),
                        format!("{bad}: joint angles within ±360°"),
                    ));
                }
            }
        }
        let pd_given = file.pd_kp_v_per_rad.is_some() || file.pd_kd_v_s_per_rad.is_some();
        match file.hold {
            HoldKind::Pd if file.pd_kp_v_per_rad.is_none() || file.pd_kd_v_s_per_rad.is_none() => Err(error(
                "hold".into(),
                "hold = \"pd\" needs pd_kp_v_per_rad and pd_kd_v_s_per_rad".into(),
            )),
            HoldKind::Locked if pd_given => Err(error(
                "pd_kp_v_per_rad".into(),
                "PD gains are for hold = \"pd\"; the brakes (locked) take none".into(),
            )),
            _ => Ok(file),
        }
    }
}

/// §6.5 as the thesis ran it: the estimated parameters of Table 6.1 fitted
/// to the measured locked frequencies of Table 6.2 (the straight horizontal
/// arm), checked on the bent arm of Tables 5.4-5.5.
pub const THESIS_SECTION_6_5: &str = include_str!("thesis-6-5.toml");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_tuning_file_reads() {
        let file = TuneFile::from_toml_str("thesis-6-5", THESIS_SECTION_6_5).unwrap();
        assert_eq!(file.parameter.len(), 9);
        assert_eq!(
            file.target.iter().map(|t| t.measured_hz).collect::<Vec<_>>(),
            [2.32, 2.59, 7.0, 7.68]
        );
        assert_eq!(file.check.len(), 4);
    }

    #[test]
    fn bad_files_name_the_key() {
        let base = THESIS_SECTION_6_5;
        let err = |text: &str| TuneFile::from_toml_str("t.toml", text).unwrap_err();
        let e = err(&base.replacen("lower = 0.8", "lower = 9e9", 1));
        assert!(
            e.key.starts_with("parameter[0]") && e.reason.contains("lower < upper"),
            "{e}"
        );
        let e = err(&base.replacen("measured_hz = 2.32", "measured_hz = -2.32", 1));
        assert_eq!(e.key, "target[0].measured_hz");
        let e = err(&base.replacen("rank = 1", "rank = 0", 1));
        assert_eq!(e.key, "target[0].rank");
        let e = err(&base.replacen("hold = \"locked\"", "hold = \"pd\"", 1));
        assert_eq!(e.key, "hold");
        // An unknown plane is located by its line (the key path of a value
        // inside an array of tables is not recovered by toml_file).
        let text = base.replacen("plane = \"in-plane\"", "plane = \"sideways\"", 1);
        let e = err(&text);
        let line = text.lines().position(|l| l.contains("sideways")).unwrap() + 1;
        assert!(e.reason.contains("sideways") && e.line == Some(line), "{e}");
    }
}
