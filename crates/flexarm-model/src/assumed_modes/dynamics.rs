//! Equations of motion (eq 4.45 with eqs 4.47 and 4.48):
//!
//! D(q) q̈ + C(q, q̇) q̇ + ∂V/∂q + C_d q̇ = B τ,
//!
//! in the particle (Kane) form of Lagrange's equations over the bodies of the
//! model (Gauss points of the distributed mass, lumped bodies, rigid links),
//! each with mass m, inertia I_w = R I Rᵀ and Jacobians J_v, J_ω:
//!
//! - D = Σ (m J_vᵀ J_v + J_ωᵀ I_w J_ω) + diag(I_own) (eqs 4.35, 4.36 and 4.37; I_own
//!   the motor and hub inertias that see only their own rate, eq 4.35);
//! - C q̇ = Σ J_vᵀ m J̇_v q̇ + J_ωᵀ (I_w J̇_ω q̇ + ω × I_w ω), and the factor
//!   C = Σ m J_vᵀ J̇_v + J_ωᵀ I_w J̇_ω + J_ωᵀ [ω]× I_w J_ω, for which Ḋ − 2C is
//!   skew-symmetric;
//! - ∂V/∂q = Σ m g J_vᵀ e_z + K q (gravity along −z, eq 4.39; strain energy
//!   eq 4.40 and the drive springs of eq 4.48);
//! - C_d: joint viscous damping and γ K (eq 4.11).

use crate::assumed_modes::distributed::{PointSums, add_distributed, add_link_sums};
use crate::assumed_modes::kinematics::{
    Frame, Scalar, V3, add, cross, dot, move_by_offset, move_to_body, visit_bodies, walk_links,
};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel, Body, FrameBuffers, Link, Scratch};
use crate::spd_solve::ldl_solve_in_place;
use nalgebra::{DMatrix, DVector, DVectorView};
use num_dual::Dual64;
use thiserror::Error;

/// Why a dynamics call could not be evaluated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DynamicsError {
    #[error("{what}: expected {expected} values, got {got}")]
    WrongLength {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("singular mass matrix at coordinate {coordinate}")]
    SingularMassMatrix { coordinate: String },
}

pub(crate) fn check_length(what: &'static str, values: &[f64], expected: usize) -> Result<(), DynamicsError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(DynamicsError::WrongLength {
            what,
            expected,
            got: values.len(),
        })
    }
}

/// I_w = R I Rᵀ for a body's frame.
fn world_inertia<T: Scalar>(frame: &Frame<T>, body: &Body) -> [V3<T>; 3] {
    let r = &frame.rotation;
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let mut s = T::zero();
            for a in 0..3 {
                for b in 0..3 {
                    let ib = body.inertia_kg_m2[a][b];
                    if ib != 0.0 {
                        s += r[a][i] * r[b][j] * ib;
                    }
                }
            }
            s
        })
    })
}

fn times<T: Scalar>(m: &[V3<T>; 3], v: V3<T>) -> V3<T> {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

fn has_inertia(body: &Body) -> bool {
    body.inertia_kg_m2 != [[0.0; 3]; 3]
}

/// Where [`terms_into`] writes: D (column-major n × n, upper triangle during
/// the assembly), C q̇ and ∂V/∂q; with `inertial` false only ∂V/∂q (the
/// static solvers' need: the walk without the mass matrix's assembly), D
/// and C q̇ left as they were.
pub(crate) struct TermsOut<'a, T> {
    pub(crate) mass_matrix: &'a mut [T],
    pub(crate) velocity_product: &'a mut [T],
    pub(crate) potential_gradient: &'a mut [T],
    pub(crate) inertial: bool,
}

