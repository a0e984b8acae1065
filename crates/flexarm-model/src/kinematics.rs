//! Kinematics of the reduced-order model (§6.4, docs/conventions.md §1-3).
//!
//! Everything is computed in the link-2 frame F2 = R01·R12 (eqs 6.4, 4.19 and 4.20)
//! and rotated to the base frame only where a caller needs world coordinates:
//! the mass matrix and the generalised forces are frame invariant, and in F2
//! the base angle θ1 drops out of them altogether.
//!
//! The code is generic over the scalar so that the same lines evaluate plain
//! `f64` in the simulator and dual numbers (num-dual) for exact derivatives:
//! the time derivative of the Jacobian in [`crate::dynamics::coriolis_matrix`],
//! and the linearisations of later issues.

use crate::model::Model;
use num_dual::DualNum;

/// Scalar the kinematics and dynamics run on: `f64` or a num-dual number.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// A 3-vector; frames are named where it is used.
pub type V3<T> = [T; 3];

/// Number of generalised coordinates q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z] (eq 6.26).
pub const DOF: usize = 7;

/// a + b.
pub fn add<T: Scalar>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// s · a.
pub fn scale<T: Scalar>(a: V3<T>, s: T) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// a · b.
pub fn dot<T: Scalar>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// a × b.
pub fn cross<T: Scalar>(a: V3<T>, b: V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// e_z × a: the derivative of a vector rotated about the local z axis.
fn ez_cross<T: Scalar>(a: V3<T>) -> V3<T> {
    [-a[1], a[0], T::zero()]
}

// Cross products with vectors known to lie in the x-y plane or along an axis.
// IEEE arithmetic cannot drop a product with 0.0, so the hot path spells them out.

/// [a0, a1, 0] × b.
fn cross_xy<T: Scalar>(a: [T; 2], b: V3<T>) -> V3<T> {
    [a[1] * b[2], -(a[0] * b[2]), a[0] * b[1] - a[1] * b[0]]
}
/// a × [b0, b1, 0].
fn cross_with_xy<T: Scalar>(a: V3<T>, b: [T; 2]) -> V3<T> {
    [-(a[2] * b[1]), a[2] * b[0], a[0] * b[1] - a[1] * b[0]]
}
fn xy<T: Scalar>(a: V3<T>) -> [T; 2] {
    [a[0], a[1]]
}

/// A point mass seen from the rotating link-2 frame F2.
#[derive(Debug, Clone, Copy)]
pub struct PointMass<T> {
    /// Position from the shoulder, in F2 (m).
    pub position: V3<T>,
    /// ∂r/∂q expressed in F2, one column per coordinate.
    pub jacobian: [V3<T>; DOF],
    /// Inertial acceleration at q̈ = 0 (the velocity-product part J̇q̇), in F2 (m/s²).
    pub bias_acceleration: V3<T>,
}

/// The kinematic quantities one dynamics evaluation needs.
#[derive(Debug, Clone, Copy)]
pub struct ArmKinematics<T> {
    /// Up direction z0 expressed in F2: [sin θ2, cos θ2, 0].
    pub up: V3<T>,
    /// Angular velocity of F2, in F2 (rad/s).
    pub omega: V3<T>,
    /// Elbow mass m2 (eq 6.9).
    pub elbow: PointMass<T>,
    /// Tip mass m3 (eq 6.10).
    pub tip: PointMass<T>,
    /// Flexible rotation φ2 of the link-2 tip (eq 6.24), rad, in F2.
    pub phi2: V3<T>,
    /// ∂φ2/∂q (only θ3 and the δ columns are non-zero).
    pub phi2_jacobian: [V3<T>; DOF],
    /// Moment the forearm's elastic force exerts on the link-2 tip, in F2 (N·m):
    /// M = R23 (d3 × F3), the right-hand side of eq 6.24.
    pub elbow_moment: V3<T>,
}

/// Evaluates positions, Jacobians and velocity-product accelerations of both masses.
#[inline]
pub fn evaluate<T: Scalar>(model: &Model, q: &[T; DOF], qd: &[T; DOF]) -> ArmKinematics<T> {
    let zero = T::zero();
    let one = T::one();
    let p = &model.params;
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = q[2].sin_cos();
    let [d2y, d2z, d3y, d3z] = [q[3], q[4], q[5], q[6]];
    let [w1, w2, w3] = [qd[0], qd[1], qd[2]];
    let [v2y, v2z, v3y, v3z] = [qd[3], qd[4], qd[5], qd[6]];

    let up = [s2, c2, zero];
    let omega = [up[0] * w1, up[1] * w1, w2];
    // Derivative of omega's F2 components at q̈ = 0: θ̇1 θ̇2 ∂up/∂θ2 (in the x-y plane).
    let omega_dot = [c2 * w1 * w2, -s2 * w1 * w2];

    // Forearm vector w = R23 d3 with d3 = [l3, δ3y, δ3z] (eq 6.8), and its partials
    // (∂w/∂θ3 = e_z × w and ∂w/∂δ3y lie in the x-y plane, ∂w/∂δ3z = e_z).
    let l3 = T::from(p.l3);
    let w = [c3 * l3 - s3 * d3y, s3 * l3 + c3 * d3y, d3z];
    let w_th3 = [-w[1], w[0]];
    let w_d3y = [-s3, c3];

    let rotation = elbow_rotation(p, s3, c3, [d2y, d2z, d3y, d3z]);
    let (phi2, elbow_moment, phi_th3) = (rotation.phi, rotation.moment, rotation.d_phi_d_theta3);
    let [phi_d2y, phi_d2z, phi_d3y, phi_d3z] = rotation.d_phi_d_deflection;
    let (kappa, kt, kr, kc) = (p.kappa, p.k2_torsion, p.k2_rotation, p.k2_coupling);
    // The non-zero parts: ∂φ2/∂δ2y = a e_z, ∂φ2/∂δ2z = −a e_y, ∂φ2/∂δ3y = b e_z;
    // ∂φ2/∂θ3, ∂φ2/∂δ3z and the second derivatives lie in the x-y plane.
    let (a, b) = (kc / kr, kappa / kr);
    let phi_th3_th3 = [-(s3 * d3z) * (kappa / kt), c3 * d3z * (kappa / kr)];
    let phi_th3_d3z = [c3 * (kappa / kt), s3 * (kappa / kr)];

    // Elbow: p2 = d2 = [l2, δ2y, δ2z] (eqs 6.7, 6.9).
    let p2 = [T::from(p.l2), d2y, d2z];
    let e_y = [zero, one, zero];
    let e_z = [zero, zero, one];
    let v0 = [zero; 3];
    let elbow_velocity = [zero, v2y, v2z];
    let elbow = PointMass {
        position: p2,
        jacobian: [cross_xy(xy(up), p2), ez_cross(p2), v0, e_y, e_z, v0, v0],
        bias_acceleration: frame_bias(omega, omega_dot, p2, elbow_velocity, v0),
    };

    // Tip: p3 = d2 + (I + skew φ2) w (eq 6.10 with 2R_e2 = I + skew φ2); its
    // partials ∂p3/∂s = ∂d2/∂s + ∂w/∂s + ∂φ2/∂s × w + φ2 × ∂w/∂s.
    let p3 = add(add(p2, w), cross(phi2, w));
    let p3_th3 = add(
        [w_th3[0], w_th3[1], zero],
        add(cross_xy(xy(phi_th3), w), cross_with_xy(phi2, w_th3)),
    );
    let p3_d2y = [-(w[1] * a), one + w[0] * a, zero];
    let p3_d2z = [-(w[2] * a), zero, one + w[0] * a];
    let p3_d3y = add(
        [w_d3y[0] - w[1] * b, w_d3y[1] + w[0] * b, zero],
        cross_with_xy(phi2, w_d3y),
    );
    let p3_d3z = add(cross_xy(xy(phi_d3z), w), [phi2[1], -phi2[0], one]);
    let tip_jacobian = [
        cross_xy(xy(up), p3),
        ez_cross(p3),
        p3_th3,
        p3_d2y,
        p3_d2z,
        p3_d3y,
        p3_d3z,
    ];

    let w_dot = [
        w_th3[0] * w3 + w_d3y[0] * v3y,
        w_th3[1] * w3 + w_d3y[1] * v3y,
        v3z,
    ];
    let phi_dot = [
        phi_th3[0] * w3 + phi_d3z[0] * v3z,
        phi_th3[1] * w3 - v2z * a + phi_d3z[1] * v3z,
        v2y * a + v3y * b,
    ];
    // Second time derivatives at zero second derivatives of q (all in the x-y plane).
    let (th3_sq, th3_v3y, th3_v3z) = (w3 * w3, w3 * v3y * 2.0, w3 * v3z * 2.0);
    let w_ddot = [-(w[0] * th3_sq) - c3 * th3_v3y, -(w[1] * th3_sq) - s3 * th3_v3y];
    let phi_ddot = [
        phi_th3_th3[0] * th3_sq + phi_th3_d3z[0] * th3_v3z,
        phi_th3_th3[1] * th3_sq + phi_th3_d3z[1] * th3_v3z,
    ];
    let p3_ddot = add(
        add([w_ddot[0], w_ddot[1], zero], cross_xy(phi_ddot, w)),
        add(
            scale(cross(phi_dot, w_dot), T::from(2.0)),
            cross_with_xy(phi2, w_ddot),
        ),
    );
    let tip_velocity = add(
        add(elbow_velocity, w_dot),
        add(cross(phi_dot, w), cross(phi2, w_dot)),
    );
    let tip = PointMass {
        position: p3,
        jacobian: tip_jacobian,
        bias_acceleration: frame_bias(omega, omega_dot, p3, tip_velocity, p3_ddot),
    };

    ArmKinematics {
        up,
        omega,
        elbow,
        tip,
        phi2,
        phi2_jacobian: [v0, v0, phi_th3, phi_d2y, phi_d2z, phi_d3y, phi_d3z],
        elbow_moment,
    }
}

/// The elbow's flexible rotation and what depends on it, at given deflections.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ElbowRotation<T> {
    /// φ2 (rad), in F2.
    pub phi: V3<T>,
    /// M = R23 (d3 × F3), the forearm's moment on the link-2 tip (N·m), in F2.
    pub moment: V3<T>,
    pub d_phi_d_theta3: V3<T>,
    /// ∂φ2/∂[δ2y, δ2z, δ3y, δ3z]; independent of δ.
    pub d_phi_d_deflection: [V3<T>; 4],
}

