//! Analyses about a rest configuration: static deflection under gravity,
//! exact linearisation, and modal analysis (eq 4.45 linearised; §4.5).

use crate::assumed_modes::cholesky::{cholesky_in_place, cholesky_solve};
use crate::assumed_modes::dynamics::{self, DynamicsError, check_length, potential_hessian};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Failures of the static and modal analyses.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModalError {
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    #[error("static deflection: Newton did not converge in {iterations} steps (last step {last_step:e})")]
    StaticDidNotConverge { iterations: usize, last_step: f64 },
    #[error("the stiffness at rest is singular for the flexible coordinates (pivot {coordinate})")]
    SingularStiffness { coordinate: String },
    #[error("coordinate index {index} is out of range (the arm has {count})")]
    UnknownCoordinate { index: usize, count: usize },
    #[error("symmetric eigenvalue iteration did not converge in {iterations} sweeps")]
    EigenDidNotConverge { iterations: usize },
}

const NEWTON_ITERATIONS: usize = 50;
const EIGEN_ITERATIONS: usize = 1000;

/// An equilibrium at given joint angles: the full q and the joint torques that hold it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StaticEquilibrium {
    pub q: Vec<f64>,
    pub holding_torque_n_m: Vec<f64>,
}

/// Static deflection under gravity at the joint (link-side) angles θ: Newton
/// on ∂V/∂p = 0 for the flexible coordinates p (the Hessian by dual numbers;
/// V is not quadratic in p because the tip rotations of eq 4.22 are kept
/// exact), capped at 50 steps. The holding torque is ∂V/∂θ, and with a
/// flexible drive the motor angle is θm = θ + τ/kt (eq 4.48).
pub fn static_deflection(
    model: &AssumedModesModel,
    joint_angles_rad: &[f64],
) -> Result<StaticEquilibrium, ModalError> {
    check_length("joint angles", joint_angles_rad, model.joint_count)?;
    let n = model.coordinate_count();
    let mut q = vec![0.0; n];
    for (j, &angle) in joint_angles_rad.iter().enumerate() {
        q[model.joint_coordinate(j)] = angle;
        if let Some(m) = model.motor_coordinate(j) {
            q[m] = angle;
        }
    }
    let flexible: Vec<usize> = model.flexible_coordinates().collect();
    let mut data = AssumedModesData::new(model);
    let zero = vec![0.0; n];
    let mut last_step = f64::INFINITY;
    let mut converged = flexible.is_empty();
    for _ in 0..NEWTON_ITERATIONS {
        if converged {
            break;
        }
        dynamics::evaluate_potential_gradient(model, &mut data, &q, &zero);
        let hessian = potential_hessian(model, &q)?;
        let mut k = select(&hessian, &flexible);
        let mut step: Vec<f64> = flexible.iter().map(|&i| -data.potential_gradient[i]).collect();
        cholesky_in_place(&mut k).map_err(|pivot| ModalError::SingularStiffness {
            coordinate: model.coordinate_names()[flexible[pivot]].clone(),
        })?;
        cholesky_solve(&k, &mut step);
        last_step = step.iter().fold(0.0f64, |m, s| m.max(s.abs()));
        for (s, &i) in step.iter().zip(&flexible) {
            q[i] += s;
        }
        let size = q.iter().fold(1e-3f64, |m, x| m.max(x.abs()));
        converged = last_step <= 1e-13 * size;
    }
    if !converged {
        return Err(ModalError::StaticDidNotConverge {
            iterations: NEWTON_ITERATIONS,
            last_step,
        });
    }
    dynamics::evaluate_potential_gradient(model, &mut data, &q, &zero);
    let mut holding = vec![0.0; model.joint_count];
    for (j, torque) in holding.iter_mut().enumerate() {
        let link_side = model.joint_coordinate(j);
        *torque = data.potential_gradient[link_side];
        if let Some(m) = model.motor_coordinate(j) {
            let kt = model.stiffness[(m, m)];
            q[m] = q[link_side] + *torque / kt;
        }
    }
    Ok(StaticEquilibrium {
        q,
        holding_torque_n_m: holding,
    })
}

/// The linearisation ẋ = A x + B u about an equilibrium, x = [q − q0; q̇],
/// u = τ − τ0.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
}

/// Exact linearisation about an equilibrium (q̇ = 0, q̈ = 0): there C q̇ and
/// its q̇-derivative vanish and ∂D⁻¹/∂q multiplies a zero residual, so
/// A = [[0, I], [−D⁻¹ ∂²V/∂q², −D⁻¹ C_d]], B = [0; D⁻¹ B_τ] (stacked), with the
/// Hessian of V by dual numbers.
pub fn linearize(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    equilibrium: &StaticEquilibrium,
) -> Result<Linearization, ModalError> {
    let n = model.coordinate_count();
    let q = &equilibrium.q;
    dynamics::dynamics_terms(model, data, q, &vec![0.0; n])?;
    let hessian = potential_hessian(model, q)?;
    data.factor.copy_from(&data.mass_matrix);
    factor(model, &mut data.factor)?;
    let solve = |m: &DMatrix<f64>| -> DMatrix<f64> {
        let mut out = m.clone();
        for mut column in out.column_iter_mut() {
            cholesky_solve(&data.factor, column.as_mut_slice());
        }
        out
    };
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-solve(&hessian)));
    a.view_mut((n, n), (n, n)).copy_from(&(-solve(&model.damping)));
    let mut b = DMatrix::zeros(2 * n, model.joint_count);
    b.view_mut((n, 0), (n, model.joint_count))
        .copy_from(&solve(&model.input));
    Ok(Linearization { a, b })
}

