//! Kinematics of the chain (eqs 4.19, 4.20, 4.21, 4.22, 4.23, 4.24, 4.25, 4.26, 4.27, 4.28, 4.29, 4.30, 4.31, 4.32, 4.33 and 4.34) with velocity Jacobians and the
//! velocity-product (bias) accelerations, built recursively frame by frame.
//!
//! A frame carries its rotation R (columns: the local axes in the base frame),
//! origin r, angular velocity ω, velocity v, the Jacobians J_ω = ∂ω/∂q̇ and
//! J_v = ∂v/∂q̇, and the bias accelerations J̇_ω q̇, J̇_v q̇ (the accelerations at
//! q̈ = 0). Two moves build every frame:
//!
//! - a rotation by an angle a = cᵀq about a local axis e: with u = R e,
//!   ω ← ω + u ȧ, J_ω ← J_ω + u cᵀ, J̇_ω q̇ ← J̇_ω q̇ + ω × u ȧ;
//! - a translation by d(q) in local coordinates: with ρ = R d,
//!   r ← r + ρ, v ← v + ω × ρ + R ḋ, J_v ← J_v − [ρ]× J_ω + R ∂d/∂q,
//!   J̇_v q̇ ← J̇_v q̇ + J̇_ω q̇ × ρ + ω × (ω × ρ) + 2 ω × R ḋ + R (∂²d/∂q² q̇ q̇).
//!
//! A point x of a flexible link sits at d = [x + u, Σψ_y p_y, Σψ_z p_z] from
//! the link's joint frame (eqs 4.30, 4.31 and 4.32; u = −½∫(w′y² + w′z²) is the axial
//! foreshortening when geometric stiffening is on), and its frame is turned by
//! rot(z, φz) rot(y, φy) rot(x, φx) (eq 4.22, kept exact rather than to first
//! order so that rigid bodies see a true rotation) with φz = Σψ′_y p_y,
//! φy = −Σψ′_z p_z (a deflection along +z tilts the x axis towards +z, a
//! negative turn about y; eq 4.24 prints the sign the other way) and
//! φx = (x/L) p_x (eq 4.18). The next joint frame is the deformed tip frame
//! (eq 4.29). The code is generic over the scalar so that dual numbers give
//! exact derivatives (J̇, Hessians) through the same lines.

use crate::assumed_modes::model::{AssumedModesModel, Body, FrameBuffers, Link, Station, StationRotation};
use num_dual::DualNum;

/// Scalar the kinematics run on: `f64` or a num-dual number.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

pub(crate) type V3<T> = [T; 3];

