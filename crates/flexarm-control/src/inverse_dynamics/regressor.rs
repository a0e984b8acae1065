//! The joint rows of the linear-in-the-parameters form of eq 10.37/10.44:
//!
//! [D(q) q̈_r + C(q, q̇) q̇_r + ∂V/∂q]_joints = Y(q, q̇, q̇_r, q̈_r) a + y₀(q),
//!
//! with a = [I_m1, I_m2, I_m3, m2, m3] the parameters the thesis adapts
//! (§10.8: "the three joints inertia, elbow mass, and payload"; Γ of eq 10.51
//! has five entries). Only the rows of the joints are needed (eq 10.34: τ = B†(…)).
//!
//! With D = diag(I_m, 0) + Σ m JᵀJ, C = Σ m J_wᵀ J̇_w (base-frame Jacobians,
//! the factorisation for which Ḋ − 2C is skew, §10.2 property 4;
//! [`flexarm_model::dynamics::coriolis_matrix`]) and V = Σ m g up·r + elastic energy
//! (docs/conventions.md §3), each column is
//!
//! - Y[:, I_mi] = e_i q̈_r,i,
//! - Y[:, m] = J_jointsᵀ (J q̈_r + J̇_w q̇_r + g·up) for the elbow and the tip mass,
//!
//! and y₀ is the parameter-free elastic term: the elbow rotation φ2 depends on
//! θ3, so the elastic energy has a θ3 row M·∂φ2/∂θ3. The kinematics work in the
//! rotating link-2 frame F2 = Q(θ1, θ2); the base-frame J̇_w = Q (ω × J + dJ/dt),
//! ω the angular velocity of F2, dJ/dt the derivative of the F2 components
//! (exact, by a dual-number pass with derivative q̇). The links' lengths and
//! stiffnesses are the "nonlinear parameters α" of eq 10.37 and come from the
//! model; its masses and inertias do not enter Y.

use flexarm_model::kinematics::{self, DOF, PointMass, V3, add, cross, dot, scale};
use flexarm_model::model::Model;
use num_dual::Dual64;

/// Number of adapted parameters: [I_m1, I_m2, I_m3, m2, m3].
pub const PARAMETERS: usize = 5;

/// Y and y₀ of the joint rows at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRegression {
    /// Y (3 × 5): N·m per kg·m² in the inertia columns, N·m per kg in the mass columns.
    pub regressor: [[f64; PARAMETERS]; 3],
    /// y₀: the elastic term, independent of a (N·m).
    pub known_n_m: [f64; 3],
}

impl JointRegression {
    /// Y a + y₀ (N·m).
    pub fn torque_n_m(&self, parameters: &[f64; PARAMETERS]) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.known_n_m[i]
                + (0..PARAMETERS)
                    .map(|c| self.regressor[i][c] * parameters[c])
                    .sum::<f64>()
        })
    }
}

/// The model's values of a = [I_m1, I_m2, I_m3, m2, m3] (kg·m², kg).
pub fn parameters(model: &Model) -> [f64; PARAMETERS] {
    let j = &model.joints;
    [
        j[0].inertia_kg_m2,
        j[1].inertia_kg_m2,
        j[2].inertia_kg_m2,
        model.params.m2,
        model.params.m3,
    ]
}