/// φ2 = K22⁻¹ (M − K23ᵀ δ2) with M = R23 [0, −κ δ3z, κ δ3y] (eq 6.24 with
/// eq 6.23 substituted; docs/conventions.md §3). Linear in the deflections.
pub(crate) fn elbow_rotation<T: Scalar>(
    p: &crate::model::ModelParams,
    s3: T,
    c3: T,
    deflection: [T; 4],
) -> ElbowRotation<T> {
    let zero = T::zero();
    let [d2y, d2z, d3y, d3z] = deflection;
    let (kappa, kt, kr, kc) = (p.kappa, p.k2_torsion, p.k2_rotation, p.k2_coupling);
    let moment = [s3 * d3z * kappa, -(c3 * d3z) * kappa, d3y * kappa];
    ElbowRotation {
        phi: [
            moment[0] * (1.0 / kt),
            (moment[1] - d2z * kc) * (1.0 / kr),
            (moment[2] + d2y * kc) * (1.0 / kr),
        ],
        moment,
        d_phi_d_theta3: [c3 * d3z * (kappa / kt), s3 * d3z * (kappa / kr), zero],
        d_phi_d_deflection: [
            [zero, zero, T::from(kc / kr)],
            [zero, T::from(-kc / kr), zero],
            [zero, zero, T::from(kappa / kr)],
            [s3 * (kappa / kt), -c3 * (kappa / kr), zero],
        ],
    }
}