fn factor(model: &AssumedModesModel, m: &mut DMatrix<f64>) -> Result<(), ModalError> {
    cholesky_in_place(m).map_err(|pivot| {
        ModalError::Dynamics(DynamicsError::SingularMassMatrix {
            coordinate: model.coordinate_names()[pivot].clone(),
        })
    })
}

/// Which coordinates move in a modal analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Constraint {
    /// Joint (and motor) angles clamped: the flexible coordinates only (the
    /// thesis' "zeros", §4.5).
    Locked,
    /// Every coordinate free: joints pinned with their inertia (the "poles").
    Unlocked,
}

/// Natural frequencies (ascending), damping ratios and mass-normalised mode
/// shapes (columns over all n coordinates, zero on clamped ones).
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// ω_i, rad/s; a negative ω² (an unstable rest) is reported as −√|ω²|.
    pub frequencies_rad_s: Vec<f64>,
    /// ζ_i = φ_iᵀ C_d φ_i / (2 ω_i), exact for proportional damping such as γ K.
    pub damping_ratios: Vec<f64>,
    pub mode_shapes: DMatrix<f64>,
}

/// Modal analysis at q (with q̇ = 0): K φ = ω² D φ with K = ∂²V/∂q² (gravity
/// included), solved as the symmetric problem L⁻¹ K L⁻ᵀ y = ω² y after the
/// Cholesky factorisation D = L Lᵀ, φ = L⁻ᵀ y; the eigenvalue iteration is capped.
pub fn modal_analysis(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    q: &[f64],
    constraint: Constraint,
) -> Result<Modes, ModalError> {
    let free: Vec<usize> = match constraint {
        Constraint::Locked => model.flexible_coordinates().collect(),
        Constraint::Unlocked => (0..model.coordinate_count()).collect(),
    };
    modal_analysis_of(model, data, q, &free)
}

/// [`modal_analysis`] with only the coordinates `free` (indices into q,
/// ascending) moving and every other one clamped: the constrained systems
/// whose eigenvalues are the zeros of §4.5. Indices out of range are an error.
pub fn modal_analysis_of(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    q: &[f64],
    free: &[usize],
) -> Result<Modes, ModalError> {
    let n = model.coordinate_count();
    if let Some(&bad) = free.iter().find(|&&i| i >= n) {
        return Err(ModalError::UnknownCoordinate { index: bad, count: n });
    }
    dynamics::dynamics_terms(model, data, q, &vec![0.0; n])?;
    let m = free.len();
    if m == 0 {
        return Ok(Modes {
            frequencies_rad_s: Vec::new(),
            damping_ratios: Vec::new(),
            mode_shapes: DMatrix::zeros(n, 0),
        });
    }
    let hessian = potential_hessian(model, q)?;
    let mut l = select(&data.mass_matrix, free);
    cholesky_in_place(&mut l).map_err(|pivot| {
        ModalError::Dynamics(DynamicsError::SingularMassMatrix {
            coordinate: model.coordinate_names()[free[pivot]].clone(),
        })
    })?;
    // S = L⁻¹ K L⁻ᵀ: solve L X = K, then L Sᵀ = Xᵀ.
    let mut s = select(&hessian, free);
    lower_solve_columns(&l, &mut s);
    s.transpose_mut();
    lower_solve_columns(&l, &mut s);
    let s = 0.5 * (&s + s.transpose());
    let eigen =
        SymmetricEigen::try_new(s, 1e-15, EIGEN_ITERATIONS).ok_or(ModalError::EigenDidNotConverge {
            iterations: EIGEN_ITERATIONS,
        })?;
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let damping = select(&model.damping, free);
    let mut frequencies = Vec::with_capacity(m);
    let mut ratios = Vec::with_capacity(m);
    let mut shapes = DMatrix::zeros(n, m);
    for (column, &k) in order.iter().enumerate() {
        let lambda = eigen.eigenvalues[k];
        let omega = lambda.signum() * lambda.abs().sqrt();
        // φ = L⁻ᵀ y.
        let mut phi: DVector<f64> = eigen.eigenvectors.column(k).into_owned();
        upper_solve(&l, phi.as_mut_slice());
        let c = phi.dot(&(&damping * &phi));
        frequencies.push(omega);
        ratios.push(if omega > 0.0 { c / (2.0 * omega) } else { 0.0 });
        for (i, &coordinate) in free.iter().enumerate() {
            shapes[(coordinate, column)] = phi[i];
        }
    }
    Ok(Modes {
        frequencies_rad_s: frequencies,
        damping_ratios: ratios,
        mode_shapes: shapes,
    })
}

pub(crate) fn select(m: &DMatrix<f64>, indices: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(indices.len(), indices.len(), |i, j| m[(indices[i], indices[j])])
}

/// X ← L⁻¹ X, column by column.
fn lower_solve_columns(l: &DMatrix<f64>, x: &mut DMatrix<f64>) {
    let n = l.nrows();
    for mut column in x.column_iter_mut() {
        for i in 0..n {
            let mut s = column[i];
            for k in 0..i {
                s -= l[(i, k)] * column[k];
            }
            column[i] = s / l[(i, i)];
        }
    }
}

/// x ← L⁻ᵀ x.
fn upper_solve(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}
