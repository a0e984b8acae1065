//! The robot description: what a user writes in a robot TOML file.
//!
//! The schema is documented key by key in `docs/robot-file.md`; the embedded
//! robots in `robots/*.toml` are complete examples. All quantities are SI
//! except angles in the file, which are in degrees (names end in `_deg`).
//! Parsing a text is not I/O: reading the file is the caller's business, the
//! caller passes the text and a name to quote in errors.

use crate::friction::FrictionCurveSpec;
use crate::toml_file::{Bound, FileError};
use serde::{Deserialize, Serialize};

/// A robot file that could not be accepted: where, which key, and why.
pub type RobotFileError = FileError;

/// Complete description of a two-link, three-joint flexible arm (Figure 4.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Short name used on the command line and in reports.
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Magnitude of gravity, acting along −z0 (docs/conventions.md §1).
    pub gravity_m_s2: f64,
    /// Lumped masses of eqs 6.11 and 6.12.
    pub masses: Masses,
    /// The upper arm, link 2 in the thesis' numbering (shoulder to elbow).
    pub link2: LinkSpec,
    /// The forearm, link 3 (elbow to tip).
    pub link3: LinkSpec,
    /// Base, shoulder and elbow joints (drives and encoders).
    pub joints: Joints,
    /// Structural damping of the links.
    pub structural_damping: StructuralDamping,
}

/// The two point masses of the reduced model (§6.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Masses {
    /// m2: elbow drive plus half of both links (Table 6.1).
    pub elbow_mass_kg: f64,
    /// m3: payload plus half of the forearm (Table 6.1).
    pub tip_mass_kg: f64,
}

/// One flexible link: a uniform Bernoulli-Euler beam clamped at its root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Centre-to-centre length that places the next mass (Table 3.4: 0.85 m, 0.75 m).
    pub position_length_m: f64,
    /// Length of the flexible tube used in the stiffness of eq 6.3 (Table 3.4: 0.635 m).
    pub flexible_length_m: f64,
    /// EI, the same in both bending planes (round tube).
    pub bending_rigidity_n_m2: f64,
    /// GJ.
    pub torsional_rigidity_n_m2: f64,
}

/// The three joints, in the order of the generalised coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    pub base: JointSpec,
    pub shoulder: JointSpec,
    pub elbow: JointSpec,
}

impl Joints {
    /// Base, shoulder, elbow.
    pub fn as_array(&self) -> [&JointSpec; 3] {
        [&self.base, &self.shoulder, &self.elbow]
    }
}

/// A harmonic-drive joint with its DC motor, amplifier and encoder, robot side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Motor and gear inertia seen at the joint (Tables 5.8, 6.1).
    pub inertia_kg_m2: f64,
    /// K_T of eq 4.10 / Table 5.6: joint torque per amplifier volt.
    pub torque_constant_n_m_per_v: f64,
    /// Effective viscous damping incl. back-EMF (Table 5.7).
    pub viscous_damping_n_m_s_per_rad: f64,
    /// Sliding (Coulomb) friction torque (Table 5.7).
    pub coulomb_friction_n_m: f64,
    /// Breakaway torque: a stuck joint stays stuck below it (docs/conventions.md §5).
    pub stiction_n_m: f64,
    /// Stribeck curve and angle ripple (`[joints.NAME.friction_curve]`; none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_curve: Option<FrictionCurveSpec>,
    /// Amplifier saturation, symmetric (±).
    pub voltage_limit_v: f64,
    /// Joint range in model coordinates (Table 3.5).
    pub lower_limit_deg: f64,
    pub upper_limit_deg: f64,
    /// One encoder count (Table 3.5: 3.6e-4 degrees).
    pub encoder_resolution_deg: f64,
}

/// Structural damping of the links, in one of two forms (exactly one given):
/// stiffness proportional (eq 4.11) with γ set from the first locked mode's
/// ratio, or modal damping (eq 5.8) from measured ratios per mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructuralDamping {
    /// Damping ratio of the first joint-locked mode at the straight horizontal
    /// configuration; the thesis measured 0.2-1.4 % (Tables 5.2, 5.3, 5.4 and 5.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_mode_damping_ratio: Option<f64>,
    /// Modal damping (eq 5.8): the ratios of the first and second joint-locked
    /// modes of the straight horizontal arm in its vertical plane (in-plane,
    /// Table 5.3: 0.0068, 0.0140) …
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub in_plane_damping_ratios: Option<[f64; 2]>,
    /// … and out of it (Table 5.2: 0.0018, 0.0127).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out_of_plane_damping_ratios: Option<[f64; 2]>,
}