/// Inertial acceleration (q̈ = 0 part) of a point moving in the rotating frame:
/// p̈ + 2ω×ṗ + ω̇×p + ω×(ω×p), with ω̇ in the x-y plane.
fn frame_bias<T: Scalar>(omega: V3<T>, omega_dot: [T; 2], p: V3<T>, p_dot: V3<T>, p_ddot: V3<T>) -> V3<T> {
    let coriolis = scale(cross(omega, p_dot), T::from(2.0));
    let euler = cross_xy(omega_dot, p);
    let centripetal = cross(omega, cross(omega, p));
    add(add(p_ddot, coriolis), add(euler, centripetal))
}

/// Rotation F2 → base frame, Q = R01·R12 (eqs 4.19 and 4.20, 6.4), row-major.
pub fn link2_frame<T: Scalar>(theta1: T, theta2: T) -> [[T; 3]; 3] {
    let (s1, c1) = theta1.sin_cos();
    let (s2, c2) = theta2.sin_cos();
    let zero = T::zero();
    // R01 = rot(z, θ1); R12 = [[c2, −s2, 0], [0, 0, −1], [s2, c2, 0]].
    [
        [c1 * c2, -(c1 * s2), s1],
        [s1 * c2, -(s1 * s2), -c1],
        [s2, c2, zero],
    ]
}

