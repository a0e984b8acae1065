//! The reduced model's arm as points in the base frame F0 (docs/conventions.md
//! §1, m): the shoulder, the elbow and the tip, each rigid (the undeformed
//! links at the same joint angles) and deflected, for a 3D view of what a
//! controller estimates (its `estimated_coordinates`) or of the plant's q.
//! The deflected points are the mass positions of eqs 6.9 and 6.10 (the
//! translations of eqs 6.7 and 6.8 through the rotations of eqs 4.19, 4.20
//! and 4.21 and the upper arm's tip rotation φ2 of eq 4.22), so the tip's
//! displacement is [`crate::kinematics::tip_deflection_in_forearm_frame`]
//! turned into F0. A viewer exaggerates the deflection with
//! [`ArmPoints::exaggerated`]: millimetres of vibration on a 1.6 m arm
//! are invisible at scale.

use crate::kinematics::{DOF, mass_positions};
use crate::model::Model;

/// Where the arm is, in F0 (m), rigid and deflected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoints {
    /// The shoulder: F0's origin (the base and shoulder axes meet there).
    pub shoulder_m: [f64; 3],
    /// The elbow (the elbow mass, l2 from the shoulder) with the links undeformed.
    pub elbow_rigid_m: [f64; 3],
    /// The elbow with the upper arm deflected (eq 6.9).
    pub elbow_m: [f64; 3],
    /// The tip (the tip mass) with the links undeformed.
    pub tip_rigid_m: [f64; 3],
    /// The tip with both links deflected (eq 6.10).
    pub tip_m: [f64; 3],
}

impl ArmPoints {
    /// The elbow's displacement by the deflection (F0, m).
    pub fn elbow_deflection_m(&self) -> [f64; 3] {
        difference(self.elbow_m, self.elbow_rigid_m)
    }

    /// The tip's displacement by the deflection (F0, m).
    pub fn tip_deflection_m(&self) -> [f64; 3] {
        difference(self.tip_m, self.tip_rigid_m)
    }

    /// The polyline shoulder → elbow → tip with each point's displacement
    /// scaled by `factor` (1: the deflected arm; 0: the rigid one; 50: a
    /// millimetre shown as 5 cm). Scaling the displacements rather than the
    /// coordinates keeps the links' lengths where the deflection is small.
    pub fn exaggerated(&self, factor: f64) -> [[f64; 3]; 3] {
        let scaled = |rigid: [f64; 3], displacement: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| rigid[i] + factor * displacement[i])
        };
        [
            self.shoulder_m,
            scaled(self.elbow_rigid_m, self.elbow_deflection_m()),
            scaled(self.tip_rigid_m, self.tip_deflection_m()),
        ]
    }
}

fn difference(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| a[i] - b[i])
}

