//! Modal damping of the assumed-modes arm (eq 5.8, docs/conventions.md §6):
//! C = M ψ diag(2ζω) ψᵀ M on the flexible coordinates, from the
//! mass-normalised joint-locked modes ψ at q = 0 (the straight horizontal
//! arm in the thesis layout), each mode given its measured ratio by kind and
//! rank ([`ModalDampingRatios`]). The ratio assignment and the matrix are
//! those of the reduced model ([`crate::modal_damping`]).
//!
//! The flexible coordinates fall into two families: the in-plane one (the
//! links' y bending) and the out-of-plane one (z bending and torsion, both
//! antisymmetric about the arm's vertical plane). Where the locked M and
//! ∂²V/∂q² at q = 0 do not couple the families (the straight thesis arm,
//! whose vertical plane is a plane of mirror symmetry, up to the round-off
//! of cos 90° in the shoulder's fixed rotation), each family's modes are
//! solved on its own block, so C couples neither family to the other, as M
//! and K do not; a repeated frequency across the families cannot mix them.
//! Elsewhere (an arm of another geometry) the modes of all flexible
//! coordinates are solved together.

use crate::assumed_modes::analysis::{ModalError, modal_analysis_of, select};
use crate::assumed_modes::compile::CompileError;
use crate::assumed_modes::dynamics::{dynamics_terms, potential_hessian};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel};
use crate::assumed_modes::spec::{ArmSpec, LinkSpec, ModalDampingRatios, StructuralDamping};
use crate::modal_damping::{damping_matrix, ratio_by_rank};
use crate::toml_file::Bound;
use nalgebra::DMatrix;

/// Coupling below this fraction of √|X_ii X_jj| counts as none (the
/// round-off of the fixed rotations is ~1e-16).
const DECOUPLED: f64 = 1e-12;

/// What a locked mode is, for its ratio.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    InPlane,
    OutOfPlane,
    Torsion,
}

const KINDS: [Kind; 3] = [Kind::InPlane, Kind::OutOfPlane, Kind::Torsion];

/// The list key of a kind under `structural_damping.modal-ratios`.
fn list_key(kind: Kind) -> &'static str {
    match kind {
        Kind::InPlane => "in_plane",
        Kind::OutOfPlane => "out_of_plane",
        Kind::Torsion => "torsion",
    }
}

/// Checks of the damping form that need no modal analysis, with the key
/// (relative to the arm spec) and the reason: γ ≥ 0, every ratio finite and
/// in [0, 1), each modal list non-empty and no longer than the arm has
/// bending coordinates in its plane, a torsion ratio only with torsion.
pub(crate) fn check_damping(arm: &ArmSpec) -> Result<(), (String, String)> {
    let ratio = |key: String, z: f64| {
        Bound::NonNegative
            .check(z)
            .map_err(|reason| (key.clone(), reason))?;
        if z >= 1.0 {
            return Err((
                key,
                format!("must be below 1 (a ratio, not a percentage), got {z}"),
            ));
        }
        Ok(())
    };
    match &arm.structural_damping {
        StructuralDamping::None => Ok(()),
        StructuralDamping::StiffnessProportionalS(gamma) => Bound::NonNegative
            .check(*gamma)
            .map_err(|reason| ("structural_damping.stiffness-proportional-s".into(), reason)),
        StructuralDamping::FirstLockedModeRatio(z) => {
            ratio("structural_damping.first-locked-mode-ratio".into(), *z)
        }
        StructuralDamping::ModalRatios(ratios) => {
            let counts = coordinate_counts(arm);
            let key = |name: &str| format!("structural_damping.modal-ratios.{name}");
            for (kind, list) in [
                (Kind::InPlane, &ratios.in_plane),
                (Kind::OutOfPlane, &ratios.out_of_plane),
            ] {
                let name = list_key(kind);
                let available = counts[kind as usize];
                if list.is_empty() || list.len() > available.max(1) {
                    return Err((
                        key(name),
                        format!(
                            "give 1 to {} ratios (one per {name} bending mode, lowest first), got {}",
                            available.max(1),
                            list.len()
                        ),
                    ));
                }
                for (i, z) in list.iter().enumerate() {
                    ratio(format!("{}[{i}]", key(name)), *z)?;
                }
            }
            if let Some(z) = ratios.torsion {
                if counts[Kind::Torsion as usize] == 0 {
                    return Err((key("torsion"), "the arm has no torsion coordinate".into()));
                }
                ratio(key("torsion"), z)?;
            }
            Ok(())
        }
    }
}

/// The arm's bending coordinates along y, along z, and torsion coordinates.
fn coordinate_counts(arm: &ArmSpec) -> [usize; 3] {
    let mut counts = [0; 3];
    for joint in &arm.joints {
        if let LinkSpec::Flexible(f) = &joint.link {
            counts[Kind::InPlane as usize] += f.bending_modes_y;
            counts[Kind::OutOfPlane as usize] += f.bending_modes_z;
            counts[Kind::Torsion as usize] += usize::from(f.torsion);
        }
    }
    counts
}