/// Applies a row-major rotation to a vector.
pub fn rotate<T: Scalar>(r: &[[T; 3]; 3], v: V3<T>) -> V3<T> {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

/// Base-frame positions of the elbow and tip masses (m), deflections included.
pub fn mass_positions(model: &Model, q: &[f64; DOF]) -> ([f64; 3], [f64; 3]) {
    let k = evaluate(model, q, &[0.0; DOF]);
    let frame = link2_frame(q[0], q[1]);
    (rotate(&frame, k.elbow.position), rotate(&frame, k.tip.position))
}

/// Tip displacement caused by the deflections, in the undeformed forearm frame
/// F3 = R01·R12·R23: [along the forearm, in the arm's vertical plane (y), out of it (z)] (m).
pub fn tip_deflection_in_forearm_frame(model: &Model, q: &[f64; DOF]) -> [f64; 3] {
    let flexible = evaluate(model, q, &[0.0; DOF]).tip.position;
    let mut rigid_q = *q;
    rigid_q[3..].fill(0.0);
    let rigid = evaluate(model, &rigid_q, &[0.0; DOF]).tip.position;
    let diff = [
        flexible[0] - rigid[0],
        flexible[1] - rigid[1],
        flexible[2] - rigid[2],
    ];
    // F2 → F3 is R23ᵀ.
    let (s3, c3) = q[2].sin_cos();
    [c3 * diff[0] + s3 * diff[1], -s3 * diff[0] + c3 * diff[1], diff[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;
    use num_dual::{Dual2_64, Dual64};

    fn sample_q() -> [f64; DOF] {
        [0.3, 0.7, -0.9, 0.012, -0.02, 0.03, 0.015]
    }
    fn sample_qd() -> [f64; DOF] {
        [0.8, -1.1, 1.7, 0.2, -0.35, 0.5, 0.3]
    }

    /// The analytic Jacobian columns equal dual-number derivatives of the position.
    #[test]
    fn jacobian_matches_automatic_differentiation() {
        let model = robots::thesis();
        let q = sample_q();
        let k = evaluate(&model, &q, &[0.0; DOF]);
        for j in 0..DOF {
            let qdual: [Dual64; DOF] =
                std::array::from_fn(|i| Dual64::new(q[i], if i == j { 1.0 } else { 0.0 }));
            let kd = evaluate(&model, &qdual, &[Dual64::from(0.0); DOF]);
            // F2 itself turns with θ1 and θ2, so compare base-frame positions.
            let frame = link2_frame(qdual[0], qdual[1]);
            let world_tip = rotate(&frame, kd.tip.position);
            let world_elbow = rotate(&frame, kd.elbow.position);
            let frame_re = link2_frame(q[0], q[1]);
            let j_tip = rotate(&frame_re, k.tip.jacobian[j]);
            let j_elbow = rotate(&frame_re, k.elbow.jacobian[j]);
            for a in 0..3 {
                approx::assert_abs_diff_eq!(world_tip[a].eps, j_tip[a], epsilon = 1e-13);
                approx::assert_abs_diff_eq!(world_elbow[a].eps, j_elbow[a], epsilon = 1e-13);
            }
        }
    }

    /// The bias acceleration equals the second time derivative of the world
    /// position along q(t) = q + q̇ t (so q̈ = 0), taken with second-order duals.
    #[test]
    fn bias_acceleration_matches_second_derivative() {
        let model = robots::thesis();
        let (q, qd) = (sample_q(), sample_qd());
        let k = evaluate(&model, &q, &qd);
        let qt: [Dual2_64; DOF] = std::array::from_fn(|i| Dual2_64::new(q[i], qd[i], 0.0));
        let zero = [Dual2_64::from(0.0); DOF];
        let kd = evaluate(&model, &qt, &zero);
        let frame = link2_frame(qt[0], qt[1]);
        let frame_re = link2_frame(q[0], q[1]);
        for (mass_dual, mass) in [(kd.tip, k.tip), (kd.elbow, k.elbow)] {
            let world = rotate(&frame, mass_dual.position);
            let expected = rotate(&frame_re, mass.bias_acceleration);
            for a in 0..3 {
                approx::assert_abs_diff_eq!(world[a].v2, expected[a], epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn straight_horizontal_rigid_arm_points_along_x0() {
        let model = robots::thesis();
        let (elbow, tip) = mass_positions(&model, &[0.0; DOF]);
        approx::assert_abs_diff_eq!(elbow[0], 0.85, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(tip[0], 1.60, epsilon = 1e-15);
        let (_, up) = mass_positions(
            &model,
            &[0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        approx::assert_abs_diff_eq!(up[2], 1.60, epsilon = 1e-15);
        // θ1 = 90° swings the horizontal arm to +y0.
        let (_, side) = mass_positions(
            &model,
            &[std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        approx::assert_abs_diff_eq!(side[1], 1.60, epsilon = 1e-15);
    }
}