/// Y and y₀ at (q, q̇) for the virtual reference velocity `qd_r` and
/// acceleration `qdd_r` (all in the order of eq 6.26). Allocation-free.
pub fn joint_regression(
    model: &Model,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qd_r: &[f64; DOF],
    qdd_r: &[f64; DOF],
) -> JointRegression {
    // Jacobians and their time derivatives (F2 components) along q(t) = q + q̇ t.
    let qt: [Dual64; DOF] = std::array::from_fn(|i| Dual64::new(q[i], qd[i]));
    let k = kinematics::evaluate(model, &qt, &[Dual64::from(0.0); DOF]);
    let (s2, c2) = q[1].sin_cos();
    let up = [s2, c2, 0.0];
    let omega = [s2 * qd[0], c2 * qd[0], qd[1]];
    let gravity = scale(up, model.params.g);

    let mut regressor = [[0.0; PARAMETERS]; 3];
    for i in 0..3 {
        regressor[i][i] = qdd_r[i];
    }
    for (column, mass) in [(3, &k.elbow), (4, &k.tip)] {
        let acceleration = reference_acceleration(mass, omega, qd_r, qdd_r);
        let specific = add(acceleration, gravity);
        for i in 0..3 {
            regressor[i][column] = dot(mass.jacobian[i].map(|x| x.re), specific);
        }
    }
    let moment = k.elbow_moment.map(|x| x.re);
    let d_phi_d_theta3 = k.phi2_jacobian[2].map(|x| x.re);
    JointRegression {
        regressor,
        known_n_m: [0.0, 0.0, dot(moment, d_phi_d_theta3)],
    }
}

/// J q̈_r + J̇_w q̇_r of one mass in F2 components: J q̈_r + dJ/dt q̇_r + ω × (J q̇_r).
fn reference_acceleration(
    mass: &PointMass<Dual64>,
    omega: V3<f64>,
    qd_r: &[f64; DOF],
    qdd_r: &[f64; DOF],
) -> V3<f64> {
    let mut velocity = [0.0; 3];
    let mut acceleration = [0.0; 3];
    for (s, column) in mass.jacobian.iter().enumerate() {
        for a in 0..3 {
            velocity[a] += column[a].re * qd_r[s];
            acceleration[a] += column[a].re * qdd_r[s] + column[a].eps * qd_r[s];
        }
    }
    add(acceleration, cross(omega, velocity))
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::dynamics::{self, Matrix7, Vector7};
    use flexarm_model::robots;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Y a + y₀ equals the joint rows of D q̈_r + C(q, q̇) q̇_r + ∂V/∂q assembled
    /// from the dynamics module (mass matrix, Coriolis matrix, potential
    /// gradient) at random states. Y is evaluated once, on the nominal model,
    /// and multiplied by the parameters of arms that differ in payload and
    /// joint inertias: the equations are linear in a (Property 3, §10.2).
    #[test]
    fn regressor_reproduces_the_joint_rows_of_the_dynamics() {
        let nominal = robots::thesis();
        let heavy = nominal.with_payload_delta(0.5).unwrap();
        let mut other = nominal.clone();
        other.params.m2 = 6.0;
        other.joints[0].inertia_kg_m2 = 0.7;
        other.joints[2].inertia_kg_m2 = 3.1;
        let mut rng = StdRng::seed_from_u64(7);
        let mut uniform = |scale: f64| rng.random_range(-scale..scale);
        let scales = [2.0, 2.0, 2.0, 0.05, 0.05, 0.05, 0.05];
        for _ in 0..20 {
            let q: [f64; DOF] = std::array::from_fn(|i| uniform(scales[i]));
            let qd: [f64; DOF] = std::array::from_fn(|i| uniform(scales[i] * 2.0));
            let qd_r: [f64; DOF] = std::array::from_fn(|i| uniform(scales[i] * 2.0));
            let qdd_r: [f64; DOF] = std::array::from_fn(|i| uniform(scales[i] * 10.0));
            let regression = joint_regression(&nominal, &q, &qd, &qd_r, &qdd_r);
            for model in [&nominal, &heavy, &other] {
                let d = Matrix7::from(dynamics::mass_matrix(model, &q));
                let c = dynamics::coriolis_matrix(model, &q, &qd);
                let g = Vector7::from(dynamics::potential_gradient(model, &q));
                let expected = d * Vector7::from(qdd_r) + c * Vector7::from(qd_r) + g;
                let got = regression.torque_n_m(&parameters(model));
                for i in 0..3 {
                    let size = expected[i].abs().max(1.0);
                    assert!(
                        (got[i] - expected[i]).abs() <= 1e-9 * size,
                        "row {i}: {} vs {}",
                        got[i],
                        expected[i]
                    );
                }
            }
        }
    }
}