pub(crate) fn dot<T: Scalar>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross<T: Scalar>(a: V3<T>, b: V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn add<T: Scalar>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale<T: Scalar>(a: V3<T>, s: T) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn scale_f<T: Scalar>(a: V3<T>, s: f64) -> V3<T> {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// A frame of the chain with its velocities, Jacobians and bias accelerations
/// (all in base-frame coordinates). Jacobian entries are kept only for the
/// coordinates of the link being walked; readers look at those.
#[derive(Debug, Clone)]
pub(crate) struct Frame<T> {
    pub(crate) rotation: [V3<T>; 3],
    pub(crate) position: V3<T>,
    pub(crate) angular_velocity: V3<T>,
    pub(crate) velocity: V3<T>,
    pub(crate) angular_bias: V3<T>,
    pub(crate) linear_bias: V3<T>,
    pub(crate) angular_jacobian: Vec<V3<T>>,
    pub(crate) linear_jacobian: Vec<V3<T>>,
}

impl<T: Scalar> Frame<T> {
    pub(crate) fn new(n: usize) -> Self {
        let zero = [T::zero(); 3];
        let mut frame = Self {
            rotation: [zero; 3],
            position: zero,
            angular_velocity: zero,
            velocity: zero,
            angular_bias: zero,
            linear_bias: zero,
            angular_jacobian: vec![zero; n],
            linear_jacobian: vec![zero; n],
        };
        frame.reset();
        frame
    }

    /// The base frame at rest.
    fn reset(&mut self) {
        let zero = [T::zero(); 3];
        self.rotation =
            std::array::from_fn(|c| std::array::from_fn(|r| T::from(if r == c { 1.0 } else { 0.0 })));
        self.position = zero;
        self.angular_velocity = zero;
        self.velocity = zero;
        self.angular_bias = zero;
        self.linear_bias = zero;
        self.angular_jacobian.fill(zero);
        self.linear_jacobian.fill(zero);
    }

    /// Copies everything, every Jacobian column included.
    fn copy_all(&mut self, other: &Self) {
        self.rotation = other.rotation;
        self.position = other.position;
        self.angular_velocity = other.angular_velocity;
        self.velocity = other.velocity;
        self.angular_bias = other.angular_bias;
        self.linear_bias = other.linear_bias;
        self.angular_jacobian.copy_from_slice(&other.angular_jacobian);
        self.linear_jacobian.copy_from_slice(&other.linear_jacobian);
    }

    pub(crate) fn copy_from(&mut self, other: &Self, active: &[usize]) {
        self.rotation = other.rotation;
        self.position = other.position;
        self.angular_velocity = other.angular_velocity;
        self.velocity = other.velocity;
        self.angular_bias = other.angular_bias;
        self.linear_bias = other.linear_bias;
        for &k in active {
            self.angular_jacobian[k] = other.angular_jacobian[k];
            self.linear_jacobian[k] = other.linear_jacobian[k];
        }
    }

    /// A local vector in base-frame coordinates, R a.
    pub(crate) fn to_base(&self, a: V3<T>) -> V3<T> {
        add(
            add(scale(self.rotation[0], a[0]), scale(self.rotation[1], a[1])),
            scale(self.rotation[2], a[2]),
        )
    }

    /// R ← R F for a constant rotation F given by columns.
    fn rotate_fixed(&mut self, f: &[[f64; 3]; 3]) {
        let r = self.rotation;
        self.rotation = std::array::from_fn(|c| {
            add(
                add(scale_f(r[0], f[c][0]), scale_f(r[1], f[c][1])),
                scale_f(r[2], f[c][2]),
            )
        });
    }

    /// R ← R rot(e_axis, a) with a = Σ c_k q_k, rate ȧ; `columns` lists (k, c_k).
    fn rotate(&mut self, axis: usize, angle: T, rate: T, columns: impl Iterator<Item = (usize, f64)>) {
        let u = self.rotation[axis];
        self.angular_bias = add(self.angular_bias, scale(cross(self.angular_velocity, u), rate));
        self.angular_velocity = add(self.angular_velocity, scale(u, rate));
        for (k, c) in columns {
            self.angular_jacobian[k] = add(self.angular_jacobian[k], scale_f(u, c));
        }
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let (s, c) = (angle.sin(), angle.cos());
        let (ri, rj) = (self.rotation[i], self.rotation[j]);
        self.rotation[i] = add(scale(ri, c), scale(rj, s));
        self.rotation[j] = add(scale(ri, -s), scale(rj, c));
    }

    /// Translation by d (local), with ḋ and the bias ∂²d/∂q² q̇ q̇ (local);
    /// the columns ∂d/∂q_k (local) are added by the caller through `add_linear_column`.
    fn translate(&mut self, d: V3<T>, rate: V3<T>, bias: V3<T>, active: &[usize]) {
        let rho = self.to_base(d);
        let rho_rate = self.to_base(rate);
        let w = self.angular_velocity;
        self.linear_bias = add(
            add(self.linear_bias, cross(self.angular_bias, rho)),
            add(
                add(cross(w, cross(w, rho)), scale_f(cross(w, rho_rate), 2.0)),
                self.to_base(bias),
            ),
        );
        self.velocity = add(self.velocity, add(cross(w, rho), rho_rate));
        for &k in active {
            self.linear_jacobian[k] = add(self.linear_jacobian[k], cross(self.angular_jacobian[k], rho));
        }
        self.position = add(self.position, rho);
    }
}

/// The offset of a link point from the link's joint frame (local
/// coordinates): d, ḋ and the bias ∂²d/∂q² q̇ q̇ (eqs 4.30, 4.31 and 4.32 with the
/// foreshortening u = −½ Σ_planes pᵀ H p: ∂u/∂p = −H p, u̇ = −pᵀ H ṗ, bias −ṗᵀ H ṗ).
pub(crate) struct Offset<T> {
    pub(crate) d: V3<T>,
    pub(crate) rate: V3<T>,
    pub(crate) bias: V3<T>,
}

pub(crate) fn station_offset<T: Scalar>(link: &Link, station: &Station, q: &[T], qd: &[T]) -> Offset<T> {
    let (py, pz) = (&q[link.modes_y.clone()], &q[link.modes_z.clone()]);
    let (vy, vz) = (&qd[link.modes_y.clone()], &qd[link.modes_z.clone()]);
    let mut d = [T::from(station.x_m), T::zero(), T::zero()];
    let mut rate = [T::zero(); 3];
    for (i, s) in station.shape_y.iter().enumerate() {
        d[1] += py[i] * s[0];
        rate[1] += vy[i] * s[0];
    }
    for (i, s) in station.shape_z.iter().enumerate() {
        d[2] += pz[i] * s[0];
        rate[2] += vz[i] * s[0];
    }
    let mut bias = [T::zero(); 3];
    if link.geometric_stiffening {
        for (p, v, h) in [
            (py, vy, &station.foreshortening_y),
            (pz, vz, &station.foreshortening_z),
        ] {
            let m = p.len();
            for i in 0..m {
                let (mut hp, mut hv) = (T::zero(), T::zero());
                for j in 0..m {
                    hp += p[j] * h[i * m + j];
                    hv += v[j] * h[i * m + j];
                }
                d[0] -= p[i] * hp * 0.5;
                rate[0] -= v[i] * hp;
                bias[0] -= v[i] * hv;
            }
        }
    }
    Offset { d, rate, bias }
}

/// ∂d/∂p for the link's own bending coordinates, in the order of q (y
/// modes, then z modes): ∂d/∂p_i = [−(H p)_i, ψ_i, 0] for a y mode and
/// [−(H p)_i, 0, ψ_i] for a z mode. `column` gets the coordinate index, the
/// plane's local axis (1 or 2), ψ_i and the axial part −(H p)_i (zero
/// without stiffening).
pub(crate) fn mode_columns<T: Scalar>(
    link: &Link,
    station: &Station,
    q: &[T],
    mut column: impl FnMut(usize, usize, f64, T),
) {
    let planes = [
        (&station.shape_y, &station.foreshortening_y, &link.modes_y, 1),
        (&station.shape_z, &station.foreshortening_z, &link.modes_z, 2),
    ];
    for (shape, h, range, axis) in planes {
        let p = &q[range.clone()];
        for (i, s) in shape.iter().enumerate() {
            let axial = if link.geometric_stiffening {
                axial_column(h, p, i)
            } else {
                T::zero()
            };
            column(range.start + i, axis, s[0], axial);
        }
    }
}

/// Moves `frame` (the joint frame of `link`) to the point `station` of the
/// link, turning it as `rotation` says.
pub(crate) fn move_to_station<T: Scalar>(
    frame: &mut Frame<T>,
    link: &Link,
    station: &Station,
    q: &[T],
    qd: &[T],
    rotation: StationRotation,
) {
    // The root of a rigid link (x = 0, no shapes) is its joint frame.
    if station.x_m != 0.0 || !station.shape_y.is_empty() || !station.shape_z.is_empty() {
        let Offset { d, rate, bias } = station_offset(link, station, q, qd);
        frame.translate(d, rate, bias, &link.active);
    }
    let r = frame.rotation;
    mode_columns(link, station, q, |k, axis, psi, axial| {
        let column = add(scale_f(r[axis], psi), scale(r[0], axial));
        frame.linear_jacobian[k] = add(frame.linear_jacobian[k], column);
    });
    match rotation {
        StationRotation::None => return,
        StationRotation::TwistOnly => {
            if let Some(k) = link.torsion {
                frame.rotate(
                    0,
                    q[k] * station.twist,
                    qd[k] * station.twist,
                    std::iter::once((k, station.twist)),
                );
            }
            return;
        }
        StationRotation::Full => {}
    }
    let (py, pz) = (&q[link.modes_y.clone()], &q[link.modes_z.clone()]);
    let (vy, vz) = (&qd[link.modes_y.clone()], &qd[link.modes_z.clone()]);
    // A plane without modes (a rigid link) does not turn the frame.
    if !station.shape_y.is_empty() {
        let (mut angle, mut rate) = (T::zero(), T::zero());
        for (i, s) in station.shape_y.iter().enumerate() {
            angle += py[i] * s[1];
            rate += vy[i] * s[1];
        }
        let columns = station
            .shape_y
            .iter()
            .enumerate()
            .map(|(i, s)| (link.modes_y.start + i, s[1]));
        frame.rotate(2, angle, rate, columns);
    }
    if !station.shape_z.is_empty() {
        let (mut angle, mut rate) = (T::zero(), T::zero());
        for (i, s) in station.shape_z.iter().enumerate() {
            angle -= pz[i] * s[1];
            rate -= vz[i] * s[1];
        }
        let columns = station
            .shape_z
            .iter()
            .enumerate()
            .map(|(i, s)| (link.modes_z.start + i, -s[1]));
        frame.rotate(1, angle, rate, columns);
    }
    if let Some(k) = link.torsion {
        frame.rotate(
            0,
            q[k] * station.twist,
            qd[k] * station.twist,
            std::iter::once((k, station.twist)),
        );
    }
}

/// ∂u/∂p_i = −(H p)_i.
fn axial_column<T: Scalar>(h: &[f64], p: &[T], i: usize) -> T {
    let m = p.len();
    let mut s = T::zero();
    for j in 0..m {
        s -= p[j] * h[i * m + j];
    }
    s
}

/// Moves `frame` from a link's joint frame to the body's centre of mass.
pub(crate) fn move_to_body<T: Scalar>(frame: &mut Frame<T>, link: &Link, body: &Body, q: &[T], qd: &[T]) {
    move_to_station(frame, link, &body.station, q, qd, body.rotation);
    move_by_offset(frame, link, body);
}

/// Moves a frame at a body's station to the body's centre of mass.
pub(crate) fn move_by_offset<T: Scalar>(frame: &mut Frame<T>, link: &Link, body: &Body) {
    if body.offset_m != [0.0; 3] {
        let zero = [T::zero(); 3];
        frame.translate(body.offset_m.map(T::from), zero, zero, &link.active);
    }
}

/// Walks the chain at (q, q̇) and calls `visit` with each link while
/// `frames.chain` is that link's joint frame and `frames.tip` its deformed
/// tip frame (`frames.body` is free scratch).
pub(crate) fn walk_links<T: Scalar>(
    model: &AssumedModesModel,
    q: &[T],
    qd: &[T],
    frames: &mut FrameBuffers<T>,
    mut visit: impl FnMut(&Link, &mut FrameBuffers<T>),
) {
    frames.tip.reset();
    for link in &model.links {
        std::mem::swap(&mut frames.chain, &mut frames.tip);
        move_to_joint(&mut frames.chain, link, q, qd);
        frames.tip.copy_all(&frames.chain);
        move_to_station(&mut frames.tip, link, &link.tip, q, qd, StationRotation::Full);
        visit(link, frames);
    }
}

/// Calls `visit` with every body (lumped bodies and the Gauss points of the
/// distributed mass) and its frame at the centre of mass.
pub(crate) fn visit_bodies<T: Scalar>(
    model: &AssumedModesModel,
    q: &[T],
    qd: &[T],
    frames: &mut FrameBuffers<T>,
    mut visit: impl FnMut(&Link, &Body, &Frame<T>),
) {
    walk_links(model, q, qd, frames, |link, frames| {
        for body in link
            .bodies
            .iter()
            .chain(&link.mass_points)
            .chain(&link.polar_points)
        {
            frames.body.copy_from(&frames.chain, &link.active);
            move_to_body(&mut frames.body, link, body, q, qd);
            visit(link, body, &frames.body);
        }
    });
}

/// The fixed rotation and the joint rotation rot(z, θ) (eqs 4.19, 4.20 and 4.21).
fn move_to_joint<T: Scalar>(frame: &mut Frame<T>, link: &Link, q: &[T], qd: &[T]) {
    frame.rotate_fixed(&link.fixed_rotation);
    let j = link.joint_coordinate;
    frame.rotate(2, q[j], qd[j], std::iter::once((j, 1.0)));
}

/// Leaves `frames.chain` at the point x (m) of link `joint`, offset by
/// `offset_m` in the deformed frame there.
pub(crate) fn walk_to_point<T: Scalar>(
    model: &AssumedModesModel,
    joint: usize,
    station: &Station,
    offset_m: [f64; 3],
    q: &[T],
    qd: &[T],
    frames: &mut FrameBuffers<T>,
) {
    frames.chain.reset();
    for index in 0..=joint {
        let link = &model.links[index];
        if index > 0 {
            let previous = &model.links[index - 1];
            move_to_station(
                &mut frames.chain,
                previous,
                &previous.tip,
                q,
                qd,
                StationRotation::Full,
            );
        }
        move_to_joint(&mut frames.chain, link, q, qd);
    }
    let link = &model.links[joint];
    move_to_station(&mut frames.chain, link, station, q, qd, StationRotation::Full);
    if offset_m != [0.0; 3] {
        let zero = [T::zero(); 3];
        frames
            .chain
            .translate(offset_m.map(T::from), zero, zero, &link.active);
    }
}
