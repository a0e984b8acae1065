//! A link's distributed mass (eq 4.37) in the mass matrix, the velocity
//! product and the gravity forces, through its mass moments.
//!
//! The Gauss points r_k = r + ρ_k, ρ_k = R d_k, of a link are not visited one
//! coordinate pair at a time: their sums (M = Σ m_k, S = Σ m_k ρ_k,
//! J = Σ m_k (|ρ_k|² I − ρ_k ρ_kᵀ), Σ m_k a_k, Σ m_k ρ_k × a_k with a_k the
//! points' bias accelerations, and per own mode Σ m ψ, Σ m ψ ρ, Σ m ψ a) are
//! gathered first and enter D as for one rigid body plus the modal terms
//! ([`add_distributed`]), so a point costs the same however many coordinates
//! the arm has. The link's lumped bodies and polar inertia add to the same
//! sums, which enter the coordinates before the link's own once
//! ([`add_link_sums`]).
//!
//! Two gathers give the same sums:
//! - without geometric stiffening d_k = [x_k, Σψ_yi p_yi, Σψ_zi p_zi] is
//!   linear in p, so every sum is a contraction of the link's constant
//!   [`MassMoments`] with p and ṗ ([`gather_moments`]): no loop over points;
//! - with stiffening the axial foreshortening makes d_k quadratic in p, and
//!   the points are summed one by one ([`gather_points`]).

use crate::assumed_modes::dynamics::TermsOut;
use crate::assumed_modes::kinematics::{Frame, Scalar, V3, add, cross, dot, mode_columns, station_offset};
use crate::assumed_modes::model::{Link, MassMoments, Scratch};
use std::ops::Range;

/// Sums over a link's Gauss points in base-frame coordinates. The per-mode
/// sums sit in the scratch: `mode_sums[k] = [Σ m ψ_k, Σ m u_k]`,
/// `mode_force[k] = Σ m ψ_k ρ`, `mode_moment[k] = Σ m ψ_k a`, and with
/// stiffening `moment_columns[k] = Σ m u_k ρ`, `inertia_columns[k] = Σ m u_k a`
/// (u_k the axial part of the point's own column).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointSums<T> {
    /// M = Σ m.
    pub(crate) mass: f64,
    /// S = Σ m ρ.
    pub(crate) first: V3<T>,
    /// J = Σ m (|ρ|² I − ρ ρᵀ), by rows.
    pub(crate) inertia: [V3<T>; 3],
    /// Σ m a.
    pub(crate) force: V3<T>,
    /// Σ m ρ × a.
    pub(crate) moment: V3<T>,
}

/// The own bending coordinates of a link (y modes, then z modes).
fn own_modes(link: &Link) -> Range<usize> {
    link.modes_y.start..link.modes_z.end
}

fn scaled<T: Scalar>(a: V3<T>, s: T) -> V3<T> {
    a.map(|x| x * s)
}

/// J = tr(P) I − P for P = Σ m ρ ρᵀ given by its upper triangle.
fn inertia_of<T: Scalar>(second: &[V3<T>; 3]) -> [V3<T>; 3] {
    let trace = second[0][0] + second[1][1] + second[2][2];
    [
        [trace - second[0][0], -second[0][1], -second[0][2]],
        [-second[0][1], trace - second[1][1], -second[1][2]],
        [-second[0][2], -second[1][2], trace - second[2][2]],
    ]
}

