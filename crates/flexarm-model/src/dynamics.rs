//! Equations of motion of the reduced-order model (eq 6.25):
//!
//! D(q) q̈ + C(q, q̇) q̇ + ∂V/∂q = Q_applied,
//!
//! with q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z] (eq 6.26), the kinetic energy of
//! eq 6.11 and the potential of eq 6.12 after eliminating the flexible
//! rotations by eqs 6.23 and 6.24 (docs/conventions.md §3). ∂V/∂q is the thesis'
//! G(q) + K q; since the elbow rotation φ2 depends on θ3, the elastic energy
//! contributes to the θ3 row as well.
//!
//! For point masses Lagrange's equations give D = Σ m JᵀJ + diag(I_m) and
//! C q̇ = Σ m Jᵀ J̇ q̇, with J the Jacobian of each mass position; the factor
//! C = Σ m Jᵀ J̇ makes Ḋ − 2C skew-symmetric (§10.2, property 4).

use crate::eigen::{self, EigenError};
use crate::kinematics::{self, ArmKinematics, DOF, Scalar, V3, dot};
use crate::model::{Model, ModelParams};
use crate::spd_solve::solve_spd7_in_place;
use nalgebra::{SMatrix, SVector};
use num_dual::Dual64;

pub type Matrix7 = SMatrix<f64, DOF, DOF>;
pub type Vector7 = SVector<f64, DOF>;
pub type Matrix4 = SMatrix<f64, 4, 4>;

/// The configuration-dependent terms of eq 6.25 at one state, in the order
/// of q (plain arrays: `Matrix7::from` views them as nalgebra matrices).
/// Generic over the scalar so that dual numbers give exact linearisations.
#[derive(Debug, Clone, Copy)]
pub struct DynamicsTerms<T = f64> {
    /// D(q), symmetric; kg·m², kg·m or kg as the rows' units require.
    pub mass_matrix: [[T; DOF]; DOF],
    /// C(q, q̇) q̇: Coriolis and centrifugal generalised forces (no damping).
    pub velocity_product: [T; DOF],
    /// ∂V/∂q = G(q) + K q: gravity (g along −z0) plus elastic restoring forces.
    pub potential_gradient: [T; DOF],
    /// Structural damping on the deflection rows, γ K_el(θ3) δ̇ (eq 4.11), N.
    pub structural_damping: [T; 4],
}

/// Evaluates D, C q̇ and ∂V/∂q together from one kinematics pass.
#[inline]
pub fn terms<T: Scalar>(model: &Model, q: &[T; DOF], qd: &[T; DOF]) -> DynamicsTerms<T> {
    let k = kinematics::evaluate(model, q, qd);
    let p = &model.params;
    let mut velocity_product: [T; DOF] =
        std::array::from_fn(|j| dot(k.tip.jacobian[j], k.tip.bias_acceleration) * p.m3);
    for j in ELBOW_COORDINATES {
        velocity_product[j] += dot(k.elbow.jacobian[j], k.elbow.bias_acceleration) * p.m2;
    }
    DynamicsTerms {
        mass_matrix: mass_matrix_from(model, &k),
        velocity_product,
        potential_gradient: potential_gradient_from(model, q, &k),
        structural_damping: structural_damping_from(model, qd, &k),
    }
}

/// γ K_el(θ3) δ̇ (or the modal damping's C δ̇): the elastic force law of [`deflection_rows`] applied to the
/// deflection rates, with the rates' φ2 and moment from ∂φ2/∂δ (which does
/// not depend on δ) and the moment identity M = K22 φ2 + K23ᵀ δ2.
#[inline]
fn structural_damping_from<T: Scalar>(model: &Model, qd: &[T; DOF], k: &ArmKinematics<T>) -> [T; 4] {
    let p = &model.params;
    let rates = [qd[3], qd[4], qd[5], qd[6]];
    if let Some(c) = &model.modal_damping_n_s_per_m {
        // Modal damping (eq 5.8): a constant C δ̇.
        return std::array::from_fn(|r| (0..4).fold(T::zero(), |sum, j| sum + rates[j] * c[r][j]));
    }
    let d_phi = [
        k.phi2_jacobian[3],
        k.phi2_jacobian[4],
        k.phi2_jacobian[5],
        k.phi2_jacobian[6],
    ];
    let phi: V3<T> = std::array::from_fn(|a| {
        d_phi[0][a] * rates[0] + d_phi[1][a] * rates[1] + d_phi[2][a] * rates[2] + d_phi[3][a] * rates[3]
    });
    let moment = [
        phi[0] * p.k2_torsion,
        phi[1] * p.k2_rotation + rates[1] * p.k2_coupling,
        phi[2] * p.k2_rotation - rates[0] * p.k2_coupling,
    ];
    deflection_rows(p, rates, phi, moment, &d_phi).map(|f| f * model.structural_damping_s)
}