/// D, C q̇ and ∂V/∂q at (q, q̇), in any scalar: per link, its distributed
/// mass through its mass moments, its lumped bodies and its polar inertia
/// each for the link's own coordinates and into the link's sums, which then
/// enter the coordinates before the link's own once (`distributed` module).
pub(crate) fn terms_into<T: Scalar>(
    model: &AssumedModesModel,
    q: &[T],
    qd: &[T],
    frames: &mut FrameBuffers<T>,
    scratch: &mut Scratch<T>,
    out: TermsOut<'_, T>,
) {
    let n = model.coordinate_count();
    let g = model.gravity_m_s2;
    let inertial = out.inertial;
    if inertial {
        out.mass_matrix.fill(T::zero());
        out.velocity_product.fill(T::zero());
    }
    out.potential_gradient.fill(T::zero());
    let mut out = out;
    walk_links(model, q, qd, frames, |link, frames| {
        let mut sums = if link.mass_points.is_empty() {
            PointSums::zero()
        } else {
            add_distributed(n, g, link, &frames.chain, q, qd, scratch, &mut out)
        };
        for body in &link.bodies {
            let frame = if body.at_tip && body.offset_m == [0.0; 3] {
                &frames.tip
            } else if body.at_tip {
                frames.body.copy_from(&frames.tip, &link.active);
                move_by_offset(&mut frames.body, link, body);
                &frames.body
            } else {
                frames.body.copy_from(&frames.chain, &link.active);
                move_to_body(&mut frames.body, link, body, q, qd);
                &frames.body
            };
            add_body(
                n,
                g,
                link,
                body,
                &frames.chain,
                frame,
                &mut sums,
                scratch,
                &mut out,
            );
        }
        if let Some(torsion) = link.torsion.filter(|_| inertial && !link.polar_points.is_empty()) {
            add_polar(n, link, torsion, &frames.chain, qd, &mut sums, scratch, &mut out);
        }
        add_link_sums(n, g, link, &frames.chain, &sums, scratch, &mut out);
    });
    let TermsOut {
        mass_matrix,
        potential_gradient,
        ..
    } = out;
    if inertial {
        for a in 0..n {
            mass_matrix[a + a * n] += model.own_inertia_kg_m2[a];
            for b in 0..a {
                mass_matrix[a + b * n] = mass_matrix[b + a * n];
            }
        }
    }
    for &(a, b, k) in &model.stiffness_entries {
        potential_gradient[a] += q[b] * k;
    }
}

/// The link's own coordinates (bending y, bending z, torsion): the last of
/// its active ones.
fn own_coordinates(link: &Link) -> &[usize] {
    let count = link.modes_y.len() + link.modes_z.len() + usize::from(link.torsion.is_some());
    &link.active[link.active.len() - count..]
}

/// One lumped body at ρ from its link's joint frame `root`, with mass m,
/// I_w = Σ d (R l)(R l)ᵀ over its rank-one inertia terms, and its frame's
/// Jacobians J_v, J_ω, angular velocity ω and bias accelerations a, α:
/// - into the link's sums, for the coordinates before the link's own:
///   M += m, S += m ρ, J += I_w + m (|ρ|² I − ρ ρᵀ), Σ m a += m a,
///   Σ m ρ × a + torques += ρ × m a + I_w α + ω × I_w ω;
/// - the own columns F_i += m J_vi, N_i += ρ × m J_vi + I_w J_ωi;
/// - for own coordinates i, j: D_ij += m J_vi·J_vj + J_ωiᵀ I_w J_ωj,
///   C q̇_i += J_vi·m a + J_ωi·(I_w α + ω × I_w ω), ∂V/∂q_i += m g J_vi·e_z.
#[allow(clippy::too_many_arguments)]
fn add_body<T: Scalar>(
    n: usize,
    g: f64,
    link: &Link,
    body: &Body,
    root: &Frame<T>,
    frame: &Frame<T>,
    sums: &mut PointSums<T>,
    scratch: &mut Scratch<T>,
    out: &mut TermsOut<'_, T>,
) {
    let m = body.mass_kg;
    let (jv, jw) = (&frame.linear_jacobian, &frame.angular_jacobian);
    let rho: V3<T> = std::array::from_fn(|r| frame.position[r] - root.position[r]);
    let weighted = rho.map(|x| x * m);
    sums.mass += m;
    sums.first = add(sums.first, weighted);
    let own = own_coordinates(link);
    if !out.inertial {
        for &k in own {
            out.potential_gradient[k] += jv[k][2] * (m * g);
        }
        return;
    }
    let w = frame.angular_velocity;
    let zero = [T::zero(); 3];
    let mut iw = [zero; 3];
    for &(axis, d) in &body.principal_axes {
        let u = frame.to_base(axis.map(T::from));
        for r in 0..3 {
            for c in 0..3 {
                iw[r][c] += u[r] * u[c] * d;
            }
        }
    }
    let times = |v: V3<T>| [dot(iw[0], v), dot(iw[1], v), dot(iw[2], v)];
    let rotary = !body.principal_axes.is_empty();
    let torque = if rotary {
        add(times(frame.angular_bias), cross(w, times(w)))
    } else {
        zero
    };
    let force = frame.linear_bias.map(|x| x * m);
    let squared = dot(weighted, rho);
    for r in 0..3 {
        for c in 0..3 {
            sums.inertia[r][c] += iw[r][c] - weighted[r] * rho[c];
        }
        sums.inertia[r][r] += squared;
    }
    sums.force = add(sums.force, force);
    sums.moment = add(sums.moment, add(cross(rho, force), torque));
    for &k in own {
        scratch.moment_columns[k] = jv[k].map(|x| x * m);
        scratch.inertia_columns[k] = if rotary { times(jw[k]) } else { zero };
    }
    for (ik, &k) in own.iter().enumerate() {
        let (column, jwk) = (scratch.moment_columns[k], jw[k]);
        for &l in &own[ik..] {
            out.mass_matrix[k + l * n] += dot(column, jv[l]) + dot(jwk, scratch.inertia_columns[l]);
        }
        out.velocity_product[k] += dot(jv[k], force) + dot(jwk, torque);
        out.potential_gradient[k] += jv[k][2] * (m * g);
        scratch.mode_force[k] = add(scratch.mode_force[k], column);
        scratch.mode_moment[k] = add(
            scratch.mode_moment[k],
            add(cross(rho, column), scratch.inertia_columns[k]),
        );
    }
}

