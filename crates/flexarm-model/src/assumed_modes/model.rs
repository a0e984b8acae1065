//! The compiled, immutable model and the workspace sized from it
//! (docs: `next-phase.md` §3, MuJoCo's mjModel/mjData split).

use crate::assumed_modes::kinematics::{Frame, Scalar};

use crate::assumed_modes::shapes::Shape;
use nalgebra::{DMatrix, DVector};
use std::ops::Range;

/// An arm compiled from an [`crate::assumed_modes::ArmSpec`]: coordinate
/// layout, shape functions tabulated at the stations where they are needed,
/// modal stiffness, damping and input matrices. Plain immutable data.
#[derive(Debug, Clone)]
pub struct AssumedModesModel {
    pub(crate) gravity_m_s2: f64,
    pub(crate) links: Vec<Link>,
    pub(crate) coordinate_names: Vec<String>,
    pub(crate) joint_count: usize,
    pub(crate) flexible: Range<usize>,
    /// K: ∫EIψ″ψ″ (eq 4.40), GJ/L, and the drive springs kt (eq 4.48).
    pub(crate) stiffness: DMatrix<f64>,
    /// The non-zero entries (row, column, value) of K and of the damping matrix.
    pub(crate) stiffness_entries: Vec<(usize, usize, f64)>,
    pub(crate) damping_entries: Vec<(usize, usize, f64)>,
    /// Joint viscous damping plus the structural damping.
    pub(crate) damping: DMatrix<f64>,
    /// The structural part of `damping`, non-zero on the flexible block only:
    /// γ K (eq 4.11) or the modal damping matrix of eq 5.8.
    pub(crate) structural_damping: DMatrix<f64>,
    /// B: joint torques to generalised forces.
    pub(crate) input: DMatrix<f64>,
    /// Inertias that see only their own coordinate's rate (eq 4.35).
    pub(crate) own_inertia_kg_m2: Vec<f64>,
    pub(crate) structural_damping_s: f64,
}

/// One joint and the link it moves.
#[derive(Debug, Clone)]
pub(crate) struct Link {
    pub(crate) joint_name: String,
    /// Fixed rotation before the joint rotation, stored by columns.
    pub(crate) fixed_rotation: [[f64; 3]; 3],
    pub(crate) joint_coordinate: usize,
    pub(crate) motor_coordinate: Option<usize>,
    /// Joint axis to the tip (the next joint), m: root offset + flexible length.
    pub(crate) length_m: f64,
    /// Rigid offset before the flexible span, and the span's length, m.
    pub(crate) root_offset_m: f64,
    pub(crate) flexible_length_m: f64,
    pub(crate) modes_y: Range<usize>,
    pub(crate) modes_z: Range<usize>,
    pub(crate) torsion: Option<usize>,
    pub(crate) shapes_y: Vec<Shape>,
    pub(crate) shapes_z: Vec<Shape>,
    pub(crate) geometric_stiffening: bool,
    /// Coordinates that move points of this link, ascending.
    pub(crate) active: Vec<usize>,
    pub(crate) tip: Station,
    /// Lumped bodies, a rigid link's own mass, and the polar inertia of the
    /// distributed torsion (on a 3-point rule).
    pub(crate) bodies: Vec<Body>,
    /// The distributed mass lumped at the Gauss points: point masses.
    pub(crate) mass_points: Vec<Body>,
    /// The distributed polar inertia ρJ on a 3-point rule (twist-only frames).
    pub(crate) polar_points: Vec<Body>,
    /// Σ I_k, Σ I_k t_k, Σ I_k t_k² over the polar points (t = x/L), kg·m².
    pub(crate) polar_moments: [f64; 3],
    /// Moments of the mass points, which give the distributed mass's terms
    /// without a loop over the points when there is no stiffening.
    pub(crate) mass_moments: MassMoments,
}