/// ∂V/∂q alone (N·m on the joint rows, N on the deflection rows).
pub fn potential_gradient<T: Scalar>(model: &Model, q: &[T; DOF]) -> [T; DOF] {
    let k = kinematics::evaluate(model, q, &[T::zero(); DOF]);
    potential_gradient_from(model, q, &k)
}

#[inline]
fn potential_gradient_from<T: Scalar>(model: &Model, q: &[T; DOF], k: &ArmKinematics<T>) -> [T; DOF] {
    let p = &model.params;
    let elastic = elastic_gradient(p, q, k);
    // Gravity: m g ∂z/∂q with the height z = up · position in F2. The base
    // column up × p is horizontal, and of the elbow's columns only θ2 and δ2y
    // (e_y) have a vertical part.
    let mut gradient = elastic;
    for j in 1..DOF {
        gradient[j] += dot(k.tip.jacobian[j], k.up) * (p.g * p.m3);
    }
    gradient[1] += dot(k.elbow.jacobian[1], k.up) * (p.g * p.m2);
    gradient[3] += k.up[1] * (p.g * p.m2);
    gradient
}

/// D(q) = diag(I_m1, I_m2, I_m3, 0, 0, 0, 0) + Σ m Jᵀ J (eq 6.11).
pub fn mass_matrix<T: Scalar>(model: &Model, q: &[T; DOF]) -> [[T; DOF]; DOF] {
    let k = kinematics::evaluate(model, q, &[T::zero(); DOF]);
    mass_matrix_from(model, &k)
}

/// Coordinates that move the elbow mass (θ3, δ3y, δ3z do not).
const ELBOW_COORDINATES: [usize; 4] = [0, 1, 3, 4];

#[inline]
fn mass_matrix_from<T: Scalar>(model: &Model, k: &ArmKinematics<T>) -> [[T; DOF]; DOF] {
    let p = &model.params;
    let mut d = [[T::zero(); DOF]; DOF];
    for i in 0..DOF {
        for j in i..DOF {
            d[i][j] = dot(k.tip.jacobian[i], k.tip.jacobian[j]) * p.m3;
        }
    }
    for (a, &i) in ELBOW_COORDINATES.iter().enumerate() {
        for &j in &ELBOW_COORDINATES[a..] {
            d[i][j] += dot(k.elbow.jacobian[i], k.elbow.jacobian[j]) * p.m2;
        }
    }
    for (i, joint) in model.joints.iter().enumerate() {
        d[i][i] += T::from(joint.inertia_kg_m2);
    }
    for i in 0..DOF {
        for j in 0..i {
            d[i][j] = d[j][i];
        }
    }
    d
}