/// The structural damping a robot file asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DampingLaw {
    /// γ K_el with γ giving the first locked mode this ratio (eq 4.11).
    StiffnessProportional { first_mode_damping_ratio: f64 },
    /// C = M ψ diag(2ζω) ψᵀ M from the locked modes of the straight arm (eq 5.8).
    Modal {
        in_plane: [f64; 2],
        out_of_plane: [f64; 2],
    },
}

impl StructuralDamping {
    /// The law given, or why the section is not one: exactly one form.
    pub fn law(&self) -> Result<DampingLaw, (String, String)> {
        let key = "structural_damping".to_string();
        match (self.first_mode_damping_ratio, self.in_plane_damping_ratios, self.out_of_plane_damping_ratios) {
            (Some(first_mode_damping_ratio), None, None) => Ok(DampingLaw::StiffnessProportional {
                first_mode_damping_ratio,
            }),
            (None, Some(in_plane), Some(out_of_plane)) => Ok(DampingLaw::Modal { in_plane, out_of_plane }),
            (None, None, None) => Err((
                key,
                "give first_mode_damping_ratio (stiffness proportional) or both in_plane_damping_ratios \
                 and out_of_plane_damping_ratios (modal damping, eq 5.8)"
                    .into(),
            )),
            (Some(_), _, _) => Err((
                key,
                "first_mode_damping_ratio (stiffness proportional) and modal damping ratios exclude each other".into(),
            )),
            _ => Err((
                key,
                "modal damping needs both in_plane_damping_ratios and out_of_plane_damping_ratios".into(),
            )),
        }
    }

    /// Every ratio given, with its key.
    fn ratios(&self) -> Vec<(String, f64)> {
        let mut out: Vec<(String, f64)> = self
            .first_mode_damping_ratio
            .map(|z| ("structural_damping.first_mode_damping_ratio".to_string(), z))
            .into_iter()
            .collect();
        for (name, ratios) in [
            ("in_plane_damping_ratios", self.in_plane_damping_ratios),
            ("out_of_plane_damping_ratios", self.out_of_plane_damping_ratios),
        ] {
            for (i, z) in ratios.iter().flatten().enumerate() {
                out.push((format!("structural_damping.{name}[{i}]"), *z));
            }
        }
        out
    }
}

impl RobotSpec {
    /// Parses and validates a robot file. `source_name` is quoted in errors.
    pub fn from_toml_str(source_name: &str, text: &str) -> Result<Self, RobotFileError> {
        crate::bounds::check_settings_file_size(source_name, text)?;
        let spec: RobotSpec = crate::toml_file::parse(source_name, text)?;
        spec.validate()
            .map_err(|(key, reason)| FileError::at_key(source_name, text, key, reason))?;
        Ok(spec)
    }