/// The sums of a link without geometric stiffening from its mass moments.
/// With the local sums v_i = Σ m ψ_i d = [Σmxψ_i, Σ_j G_ij p_j (y), Σ_j G_ij p_j (z)]
/// and w_i = Σ m ψ_i ḋ (the same with ṗ, no axial part), G_ij = Σ m ψ_i ψ_j:
/// S = R [Σmx, Σ_y (Σmψ_i) p_i, Σ_z (Σmψ_i) p_i], Ṡ = Σ m ρ̇ likewise with ṗ,
/// Σ m ρρᵀ = R Q Rᵀ with Q = Σ m d dᵀ, and, the points' bias accelerations
/// being a_k = a₀ + α × ρ_k + ω × (ω × ρ_k) + 2 ω × ρ̇_k:
/// - Σ m a = M a₀ + α × S + ω × (ω × S) + 2 ω × Ṡ;
/// - Σ m ρ × a = S × a₀ + J α + ω × J ω + 2 (ω tr P − Σ m ρ̇ (ρ·ω)),
///   P = Σ m d ḋᵀ;
/// - Σ m ψ_i ρ = R v_i, Σ m ψ_i a = (Σmψ_i) a₀ + α × R v_i + ω × (ω × R v_i) + 2 ω × R w_i.
pub(crate) fn gather_moments<T: Scalar>(
    link: &Link,
    root: &Frame<T>,
    q: &[T],
    qd: &[T],
    scratch: &mut Scratch<T>,
) -> PointSums<T> {
    let moments: &MassMoments = &link.mass_moments;
    let own = own_modes(link);
    let count = own.len();
    let y_count = link.modes_y.len();
    let zero = [T::zero(); 3];
    let (mut s_local, mut rate_local) = ([T::from(moments.first_m), T::zero(), T::zero()], zero);
    // Q = Σ m d dᵀ (upper triangle) and P = Σ m d ḋᵀ (its first column is zero).
    let mut q_local = [zero; 3];
    q_local[0][0] = T::from(moments.second_m2);
    let mut p_local = [zero; 3];
    for (i, k) in own.clone().enumerate() {
        let axis = if i < y_count { 1 } else { 2 };
        let row = &moments.shape_products[i * count..(i + 1) * count];
        let (mut v, mut w) = ([T::from(moments.shape_x[i]), T::zero(), T::zero()], zero);
        for (j, kj) in own.clone().enumerate() {
            let along = if j < y_count { 1 } else { 2 };
            v[along] += q[kj] * row[j];
            w[along] += qd[kj] * row[j];
        }
        let (p, pd) = (q[k], qd[k]);
        s_local[axis] += p * moments.shape[i];
        rate_local[axis] += pd * moments.shape[i];
        q_local[0][axis] += p * moments.shape_x[i];
        for c in axis..3 {
            q_local[axis][c] += p * v[c];
        }
        for r in 0..3 {
            p_local[r][axis] += pd * v[r];
        }
        scratch.mode_sums[k] = [T::from(moments.shape[i]), T::zero()];
        scratch.mode_force[k] = v;
        scratch.mode_moment[k] = w;
    }
    let r = &root.rotation;
    let (w, alpha, a0) = (root.angular_velocity, root.angular_bias, root.linear_bias);
    let first = root.to_base(s_local);
    let rate = root.to_base(rate_local);
    // R Q Rᵀ by its upper triangle, through the columns of R Q.
    let full = |c: usize, d: usize| if c <= d { q_local[c][d] } else { q_local[d][c] };
    let rq: [V3<T>; 3] = std::array::from_fn(|d| root.to_base([full(0, d), full(1, d), full(2, d)]));
    let mut second = [zero; 3];
    for a in 0..3 {
        for b in a..3 {
            second[a][b] = rq[0][a] * r[0][b] + rq[1][a] * r[1][b] + rq[2][a] * r[2][b];
        }
    }
    let inertia = inertia_of(&second);
    let times = |v: V3<T>| [dot(inertia[0], v), dot(inertia[1], v), dot(inertia[2], v)];
    let force = add(
        add(scaled(a0, T::from(moments.mass_kg)), cross(alpha, first)),
        add(cross(w, cross(w, first)), scaled(cross(w, rate), T::from(2.0))),
    );
    // Σ m ρ̇ (ρ·ω) = R Pᵀ Rᵀ ω.
    let w_local = [dot(r[0], w), dot(r[1], w), dot(r[2], w)];
    let p_transpose_w = root.to_base(std::array::from_fn(|c| {
        p_local[0][c] * w_local[0] + p_local[1][c] * w_local[1] + p_local[2][c] * w_local[2]
    }));
    let trace = p_local[0][0] + p_local[1][1] + p_local[2][2];
    let coriolis = add(scaled(w, trace), p_transpose_w.map(|x| -x));
    let moment = add(
        add(cross(first, a0), times(alpha)),
        add(cross(w, times(w)), scaled(coriolis, T::from(2.0))),
    );
    for (i, k) in own.enumerate() {
        let psi_rho = root.to_base(scratch.mode_force[k]);
        let psi_rate = root.to_base(scratch.mode_moment[k]);
        scratch.mode_force[k] = psi_rho;
        scratch.mode_moment[k] = add(
            add(scaled(a0, T::from(moments.shape[i])), cross(alpha, psi_rho)),
            add(
                cross(w, cross(w, psi_rho)),
                scaled(cross(w, psi_rate), T::from(2.0)),
            ),
        );
    }
    PointSums {
        mass: moments.mass_kg,
        first,
        inertia,
        force,
        moment,
    }
}

