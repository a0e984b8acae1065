//! The embedded robots: complete robot files compiled into the library, so the
//! thesis arm works with no file on disk and serves tests, benches and apps.

use crate::arm::ArmModel;
use crate::assumed_modes::{self, ModalDampingRatios, StructuralDamping};
use crate::flexible_robot::{self, ActuatorSpec, FlexibleRobotError, FlexibleRobotSpec, ModelKind};
use crate::friction::FrictionCurveSpec;
use crate::model::Model;
use crate::robot::{RobotFileError, RobotSpec};
use std::sync::Arc;
use thiserror::Error;

/// (name, TOML text) of every embedded robot.
const EMBEDDED: [(&str, &str); 2] = [
    ("thesis", include_str!("../robots/thesis.toml")),
    (
        "thesis-estimated",
        include_str!("../robots/thesis-estimated.toml"),
    ),
];

/// Names of the embedded reduced-model robots; the first is the default.
pub fn names() -> impl Iterator<Item = &'static str> {
    EMBEDDED.iter().map(|(n, _)| *n)
}

/// Builds the spec of an embedded assumed-modes robot.
type SpecBuilder = fn() -> FlexibleRobotSpec;

/// The embedded assumed-modes robots (Chapter 4): name and spec builder.
const FLEXIBLE: [(&str, SpecBuilder); 3] = [
    ("thesis-high-order", thesis_high_order_spec),
    ("single-link-hub", single_link_hub_spec),
    ("planar-two-link", planar_two_link_spec),
];

/// Names of the embedded assumed-modes robots.
pub fn flexible_names() -> impl Iterator<Item = &'static str> {
    FLEXIBLE.iter().map(|(n, _)| *n)
}

/// The spec of an embedded assumed-modes robot.
pub fn embedded_flexible_spec(name: &str) -> Option<FlexibleRobotSpec> {
    FLEXIBLE
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, build)| build())
}

/// A robot file of either kind, or an embedded robot, that cannot be used as an arm.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmLoadError {
    #[error(transparent)]
    Reduced(#[from] RobotFileError),
    #[error(transparent)]
    Flexible(#[from] FlexibleRobotError),
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
}

/// Any embedded robot (reduced or assumed-modes) as an arm; `None` if there is
/// no embedded robot of that name.
pub fn embedded_arm(name: &str) -> Option<Result<Arc<dyn ArmModel>, ArmLoadError>> {
    if let Some(spec) = embedded_flexible_spec(name) {
        return Some(
            flexible_robot::compile_flexible(&spec)
                .map(|r| Arc::new(r) as Arc<dyn ArmModel>)
                .map_err(ArmLoadError::from),
        );
    }
    embedded_spec(name).map(|parsed| {
        let model = crate::compile(&parsed?)?;
        Ok(Arc::new(model) as Arc<dyn ArmModel>)
    })
}

/// Whether a robot file's text describes an assumed-modes arm (`model =
/// "assumed-modes"`) rather than a reduced model.
pub fn is_flexible_robot_file(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.get("model").and_then(|v| v.as_str()) == Some("assumed-modes"))
}

/// A robot file of either kind as an arm; `source_name` is quoted in errors.
pub fn arm_from_toml_str(source_name: &str, text: &str) -> Result<Arc<dyn ArmModel>, ArmLoadError> {
    if is_flexible_robot_file(text) {
        let spec = FlexibleRobotSpec::from_toml_str(source_name, text)?;
        Ok(Arc::new(flexible_robot::compile_flexible(&spec)?))
    } else {
        let spec = RobotSpec::from_toml_str(source_name, text)?;
        Ok(Arc::new(crate::compile(&spec)?))
    }
}

/// The thesis' actuators (Tables 3.5, 5.6) with the friction of `thesis.toml`
/// (sliding T_v/0.95 and breakaway T_T + T_h of Table 7.3, its Stribeck curve
/// and ripple): base, shoulder, elbow.
fn thesis_actuators() -> Vec<ActuatorSpec> {
    let curve = FrictionCurveSpec {
        stribeck_velocity_rad_s: 0.0075,
        ripple_fraction: 0.1,
        ripple_cycles_per_revolution: 200.0,
        ripple_phase_deg: 0.0,
    };
    let actuator = |kt: f64, [sliding, breakaway]: [f64; 2], volts: f64, range: [f64; 2]| ActuatorSpec {
        torque_constant_n_m_per_v: kt,
        coulomb_friction_n_m: sliding,
        stiction_n_m: breakaway,
        friction_curve: Some(curve),
        voltage_limit_v: volts,
        lower_limit_deg: range[0],
        upper_limit_deg: range[1],
        encoder_resolution_deg: 3.6e-4,
    };
    vec![
        actuator(46.75, [11.81, 15.90], 10.0, [-135.0, 135.0]),
        actuator(46.75, [9.35, 14.02], 10.0, [-30.0, 90.0]),
        actuator(45.75, [9.55, 14.97], 4.59, [-90.0, 90.0]),
    ]
}

