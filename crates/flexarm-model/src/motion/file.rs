//! The motion file (docs/motion-file.md): the angle convention, the start
//! angles and a list of `[[segment]]` tables, parsed with the errors every
//! TOML file of the project gives (file, line, key, reason; [`crate::toml_file`]).

use super::{MAX_MOTION_DURATION_S, MAX_SEGMENT_DURATION_S, MAX_SEGMENTS};
use crate::inverse_kinematics::ElbowPosture;
use crate::toml_file::{Bound, FileError, shown};
use serde::{Deserialize, Serialize};

/// How the file's joint angles are measured (docs/conventions.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleConvention {
    /// The model's θ1, θ2, θ3: θ2 = θ3 = 0 is the arm straight and horizontal.
    Model,
    /// The operator's φ1, φ2, φ3 from the vertical home (Appendix C.3):
    /// θ1 = φ1, θ2 = 90° − φ2, θ3 = −φ3; three joints only.
    Operator,
}

impl AngleConvention {
    /// `model` or `operator`, as the file writes it.
    pub fn key(self) -> &'static str {
        match self {
            AngleConvention::Model => "model",
            AngleConvention::Operator => "operator",
        }
    }

    /// Angles of this convention (deg) in model coordinates (deg).
    pub fn to_model_deg(self, angles_deg: &[f64]) -> Vec<f64> {
        match self {
            AngleConvention::Model => angles_deg.to_vec(),
            AngleConvention::Operator => angles_deg
                .iter()
                .enumerate()
                .map(|(j, &a)| match j {
                    1 => 90.0 - a,
                    2 => -a,
                    _ => a,
                })
                .collect(),
        }
    }

    /// Model angles (deg) in this convention (deg): the inverse of [`AngleConvention::to_model_deg`].
    pub fn from_model_deg(self, model_deg: &[f64]) -> Vec<f64> {
        // Each map of §2 is its own inverse: φ2 = 90° − θ2, φ3 = −θ3.
        self.to_model_deg(model_deg)
    }
}

/// What a segment does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// A fifth-order step of every joint (eq 7.8) to `to_deg`.
    Step,
    /// The joints held where they are.
    Hold,
    /// The tip along a straight line to `to_m`, eq 7.8's s(τ) along it.
    Line,
    /// The tip along the circular arc through `through_m` to `to_m`.
    Arc,
}

impl SegmentKind {
    /// As the file writes it.
    pub fn key(self) -> &'static str {
        match self {
            SegmentKind::Step => "step",
            SegmentKind::Hold => "hold",
            SegmentKind::Line => "line",
            SegmentKind::Arc => "arc",
        }
    }

    /// A tip path turned into joint angles by the inverse kinematics.
    pub fn is_cartesian(self) -> bool {
        matches!(self, SegmentKind::Line | SegmentKind::Arc)
    }
}

impl std::fmt::Display for SegmentKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// One `[[segment]]` table; which keys it needs depends on its `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    pub kind: SegmentKind,
    /// How long it takes (s), positive, at most [`MAX_SEGMENT_DURATION_S`].
    pub duration_s: f64,
    /// `step`: the joint angles it ends at (deg, the file's convention), one per joint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_deg: Option<Vec<f64>>,
    /// `line`, `arc`: where the tip ends (m, base frame from the shoulder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_m: Option<[f64; 3]>,
    /// `arc`: a point the arc passes through between its start and `to_m` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub through_m: Option<[f64; 3]>,
    /// `line`, `arc`: the elbow posture, which must be the one the segment
    /// starts in (default: that one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<ElbowPosture>,
}

/// A motion file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// The convention of `start_deg` and every `to_deg`; no default.
    pub angles: AngleConvention,
    /// The joint angles at t = 0 (deg), one per joint.
    pub start_deg: Vec<f64>,
    /// The segments in order, each starting where the previous one ends.
    #[serde(rename = "segment")]
    pub segments: Vec<SegmentSpec>,
}