/// A link's distributed polar inertia: points of inertia I_k about the
/// joint frame's x axis e, turned by their twist t_k p_x, so ω_k = ω + e t_k ṗ_x.
/// With the moments I0 = Σ I_k, I1 = Σ I_k t_k, I2 = Σ I_k t_k²: J += I0 e eᵀ,
/// Σ torques += I0 e (e·J̇_ω q̇) + (ω × e) (I0 e·ω + I1 ṗ_x) and N_x += I1 e
/// in the link's sums (D_ax = I1 e·J_ωa), D_xx += I2, C q̇_x += I1 (e·J̇_ω q̇).
#[allow(clippy::too_many_arguments)]
fn add_polar<T: Scalar>(
    n: usize,
    link: &Link,
    torsion: usize,
    root: &Frame<T>,
    qd: &[T],
    sums: &mut PointSums<T>,
    scratch: &mut Scratch<T>,
    out: &mut TermsOut<'_, T>,
) {
    let [i0, i1, i2] = link.polar_moments;
    let e = root.rotation[0];
    let w = root.angular_velocity;
    let (along_bias, along_w, w_cross_e) = (dot(e, root.angular_bias), dot(e, w), cross(w, e));
    let spin = along_w * i0 + qd[torsion] * i1;
    for r in 0..3 {
        for c in 0..3 {
            sums.inertia[r][c] += e[r] * e[c] * i0;
        }
    }
    sums.moment = add(
        sums.moment,
        add(e.map(|x| x * (along_bias * i0)), w_cross_e.map(|x| x * spin)),
    );
    scratch.mode_moment[torsion] = add(scratch.mode_moment[torsion], e.map(|x| x * i1));
    out.mass_matrix[torsion + torsion * n] += T::from(i2);
    out.velocity_product[torsion] += along_bias * i1;
}

/// Fills `data.mass_matrix`, `data.velocity_product` and
/// `data.potential_gradient` at (q, q̇). Lengths are the caller's to check.
pub(crate) fn evaluate_terms(model: &AssumedModesModel, data: &mut AssumedModesData, q: &[f64], qd: &[f64]) {
    terms_into(
        model,
        q,
        qd,
        &mut data.frames,
        &mut data.scratch,
        TermsOut {
            mass_matrix: data.mass_matrix.as_mut_slice(),
            velocity_product: data.velocity_product.as_mut_slice(),
            potential_gradient: data.potential_gradient.as_mut_slice(),
            inertial: true,
        },
    );
}

