//! The user-editable description of an assumed-modes arm (serde, TOML-friendly,
//! SI units in the key names). [`crate::assumed_modes::compile`] validates it
//! and turns it into an [`crate::assumed_modes::AssumedModesModel`].

use serde::{Deserialize, Serialize};

/// A serial arm of revolute joints, each carrying one link (rigid or
/// flexible), plus lumped bodies attached to the links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Magnitude of gravity, acting along −z of the base frame (docs/conventions.md §1), m/s².
    pub gravity_m_s2: f64,
    /// Joints from the base outwards; joint i carries link i.
    pub joints: Vec<JointSpec>,
    /// Point masses and rigid bodies attached to links (elbow drive, payload).
    #[serde(default)]
    pub bodies: Vec<BodySpec>,
    /// Structural damping of the flexible coordinates: C = γ K (eq 4.11) or
    /// modal (eq 5.8).
    #[serde(default)]
    pub structural_damping: StructuralDamping,
}

/// A revolute joint: a fixed rotation from the parent frame, then a rotation
/// by the joint angle about the local z axis (eqs 4.19, 4.20 and 4.21). The parent frame
/// of joint 0 is the base frame; of joint i > 0 the deformed tip frame of link
/// i − 1 (eq 4.29).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Name used in coordinate names and error messages ("base", "shoulder").
    pub name: String,
    /// Fixed rotations applied in order before the joint rotation, e.g. the
    /// shoulder's rot(x, 90°) of eq 4.20.
    #[serde(default)]
    pub fixed_rotations: Vec<AxisRotation>,
    /// Motor-side (rotor and gear) inertia reflected to the joint, kg·m² (eq 4.35).
    #[serde(default)]
    pub motor_inertia_kg_m2: f64,
    /// Link-side hub inertia about the joint axis, kg·m².
    #[serde(default)]
    pub hub_inertia_kg_m2: f64,
    /// Drive stiffness kt, N·m/rad. `Some` turns joint flexibility on (eq 4.48):
    /// the motor angle θm becomes a coordinate and the torque acts on it.
    #[serde(default)]
    pub drive_stiffness_n_m_rad: Option<f64>,
    /// Viscous joint damping, N·m·s/rad (§4.2.5); on the motor angle when the
    /// joint is flexible, on the joint angle otherwise.
    #[serde(default)]
    pub viscous_damping_n_m_s_rad: f64,
    /// The link this joint moves.
    pub link: LinkSpec,
}

/// A rotation about one axis of the current frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisRotation {
    pub axis: Axis,
    pub angle_deg: f64,
}

/// A coordinate axis of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub(crate) fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A link: its undeformed axis is the local x axis of its joint frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum LinkSpec {
    Rigid(RigidLinkSpec),
    Flexible(FlexibleLinkSpec),
}

/// A rigid link: the next joint sits at [length_m, 0, 0] of the joint frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidLinkSpec {
    /// Joint-to-joint length along local x, m (zero is allowed: the thesis' link 1).
    pub length_m: f64,
    #[serde(default)]
    pub mass_kg: f64,
    /// Centre of mass in the joint frame, m.
    #[serde(default)]
    pub centre_of_mass_m: [f64; 3],
    /// Inertia tensor about the centre of mass, joint-frame axes, kg·m².
    #[serde(default)]
    pub inertia_kg_m2: [[f64; 3]; 3],
}