    /// Serialises back to TOML (for `flexarm robot show`).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a RobotSpec always serialises")
    }

    /// Checks physical admissibility; returns the offending key and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let mut checks: Vec<(String, f64, Bound)> = vec![
            ("gravity_m_s2".into(), self.gravity_m_s2, Bound::NonNegative),
            (
                "masses.elbow_mass_kg".into(),
                self.masses.elbow_mass_kg,
                Bound::Positive,
            ),
            (
                "masses.tip_mass_kg".into(),
                self.masses.tip_mass_kg,
                Bound::Positive,
            ),
        ];
        checks.extend(
            self.structural_damping
                .ratios()
                .into_iter()
                .map(|(key, z)| (key, z, Bound::NonNegative)),
        );
        for (name, link) in [("link2", &self.link2), ("link3", &self.link3)] {
            checks.extend([
                (
                    format!("{name}.position_length_m"),
                    link.position_length_m,
                    Bound::Length,
                ),
                (
                    format!("{name}.flexible_length_m"),
                    link.flexible_length_m,
                    Bound::Length,
                ),
                (
                    format!("{name}.bending_rigidity_n_m2"),
                    link.bending_rigidity_n_m2,
                    Bound::Positive,
                ),
                (
                    format!("{name}.torsional_rigidity_n_m2"),
                    link.torsional_rigidity_n_m2,
                    Bound::Positive,
                ),
            ]);
        }
        for (name, j) in ["base", "shoulder", "elbow"].iter().zip(self.joints.as_array()) {
            let k = |field: &str| format!("joints.{name}.{field}");
            checks.extend([
                (k("inertia_kg_m2"), j.inertia_kg_m2, Bound::Positive),
                (
                    k("torque_constant_n_m_per_v"),
                    j.torque_constant_n_m_per_v,
                    Bound::Positive,
                ),
                (
                    k("viscous_damping_n_m_s_per_rad"),
                    j.viscous_damping_n_m_s_per_rad,
                    Bound::NonNegative,
                ),
                (
                    k("coulomb_friction_n_m"),
                    j.coulomb_friction_n_m,
                    Bound::NonNegative,
                ),
                (k("stiction_n_m"), j.stiction_n_m, Bound::NonNegative),
                (k("voltage_limit_v"), j.voltage_limit_v, Bound::Positive),
                (k("lower_limit_deg"), j.lower_limit_deg, Bound::Finite),
                (k("upper_limit_deg"), j.upper_limit_deg, Bound::Finite),
                (
                    k("encoder_resolution_deg"),
                    j.encoder_resolution_deg,
                    Bound::NonNegative,
                ),
            ]);
        }
        for (key, value, bound) in &checks {
            bound.check(*value).map_err(|reason| (key.clone(), reason))?;
        }
        for (name, j) in ["base", "shoulder", "elbow"].iter().zip(self.joints.as_array()) {
            if j.lower_limit_deg >= j.upper_limit_deg {
                return Err((
                    format!("joints.{name}.upper_limit_deg"),
                    format!(
                        "upper limit {} deg must exceed lower limit {} deg",
                        j.upper_limit_deg, j.lower_limit_deg
                    ),
                ));
            }
            if let Some(curve) = &j.friction_curve {
                curve
                    .validate()
                    .map_err(|(k, reason)| (format!("joints.{name}.friction_curve.{k}"), reason))?;
            }
            if j.stiction_n_m < j.coulomb_friction_n_m {
                return Err((
                    format!("joints.{name}.stiction_n_m"),
                    format!(
                        "breakaway torque {} N·m is below the sliding friction {} N·m",
                        j.stiction_n_m, j.coulomb_friction_n_m
                    ),
                ));
            }
        }
        // The flexible tube is a part of the link between the two masses.
        for (name, link) in [("link2", &self.link2), ("link3", &self.link3)] {
            if link.flexible_length_m > link.position_length_m {
                return Err((
                    format!("{name}.flexible_length_m"),
                    format!(
                        "flexible length {} m exceeds the link's position length {} m \
                         (the flexible tube is part of the link)",
                        link.flexible_length_m, link.position_length_m
                    ),
                ));
            }
        }
        self.structural_damping.law()?;
        if let Some((key, _)) = self
            .structural_damping
            .ratios()
            .into_iter()
            .find(|(_, z)| *z >= 1.0)
        {
            return Err((key, "must be below 1 (a ratio, not a percentage)".into()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    fn thesis_text() -> &'static str {
        robots::embedded_text("thesis").unwrap()
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let text = thesis_text().replace("tip_mass_kg", "tip_mass_kgs");
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "masses.tip_mass_kgs");
        let expected_line = text.lines().position(|l| l.starts_with("tip_mass_kgs")).unwrap() + 1;
        assert_eq!(err.line, Some(expected_line));
        assert!(err.to_string().starts_with(&format!(
            "my.toml:{expected_line}: masses.tip_mass_kgs: unknown field,"
        )));
    }

    #[test]
    fn missing_key_is_named() {
        let text: String = thesis_text()
            .lines()
            .filter(|l| !l.starts_with("tip_mass_kg"))
            .map(|l| format!("{l}\n"))
            .collect();
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "masses.tip_mass_kg");
        assert_eq!(err.reason, "missing field");
    }

    #[test]
    fn non_positive_stiffness_is_rejected_with_line() {
        let text = thesis_text().replacen("bending_rigidity_n_m2 = 890.0", "bending_rigidity_n_m2 = -1.0", 1);
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "link2.bending_rigidity_n_m2");
        let expected_line = text.lines().position(|l| l.contains("= -1.0")).unwrap() + 1;
        assert_eq!(err.line, Some(expected_line));
        assert!(err.reason.contains("positive"));
    }

    /// A `[joints.NAME.friction_curve]` table reaches the compiled joint (the
    /// thesis file's: 0.0075 rad/s, 10 %, 200 per revolution); an impossible
    /// ripple is refused with its full key and line; a table without it is
    /// plain Coulomb friction.
    #[test]
    fn a_friction_curve_is_read_and_checked() {
        let text = thesis_text();
        let model = crate::compile(&RobotSpec::from_toml_str("my.toml", text).unwrap()).unwrap();
        let f = model.joints[2].friction;
        assert_eq!((f.stribeck_velocity_rad_s, f.ripple_fraction), (0.0075, 0.1));
        assert_eq!(f.ripple_cycles_per_revolution, 200.0);
        let bad = text.replacen("ripple_fraction = 0.1", "ripple_fraction = 1.5", 1);
        let err = RobotSpec::from_toml_str("my.toml", &bad).unwrap_err();
        assert_eq!(err.key, "joints.base.friction_curve.ripple_fraction");
        let expected_line = bad.lines().position(|l| l.contains("= 1.5")).unwrap() + 1;
        assert_eq!(err.line, Some(expected_line));
        let unknown = text.replacen("ripple_fraction", "ripple_fractoin", 1);
        assert!(RobotSpec::from_toml_str("my.toml", &unknown).is_err());
        let header = "[joints.shoulder.friction_curve]\n";
        let plain = text.replace(header, "[joints.shoulder.unused]\n");
        assert!(
            RobotSpec::from_toml_str("my.toml", &plain).is_err(),
            "an unknown table is refused"
        );
    }

    /// A forearm whose flexible tube (0.8 m) is longer than the link (0.75 m)
    /// is refused at load, naming the file, the line and the key.
    #[test]
    fn flexible_length_beyond_the_link_is_rejected_with_its_key() {
        let text = thesis_text().replacen(
            "position_length_m = 0.75\nflexible_length_m = 0.635",
            "position_length_m = 0.75\nflexible_length_m = 0.8",
            1,
        );
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "link3.flexible_length_m");
        let expected_line = text.lines().position(|l| l == "flexible_length_m = 0.8").unwrap() + 1;
        assert_eq!(err.line, Some(expected_line));
        assert!(
            err.reason.contains("0.8 m exceeds") && err.reason.contains("0.75 m"),
            "{}",
            err.reason
        );
        assert!(
            err.to_string()
                .starts_with(&format!("my.toml:{expected_line}: link3.flexible_length_m"))
        );
    }

    #[test]
    fn non_finite_number_is_rejected() {
        let text = thesis_text().replacen("elbow_mass_kg = 9.1", "elbow_mass_kg = nan", 1);
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "masses.elbow_mass_kg");
        assert!(err.reason.contains("finite"));
    }

    #[test]
    fn wrong_type_is_reported_not_panicked() {
        let text = thesis_text().replacen("elbow_mass_kg = 9.1", "elbow_mass_kg = \"heavy\"", 1);
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "masses.elbow_mass_kg");
        assert_eq!(
            err.line,
            text.lines().position(|l| l.contains("heavy")).map(|i| i + 1)
        );
        assert!(err.reason.starts_with("invalid type: string"), "{}", err.reason);
    }

    /// A key given twice, or a table header repeated, is named.
    #[test]
    fn duplicate_key_is_named() {
        let text = thesis_text().replacen("tip_mass_kg = 1.9", "tip_mass_kg = 1.9\ntip_mass_kg = 2.0", 1);
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        let line = text.lines().position(|l| l == "tip_mass_kg = 2.0").unwrap() + 1;
        assert_eq!((err.key.as_str(), err.line), ("masses.tip_mass_kg", Some(line)));
        assert!(err.reason.contains("duplicate"), "{}", err.reason);

        let text = thesis_text().replacen("[link3]", "[link2]", 1);
        let err = RobotSpec::from_toml_str("my.toml", &text).unwrap_err();
        assert_eq!(err.key, "link2");
    }

    #[test]
    fn round_trip_through_toml_preserves_the_spec() {
        let spec = RobotSpec::from_toml_str("thesis", thesis_text()).unwrap();
        let again = RobotSpec::from_toml_str("again", &spec.to_toml_string()).unwrap();
        assert_eq!(spec, again);
    }
}
