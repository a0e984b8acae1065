//! Inverse kinematics of the rigid arm (Appendix C.3, eqs C.1, C.2, C.3 and C.4), in the
//! model's frames (docs/conventions.md §1, §2): the tip position is measured
//! from the shoulder (the intersection of the base and shoulder axes) in the
//! base frame, z0 up.

use crate::model::Model;
use thiserror::Error;

/// Which of the two arm configurations reaching a point to return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElbowPosture {
    /// Elbow above the shoulder-tip line: θ3 ≤ 0 (the standard test's end posture).
    Up,
    /// Elbow below it: θ3 ≥ 0.
    Down,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum InverseKinematicsError {
    #[error(
        "tip position {distance_m:.4} m from the shoulder is outside the workspace \
         ({min_m:.4} m to {max_m:.4} m)"
    )]
    OutOfReach { distance_m: f64, min_m: f64, max_m: f64 },
    #[error("tip position has a non-finite coordinate")]
    NonFinite,
}

/// Rigid-arm tip position (m, base frame) for joint angles θ (rad).
pub fn rigid_tip_position(model: &Model, theta: &[f64; 3]) -> [f64; 3] {
    let (l2, l3) = (model.params.l2, model.params.l3);
    let reach = l2 * theta[1].cos() + l3 * (theta[1] + theta[2]).cos();
    let height = l2 * theta[1].sin() + l3 * (theta[1] + theta[2]).sin();
    [theta[0].cos() * reach, theta[0].sin() * reach, height]
}

/// Joint angles (rad) that put the rigid tip at `tip_m`. On the base axis the
/// base angle is arbitrary and 0 is returned.
pub fn inverse_kinematics(
    model: &Model,
    tip_m: &[f64; 3],
    posture: ElbowPosture,
) -> Result<[f64; 3], InverseKinematicsError> {
    if tip_m.iter().any(|c| !c.is_finite()) {
        return Err(InverseKinematicsError::NonFinite);
    }
    let (l2, l3) = (model.params.l2, model.params.l3);
    let [x, y, z] = *tip_m;
    let distance = (x * x + y * y + z * z).sqrt(); // eq C.1
    let (min_m, max_m) = ((l2 - l3).abs(), l2 + l3);
    let cos3 = (distance * distance - l2 * l2 - l3 * l3) / (2.0 * l2 * l3); // eq C.4
    if !(-1.0..=1.0).contains(&cos3) {
        return Err(InverseKinematicsError::OutOfReach {
            distance_m: distance,
            min_m,
            max_m,
        });
    }
    let theta3 = match posture {
        ElbowPosture::Up => -cos3.acos(),
        ElbowPosture::Down => cos3.acos(),
    };
    let horizontal = (x * x + y * y).sqrt();
    let theta1 = if horizontal > 0.0 { y.atan2(x) } else { 0.0 }; // eq C.2
    // eq C.3, measured from the horizontal instead of the vertical.
    let theta2 = z.atan2(horizontal) - (l3 * theta3.sin()).atan2(l2 + l3 * theta3.cos());
    Ok([theta1, theta2, theta3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    #[test]
    fn inverse_of_forward_is_the_identity_for_both_postures() {
        let model = robots::thesis();
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..500 {
            let theta3: f64 = rng.random_range(0.05..1.5);
            for (posture, t3) in [(ElbowPosture::Down, theta3), (ElbowPosture::Up, -theta3)] {
                let theta = [rng.random_range(-2.3..2.3), rng.random_range(-0.5..1.5), t3];
                let tip = rigid_tip_position(&model, &theta);
                let back = inverse_kinematics(&model, &tip, posture).unwrap();
                // Where the arm folds back over the base axis the base angle flips by π;
                // compare positions there, angles elsewhere.
                let again = rigid_tip_position(&model, &back);
                for a in 0..3 {
                    approx::assert_abs_diff_eq!(again[a], tip[a], epsilon = 1e-12);
                }
                let reach = model.params.l2 * theta[1].cos() + model.params.l3 * (theta[1] + t3).cos();
                if reach > 1e-3 {
                    for a in 0..3 {
                        approx::assert_abs_diff_eq!(back[a], theta[a], epsilon = 1e-10);
                    }
                }
            }
        }
    }

    #[test]
    fn points_out_of_reach_are_an_error() {
        let model = robots::thesis();
        let err = inverse_kinematics(&model, &[1.7, 0.0, 0.0], ElbowPosture::Up).unwrap_err();
        assert!(
            matches!(err, InverseKinematicsError::OutOfReach { max_m, .. } if (max_m - 1.6).abs() < 1e-12)
        );
        let err = inverse_kinematics(&model, &[0.05, 0.0, 0.0], ElbowPosture::Up).unwrap_err();
        assert!(matches!(err, InverseKinematicsError::OutOfReach { .. }));
        assert!(inverse_kinematics(&model, &[f64::NAN, 0.0, 0.0], ElbowPosture::Up).is_err());
    }

    #[test]
    fn standard_end_posture_is_elbow_up() {
        let model = robots::thesis();
        let theta = [40f64.to_radians(), 50f64.to_radians(), -40f64.to_radians()];
        let tip = rigid_tip_position(&model, &theta);
        let up = inverse_kinematics(&model, &tip, ElbowPosture::Up).unwrap();
        for a in 0..3 {
            approx::assert_abs_diff_eq!(up[a], theta[a], epsilon = 1e-12);
        }
    }
}