/// A uniform Bernoulli-Euler link (§4.2.1) with assumed modes (eq 4.12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlexibleLinkSpec {
    /// Flexible length along local x, m.
    pub length_m: f64,
    /// Rigid, massless offset from the joint axis to the root of the flexible
    /// span (§4.1: the joints' offsets are subtracted from the centre-to-centre
    /// distance), m: the span is clamped at x = root_offset_m and the next
    /// joint (and a body at the tip) sits at x = root_offset_m + length_m.
    #[serde(default)]
    pub root_offset_m: f64,
    /// Distributed mass μ (eq 4.37), kg/m.
    pub mass_per_length_kg_m: f64,
    /// EI for deflection along local y (the thesis' E I_zz of eq 4.40), N·m².
    pub bending_rigidity_y_n_m2: f64,
    /// EI for deflection along local z (the thesis' E I_yy of eq 4.40), N·m².
    pub bending_rigidity_z_n_m2: f64,
    /// Torsional rigidity GJ, N·m²/rad.
    #[serde(default)]
    pub torsional_rigidity_n_m2: f64,
    /// Polar mass moment of inertia per length ρJ, kg·m (the torsion's own inertia).
    #[serde(default)]
    pub polar_inertia_per_length_kg_m: f64,
    /// Number of bending modes with deflection along y.
    pub bending_modes_y: usize,
    /// Number of bending modes with deflection along z.
    pub bending_modes_z: usize,
    /// The shape functions ψ of eq 4.13.
    pub shape: ShapeChoice,
    /// Torsion linear in x (eq 4.18): one coordinate, the tip twist.
    #[serde(default)]
    pub torsion: bool,
    /// Axial foreshortening u = −½ ∫ (w′y² + w′z²) dx in the positions (§4.2.2):
    /// centrifugal (geometric) stiffening.
    #[serde(default)]
    pub geometric_stiffening: bool,
    /// Gauss-Legendre points the distributed mass is lumped at; `None` picks
    /// enough for the shapes (see `compile`).
    #[serde(default)]
    pub quadrature_points: Option<usize>,
}

/// Choice of the assumed shape functions, each normalised to ψ(L) = 1 so the
/// bending coordinates are tip deflections in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeChoice {
    /// Clamped-free eigenfunctions (eq 4.15), roots of 1 + cos λ cosh λ = 0.
    ClampedFree,
    /// The static tip-load deflection (eq 4.17): one mode only.
    Cubic,
    /// Monomials (x/L)^(i+1), i = 1, 2, …: a Rayleigh-Ritz family.
    Polynomial,
    /// Clamped-free beam with a tip mass (kg): eigenfunctions of the
    /// clamped-tip-mass frequency equation (tip rotary inertia neglected).
    ClampedMass { tip_mass_kg: f64 },
}

/// A point mass or rigid body fixed to a link at a distance along it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub name: String,
    /// Name of the joint whose link carries the body.
    pub link: String,
    /// Distance along the undeformed link axis from the joint axis, m
    /// (0 ≤ x ≤ root offset + length; no deflection on the rigid offset).
    pub position_along_m: f64,
    /// Offset of the centre of mass in the (deformed) link frame at that point, m.
    #[serde(default)]
    pub offset_m: [f64; 3],
    pub mass_kg: f64,
    /// Inertia tensor about the centre of mass, local axes, kg·m²; zero for a point mass.
    #[serde(default)]
    pub inertia_kg_m2: [[f64; 3]; 3],
}

/// Structural damping of the flexible coordinates, in one form: none,
/// stiffness proportional C = γ K (eq 4.11) with γ given or chosen from the
/// first locked mode, or modal (eq 5.8) from measured ratios per mode.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StructuralDamping {
    #[default]
    None,
    /// γ given, s.
    StiffnessProportionalS(f64),
    /// γ = 2ζ/ω1 so that the first locked mode at q = 0 has damping ratio ζ.
    FirstLockedModeRatio(f64),
    /// C = M ψ diag(2ζω) ψᵀ M (eq 5.8) from the mass-normalised joint-locked
    /// modes ψ of the arm at q = 0 (the straight horizontal arm in the
    /// thesis layout), each mode given its ratio by kind and rank
    /// ([`ModalDampingRatios`]).
    ModalRatios(ModalDampingRatios),
}

/// The damping ratios (not percentages) of the joint-locked modes at q = 0, by
/// kind. A mode's kind is where most of its elastic energy lies (summed over
/// the links): bending along the links' y (in-plane: vertical in the thesis
/// layout), along z (out-of-plane: horizontal), or torsion. Within a kind the
/// modes are ranked by frequency: the lowest gets the first ratio of its
/// list, a mode beyond the list the last one. Torsion modes get `torsion`,
/// or without it the last out-of-plane ratio (a twist is antisymmetric about
/// the vertical plane, as the horizontal bending is).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalDampingRatios {
    /// In-plane (y) bending modes, lowest first (Table 5.3: 0.0068, 0.0140);
    /// at least one, at most one per y bending coordinate of the arm.
    pub in_plane: Vec<f64>,
    /// Out-of-plane (z) bending modes, lowest first (Table 5.2: 0.0018,
    /// 0.0127); at least one, at most one per z bending coordinate.
    pub out_of_plane: Vec<f64>,
    /// Every torsion mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion: Option<f64>,
}