/// Fills `data.potential_gradient` alone at q (`zero`: n zero rates).
/// Lengths are the caller's to check.
pub(crate) fn evaluate_potential_gradient(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    q: &[f64],
    zero: &[f64],
) {
    terms_into(
        model,
        q,
        zero,
        &mut data.frames,
        &mut data.scratch,
        TermsOut {
            mass_matrix: data.mass_matrix.as_mut_slice(),
            velocity_product: data.velocity_product.as_mut_slice(),
            potential_gradient: data.potential_gradient.as_mut_slice(),
            inertial: false,
        },
    );
}

/// D(q), C(q, q̇) q̇ and ∂V/∂q, left in `data`.
pub fn dynamics_terms(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    evaluate_terms(model, data, q, qd);
    Ok(())
}

/// Forward dynamics q̈ = D⁻¹ (B τ − C q̇ − ∂V/∂q − C_d q̇) with an LDLᵀ
/// solve in the workspace (eq 4.46); the result is also in `data.acceleration`.
/// Allocates nothing.
pub fn forward_dynamics<'a>(
    model: &AssumedModesModel,
    data: &'a mut AssumedModesData,
    q: &[f64],
    qd: &[f64],
    torque_n_m: &[f64],
) -> Result<&'a DVector<f64>, DynamicsError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    check_length("τ", torque_n_m, model.joint_count)?;
    evaluate_terms(model, data, q, qd);
    let rhs = &mut data.acceleration;
    rhs.copy_from(&data.velocity_product);
    *rhs += &data.potential_gradient;
    rhs.gemv(
        1.0,
        &model.input,
        &DVectorView::from_slice(torque_n_m, model.joint_count),
        -1.0,
    );
    for &(a, b, c) in &model.damping_entries {
        rhs[a] -= c * qd[b];
    }
    data.factor.copy_from(&data.mass_matrix);
    let scale = (0..n).map(|i| data.mass_matrix[(i, i)].abs()).fold(0.0, f64::max);
    // D is symmetric: its storage by columns is its storage by rows.
    ldl_solve_in_place(
        data.factor.as_mut_slice(),
        n,
        data.acceleration.as_mut_slice(),
        1e-13 * scale,
    )
    .map_err(|pivot| DynamicsError::SingularMassMatrix {
        coordinate: model.coordinate_names[pivot].clone(),
    })?;
    Ok(&data.acceleration)
}

/// The factor C(q, q̇) with Ḋ − 2C skew-symmetric (the adaptive controllers'
/// property), from J and J̇ (dual numbers along q̇).
pub fn coriolis_matrix(
    model: &AssumedModesModel,
    q: &[f64],
    qd: &[f64],
) -> Result<DMatrix<f64>, DynamicsError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    let qq: Vec<Dual64> = q.iter().zip(qd).map(|(&x, &v)| Dual64::new(x, v)).collect();
    let vv: Vec<Dual64> = qd.iter().map(|&v| Dual64::from(v)).collect();
    let mut frames = FrameBuffers::<Dual64>::new(n);
    let mut c = DMatrix::zeros(n, n);
    visit_bodies(model, &qq, &vv, &mut frames, |link, body, frame| {
        let m = body.mass_kg;
        let re = |v: V3<Dual64>| v.map(|x| x.re);
        let eps = |v: V3<Dual64>| v.map(|x| x.eps);
        let iw = has_inertia(body).then(|| world_inertia(frame, body).map(re));
        let w = re(frame.angular_velocity);
        for &a in &link.active {
            let (jva, jwa) = (re(frame.linear_jacobian[a]), re(frame.angular_jacobian[a]));
            for &b in &link.active {
                let mut value = m * dot(jva, eps(frame.linear_jacobian[b]));
                if let Some(iw) = &iw {
                    let jwb = re(frame.angular_jacobian[b]);
                    value += dot(jwa, times(iw, eps(frame.angular_jacobian[b])));
                    value += dot(jwa, cross(w, times(iw, jwb)));
                }
                c[(a, b)] += value;
            }
        }
    });
    Ok(c)
}