/// The flexible coordinates of each kind, ascending.
fn kind_coordinates(model: &AssumedModesModel) -> [Vec<usize>; 3] {
    let mut groups: [Vec<usize>; 3] = Default::default();
    for link in &model.links {
        groups[Kind::InPlane as usize].extend(link.modes_y.clone());
        groups[Kind::OutOfPlane as usize].extend(link.modes_z.clone());
        groups[Kind::Torsion as usize].extend(link.torsion);
    }
    groups
}

/// The structural damping matrix (n × n, non-zero on the flexible block
/// only) that gives each locked mode at q = 0 its ratio (module docs).
pub(crate) fn modal_damping(
    model: &AssumedModesModel,
    ratios: &ModalDampingRatios,
) -> Result<DMatrix<f64>, CompileError> {
    let n = model.coordinate_count();
    let q = vec![0.0; n];
    let mut data = AssumedModesData::new(model);
    dynamics_terms(model, &mut data, &q, &q).map_err(ModalError::from)?;
    let hessian = potential_hessian(model, &q).map_err(ModalError::from)?;
    let groups = kind_coordinates(model);
    let in_plane = groups[Kind::InPlane as usize].clone();
    let mut out_of_plane: Vec<usize> = groups[1..].concat();
    out_of_plane.sort_unstable();
    let families = if decoupled(&data.mass_matrix, &in_plane, &out_of_plane)
        && decoupled(&hessian, &in_plane, &out_of_plane)
    {
        vec![in_plane, out_of_plane]
    } else {
        vec![model.flexible_coordinates().collect()]
    };
    // Every locked mode: (family, column, ω, kind), ranked by ω within its kind.
    let mut modes = Vec::new();
    let mut solved = Vec::new();
    for (f, free) in families.iter().enumerate() {
        if free.is_empty() {
            continue;
        }
        let family = modal_analysis_of(model, &mut data, &q, free)?;
        for (column, &omega) in family.frequencies_rad_s.iter().enumerate() {
            if omega.is_nan() || omega <= 0.0 {
                return Err(CompileError::UnstableLockedMode {
                    frequency_rad_s: omega,
                });
            }
            let shape: Vec<f64> = family.mode_shapes.column(column).iter().copied().collect();
            modes.push((f, column, omega, kind_of(model, &groups, &shape)));
        }
        solved.push((f, family));
    }
    modes.sort_by(|a, b| a.2.total_cmp(&b.2));
    let mut ranks = [0usize; 3];
    let mut zeta = vec![Vec::new(); families.len()];
    for f in 0..families.len() {
        zeta[f] = vec![0.0; modes.iter().filter(|m| m.0 == f).count()];
    }
    for &(f, column, _, kind) in &modes {
        let rank = ranks[kind as usize];
        ranks[kind as usize] += 1;
        zeta[f][column] = match kind {
            Kind::InPlane => ratio_by_rank(&ratios.in_plane, rank),
            Kind::OutOfPlane => ratio_by_rank(&ratios.out_of_plane, rank),
            Kind::Torsion => ratios
                .torsion
                .unwrap_or_else(|| ratio_by_rank(&ratios.out_of_plane, usize::MAX)),
        };
    }
    for (kind, list) in [
        (Kind::InPlane, &ratios.in_plane),
        (Kind::OutOfPlane, &ratios.out_of_plane),
    ] {
        if list.len() > ranks[kind as usize].max(1) {
            return Err(CompileError::UnusedRatios {
                key: format!("structural_damping.modal-ratios.{}", list_key(kind)),
                given: list.len(),
                modes: ranks[kind as usize],
            });
        }
    }
    let mut c = DMatrix::zeros(n, n);
    for (f, family) in &solved {
        let free = &families[*f];
        let shapes = DMatrix::from_fn(free.len(), family.mode_shapes.ncols(), |r, k| {
            family.mode_shapes[(free[r], k)]
        });
        let block = damping_matrix(
            &select(&data.mass_matrix, free),
            &shapes,
            &family.frequencies_rad_s,
            &zeta[*f],
        );
        for (r, &i) in free.iter().enumerate() {
            for (s, &j) in free.iter().enumerate() {
                c[(i, j)] = block[(r, s)];
            }
        }
    }
    Ok(c)
}

/// Whether X couples no coordinate of `a` to one of `b` beyond round-off.
fn decoupled(x: &DMatrix<f64>, a: &[usize], b: &[usize]) -> bool {
    a.iter().all(|&i| {
        b.iter()
            .all(|&j| x[(i, j)].abs() <= DECOUPLED * (x[(i, i)] * x[(j, j)]).abs().sqrt())
    })
}

/// The kind holding the largest part of the mode's elastic energy
/// ½ φ_gᵀ K_gg φ_g (K of eq 4.40), summed over the links (as
/// `transfer::name_modes` names a mode by its largest group, link by link).
fn kind_of(model: &AssumedModesModel, groups: &[Vec<usize>; 3], phi: &[f64]) -> Kind {
    let k = &model.stiffness;
    let energy = |g: &[usize]| -> f64 {
        g.iter()
            .map(|&a| g.iter().map(|&b| phi[a] * k[(a, b)] * phi[b]).sum::<f64>())
            .sum()
    };
    KINDS
        .into_iter()
        .map(|kind| (kind, energy(&groups[kind as usize])))
        .fold((Kind::InPlane, f64::NEG_INFINITY), |best, (kind, e)| {
            if e > best.1 { (kind, e) } else { best }
        })
        .0
}