/// The sums of a link point by point (any link; needed with geometric
/// stiffening). The foreshortening's own D_ij = Σ m u_i u_j goes straight
/// into `out`.
pub(crate) fn gather_points<T: Scalar>(
    n: usize,
    link: &Link,
    root: &Frame<T>,
    q: &[T],
    qd: &[T],
    scratch: &mut Scratch<T>,
    out: &mut TermsOut<'_, T>,
) -> PointSums<T> {
    let own = own_modes(link);
    let stiffening = link.geometric_stiffening;
    let zero = [T::zero(); 3];
    for k in own.clone() {
        scratch.mode_sums[k] = [T::zero(); 2];
        scratch.mode_force[k] = zero;
        scratch.mode_moment[k] = zero;
        scratch.moment_columns[k] = zero;
        scratch.inertia_columns[k] = zero;
    }
    let w = root.angular_velocity;
    let (mut mass, mut first, mut force, mut moment) = (0.0, zero, zero, zero);
    // Σ m ρ ρᵀ (upper triangle); J after the loop.
    let mut second = [zero; 3];
    for point in &link.mass_points {
        let m = point.mass_kg;
        let offset = station_offset(link, &point.station, q, qd);
        let rho = root.to_base(offset.d);
        let rho_rate = root.to_base(offset.rate);
        let mut acceleration = add(
            add(root.linear_bias, cross(root.angular_bias, rho)),
            add(cross(w, cross(w, rho)), cross(w, rho_rate).map(|x| x * 2.0)),
        );
        if stiffening {
            acceleration = add(acceleration, root.to_base(offset.bias));
        }
        let weighted = rho.map(|x| x * m);
        mass += m;
        first = add(first, weighted);
        force = add(force, acceleration.map(|x| x * m));
        moment = add(moment, cross(weighted, acceleration));
        for r in 0..3 {
            for c in r..3 {
                second[r][c] += weighted[r] * rho[c];
            }
        }
        mode_columns(link, &point.station, q, |k, _, psi, axial| {
            let sums = &mut scratch.mode_sums[k];
            sums[0] += T::from(psi * m);
            scratch.mode_force[k] = add(scratch.mode_force[k], weighted.map(|x| x * psi));
            scratch.mode_moment[k] = add(scratch.mode_moment[k], acceleration.map(|x| x * (psi * m)));
            if stiffening {
                let am = axial * m;
                sums[1] += am;
                scratch.moment_columns[k] = add(scratch.moment_columns[k], rho.map(|x| x * am));
                scratch.inertia_columns[k] = add(scratch.inertia_columns[k], acceleration.map(|x| x * am));
                scratch.projections[k] = axial;
            }
        });
        if stiffening && out.inertial {
            for i in own.clone() {
                for j in i..own.end {
                    out.mass_matrix[i + j * n] += scratch.projections[i] * scratch.projections[j] * m;
                }
            }
        }
    }
    PointSums {
        mass,
        first,
        inertia: inertia_of(&second),
        force,
        moment,
    }
}