/// C(q, q̇) = Σ m J_wᵀ J̇_w, J_w the base-frame Jacobian (so C q̇ equals
/// [`DynamicsTerms::velocity_product`] and Ḋ − 2C is skew-symmetric).
/// For the adaptive inverse dynamics (Chapter 10); the simulator uses C q̇.
pub fn coriolis_matrix(model: &Model, q: &[f64; DOF], qd: &[f64; DOF]) -> Matrix7 {
    // Local Jacobian and its time derivative along q(t) = q + q̇ t, by dual numbers.
    let qt: [Dual64; DOF] = std::array::from_fn(|i| Dual64::new(q[i], qd[i]));
    let k = kinematics::evaluate(model, &qt, &[Dual64::from(0.0); DOF]);
    let p = &model.params;
    // Angular velocity of F2 (J̇_w = Q (ω× J + J̇) for J in F2).
    let (s2, c2) = q[1].sin_cos();
    let omega_f2 = [s2 * qd[0], c2 * qd[0], qd[1]];
    let mut c = Matrix7::zeros();
    for (m, mass) in [(p.m2, &k.elbow), (p.m3, &k.tip)] {
        let j: [V3<f64>; DOF] = mass.jacobian.map(|col| col.map(|x| x.re));
        let jdot: [V3<f64>; DOF] = std::array::from_fn(|col| {
            let d = mass.jacobian[col].map(|x| x.eps);
            kinematics::add(d, kinematics::cross(omega_f2, j[col]))
        });
        for r in 0..DOF {
            for s in 0..DOF {
                c[(r, s)] += m * dot(j[r], jdot[s]);
            }
        }
    }
    c
}

/// Elastic part of ∂V/∂q: K_el(θ3) δ on the deflection rows and M·∂φ2/∂θ3 on θ3.
fn elastic_gradient<T: Scalar>(p: &ModelParams, q: &[T; DOF], k: &ArmKinematics<T>) -> [T; DOF] {
    let deflection = [q[3], q[4], q[5], q[6]];
    let d_phi = [
        k.phi2_jacobian[3],
        k.phi2_jacobian[4],
        k.phi2_jacobian[5],
        k.phi2_jacobian[6],
    ];
    let rows = deflection_rows(p, deflection, k.phi2, k.elbow_moment, &d_phi);
    [
        T::zero(),
        T::zero(),
        dot(k.elbow_moment, k.phi2_jacobian[2]),
        rows[0],
        rows[1],
        rows[2],
        rows[3],
    ]
}

/// ∂E/∂δ = K_el(θ3) δ of the elastic energy E after the φ elimination; the
/// chain-rule part uses ∂E/∂φ2 = K23ᵀ δ2 + K22 φ2, which eq 6.24 makes M.
fn deflection_rows<T: Scalar>(
    p: &ModelParams,
    deflection: [T; 4],
    phi: V3<T>,
    moment: V3<T>,
    d_phi: &[V3<T>; 4],
) -> [T; 4] {
    let [d2y, d2z, d3y, d3z] = deflection;
    [
        d2y * p.k2_bending - phi[2] * p.k2_coupling + dot(moment, d_phi[0]),
        d2z * p.k2_bending + phi[1] * p.k2_coupling + dot(moment, d_phi[1]),
        d3y * p.k3_tip + dot(moment, d_phi[2]),
        d3z * p.k3_tip + dot(moment, d_phi[3]),
    ]
}

/// Potential energy V(q) of eq 6.12 with physical gravity (J): elastic energy
/// of both links after the φ elimination plus m g z of both masses.
pub fn potential_energy<T: Scalar>(model: &Model, q: &[T; DOF]) -> T {
    let p = &model.params;
    let k = kinematics::evaluate(model, q, &[T::zero(); DOF]);
    let [d2y, d2z, d3y, d3z] = [q[3], q[4], q[5], q[6]];
    let phi = k.phi2;
    let half = T::from(0.5);
    let link2 = (d2y * d2y + d2z * d2z) * half * p.k2_bending
        + (d2z * phi[1] - d2y * phi[2]) * p.k2_coupling
        + phi[0] * phi[0] * half * p.k2_torsion
        + (phi[1] * phi[1] + phi[2] * phi[2]) * half * p.k2_rotation;
    let link3 = (d3y * d3y + d3z * d3z) * half * p.k3_tip;
    let height = dot(k.up, k.elbow.position) * p.m2 + dot(k.up, k.tip.position) * p.m3;
    link2 + link3 + height * p.g
}

/// Kinetic energy ½ q̇ᵀ D q̇ (eq 6.11), J.
pub fn kinetic_energy(model: &Model, q: &[f64; DOF], qd: &[f64; DOF]) -> f64 {
    let d = Matrix7::from(mass_matrix(model, q));
    let v = Vector7::from(*qd);
    0.5 * v.dot(&(d * v))
}

