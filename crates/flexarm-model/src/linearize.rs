//! Linearisation of the arm about an operating point (§4.5, §8.1, §8.3), with
//! exact derivatives from dual numbers (num-dual) through the whole forward
//! dynamics, Cholesky solve included.
//!
//! The state is x = [q̇; q] (velocities first, eq 6.27) and the input the three
//! amplifier voltages (V): ẋ = A x + B u about the operating point. Joint
//! friction is left out (it is not differentiable); damping and gravity can be
//! switched off to reproduce tables computed without them (§7.4).

use crate::dynamics::{self, Damping};
use crate::kinematics::DOF;
use crate::model::Model;
use nalgebra::{DMatrix, SVector};
use num_dual::{DualSVec64, jacobian};
use thiserror::Error;

/// Number of states, 2 × 7.
pub const STATES: usize = 2 * DOF;
/// Names of the states in order (velocities first).
pub const STATE_NAMES: [&str; STATES] = [
    "thd1", "thd2", "thd3", "d2yd", "d2zd", "d3yd", "d3zd", "th1", "th2", "th3", "d2y", "d2z", "d3y", "d3z",
];

/// Where to linearise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatingPoint {
    /// At the given q (rad, m) with zero velocity, the joints' gravity torques
    /// balanced by the input (the deflection rows may not be in equilibrium).
    Configuration { q: [f64; DOF] },
    /// At the joint angles (rad) with the links at their static deflection
    /// under gravity: a true equilibrium.
    StaticEquilibrium { theta: [f64; 3] },
}

/// Which terms the linear model keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinearizeOptions {
    pub gravity: bool,
    pub damping: bool,
    /// Hold the joints (θ̈ = 0): the joint-locked system whose poles are the
    /// arm's zeros (§4.5) and whose modes the modal tests measured (§5.1.1).
    pub joints_locked: bool,
}

impl Default for LinearizeOptions {
    fn default() -> Self {
        LinearizeOptions {
            gravity: true,
            damping: true,
            joints_locked: false,
        }
    }
}

/// ẋ = A x + B u about `q0`, `u0` (x and u are deviations from them).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// 14 × 14, states in the order of [`STATE_NAMES`].
    pub a: DMatrix<f64>,
    /// 14 × 3, input in volts.
    pub b: DMatrix<f64>,
    pub q0: [f64; DOF],
    /// The input that holds the joints against gravity at q0 (V).
    pub u0: [f64; 3],
}