/// An actuator with no friction and a perfect encoder, for the sample arms.
fn ideal_actuator() -> ActuatorSpec {
    ActuatorSpec {
        torque_constant_n_m_per_v: 1.0,
        coulomb_friction_n_m: 0.0,
        stiction_n_m: 0.0,
        friction_curve: None,
        voltage_limit_v: 10.0,
        lower_limit_deg: -180.0,
        upper_limit_deg: 180.0,
        encoder_resolution_deg: 0.0,
    }
}

/// The thesis' high-order model of Chapter 4 ([`assumed_modes::thesis_high_order`]:
/// one bending mode per plane and torsion per link, joint flexibility with the
/// drive stiffnesses of Table 3.4, 12 coordinates, the estimated parameters of
/// Table 3.4), with the joint viscous damping of Table 5.7 (on the motor
/// angles, where the drives' friction acts) and the modal damping (eq 5.8)
/// of `thesis.toml`: the measured ratios of the straight arm's locked modes,
/// Tables 5.2-5.3 (vertical 0.68 % and 1.40 %, horizontal 0.18 % and 1.27 %);
/// its link torsion modes (59 and 106 Hz braked, unlike the 20-22 Hz "elbow
/// torsion" the thesis measured) take the last horizontal ratio.
fn thesis_high_order_spec() -> FlexibleRobotSpec {
    let mut layout =
        assumed_modes::thesis_high_order_layout(assumed_modes::JointInertiaSplit::RotorOnMotor, true);
    layout.viscous_damping_n_m_s_rad = [13.05, 9.55, 2.65];
    layout.structural_damping = StructuralDamping::ModalRatios(ModalDampingRatios {
        in_plane: vec![0.0068, 0.0140],
        out_of_plane: vec![0.0018, 0.0127],
        torsion: None,
    });
    FlexibleRobotSpec {
        name: "thesis-high-order".into(),
        description:
            "The thesis arm's high-order model of Chapter 4 (Table 3.4 estimated parameters, 12 coordinates)"
                .into(),
        model: ModelKind::AssumedModes,
        arm: assumed_modes::thesis_layout(&layout),
        actuators: thesis_actuators(),
    }
}

fn single_link_hub_spec() -> FlexibleRobotSpec {
    FlexibleRobotSpec {
        name: "single-link-hub".into(),
        description: "One flexible link on a hub (two modes per plane and torsion)".into(),
        model: ModelKind::AssumedModes,
        arm: assumed_modes::single_link_on_hub(),
        actuators: vec![ideal_actuator()],
    }
}

fn planar_two_link_spec() -> FlexibleRobotSpec {
    FlexibleRobotSpec {
        name: "planar-two-link".into(),
        description: "Two flexible links on parallel vertical axes (planar, two modes each)".into(),
        model: ModelKind::AssumedModes,
        arm: assumed_modes::planar_two_link(),
        actuators: vec![ideal_actuator(); 2],
    }
}

/// The TOML text of an embedded robot.
pub fn embedded_text(name: &str) -> Option<&'static str> {
    EMBEDDED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The parsed spec of an embedded robot.
pub fn embedded_spec(name: &str) -> Option<Result<RobotSpec, RobotFileError>> {
    embedded_text(name).map(|text| RobotSpec::from_toml_str(name, text))
}

/// The thesis arm with the identified parameters of Table 6.1 (the default robot).
pub fn thesis() -> Model {
    build("thesis")
}

/// The thesis arm with the estimated parameters of Table 6.1.
pub fn thesis_estimated() -> Model {
    build("thesis-estimated")
}

fn build(name: &str) -> Model {
    let spec = embedded_spec(name)
        .expect("embedded robot exists")
        .expect("embedded robot file is valid");
    crate::compile(&spec).expect("embedded robot builds")
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_embedded_robot_parses_and_builds() {
        for name in super::names() {
            let spec = super::embedded_spec(name).unwrap().unwrap();
            assert_eq!(spec.name, name);
            crate::compile(&spec).unwrap();
        }
    }

    /// Every embedded assumed-modes robot compiles, keeps its name, and its
    /// file round-trips: the TOML `--show` prints loads back to the same arm.
    #[test]
    fn every_embedded_flexible_robot_round_trips_through_its_file() {
        for name in super::flexible_names() {
            let spec = super::embedded_flexible_spec(name).unwrap();
            assert_eq!(spec.name, name);
            let text = spec.to_toml_string();
            assert!(super::is_flexible_robot_file(&text));
            let again = crate::flexible_robot::FlexibleRobotSpec::from_toml_str(name, &text).unwrap();
            assert_eq!(again, spec);
            let arm = super::arm_from_toml_str(name, &text).unwrap();
            assert_eq!(arm.name(), name);
        }
    }
}