/// Moments of a link's distributed mass over its Gauss points (eq 4.37):
/// x_k from the joint axis, ψ_i(x_k) of the link's own bending modes in the
/// order of q (y modes, then z modes).
#[derive(Debug, Clone, Default)]
pub(crate) struct MassMoments {
    /// Σ m_k, kg.
    pub(crate) mass_kg: f64,
    /// Σ m_k x_k, kg·m.
    pub(crate) first_m: f64,
    /// Σ m_k x_k², kg·m².
    pub(crate) second_m2: f64,
    /// Σ m_k ψ_i(x_k) (∫μψ_i).
    pub(crate) shape: Vec<f64>,
    /// Σ m_k x_k ψ_i(x_k) (∫μxψ_i).
    pub(crate) shape_x: Vec<f64>,
    /// Σ m_k ψ_i(x_k) ψ_j(x_k) (∫μψ_iψ_j), row-major over both planes; the
    /// same-plane entries are the modal masses.
    pub(crate) shape_products: Vec<f64>,
}

/// Shape-function values at one point x of a link.
#[derive(Debug, Clone)]
pub(crate) struct Station {
    /// Distance from the joint axis, m (the shapes are taken at x − root offset).
    pub(crate) x_m: f64,
    /// (ψ, ψ′) of each y mode.
    pub(crate) shape_y: Vec<[f64; 2]>,
    pub(crate) shape_z: Vec<[f64; 2]>,
    /// x/L of the linear torsion shape (eq 4.18).
    pub(crate) twist: f64,
    /// H_ij(x) = ∫₀ˣ ψ′_i ψ′_j ds, row-major, when stiffening is on.
    pub(crate) foreshortening_y: Vec<f64>,
    pub(crate) foreshortening_z: Vec<f64>,
}

/// A mass carried by a link: a Gauss point of its distributed mass, a lumped
/// body, or a rigid link's own mass.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub(crate) station: Station,
    pub(crate) offset_m: [f64; 3],
    pub(crate) mass_kg: f64,
    /// About the centre of mass, in the station frame.
    pub(crate) inertia_kg_m2: [[f64; 3]; 3],
    /// The same as rank-one terms Σ d l lᵀ (local l, d in kg·m²), zero terms left out.
    pub(crate) principal_axes: Vec<([f64; 3], f64)>,
    /// How the body's frame turns with the deflection at its station.
    pub(crate) rotation: StationRotation,
    /// Whether the body sits at the link's tip, whose frame is computed anyway.
    pub(crate) at_tip: bool,
}

/// How a frame at a link point turns with the deflection there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StationRotation {
    /// Not at all (point masses: only their position matters).
    None,
    /// By the twist alone: the distributed polar inertia, whose turning by the
    /// bending slopes is of second order and neglected, as the thesis does.
    TwistOnly,
    /// By rot(z, φz) rot(y, φy) rot(x, φx) (eq 4.22).
    Full,
}

impl AssumedModesModel {
    /// Number of generalised coordinates n.
    pub fn coordinate_count(&self) -> usize {
        self.coordinate_names.len()
    }

    /// Number of joints (and torque inputs).
    pub fn joint_count(&self) -> usize {
        self.joint_count
    }

    /// Names in the order of q: joint angles, then per link the bending y
    /// modes, bending z modes and torsion, then the motor angles.
    pub fn coordinate_names(&self) -> &[String] {
        &self.coordinate_names
    }

    /// Index of the joint (link-side) angle of joint `joint` in q.
    pub fn joint_coordinate(&self, joint: usize) -> usize {
        self.links[joint].joint_coordinate
    }

    /// Index of the motor angle of joint `joint` in q, if its drive is flexible.
    pub fn motor_coordinate(&self, joint: usize) -> Option<usize> {
        self.links[joint].motor_coordinate
    }

    /// Indices of the flexible (bending and torsion) coordinates.
    pub fn flexible_coordinates(&self) -> Range<usize> {
        self.flexible.clone()
    }

    /// Length of link `joint` along its undeformed axis, joint axis to tip
    /// (root offset plus flexible length), m.
    pub fn link_length_m(&self, joint: usize) -> f64 {
        self.links[joint].length_m
    }

    /// Length of link `joint`'s flexible span (0 for a rigid link), m: the
    /// beam span its deflection is measured against.
    pub fn flexible_length_m(&self, joint: usize) -> f64 {
        self.links[joint].flexible_length_m
    }

    /// The constant stiffness matrix K (elastic links and drive springs).
    pub fn stiffness_matrix(&self) -> &DMatrix<f64> {
        &self.stiffness
    }