impl MotionSpec {
    /// Parses and checks a motion file for an arm of `joints` joints;
    /// `source_name` is quoted in errors.
    pub fn from_toml_str(source_name: &str, text: &str, joints: usize) -> Result<Self, FileError> {
        crate::bounds::check_settings_file_size(source_name, text)?;
        let spec: MotionSpec = crate::toml_file::parse(source_name, text)?;
        spec.validate(joints)
            .map_err(|(key, reason)| FileError::at_key(source_name, text, key, reason))?;
        Ok(spec)
    }

    /// Every key's admissibility for an arm of `joints` joints: `Err((dotted
    /// key, reason))`. A motion that did not come from a file (the operator
    /// page's JSON) is checked with this before it is planned.
    pub fn validate(&self, joints: usize) -> Result<(), (String, String)> {
        if self.angles == AngleConvention::Operator && joints != 3 {
            return Err((
                "angles".into(),
                format!(
                    "operator angles (from the vertical home) are defined for the thesis' three joints; \
                     the arm has {joints}: use \"model\""
                ),
            ));
        }
        let angles = |key: String, values: &[f64]| -> Result<(), (String, String)> {
            if values.len() != joints {
                return Err((
                    key,
                    format!("{} angles for an arm of {joints} joints", values.len()),
                ));
            }
            for (j, v) in values.iter().enumerate() {
                Bound::Finite
                    .check(*v)
                    .map_err(|reason| (format!("{key}[{j}]"), reason))?;
            }
            Ok(())
        };
        angles("start_deg".into(), &self.start_deg)?;
        if self.segments.is_empty() || self.segments.len() > MAX_SEGMENTS {
            return Err((
                "segment".into(),
                format!(
                    "{} segments: give 1 to {MAX_SEGMENTS} [[segment]] tables",
                    self.segments.len()
                ),
            ));
        }
        let mut total_s = 0.0;
        for (i, s) in self.segments.iter().enumerate() {
            let key = |k: &str| format!("segment[{i}].{k}");
            Bound::Positive
                .check(s.duration_s)
                .and_then(|()| {
                    (s.duration_s <= MAX_SEGMENT_DURATION_S)
                        .then_some(())
                        .ok_or(format!(
                            "must be at most {MAX_SEGMENT_DURATION_S} s, got {}",
                            shown(s.duration_s)
                        ))
                })
                .map_err(|reason| (key("duration_s"), reason))?;
            total_s += s.duration_s;
            if total_s > MAX_MOTION_DURATION_S {
                return Err((
                    key("duration_s"),
                    format!("the motion would last more than {MAX_MOTION_DURATION_S} s"),
                ));
            }
            let needs = |present: bool, name: &str, wanted: bool| -> Result<(), (String, String)> {
                match (present, wanted) {
                    (false, true) => Err((key(name), format!("a {} segment needs {name}", s.kind))),
                    (true, false) => Err((key(name), format!("a {} segment takes no {name}", s.kind))),
                    _ => Ok(()),
                }
            };
            let cartesian = s.kind.is_cartesian();
            needs(s.to_deg.is_some(), "to_deg", s.kind == SegmentKind::Step)?;
            needs(s.to_m.is_some(), "to_m", cartesian)?;
            needs(s.through_m.is_some(), "through_m", s.kind == SegmentKind::Arc)?;
            if s.posture.is_some() && !cartesian {
                needs(true, "posture", false)?;
            }
            if let Some(to) = &s.to_deg {
                angles(key("to_deg"), to)?;
            }
            for (name, point) in [("to_m", s.to_m), ("through_m", s.through_m)] {
                for (c, v) in point.iter().flatten().enumerate() {
                    Bound::Position
                        .check(*v)
                        .map_err(|reason| (format!("{}[{c}]", key(name)), reason))?;
                }
            }
        }
        Ok(())
    }
}