/// Kinetic energy ½ q̇ᵀ D q̇ summed body by body, ½ Σ (m |v|² + ωᵀ I_w ω)
/// + ½ Σ I_own q̇² (eqs 4.35, 4.36, 4.37 and 4.38), in any scalar.
pub fn kinetic_energy<T: Scalar>(model: &AssumedModesModel, q: &[T], qd: &[T]) -> T {
    let mut frames = FrameBuffers::<T>::new(model.coordinate_count());
    let mut energy = T::zero();
    visit_bodies(model, q, qd, &mut frames, |_, body, frame| {
        let v = frame.velocity;
        energy += dot(v, v) * (0.5 * body.mass_kg);
        if has_inertia(body) {
            let w = frame.angular_velocity;
            energy += dot(w, times(&world_inertia(frame, body), w)) * 0.5;
        }
    });
    for (k, &inertia) in model.own_inertia_kg_m2.iter().enumerate() {
        energy += qd[k] * qd[k] * (0.5 * inertia);
    }
    energy
}

/// Potential energy Σ m g z + ½ qᵀ K q (eqs 4.39, 4.40 and 4.41), in any scalar.
pub fn potential_energy<T: Scalar>(model: &AssumedModesModel, q: &[T]) -> T {
    let n = model.coordinate_count();
    let zero = vec![T::zero(); n];
    let mut frames = FrameBuffers::<T>::new(n);
    let mut energy = T::zero();
    visit_bodies(model, q, &zero, &mut frames, |_, body, frame| {
        energy += frame.position[2] * (body.mass_kg * model.gravity_m_s2);
    });
    for &(a, b, k) in &model.stiffness_entries {
        energy += q[a] * q[b] * (0.5 * k);
    }
    energy
}

/// ∂²V/∂q² (gravity and elastic), exact: each column is the derivative of
/// ∂V/∂q along a unit direction by dual numbers.
pub fn potential_hessian(model: &AssumedModesModel, q: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    let mut frames = FrameBuffers::<Dual64>::new(n);
    let mut scratch = Scratch::<Dual64>::new(n);
    let (mut d, mut h, mut g) = (
        vec![Dual64::from(0.0); n * n],
        vec![Dual64::from(0.0); n],
        vec![Dual64::from(0.0); n],
    );
    let zero = vec![Dual64::from(0.0); n];
    let mut hessian = DMatrix::zeros(n, n);
    for k in 0..n {
        let qq: Vec<Dual64> = (0..n)
            .map(|i| Dual64::new(q[i], if i == k { 1.0 } else { 0.0 }))
            .collect();
        let out = TermsOut {
            mass_matrix: &mut d,
            velocity_product: &mut h,
            potential_gradient: &mut g,
            inertial: false,
        };
        terms_into(model, &qq, &zero, &mut frames, &mut scratch, out);
        for i in 0..n {
            hessian[(i, k)] = g[i].eps;
        }
    }
    Ok(0.5 * (&hessian + hessian.transpose()))
}

/// Kinetic and potential energy at (q, q̇), J.
pub fn energy(model: &AssumedModesModel, q: &[f64], qd: &[f64]) -> Result<(f64, f64), DynamicsError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    Ok((kinetic_energy(model, q, qd), potential_energy(model, q)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assumed_modes::{compile, thesis_high_order, thesis_layout, thesis_sized_layout};

    /// The walk without the mass matrix's assembly gives the full
    /// evaluation's ∂V/∂q exactly, with and without geometric stiffening.
    #[test]
    fn the_potential_gradient_alone_is_the_full_one() {
        let mut stiffened = thesis_sized_layout(2, true);
        stiffened.geometric_stiffening = true;
        for spec in [thesis_high_order(), thesis_layout(&stiffened)] {
            let model = compile(&spec).unwrap();
            let n = model.coordinate_count();
            let (mut full, mut alone) = (AssumedModesData::new(&model), AssumedModesData::new(&model));
            let zero = vec![0.0; n];
            for shift in [0.0, 0.4, -0.9] {
                let q: Vec<f64> = (0..n).map(|i| shift + 0.3 - 0.011 * i as f64).collect();
                evaluate_terms(&model, &mut full, &q, &zero);
                evaluate_potential_gradient(&model, &mut alone, &q, &zero);
                assert_eq!(full.potential_gradient, alone.potential_gradient);
            }
        }
    }
}