/// A link's distributed mass: its [`PointSums`] for the coordinates before
/// the link's own (entered by [`add_link_sums`] together with the link's
/// other masses), and what involves the own bending coordinates. With the
/// points' own columns c_ki = R ∂d_k/∂p_i = ψ_ki e_i + u_ki e_x (e_i the
/// plane's axis, u_ki the axial part of the foreshortening):
/// - D_ij = Σ m_k c_ki·c_kj = ∫μψ_iψ_j (same plane) + Σ m_k u_ki u_kj;
/// - C q̇_i = Σ m_k c_ki·a_k, ∂V/∂q_i = g Σ m_k c_ki·e_z;
/// - the own columns Σ m_k c_ki and Σ m_k ρ_k × c_ki left in the scratch for
///   D_ai (`mode_force`, `mode_moment`; zero for the torsion, which moves no
///   point mass).
#[allow(clippy::too_many_arguments)]
pub(crate) fn add_distributed<T: Scalar>(
    n: usize,
    g: f64,
    link: &Link,
    root: &Frame<T>,
    q: &[T],
    qd: &[T],
    scratch: &mut Scratch<T>,
    out: &mut TermsOut<'_, T>,
) -> PointSums<T> {
    let stiffening = link.geometric_stiffening;
    let sums = if stiffening {
        gather_points(n, link, root, q, qd, scratch, out)
    } else {
        gather_moments(link, root, q, qd, scratch)
    };
    let own = own_modes(link);
    let (count, y_count) = (own.len(), link.modes_y.len());
    let products = &link.mass_moments.shape_products;
    for (i, ki) in own.clone().enumerate().filter(|_| out.inertial) {
        for (j, kj) in own.clone().enumerate().skip(i) {
            if (i < y_count) == (j < y_count) {
                out.mass_matrix[ki + kj * n] += T::from(products[i * count + j]);
            }
        }
    }
    // Columns of the own modes: Σ m c = e Σmψ + e_x Σmu, Σ m ρ × c =
    // (Σmψρ) × e + (Σmuρ) × e_x, Σ m c·a = e·Σmψa + e_x·Σmua.
    let ex = root.rotation[0];
    for (i, k) in own.enumerate() {
        let e = root.rotation[if i < y_count { 1 } else { 2 }];
        let [psi, axial] = scratch.mode_sums[k];
        let (psi_rho, psi_acc) = (scratch.mode_force[k], scratch.mode_moment[k]);
        let mut force_k = e.map(|x| x * psi);
        let mut moment_k = cross(psi_rho, e);
        let mut product = dot(e, psi_acc);
        if stiffening {
            force_k = add(force_k, ex.map(|x| x * axial));
            moment_k = add(moment_k, cross(scratch.moment_columns[k], ex));
            product += dot(ex, scratch.inertia_columns[k]);
        }
        if out.inertial {
            out.velocity_product[k] += product;
        }
        out.potential_gradient[k] += force_k[2] * g;
        scratch.mode_force[k] = force_k;
        scratch.mode_moment[k] = moment_k;
    }
    if let Some(torsion) = link.torsion {
        scratch.mode_force[torsion] = [T::zero(); 3];
        scratch.mode_moment[torsion] = [T::zero(); 3];
    }
    sums
}

impl<T: Scalar> PointSums<T> {
    /// No mass.
    pub(crate) fn zero() -> Self {
        let zero = [T::zero(); 3];
        PointSums {
            mass: 0.0,
            first: zero,
            inertia: [zero; 3],
            force: zero,
            moment: zero,
        }
    }
}

