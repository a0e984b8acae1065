//! Any arm linearised about its static equilibrium, in one convention for
//! every arm (docs/conventions.md §8): x = [q̇; q − q0] (velocities first, as
//! eq 6.27 orders the reduced model's states), u = the amplifier voltages less
//! the voltages u0 that hold the equilibrium against gravity;
//! ẋ = A x + B u. Both arms compute it exactly with dual numbers: the reduced
//! model by [`crate::linearize::linearize`] (its own conventions already),
//! the assumed-modes arm by [`crate::assumed_modes::linearize`] (positions
//! first and torques in), reordered and turned into volts here.

use crate::assumed_modes::{self, AssumedModesData, AssumedModesModel, ModalError};
use crate::linearize::LinearizeError;
use crate::model::JointParams;
use nalgebra::DMatrix;
use thiserror::Error;

/// ẋ = A x + B u about q0 and u0 (x and u are deviations from them).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLinearModel {
    /// 2n × 2n over x = [q̇; q − q0] (n coordinates in the arm's order).
    pub a: DMatrix<f64>,
    /// 2n × joints, per volt.
    pub b: DMatrix<f64>,
    /// The equilibrium: the joint angles and the static deflection (rad, m).
    pub q0: Vec<f64>,
    /// The voltages that hold it against gravity (V).
    pub u0_v: Vec<f64>,
}

/// Why an arm could not be linearised.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmLinearizeError {
    #[error("{given} joint angles for an arm of {joints} joints")]
    JointCount { given: usize, joints: usize },
    #[error(transparent)]
    Reduced(#[from] LinearizeError),
    #[error(transparent)]
    AssumedModes(#[from] ModalError),
}

/// The assumed-modes arm `model` with drives `joints` linearised at the
/// joint (link-side) angles `theta_rad`, gravity and damping as in the model.
pub fn assumed_modes_linear_model(
    model: &AssumedModesModel,
    joints: &[JointParams],
    theta_rad: &[f64],
) -> Result<ArmLinearModel, ArmLinearizeError> {
    if theta_rad.len() != model.joint_count() {
        return Err(ArmLinearizeError::JointCount {
            given: theta_rad.len(),
            joints: model.joint_count(),
        });
    }
    let equilibrium = assumed_modes::static_deflection(model, theta_rad)?;
    let mut data = AssumedModesData::new(model);
    let lin = assumed_modes::linearize(model, &mut data, &equilibrium)?;
    let n = model.coordinate_count();
    // Row or column k of [q̇; q] is row or column `from(k)` of [q; q̇].
    let from = |k: usize| if k < n { n + k } else { k - n };
    let kt: Vec<f64> = joints.iter().map(|j| j.torque_constant_n_m_per_v).collect();
    Ok(ArmLinearModel {
        a: DMatrix::from_fn(2 * n, 2 * n, |r, c| lin.a[(from(r), from(c))]),
        b: DMatrix::from_fn(2 * n, kt.len(), |r, j| lin.b[(from(r), j)] * kt[j]),
        u0_v: equilibrium
            .holding_torque_n_m
            .iter()
            .zip(&kt)
            .map(|(torque, k)| torque / k)
            .collect(),
        q0: equilibrium.q,
    })
}

#[cfg(test)]
mod tests {
    use crate::arm::DriveInputs;
    use crate::dynamics::Damping;
    use crate::robots;

    /// The potential gradient alone is the generalised force at rest without
    /// input or damping, negated, for both kinds of arm.
    #[test]
    fn the_potential_gradient_is_the_force_at_rest() {
        for name in ["thesis", "thesis-high-order", "planar-two-link"] {
            let arm = robots::embedded_arm(name).unwrap().unwrap();
            let (n, m) = (arm.dims().coordinates, arm.dims().joints);
            let q: Vec<f64> = (0..n)
                .map(|i| 0.3 - 0.07 * i as f64 + if i >= m { -0.29 } else { 0.0 })
                .collect();
            let mut data = arm.new_data();
            let none = Damping {
                viscous: false,
                structural: false,
            };
            arm.mass_and_forces(&mut data, &q, &vec![0.0; n], &vec![0.0; m], none);
            let mut gradient = vec![0.0; n];
            arm.potential_gradient(&q, &mut gradient);
            for i in 0..n {
                approx::assert_relative_eq!(
                    gradient[i],
                    -data.force[i],
                    max_relative = 1e-12,
                    epsilon = 1e-9
                );
            }
        }
    }

    /// A and B against central differences of the nonlinear forward
    /// dynamics (the arm interface's accelerations, an independent path) at
    /// the equilibrium, for both kinds of arm: the reorder to [q̇; q] and the
    /// volts are right, and u0 holds the arm (q̈ = 0 there).
    #[test]
    fn a_and_b_are_the_slopes_of_the_forward_dynamics() {
        for name in ["thesis", "thesis-high-order", "planar-two-link"] {
            let arm = robots::embedded_arm(name).unwrap().unwrap();
            let joints = arm.dims().joints;
            let theta: Vec<f64> = [0.3, 0.9, -0.6][..joints].to_vec();
            let lin = arm.linear_model(&theta).unwrap();
            let n = arm.dims().coordinates;
            let kt: Vec<f64> = arm.joints().iter().map(|j| j.torque_constant_n_m_per_v).collect();
            let mut data = arm.new_data();
            let mut qdd = vec![0.0; n];
            let mut lock = vec![0.0; joints];
            let mut rate = |x: &[f64], u: &[f64]| -> Vec<f64> {
                let qd = &x[..n];
                let q: Vec<f64> = (0..n).map(|i| lin.q0[i] + x[n + i]).collect();
                let torque: Vec<f64> = (0..joints).map(|j| (lin.u0_v[j] + u[j]) * kt[j]).collect();
                let drive = DriveInputs {
                    torque_n_m: &torque,
                    friction_n_m: &vec![0.0; joints],
                    locked: &vec![false; joints],
                    damping: Damping {
                        viscous: true,
                        structural: true,
                    },
                    external: &[],
                };
                arm.accelerations(&mut data, &q, qd, &drive, &mut qdd, &mut lock)
                    .unwrap();
                qdd.iter().chain(qd).copied().collect()
            };
            let (x0, u0) = (vec![0.0; 2 * n], vec![0.0; joints]);
            let at_rest = rate(&x0, &u0);
            assert!(at_rest.iter().all(|v| v.abs() < 1e-7), "{name}: {at_rest:?}");
            let h = 1e-6;
            let scale = lin.a.amax().max(1.0);
            for c in 0..2 * n {
                let (mut up, mut down) = (x0.clone(), x0.clone());
                up[c] += h;
                down[c] -= h;
                let (fu, fd) = (rate(&up, &u0), rate(&down, &u0));
                for r in 0..2 * n {
                    let slope = (fu[r] - fd[r]) / (2.0 * h);
                    approx::assert_abs_diff_eq!(lin.a[(r, c)], slope, epsilon = 1e-5 * scale);
                }
            }
            for j in 0..joints {
                let (mut up, mut down) = (u0.clone(), u0.clone());
                up[j] += h;
                down[j] -= h;
                let (fu, fd) = (rate(&x0, &up), rate(&x0, &down));
                for r in 0..2 * n {
                    let slope = (fu[r] - fd[r]) / (2.0 * h);
                    approx::assert_abs_diff_eq!(lin.b[(r, j)], slope, epsilon = 1e-5 * lin.b.amax());
                }
            }
        }
    }
}
