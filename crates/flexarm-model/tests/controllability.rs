//! §8.1.1: the flexible states are controllable from the joints everywhere
//! except with the arm straight up, where the base cannot move the
//! out-of-plane vibration.

use flexarm_linear::analysis::uncontrollable_modes;
use flexarm_model::linearize::{LinearizeOptions, OperatingPoint, linearize};
use flexarm_model::modal::{self, Plane};
use flexarm_model::robots;

#[test]
fn only_the_vertical_arm_has_uncontrollable_modes() {
    let model = robots::thesis();
    let options = LinearizeOptions::default();
    for shoulder_deg in (-30..=90).step_by(20).chain([90]) {
        for elbow_deg in (-90..=90).step_by(20).chain([0]) {
            let theta = [
                0.0,
                f64::from(shoulder_deg).to_radians(),
                f64::from(elbow_deg).to_radians(),
            ];
            let lin = linearize(&model, OperatingPoint::StaticEquilibrium { theta }, options).unwrap();
            let hidden = uncontrollable_modes(&lin.a, &lin.b, None).unwrap();
            if shoulder_deg == 90 && elbow_deg == 0 {
                // Two out-of-plane bending modes (a conjugate pair each), at the
                // out-of-plane locked frequencies: the base is decoupled from them.
                assert_eq!(hidden.len(), 4, "{hidden:?}");
                let locked = modal::modes(
                    &linearize(
                        &model,
                        OperatingPoint::StaticEquilibrium { theta },
                        LinearizeOptions {
                            joints_locked: true,
                            ..options
                        },
                    )
                    .unwrap(),
                )
                .unwrap();
                for m in hidden.iter().filter(|m| m.im > 0.0) {
                    let hz = m.norm() / std::f64::consts::TAU;
                    assert!(
                        locked
                            .iter()
                            .any(|l| l.plane == Plane::OutOfPlane && (l.frequency_hz - hz).abs() < 1e-6 * hz),
                        "{hz} Hz"
                    );
                }
            } else {
                assert!(
                    hidden.is_empty(),
                    "at ({shoulder_deg}°, {elbow_deg}°): {hidden:?}"
                );
            }
        }
    }
}