/// K_el(θ3): Hessian of the elastic energy over δ = [δ2y, δ2z, δ3y, δ3z]
/// (N/m). Used for the stiffness-proportional structural damping of eq 4.11.
pub fn elastic_stiffness(model: &Model, theta3: f64) -> Matrix4 {
    // The elastic force is linear in δ: its columns are its values at unit deflections.
    let mut k = Matrix4::zeros();
    for col in 0..4 {
        let mut unit = [0.0; 4];
        unit[col] = 1.0;
        let f = elastic_deflection_force(&model.params, theta3, unit);
        for row in 0..4 {
            k[(row, col)] = f[row];
        }
    }
    k
}

/// K_el(θ3) δ for any δ (or δ̇), without the rest of the kinematics.
fn elastic_deflection_force(p: &ModelParams, theta3: f64, deflection: [f64; 4]) -> [f64; 4] {
    let (s3, c3) = theta3.sin_cos();
    let r = kinematics::elbow_rotation(p, s3, c3, deflection);
    deflection_rows(p, deflection, r.phi, r.moment, &r.d_phi_d_deflection)
}

/// Hessian of V over the deflections at fixed joint angles, and the gradient at δ = 0.
/// V is exactly quadratic in δ for fixed θ (docs/conventions.md §3), so these
/// two determine it.
pub(crate) fn deflection_quadratic(model: &Model, theta: &[f64; 3]) -> (Matrix4, SVector<f64, 4>) {
    let grad_at = |delta: [f64; 4]| {
        let q = [
            theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
        ];
        let g = potential_gradient(model, &q);
        SVector::<f64, 4>::from_fn(|i, _| g[3 + i])
    };
    let g0 = grad_at([0.0; 4]);
    let mut h = Matrix4::zeros();
    for col in 0..4 {
        let mut e = [0.0; 4];
        e[col] = 1.0;
        h.set_column(col, &(grad_at(e) - g0));
    }
    (0.5 * (h + h.transpose()), g0)
}

/// Static deflections [δ2y, δ2z, δ3y, δ3z] (m) under gravity with the joints
/// held at `theta` (∂V/∂δ = 0); `None` if the deflection stiffness is singular.
pub fn static_deflection(model: &Model, theta: &[f64; 3]) -> Option<[f64; 4]> {
    let (h, g0) = deflection_quadratic(model, theta);
    let delta = h.cholesky()?.solve(&(-g0));
    Some([delta[0], delta[1], delta[2], delta[3]])
}

/// Natural frequencies (rad/s, ascending) of the joint-locked arm about its
/// static equilibrium at `theta`: the zeros of §4.5, the "locked" modes of Table 6.2.
/// Empty when there is no equilibrium or the deflection mass matrix is not
/// positive definite; an error when the eigenvalue iteration does not converge.
pub fn locked_natural_frequencies_rad_s(model: &Model, theta: &[f64; 3]) -> Result<Vec<f64>, EigenError> {
    Ok(locked_modes(model, theta)?.map_or_else(Vec::new, |modes| modes.frequencies_rad_s.to_vec()))
}

/// The undamped joint-locked modes about the static equilibrium at `theta`.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedModes {
    /// ω_i (rad/s), ascending.
    pub frequencies_rad_s: [f64; 4],
    /// Mass-normalised shapes over [δ2y, δ2z, δ3y, δ3z] (columns, ψᵀ M ψ = I).
    pub shapes: Matrix4,
    /// The deflection block M of the mass matrix there.
    pub mass: Matrix4,
}

