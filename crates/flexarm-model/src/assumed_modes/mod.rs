//! The general assumed-modes arm (Chapter 4; flexarm issue 11, §2): a serial
//! arm of revolute joints whose links are rigid or flexible, described by an
//! [`ArmSpec`], compiled once by [`compile`] into an immutable
//! [`AssumedModesModel`], and evaluated with a preallocated
//! [`AssumedModesData`] workspace.
//!
//! # Coordinates
//! q = [θ_1 … θ_J, p_1 …, θm_1 …]: the joint (link-side) angles first, then
//! the flexible coordinates link by link (per link its bending modes along y,
//! its bending modes along z, its torsion), then the motor angles of the
//! joints whose drive is flexible (eq 4.48), in joint order.
//! [`AssumedModesModel::coordinate_names`] spells them out. Bending
//! coordinates are tip deflections of each mode (ψ(L) = 1), m; angles, rad.
//! The thesis' encoders sit on the motors: with a flexible drive the motor
//! angle θm is what they measured, the link-side angle θ is what the dynamics
//! of the links see; both are coordinates and both are reported.
//!
//! # Formulation
//! Each link's deflection is the sum of assumed modes w(x, t) = Σ ψ_i(x) p_i(t)
//! (eq 4.12) in two bending planes plus a torsion linear in x (eq 4.18);
//! positions follow eqs 4.30, 4.31, 4.32, 4.33 and 4.34 with the exact deflection rotation of
//! eq 4.22 ([`kinematics`](self) module docs). The distributed mass (eq 4.37)
//! is lumped at Gauss-Legendre points, so kinetic and gravity energies are
//! sums over bodies (Gauss points, lumped bodies, rigid links), and Lagrange's
//! equations (eqs 4.43 and 4.44) take the particle (Kane) form: D = Σ m J_vᵀJ_v +
//! J_ωᵀ I_w J_ω, C q̇ = Σ J_vᵀ m J̇_v q̇ + J_ωᵀ (I_w J̇_ω q̇ + ω × I_w ω), the
//! gravity forces Σ m g J_vᵀ e_z and the strain energy ½ pᵀ K p with
//! K_ij = ∫ EI ψ″_i ψ″_j dx (eq 4.40). A flexible drive adds the motor angle
//! with I_m θ̈m + kt (θm − θ) = τ (eq 4.48) and −kt (θ − θm) on the link side
//! (eq 4.47). Forward dynamics solves D q̈ = B τ − C q̇ − ∂V/∂q − C_d q̇ by an
//! LDLᵀ factorisation in the workspace (eq 4.46).
//!
//! The Gauss points of a link are not visited one coordinate pair at a time:
//! their mass moments (M, S = Σ m ρ, J = Σ m (|ρ|²I − ρρᵀ), Σ m ψ ρ, …) are
//! summed first and enter D as for one rigid body plus the modal terms
//! (`distributed` module docs), so a point costs the same however many
//! coordinates the arm has; without geometric stiffening the sums are
//! contractions of moments tabulated at compile time, with no loop over
//! the points. The link's lumped bodies and polar inertia join the same
//! sums, so the coordinates before a link's own see everything it carries
//! as one body. The distributed polar inertia ρJ, which gives
//! the torsion its own inertia, turns with the link's joint frame and its
//! twist only (its turning by the bending slopes is of second order and
//! neglected, as the thesis neglects it); lumped bodies turn with the full
//! deflection rotation of eq 4.22.
//!
//! Geometric stiffening (§4.2.2), when on, adds the axial foreshortening
//! u(x) = −½ ∫₀ˣ (w′_y² + w′_z²) ds to the positions, so that spinning
//! stiffens the bending modes (the Southwell effect).
//!
//! # Checks
//! `tests/assumed_modes_*.rs`: eq 4.16 and the tip-mass, hub-beam and
//! two-mass (eqs 3.6, 3.7 and 3.8) frequency equations, the Southwell coefficient,
//! D symmetric positive definite, Ḋ − 2C skew, energy conservation, the
//! forward dynamics against Lagrange's equations built from the energies by
//! dual numbers, linearisation against finite differences, quadrature
//! convergence, typed errors, no allocation in forward dynamics.

mod analysis;
mod cholesky;
mod compile;
mod distributed;
mod dynamics;
mod kinematics;
mod modal_damping;
mod model;
mod points;
mod samples;
mod shapes;
mod spec;
mod static_tracker;
mod transfer;

pub use analysis::{
    Constraint, Linearization, ModalError, Modes, StaticEquilibrium, linearize, modal_analysis,
    modal_analysis_of, static_deflection,
};
pub use compile::{CompileError, compile};
pub use dynamics::{
    DynamicsError, coriolis_matrix, dynamics_terms, energy, forward_dynamics, kinetic_energy,
    potential_energy, potential_hessian,
};
pub(crate) use dynamics::{TermsOut, evaluate_potential_gradient, terms_into};
pub use kinematics::Scalar;
pub(crate) use modal_damping::check_damping;
pub use model::{AssumedModesData, AssumedModesModel};
pub(crate) use points::visit_tips;
pub use points::{PointError, PointKinematics, point_kinematics, tip_kinematics};
pub use samples::{
    JointInertiaSplit, THESIS_JOINT_INERTIAS_KG_M2, ThesisLayout, ThesisLink, joint_inertia_split,
    planar_two_link, single_link_on_hub, thesis_elbow_inertia_kg_m2, thesis_high_order,
    thesis_high_order_layout, thesis_layout, thesis_payload_inertia_kg_m2,
    thesis_reflected_rotor_inertias_kg_m2, thesis_sized_layout, uniform_link,
};
pub use shapes::{Shape, ShapeError, frequency_equation, frequency_roots, gauss_legendre_unit};
pub use spec::{
    ArmSpec, Axis, AxisRotation, BodySpec, FlexibleLinkSpec, JointSpec, LinkSpec, ModalDampingRatios,
    RigidLinkSpec, ShapeChoice, StructuralDamping,
};
pub use static_tracker::StaticTracker;
pub use transfer::{
    Clamp, JointTransfer, MeasuredAngle, ModeKind, NamedMode, Plane, PolesZeros, modes_at, name_modes,
    poles_and_zeros,
};