/// Everything a link carries (distributed mass, lumped bodies, polar
/// inertia), summed about its joint frame into `sums` and the own columns
/// F_i, N_i (`mode_force`, `mode_moment`), enters the coordinates a, b
/// before the link's own as one body would. With the joint frame's
/// Jacobians J_v, J_ω (a point at ρ moves with J_v + J_ω × ρ there):
/// - D_ab = M J_va·J_vb + J_va·(J_ωb × S) + J_vb·(J_ωa × S) + J_ωaᵀ J J_ωb,
///   D_ai = J_va·F_i + J_ωa·N_i;
/// - C q̇_a = J_va·Σ m a + J_ωa·(Σ m ρ × a + Σ torques);
/// - ∂V/∂q_a = g (M J_va + J_ωa × S)·e_z.
pub(crate) fn add_link_sums<T: Scalar>(
    n: usize,
    g: f64,
    link: &Link,
    root: &Frame<T>,
    sums: &PointSums<T>,
    scratch: &mut Scratch<T>,
    out: &mut TermsOut<'_, T>,
) {
    let own_count = own_modes(link).len() + usize::from(link.torsion.is_some());
    let (foreign, own) = link.active.split_at(link.active.len() - own_count);
    let PointSums {
        mass,
        first,
        inertia,
        force,
        moment,
    } = *sums;
    let (jv, jw) = (&root.linear_jacobian, &root.angular_jacobian);
    if !out.inertial {
        for &a in foreign {
            let moment_a = cross(jw[a], first);
            out.potential_gradient[a] += (jv[a][2] * mass + moment_a[2]) * g;
        }
        return;
    }
    for &a in foreign {
        scratch.moment_columns[a] = cross(jw[a], first);
        scratch.inertia_columns[a] = [
            dot(inertia[0], jw[a]),
            dot(inertia[1], jw[a]),
            dot(inertia[2], jw[a]),
        ];
    }
    for (ia, &a) in foreign.iter().enumerate() {
        let (jva, jwa) = (jv[a], jw[a]);
        let column = jva.map(|x| x * mass);
        let moment_a = scratch.moment_columns[a];
        for &b in &foreign[ia..] {
            out.mass_matrix[a + b * n] += dot(column, jv[b])
                + dot(jva, scratch.moment_columns[b])
                + dot(jv[b], moment_a)
                + dot(jwa, scratch.inertia_columns[b]);
        }
        for &k in own {
            out.mass_matrix[a + k * n] += dot(jva, scratch.mode_force[k]) + dot(jwa, scratch.mode_moment[k]);
        }
        out.velocity_product[a] += dot(jva, force) + dot(jwa, moment);
        out.potential_gradient[a] += (jva[2] * mass + moment_a[2]) * g;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assumed_modes::kinematics::walk_links;
    use crate::assumed_modes::model::{AssumedModesModel, FrameBuffers};
    use crate::assumed_modes::{
        compile, planar_two_link, thesis_high_order, thesis_layout, thesis_sized_layout,
    };
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn close(what: &str, a: V3<f64>, b: V3<f64>, scale: f64) {
        for r in 0..3 {
            assert!(
                (a[r] - b[r]).abs() <= 1e-12 * scale,
                "{what}: {a:?} against {b:?} (scale {scale})"
            );
        }
    }

    fn norm(a: V3<f64>) -> f64 {
        dot(a, a).sqrt()
    }

    /// The moments' contractions give the sums over the Gauss points to
    /// round-off, at random states (deflections ±5 cm, rates ±2, joint
    /// angles ±3 rad), on links with and without a rigid root offset and with
    /// one to four modes per plane.
    #[test]
    fn moment_sums_match_point_sums() {
        let models: Vec<AssumedModesModel> = [
            thesis_layout(&thesis_sized_layout(1, true)),
            thesis_layout(&thesis_sized_layout(4, false)),
            thesis_high_order(),
            planar_two_link(),
        ]
        .iter()
        .map(|spec| compile(spec).unwrap())
        .collect();
        let mut rng = StdRng::seed_from_u64(11);
        for model in &models {
            let n = model.coordinate_count();
            let mut frames = FrameBuffers::<f64>::new(n);
            let (mut by_moments, mut by_points) = (Scratch::<f64>::new(n), Scratch::<f64>::new(n));
            let (mut d, mut h, mut g) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
            for _ in 0..50 {
                let flexible = model.flexible_coordinates();
                let q: Vec<f64> = (0..n)
                    .map(|i| {
                        let bound = if flexible.contains(&i) { 0.05 } else { 3.0 };
                        rng.random_range(-bound..bound)
                    })
                    .collect();
                let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
                let mut checked = 0;
                walk_links(model, &q, &qd, &mut frames, |link, frames| {
                    if link.mass_points.is_empty() {
                        return;
                    }
                    assert!(!link.geometric_stiffening);
                    let root = &frames.chain;
                    let a = gather_moments(link, root, &q, &qd, &mut by_moments);
                    let mut out = TermsOut {
                        mass_matrix: &mut d,
                        velocity_product: &mut h,
                        potential_gradient: &mut g,
                        inertial: true,
                    };
                    let b = gather_points(n, link, root, &q, &qd, &mut by_points, &mut out);
                    assert!((a.mass - b.mass).abs() <= 1e-14 * b.mass);
                    let length = link.length_m;
                    close("S", a.first, b.first, b.mass * length);
                    for r in 0..3 {
                        close("J", a.inertia[r], b.inertia[r], b.mass * length * length);
                    }
                    close("Σ m a", a.force, b.force, norm(b.force).max(b.mass));
                    close(
                        "Σ m ρ × a",
                        a.moment,
                        b.moment,
                        norm(b.moment).max(b.mass * length),
                    );
                    for k in own_modes(link) {
                        let (sa, sb) = (by_moments.mode_sums[k][0], by_points.mode_sums[k][0]);
                        assert!((sa - sb).abs() <= 1e-14 * b.mass, "Σ m ψ");
                        close(
                            "Σ m ψ ρ",
                            by_moments.mode_force[k],
                            by_points.mode_force[k],
                            b.mass * length,
                        );
                        let scale = norm(by_points.mode_moment[k]).max(norm(b.force));
                        close(
                            "Σ m ψ a",
                            by_moments.mode_moment[k],
                            by_points.mode_moment[k],
                            scale,
                        );
                    }
                    checked += 1;
                });
                assert_eq!(checked, 2);
            }
        }
    }
}