/// [`locked_natural_frequencies_rad_s`] with the shapes: H ψ = ω² M ψ solved
/// as the symmetric L⁻¹ H L⁻ᵀ y = ω² y (M = L Lᵀ), ψ = L⁻ᵀ y. `None` when
/// there is no equilibrium or M is not positive definite.
pub fn locked_modes(model: &Model, theta: &[f64; 3]) -> Result<Option<LockedModes>, EigenError> {
    let Some(delta) = static_deflection(model, theta) else {
        return Ok(None);
    };
    let (h, _) = deflection_quadratic(model, theta);
    let q = [
        theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
    ];
    let d = Matrix7::from(mass_matrix(model, &q));
    let m = d.fixed_view::<4, 4>(3, 3).into_owned();
    let Some(chol) = m.cholesky() else {
        return Ok(None);
    };
    // Symmetric form L⁻¹ H L⁻ᵀ of the generalised problem H φ = ω² M φ.
    // A triangular solve, not `try_inverse` (its determinant underflows on tiny masses).
    let Some(l_inv) = chol.l().solve_lower_triangular(&SMatrix::<f64, 4, 4>::identity()) else {
        return Ok(None);
    };
    let a = l_inv * h * l_inv.transpose();
    let a = nalgebra::DMatrix::from_fn(4, 4, |r, c| a[(r, c)]);
    let eigen = eigen::symmetric_eigen(&a, "the joint-locked arm's stiffness over mass")?;
    let mut order = [0, 1, 2, 3];
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
    let y = Matrix4::from_fn(|r, c| eigen.eigenvectors[(r, order[c])]);
    Ok(Some(LockedModes {
        frequencies_rad_s: order.map(|i| eigen.eigenvalues[i].max(0.0).sqrt()),
        shapes: l_inv.transpose() * y,
        mass: m,
    }))
}

/// Solves D q̈ = f with the joints marked `locked` held (q̈_i = 0); returns q̈
/// and, for each locked joint, the torque the lock must supply (N·m).
/// `None` when D is not positive definite (a diverged state).
pub fn solve_accelerations<T: Scalar>(
    mass_matrix: &[[T; DOF]; DOF],
    force: &[T; DOF],
    locked: [bool; 3],
) -> Option<([T; DOF], [T; 3])> {
    let zero = T::zero();
    let mut qdd = *force;
    let solved = if locked.iter().any(|l| *l) {
        // Replace each locked row and column by the identity: q̈_i = 0 decouples.
        let mut d = *mass_matrix;
        for i in (0..3).filter(|&i| locked[i]) {
            d[i] = [zero; DOF];
            for row in d.iter_mut() {
                row[i] = zero;
            }
            d[i][i] = T::one();
            qdd[i] = zero;
        }
        solve_spd7_in_place(&d, &mut qdd)
    } else {
        solve_spd7_in_place(mass_matrix, &mut qdd)
    };
    if !solved {
        return None;
    }
    let mut lock_torque = [zero; 3];
    for i in (0..3).filter(|&i| locked[i]) {
        lock_torque[i] = (0..DOF).map(|j| mass_matrix[i][j] * qdd[j]).sum::<T>() - force[i];
    }
    Some((qdd, lock_torque))
}

/// Which dissipative terms act (friction is the plant's business, §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Damping {
    /// Joint viscous damping b θ̇ (Table 5.7).
    pub viscous: bool,
    /// Structural damping γ K_el δ̇ (eq 4.11).
    pub structural: bool,
}

/// Generalised forces of eq 6.25 other than friction: [τ; 0] − C q̇ − ∂V/∂q − damping.
#[inline]
pub fn applied_forces<T: Scalar>(
    model: &Model,
    terms: &DynamicsTerms<T>,
    qd: &[T; DOF],
    joint_torque_n_m: &[T; 3],
    damping: Damping,
) -> [T; DOF] {
    let mut force: [T; DOF] =
        std::array::from_fn(|i| -terms.velocity_product[i] - terms.potential_gradient[i]);
    for i in 0..3 {
        force[i] += joint_torque_n_m[i];
        if damping.viscous {
            force[i] -= qd[i] * model.joints[i].viscous_damping_n_m_s_per_rad;
        }
    }
    if damping.structural {
        for r in 0..4 {
            force[3 + r] -= terms.structural_damping[r];
        }
    }
    force
}

/// q̈ of the smooth model (no joint friction) for given joint torques: what
/// linearisation differentiates. `None` if D is not positive definite.
pub fn forward_dynamics<T: Scalar>(
    model: &Model,
    q: &[T; DOF],
    qd: &[T; DOF],
    joint_torque_n_m: &[T; 3],
    damping: Damping,
) -> Option<[T; DOF]> {
    let t = terms(model, q, qd);
    let force = applied_forces(model, &t, qd, joint_torque_n_m, damping);
    solve_accelerations(&t.mass_matrix, &force, [false; 3]).map(|(qdd, _)| qdd)
}