    /// The constant damping matrix (joint viscous damping and the structural damping).
    pub fn damping_matrix(&self) -> &DMatrix<f64> {
        &self.damping
    }

    /// The structural part of [`Self::damping_matrix`] (n × n, zero outside
    /// the flexible coordinates): γ K (eq 4.11) or the modal damping matrix
    /// of eq 5.8, constant, so the plant can switch it off on its own.
    pub fn structural_damping_matrix(&self) -> &DMatrix<f64> {
        &self.structural_damping
    }

    /// B (n × joints): torques act on the motor angles with a flexible drive,
    /// on the joint angles otherwise.
    pub fn input_matrix(&self) -> &DMatrix<f64> {
        &self.input
    }

    /// γ of C = γ K (eq 4.11), s; 0 with modal or no structural damping.
    pub fn structural_damping_s(&self) -> f64 {
        self.structural_damping_s
    }

    pub fn gravity_m_s2(&self) -> f64 {
        self.gravity_m_s2
    }
}

/// Frames the kinematics pass works in, sized for n coordinates.
#[derive(Debug, Clone)]
pub(crate) struct FrameBuffers<T> {
    /// Walks the chain: each link's joint frame.
    pub(crate) chain: Frame<T>,
    /// The deformed tip frame of the link being walked (the next joint's parent).
    pub(crate) tip: Frame<T>,
    /// A body's frame, rebuilt from the chain for each body.
    pub(crate) body: Frame<T>,
}

impl<T: Scalar> FrameBuffers<T> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            chain: Frame::new(n),
            tip: Frame::new(n),
            body: Frame::new(n),
        }
    }
}

/// Per-coordinate scratch of the mass-matrix assembly.
#[derive(Debug, Clone)]
pub(crate) struct Scratch<T> {
    /// u · J_ω columns for a principal axis u.
    pub(crate) projections: Vec<T>,
    /// Σ m ψ and Σ m u of a link's own modes (see `add_distributed`).
    pub(crate) mode_sums: Vec<[T; 2]>,
    /// Σ m_k ∂r_k/∂p_i and Σ m_k r_k × ∂r_k/∂p_i of a link's own modes.
    pub(crate) mode_force: Vec<[T; 3]>,
    pub(crate) mode_moment: Vec<[T; 3]>,
    /// J_ω × S and J J_ω columns of the link's joint frame.
    pub(crate) moment_columns: Vec<[T; 3]>,
    pub(crate) inertia_columns: Vec<[T; 3]>,
}

impl<T: Scalar> Scratch<T> {
    pub(crate) fn new(n: usize) -> Self {
        let zero = [T::zero(); 3];
        Self {
            projections: vec![T::zero(); n],
            mode_sums: vec![[T::zero(); 2]; n],
            mode_force: vec![zero; n],
            mode_moment: vec![zero; n],
            moment_columns: vec![zero; n],
            inertia_columns: vec![zero; n],
        }
    }
}

/// Every scratch buffer the dynamics need, sized once from a model: forward
/// dynamics allocates nothing.
#[derive(Debug, Clone)]
pub struct AssumedModesData {
    /// D(q), symmetric positive definite (kg·m², kg·m, kg as the rows require).
    pub mass_matrix: DMatrix<f64>,
    /// C(q, q̇) q̇: Coriolis and centrifugal generalised forces.
    pub velocity_product: DVector<f64>,
    /// ∂V/∂q: gravity plus elastic and drive springs.
    pub potential_gradient: DVector<f64>,
    /// q̈ from the last forward-dynamics call.
    pub acceleration: DVector<f64>,
    pub(crate) factor: DMatrix<f64>,
    pub(crate) frames: FrameBuffers<f64>,
    /// Per-coordinate scratch of the current body or link.
    pub(crate) scratch: Scratch<f64>,
}

impl AssumedModesData {
    pub fn new(model: &AssumedModesModel) -> Self {
        let n = model.coordinate_count();
        Self {
            mass_matrix: DMatrix::zeros(n, n),
            velocity_product: DVector::zeros(n),
            potential_gradient: DVector::zeros(n),
            acceleration: DVector::zeros(n),
            factor: DMatrix::zeros(n, n),
            frames: FrameBuffers::new(n),
            scratch: Scratch::new(n),
        }
    }
}