/// The arm at q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z] (rad, m; eq 6.26), the
/// deflections absolute (the static sag included, as the plant's and the
/// controllers' estimates are).
pub fn arm_points(model: &Model, q: &[f64; DOF]) -> ArmPoints {
    let mut rigid_q = *q;
    rigid_q[3..].fill(0.0);
    let (elbow_rigid_m, tip_rigid_m) = mass_positions(model, &rigid_q);
    let (elbow_m, tip_m) = mass_positions(model, q);
    ArmPoints {
        shoulder_m: [0.0; 3],
        elbow_rigid_m,
        elbow_m,
        tip_rigid_m,
        tip_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::static_deflection;
    use crate::inverse_kinematics::ElbowArm;
    use crate::kinematics::tip_deflection_in_forearm_frame;
    use crate::robots;

    /// Row-major product of two rotations.
    fn product(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    fn apply(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|k| r[i][k] * v[k]).sum())
    }

    /// R01 R12 (eqs 4.19 and 4.20, docs/conventions.md §1) and R23 (eq 4.21),
    /// written out here rather than taken from the kinematics.
    fn rotations(theta: [f64; 3]) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
        let (s1, c1) = theta[0].sin_cos();
        let (s2, c2) = theta[1].sin_cos();
        let (s3, c3) = theta[2].sin_cos();
        let r01 = [[c1, -s1, 0.0], [s1, c1, 0.0], [0.0, 0.0, 1.0]];
        let r12 = [[c2, -s2, 0.0], [0.0, 0.0, -1.0], [s2, c2, 0.0]];
        let r23 = [[c3, -s3, 0.0], [s3, c3, 0.0], [0.0, 0.0, 1.0]];
        (product(&r01, &r12), r23)
    }

    fn close(a: [f64; 3], b: [f64; 3], tolerance_m: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tolerance_m)
    }

    const POSTURES: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.3, 0.5, -0.7],
        [-1.2, 1.4, -1.9],
        [2.0, 0.2, 0.9],
    ];

    /// Without deflection both tips are the rigid arm's of Appendix C.3
    /// (ElbowArm, its own trigonometry), the elbow is l2 along the upper
    /// arm, and exaggeration moves nothing.
    #[test]
    fn undeflected_points_are_the_rigid_arm() {
        let model = robots::thesis();
        let arm = ElbowArm::of(&model);
        for theta in POSTURES {
            let q = [theta[0], theta[1], theta[2], 0.0, 0.0, 0.0, 0.0];
            let p = arm_points(&model, &q);
            let tip = arm.tip_position(&theta);
            assert!(close(p.tip_m, tip, 1e-14), "{:?} vs {tip:?}", p.tip_m);
            assert!(close(p.tip_rigid_m, tip, 1e-14));
            let (s1, c1) = theta[0].sin_cos();
            let (s2, c2) = theta[1].sin_cos();
            let l2 = model.params.l2;
            let elbow = [c1 * c2 * l2, s1 * c2 * l2, s2 * l2];
            assert!(close(p.elbow_m, elbow, 1e-14));
            assert_eq!(p.shoulder_m, [0.0; 3]);
            assert!(close(p.exaggerated(40.0)[2], tip, 1e-14));
        }
    }

    /// Under the static sag (a few cm, small against the links): the tip's
    /// displacement is the forearm-frame tip deflection turned into F0 by
    /// R01 R12 R23, the elbow's is R01 R12 [0, δ2y, δ2z] (eq 6.7: the
    /// upper arm's deflection is its tip's translation), gravity pulls the
    /// straight horizontal arm's tip down (−z0) and not sideways, and an
    /// exaggeration of k moves each point k times its displacement.
    #[test]
    fn deflected_tip_is_the_forearm_deflection_in_the_base_frame() {
        let model = robots::thesis();
        for theta in POSTURES {
            let sag = static_deflection(&model, &theta).expect("the thesis arm has a static deflection");
            let q = [theta[0], theta[1], theta[2], sag[0], sag[1], sag[2], sag[3]];
            let p = arm_points(&model, &q);
            let (r02, r23) = rotations(theta);
            let in_forearm = tip_deflection_in_forearm_frame(&model, &q);
            let expected = apply(&product(&r02, &r23), in_forearm);
            assert!(close(p.tip_deflection_m(), expected, 1e-15), "{theta:?}");
            let elbow = apply(&r02, [0.0, sag[0], sag[1]]);
            assert!(close(p.elbow_deflection_m(), elbow, 1e-15));
            let k = 25.0;
            let shown = p.exaggerated(k);
            let tip = p.tip_deflection_m();
            let expected_tip: [f64; 3] = std::array::from_fn(|i| p.tip_rigid_m[i] + k * tip[i]);
            assert!(close(shown[2], expected_tip, 1e-12));
        }
        let straight = [0.0; 3];
        let sag = static_deflection(&model, &straight).unwrap();
        let q = [0.0, 0.0, 0.0, sag[0], sag[1], sag[2], sag[3]];
        let tip = arm_points(&model, &q).tip_deflection_m();
        assert!(tip[2] < -0.01 && tip[2] > -0.1, "sag {tip:?}");
        assert!(tip[1].abs() < 1e-12, "sideways {tip:?}");
    }
}