/// `(0, 40, -40)`: joint angles in degrees, rounded to 1e-6 deg so that a
/// round trip through radians prints as written.
pub fn degrees_text(theta_rad: &[f64; 3]) -> String {
    let [a, b, c] = theta_rad.map(|t| (t.to_degrees() * 1e6).round() / 1e6 + 0.0);
    format!("({a}, {b}, {c})")
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinearizeError {
    /// The links' deflection stiffness under gravity is not positive definite
    /// at these angles: `cause` says which link and which robot-file keys.
    #[error("no static equilibrium at θ = {} deg: {cause}", degrees_text(theta_rad))]
    NoEquilibrium {
        theta_rad: [f64; 3],
        cause: &'static str,
    },
    #[error("the mass matrix is not positive definite at the operating point")]
    SingularMassMatrix,
}

/// [`dynamics::static_deflection`], or why there is none: which link gives
/// way, named by the robot-file keys that set its stiffness and its load.
pub fn static_deflection(model: &Model, theta: &[f64; 3]) -> Result<[f64; 4], LinearizeError> {
    dynamics::static_deflection(model, theta).ok_or_else(|| {
        let (h, _) = dynamics::deflection_quadratic(model, theta);
        let elastic = dynamics::elastic_stiffness(model, theta[2]);
        let finite = h.iter().all(|v| v.is_finite()) && elastic.cholesky().is_some();
        let cause = match softest_link(&h).filter(|_| finite) {
            Some(2) => {
                "link2 gives way under gravity: link2.bending_rigidity_n_m2 and \
                 link2.torsional_rigidity_n_m2 are too low (or link2.flexible_length_m too long) \
                 for masses.elbow_mass_kg, masses.tip_mass_kg and gravity_m_s2"
            }
            Some(_) => {
                "link3 gives way under gravity: link3.bending_rigidity_n_m2 is too low \
                 (or link3.flexible_length_m too long) for masses.tip_mass_kg and gravity_m_s2"
            }
            None => {
                "the links' stiffness is not finite and positive (link2, link3: \
                 bending_rigidity_n_m2, torsional_rigidity_n_m2, flexible_length_m)"
            }
        };
        LinearizeError::NoEquilibrium {
            theta_rad: *theta,
            cause,
        }
    })
}

/// The link (2 or 3) whose deflections dominate the softest direction of the
/// deflection stiffness `h` (over δ2y, δ2z, δ3y, δ3z); `None` when the
/// (capped) eigen-decomposition does not converge.
fn softest_link(h: &dynamics::Matrix4) -> Option<u8> {
    let eigen = h.try_symmetric_eigen(f64::EPSILON, 1000)?;
    let v = eigen.eigenvectors.column(eigen.eigenvalues.imin());
    Some(if v[0].abs().max(v[1].abs()) >= v[2].abs().max(v[3].abs()) {
        2
    } else {
        3
    })
}

/// Linearises `model` about `point`.
pub fn linearize(
    model: &Model,
    point: OperatingPoint,
    options: LinearizeOptions,
) -> Result<LinearModel, LinearizeError> {
    let mut model = model.clone();
    if !options.gravity {
        model.params.g = 0.0;
    }
    let q0 = match point {
        OperatingPoint::Configuration { q } => q,
        OperatingPoint::StaticEquilibrium { theta } => {
            let d = static_deflection(&model, &theta)?;
            [theta[0], theta[1], theta[2], d[0], d[1], d[2], d[3]]
        }
    };
    let gravity = dynamics::potential_gradient(&model, &q0);
    let u0: [f64; 3] = std::array::from_fn(|j| gravity[j] / model.joints[j].torque_constant_n_m_per_v);
    let damping = Damping {
        viscous: options.damping,
        structural: options.damping,
    };
    let locked = [options.joints_locked; 3];

    // Variables: x (14) then u (3), all as deviations.
    let mut z0 = SVector::<f64, { STATES + 3 }>::zeros();
    for i in 0..DOF {
        z0[DOF + i] = q0[i];
    }
    for j in 0..3 {
        z0[STATES + j] = u0[j];
    }
    let f = |z: SVector<DualSVec64<{ STATES + 3 }>, { STATES + 3 }>| {
        let qd: [_; DOF] = std::array::from_fn(|i| z[i]);
        let q: [_; DOF] = std::array::from_fn(|i| z[DOF + i]);
        let torque: [_; 3] =
            std::array::from_fn(|j| z[STATES + j] * model.joints[j].torque_constant_n_m_per_v);
        let t = dynamics::terms(&model, &q, &qd);
        let force = dynamics::applied_forces(&model, &t, &qd, &torque, damping);
        let qdd = dynamics::solve_accelerations(&t.mass_matrix, &force, locked)
            .map(|(qdd, _)| qdd)
            .unwrap_or([DualSVec64::from(f64::NAN); DOF]);
        SVector::<_, STATES>::from_fn(|i, _| if i < DOF { qdd[i] } else { qd[i - DOF] })
    };
    let (_, jac) = jacobian(f, &z0);
    if jac.iter().any(|v| !v.is_finite()) {
        return Err(LinearizeError::SingularMassMatrix);
    }
    let a = DMatrix::from_fn(STATES, STATES, |r, c| jac[(r, c)]);
    let b = DMatrix::from_fn(STATES, 3, |r, c| jac[(r, STATES + c)]);
    Ok(LinearModel { a, b, q0, u0 })
}

/// A measured signal of the linear model, for frequency responses (§4.5, §6.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Joint angle θ1, θ2 or θ3 (rad), index 0-2.
    JointAngle(usize),
    /// Kinematic acceleration of the tip mass along the undeformed forearm's
    /// y (in the arm's plane) or z axis (m/s²): what the tip accelerometers of
    /// §8.4 see, less gravity. `true` for z.
    TipAcceleration { out_of_plane: bool },
}

