//! What the tip accelerometers of §8.4 measure (eq 8.14): the specific force
//! a = Tᵀ(r̈ − g) at the tip of each link (gravity included: at rest they read
//! +g along the up direction), along the tip's deformed y and z axes.
//!
//! The link-2 sensor sits at the elbow mass in the frame R01 R12 (I + skew φ2);
//! the link-3 sensor at the tip mass in R01 R12 (I + skew φ2) R23 (I + skew φ3),
//! φ3 = −K32⁻¹ K33ᵀ δ3 = [0, −3δ3z/(2L3), 3δ3y/(2L3)] from eq 6.23 (the
//! cantilever's tip slope). Noise, bias and sampling belong to the sensor
//! model of the simulator, not here.

use crate::kinematics::{self, DOF, Scalar, V3, add, cross, dot, elbow_rotation, scale};
use crate::model::Model;

/// Accelerometer channels: [link-2 tip y, z, link-3 tip y, z].
pub const CHANNELS: usize = 4;

/// Specific force [a2y, a2z, a3y, a3z] (m/s²) for the state (q, q̇) and its
/// acceleration q̈ (from the forward dynamics).
pub fn tip_specific_force(
    model: &Model,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
) -> [f64; CHANNELS] {
    let k = kinematics::evaluate(model, q, qd);
    let g_up = scale(k.up, model.params.g);
    // Inertial acceleration in F2: J q̈ + J̇ q̇; minus gravity (−g up) gives + g up.
    let specific = |mass: &kinematics::PointMass<f64>| {
        let jq: V3<f64> = std::array::from_fn(|a| (0..DOF).map(|j| mass.jacobian[j][a] * qdd[j]).sum());
        add(add(jq, mass.bias_acceleration), g_up)
    };
    let (elbow, tip) = (specific(&k.elbow), specific(&k.tip));
    let axes = sensor_axes(model, q);
    [
        dot(elbow, axes[0]),
        dot(elbow, axes[1]),
        dot(tip, axes[2]),
        dot(tip, axes[3]),
    ]
}

/// The sensing axes of the four channels [2y, 2z, 3y, 3z] in F2 (unit to first
/// order in δ): the deformed link-2 tip axes (I + skew φ2)·e_y, e_z and the
/// deformed forearm tip axes (I + skew φ2) R23 (I + skew φ3)·e_y, e_z. Generic
/// so that dual numbers give their rates of change (the observers of §8.9).
pub fn sensor_axes<T: Scalar>(model: &Model, q: &[T; DOF]) -> [V3<T>; 4] {
    let (s3, c3) = q[2].sin_cos();
    let phi2 = elbow_rotation(&model.params, s3, c3, [q[3], q[4], q[5], q[6]]).phi;
    // Axes of the deformed link-2 tip frame: (I + skew φ2) e.
    let rotate2 = |e: V3<T>| add(e, cross(phi2, e));
    let slope = T::from(1.5 / model.params.l3_flexible);
    let phi3 = [T::zero(), -(q[6] * slope), q[5] * slope];
    let forearm_axis = |e: V3<T>| {
        let bent = add(e, cross(phi3, e));
        let r23 = [c3 * bent[0] - s3 * bent[1], s3 * bent[0] + c3 * bent[1], bent[2]];
        rotate2(r23)
    };
    let (zero, one) = (T::zero(), T::one());
    let (ey, ez) = ([zero, one, zero], [zero, zero, one]);
    [rotate2(ey), rotate2(ez), forearm_axis(ey), forearm_axis(ez)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{self, Damping};
    use crate::robots;

    /// At rest the sensors read gravity's specific force projected on their
    /// axes: for the straight horizontal arm sagging under its weight, g times
    /// the cosine of each tip's slope on the vertical (y) axis, none on z.
    #[test]
    fn at_rest_they_read_g_along_the_tilted_vertical_axes() {
        let model = robots::thesis();
        let delta = dynamics::static_deflection(&model, &[0.0; 3]).unwrap();
        let q = [0.0, 0.0, 0.0, delta[0], delta[1], delta[2], delta[3]];
        let a = tip_specific_force(&model, &q, &[0.0; DOF], &[0.0; DOF]);
        let k = kinematics::evaluate(&model, &q, &[0.0; DOF]);
        let slope2 = k.phi2[2];
        let slope3 = slope2 + 1.5 * delta[2] / model.params.l3_flexible;
        let g = model.params.g;
        // First order in the slopes (the frames are first-order rotations).
        approx::assert_relative_eq!(a[0], g, max_relative = 2.0 * slope2 * slope2);
        approx::assert_relative_eq!(a[2], g, max_relative = 2.0 * slope3 * slope3);
        assert!(a[1].abs() < 1e-12 && a[3].abs() < 1e-12);
        assert!(slope3 < -0.01, "the tip sags: {slope3}");
    }

    /// Without gravity, the reading is the kinematic acceleration of the tip
    /// mass: checked against second differences of its position along the
    /// motion (q, q̇, q̈ from the dynamics). Undeflected at that instant, so the
    /// forearm sensor's y axis is R23 e_y exactly.
    #[test]
    fn in_motion_they_read_the_tip_acceleration() {
        let mut model = robots::thesis();
        model.params.g = 0.0;
        let q0 = [0.2, 0.5, -0.7, 0.0, 0.0, 0.0, 0.0];
        let qd0 = [0.6, -0.4, 0.9, 0.05, -0.02, 0.08, 0.03];
        let damping = Damping {
            viscous: true,
            structural: true,
        };
        let torque = [30.0, -20.0, 10.0];
        let accel = |q: &[f64; DOF], qd: &[f64; DOF]| {
            dynamics::forward_dynamics(&model, q, qd, &torque, damping).unwrap()
        };
        let qdd0 = accel(&q0, &qd0);
        let a = tip_specific_force(&model, &q0, &qd0, &qdd0);
        // Taylor positions at ±h from (q, q̇, q̈): the second difference of the
        // tip position gives its acceleration to O(h²).
        let h = 1e-4;
        let at = |s: f64| -> [f64; 3] {
            let q: [f64; DOF] = std::array::from_fn(|i| q0[i] + qd0[i] * s + 0.5 * qdd0[i] * s * s);
            kinematics::mass_positions(&model, &q).1
        };
        let (p_minus, p0, p_plus) = (at(-h), at(0.0), at(h));
        let acc_world: [f64; 3] = std::array::from_fn(|i| (p_plus[i] - 2.0 * p0[i] + p_minus[i]) / (h * h));
        // Project on the forearm sensor's y axis, in the base frame.
        let (s3, c3) = q0[2].sin_cos();
        let axis = kinematics::rotate(&kinematics::link2_frame(q0[0], q0[1]), [-s3, c3, 0.0]);
        let expected: f64 = (0..3).map(|i| acc_world[i] * axis[i]).sum();
        approx::assert_relative_eq!(a[2], expected, max_relative = 1e-4, epsilon = 1e-6);
    }
}