/// Output row y = C x + D u of `signal` about the linear model's operating point.
pub fn output_row(model: &Model, lin: &LinearModel, signal: Signal) -> (Vec<f64>, Vec<f64>) {
    match signal {
        Signal::JointAngle(j) => {
            let mut c = vec![0.0; STATES];
            c[DOF + j] = 1.0;
            (c, vec![0.0; 3])
        }
        Signal::TipAcceleration { out_of_plane } => {
            // a = J q̈ at rest; q̈ is the first DOF rows of ẋ = A x + B u. J in F2,
            // projected on the forearm axis: R23 e_y = [−s3, c3, 0] or e_z.
            let k = crate::kinematics::evaluate(model, &lin.q0, &[0.0; DOF]);
            let (s3, c3) = lin.q0[2].sin_cos();
            let axis = if out_of_plane {
                [0.0, 0.0, 1.0]
            } else {
                [-s3, c3, 0.0]
            };
            let j: Vec<f64> = (0..DOF)
                .map(|i| crate::kinematics::dot(k.tip.jacobian[i], axis))
                .collect();
            let c = (0..STATES)
                .map(|col| (0..DOF).map(|i| j[i] * lin.a[(i, col)]).sum())
                .collect();
            let d = (0..3)
                .map(|col| (0..DOF).map(|i| j[i] * lin.b[(i, col)]).sum())
                .collect();
            (c, d)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    /// A forearm standing up under a 100 times heavier tip buckles: the error
    /// names the angles, the link and the robot-file keys.
    #[test]
    fn no_equilibrium_names_the_angles_the_link_and_the_keys() {
        let mut spec = robots::embedded_spec("thesis").unwrap().unwrap();
        spec.masses.tip_mass_kg *= 100.0;
        let model = crate::compile(&spec).unwrap();
        let theta = [0.0, 0.0, 90f64.to_radians()];
        let at = OperatingPoint::StaticEquilibrium { theta };
        let err = linearize(&model, at, LinearizeOptions::default()).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("no static equilibrium at θ = (0, 0, 90) deg: link3 gives way"),
            "{text}"
        );
        assert!(
            text.contains("link3.bending_rigidity_n_m2") && text.contains("masses.tip_mass_kg"),
            "{text}"
        );
    }

    /// The dual-number Jacobian equals central finite differences of the
    /// forward dynamics (f64) at a configuration away from equilibrium.
    #[test]
    fn jacobian_matches_finite_differences() {
        let model = robots::thesis();
        let q0 = [0.3, 0.7, -0.5, 0.004, -0.002, 0.006, 0.001];
        let lin = linearize(
            &model,
            OperatingPoint::Configuration { q: q0 },
            LinearizeOptions::default(),
        )
        .unwrap();
        let damping = Damping {
            viscous: true,
            structural: true,
        };
        let eval = |z: &[f64; STATES + 3]| -> [f64; STATES] {
            let qd: [f64; DOF] = std::array::from_fn(|i| z[i]);
            let q: [f64; DOF] = std::array::from_fn(|i| z[DOF + i]);
            let torque: [f64; 3] =
                std::array::from_fn(|j| z[STATES + j] * model.joints[j].torque_constant_n_m_per_v);
            let qdd = dynamics::forward_dynamics(&model, &q, &qd, &torque, damping).unwrap();
            std::array::from_fn(|i| if i < DOF { qdd[i] } else { qd[i - DOF] })
        };
        let mut z0 = [0.0; STATES + 3];
        z0[DOF..STATES].copy_from_slice(&q0);
        z0[STATES..].copy_from_slice(&lin.u0);
        for col in 0..STATES + 3 {
            let h = 1e-6;
            let (mut zp, mut zm) = (z0, z0);
            zp[col] += h;
            zm[col] -= h;
            let (fp, fm) = (eval(&zp), eval(&zm));
            for row in 0..STATES {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                let exact = if col < STATES {
                    lin.a[(row, col)]
                } else {
                    lin.b[(row, col - STATES)]
                };
                approx::assert_abs_diff_eq!(exact, fd, epsilon = 1e-5 * exact.abs().max(1.0));
            }
        }
    }

    /// Without damping, about an equilibrium, the locked arm is conservative:
    /// its eigenvalues are ±jω with ω the locked natural frequencies computed
    /// independently from the generalised symmetric eigenproblem.
    #[test]
    fn undamped_locked_poles_are_the_locked_natural_frequencies() {
        let model = robots::thesis();
        let theta = [0.2, 0.6, -0.9];
        let options = LinearizeOptions {
            damping: false,
            joints_locked: true,
            ..Default::default()
        };
        let lin = linearize(&model, OperatingPoint::StaticEquilibrium { theta }, options).unwrap();
        // Deflection block of the locked system: states 3..7 and 10..14.
        let idx = [3, 4, 5, 6, 10, 11, 12, 13];
        let sub = DMatrix::from_fn(8, 8, |r, c| lin.a[(idx[r], idx[c])]);
        let mut eig = crate::eigen::complex_eigenvalues(&sub, "the deflection block").unwrap();
        eig.retain(|l| l.im > 0.0);
        let mut w: Vec<f64> = eig.iter().map(|l| l.im).collect();
        w.sort_by(f64::total_cmp);
        let expected = dynamics::locked_natural_frequencies_rad_s(&model, &theta).unwrap();
        for (a, b) in w.iter().zip(&expected) {
            approx::assert_relative_eq!(a, b, max_relative = 1e-9);
        }
        for l in &eig {
            assert!(
                l.re.abs() < 1e-9 * l.im,
                "undamped pole off the imaginary axis: {l}"
            );
        }
    }

    /// The tip-acceleration output row equals the finite-difference
    /// acceleration of the tip along the forearm axis after a small input.
    #[test]
    fn tip_acceleration_output_matches_the_kinematics() {
        let model = robots::thesis();
        let theta = [0.0, 0.5, -0.8];
        let lin = linearize(
            &model,
            OperatingPoint::StaticEquilibrium { theta },
            LinearizeOptions::default(),
        )
        .unwrap();
        let (c, d) = output_row(&model, &lin, Signal::TipAcceleration { out_of_plane: false });
        assert!(c.iter().all(|v| v.is_finite()));
        // At rest, a unit volt on the shoulder gives a = D u at once (x = 0).
        let torque = [0.0, model.joints[1].torque_constant_n_m_per_v, 0.0];
        let damping = Damping {
            viscous: true,
            structural: true,
        };
        let gravity: [f64; 3] =
            std::array::from_fn(|j| lin.u0[j] * model.joints[j].torque_constant_n_m_per_v + torque[j]);
        let qdd = dynamics::forward_dynamics(&model, &lin.q0, &[0.0; DOF], &gravity, damping).unwrap();
        // Tip acceleration from q̈ by finite differences of the position along q̈ t²/2.
        let h = 1e-4;
        let mut q = lin.q0;
        for i in 0..DOF {
            q[i] += 0.5 * qdd[i] * h * h;
        }
        let (_, p1) = crate::kinematics::mass_positions(&model, &q);
        let (_, p0) = crate::kinematics::mass_positions(&model, &lin.q0);
        let frame = crate::kinematics::link2_frame(theta[0], theta[1]);
        let (s3, c3) = theta[2].sin_cos();
        let axis = crate::kinematics::rotate(&frame, [-s3, c3, 0.0]);
        let a: f64 = (0..3).map(|k| (p1[k] - p0[k]) * axis[k]).sum::<f64>() * 2.0 / (h * h);
        approx::assert_relative_eq!(d[1], a, max_relative = 1e-4);
    }

    /// The gravity-balancing input holds the joints: at the static equilibrium
    /// ẋ(x0, u0) = 0, so u0 times K_T equals the joint gravity torques.
    #[test]
    fn balancing_input_matches_gravity_torques() {
        let model = robots::thesis();
        let theta = [0.0, 0.4, 0.3];
        let lin = linearize(
            &model,
            OperatingPoint::StaticEquilibrium { theta },
            LinearizeOptions::default(),
        )
        .unwrap();
        let torque: [f64; 3] = std::array::from_fn(|j| lin.u0[j] * model.joints[j].torque_constant_n_m_per_v);
        let damping = Damping {
            viscous: true,
            structural: true,
        };
        let qdd = dynamics::forward_dynamics(&model, &lin.q0, &[0.0; DOF], &torque, damping).unwrap();
        for v in qdd {
            approx::assert_abs_diff_eq!(v, 0.0, epsilon = 1e-9);
        }
    }
}
