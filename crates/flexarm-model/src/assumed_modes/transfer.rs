//! Named modes and the poles and zeros of each joint's angle-to-torque
//! transfer function (§4.5, Table 4.1).
//!
//! The arm is linearised about its static equilibrium under gravity at the
//! given joint angles (`static_deflection`), without damping, so every pole
//! and zero is a pair ±iω and is reported by ω. The poles are the eigenvalues
//! of the state matrix: the free arm, torques zero. The zeros of joint j's
//! transfer function are the eigenvalues of the arm with j's measured angle
//! held, "closing each torque/joint angle loop with a very high-gain
//! proportional feedback" (§4.5), every other joint free:
//! - [`MeasuredAngle::Motor`], the encoder's angle (the thesis' encoders sit
//!   on the motors, §3.4.3): the motor angle is clamped (collocated);
//! - [`MeasuredAngle::LinkSide`], the link-side angle θ of eq 4.47: holding
//!   θ through the drive spring slaves the motor angle to the rest (its
//!   equation only fixes τ), so both θ and θm are clamped.
//!
//! With a rigid drive both are the joint angle.
//!
//! Each mode is named by the coordinate group that holds the largest share of
//! its elastic energy ½ φ_gᵀ K_gg φ_g (K of eqs 4.40 and 4.48): the bending of
//! a link in one plane, a link's torsion, or a drive spring. A mode whose
//! elastic energy is less than half of φᵀ(∂²V/∂q²)φ = ω² (a rigid or gravity
//! mode) is named by the joint with the largest share of its kinetic energy.

use crate::assumed_modes::analysis::{ModalError, Modes, modal_analysis_of, static_deflection};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A bending plane of a link frame: deflection along local y or z. In the
/// thesis layout y lies in the arm's vertical plane, z is horizontal
/// (docs/conventions.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Plane {
    Y,
    Z,
}

/// What a mode is, from its shape; links are named by the joint that moves them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ModeKind {
    Bending {
        link: String,
        plane: Plane,
    },
    Torsion {
        link: String,
    },
    /// The drive spring of a flexible joint (eq 4.48).
    Drive {
        joint: String,
    },
    /// Rigid (or gravity) motion of a joint: little elastic energy.
    Joint {
        joint: String,
    },
}

impl ModeKind {
    /// "bending y of the shoulder link", "torsion of the elbow link", "shoulder drive".
    pub fn label(&self) -> String {
        match self {
            ModeKind::Bending { link, plane } => {
                let p = if *plane == Plane::Y { "y" } else { "z" };
                format!("bending {p} of the {link} link")
            }
            ModeKind::Torsion { link } => format!("torsion of the {link} link"),
            ModeKind::Drive { joint } => format!("{joint} drive"),
            ModeKind::Joint { joint } => format!("{joint} joint (rigid)"),
        }
    }
}

/// A mode with its name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedMode {
    pub frequency_hz: f64,
    /// Negative for an unstable rest (−√|ω²|).
    pub frequency_rad_s: f64,
    pub kind: ModeKind,
    pub label: String,
    /// The named group's share of the mode's elastic energy (for `Joint`, of
    /// its block-diagonal kinetic energy), in [0, 1].
    pub share: f64,
}

/// Which coordinates a modal analysis holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Clamp {
    /// Joint and motor angles held: the flexible coordinates alone (locked modes).
    Joints,
    /// The drive coordinates held (the motor angle of a flexible drive, the
    /// joint angle of a rigid one): the fail-safe brakes on the motors, the
    /// grounded condition of the modal test (§5.1.1).
    Brakes,
    /// Nothing held (the poles).
    None,
}

/// The modes at the static equilibrium at `joint_angles_rad` (link-side
/// angles, model coordinates) with `clamp` held, ascending, named.
pub fn modes_at(
    model: &AssumedModesModel,
    joint_angles_rad: &[f64],
    clamp: Clamp,
) -> Result<Vec<NamedMode>, ModalError> {
    let q = static_deflection(model, joint_angles_rad)?.q;
    let n = model.coordinate_count();
    let held: Vec<usize> = match clamp {
        Clamp::Joints => (0..n)
            .filter(|i| !model.flexible_coordinates().contains(i))
            .collect(),
        Clamp::Brakes => (0..model.joint_count())
            .map(|j| drive_coordinate(model, j))
            .collect(),
        Clamp::None => Vec::new(),
    };
    free_modes(model, &q, &held)
}

fn drive_coordinate(model: &AssumedModesModel, joint: usize) -> usize {
    model
        .motor_coordinate(joint)
        .unwrap_or(model.joint_coordinate(joint))
}

fn free_modes(model: &AssumedModesModel, q: &[f64], held: &[usize]) -> Result<Vec<NamedMode>, ModalError> {
    let free: Vec<usize> = (0..model.coordinate_count())
        .filter(|i| !held.contains(i))
        .collect();
    let mut data = AssumedModesData::new(model);
    let modes = modal_analysis_of(model, &mut data, q, &free)?;
    Ok(name_modes(model, &data, &modes))
}

/// Names each mode of `modes` (as `modal_analysis` returns them; `data`
/// holds the mass matrix at the same q) by its largest energy share.
pub fn name_modes(model: &AssumedModesModel, data: &AssumedModesData, modes: &Modes) -> Vec<NamedMode> {
    let mut elastic: Vec<(ModeKind, Vec<usize>)> = Vec::new();
    let mut joints: Vec<(ModeKind, Vec<usize>)> = Vec::new();
    for (j, link) in model.links.iter().enumerate() {
        let name = link.joint_name.clone();
        for (plane, range) in [(Plane::Y, &link.modes_y), (Plane::Z, &link.modes_z)] {
            if !range.is_empty() {
                let kind = ModeKind::Bending {
                    link: name.clone(),
                    plane,
                };
                elastic.push((kind, range.clone().collect()));
            }
        }
        if let Some(t) = link.torsion {
            elastic.push((ModeKind::Torsion { link: name.clone() }, vec![t]));
        }
        let mut own = vec![model.joint_coordinate(j)];
        if let Some(m) = model.motor_coordinate(j) {
            own.push(m);
            elastic.push((ModeKind::Drive { joint: name.clone() }, own.clone()));
        }
        joints.push((ModeKind::Joint { joint: name }, own));
    }
    let quadratic = |m: &nalgebra::DMatrix<f64>, phi: &[f64], group: &[usize]| -> f64 {
        group
            .iter()
            .map(|&a| group.iter().map(|&b| phi[a] * m[(a, b)] * phi[b]).sum::<f64>())
            .sum()
    };
    let mut named = Vec::with_capacity(modes.frequencies_rad_s.len());
    for (c, &omega) in modes.frequencies_rad_s.iter().enumerate() {
        let phi: Vec<f64> = modes.mode_shapes.column(c).iter().copied().collect();
        let best = |groups: &[(ModeKind, Vec<usize>)], m: &nalgebra::DMatrix<f64>| {
            let energies: Vec<f64> = groups.iter().map(|(_, g)| quadratic(m, &phi, g)).collect();
            let total: f64 = energies.iter().sum();
            let (index, top) = energies
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |acc, (i, &e)| if e > acc.1 { (i, e) } else { acc },
                );
            (index, top, total)
        };
        let (index, top, total) = best(&elastic, &model.stiffness);
        let (kind, share) = if !elastic.is_empty() && total > 0.0 && total >= 0.5 * (omega * omega) {
            (elastic[index].0.clone(), top / total)
        } else {
            // Shares of the block-diagonal kinetic energy over the partition
            // joints (with their motors) + link bending and torsion: each
            // block is ≥ 0 (D is positive definite), so a share is ≤ 1, which
            // a share of the full φᵀDφ, whose cross terms may be negative, is not.
            let (index, top, joint_blocks) = best(&joints, &data.mass_matrix);
            let link_blocks: f64 = elastic
                .iter()
                .filter(|(kind, _)| !matches!(kind, ModeKind::Drive { .. }))
                .map(|(_, g)| quadratic(&data.mass_matrix, &phi, g))
                .sum();
            let kinetic = joint_blocks + link_blocks;
            let share = if kinetic > 0.0 { top / kinetic } else { 0.0 };
            (joints[index].0.clone(), share)
        };
        named.push(NamedMode {
            frequency_hz: omega / TAU,
            frequency_rad_s: omega,
            label: kind.label(),
            kind,
            share,
        });
    }
    named
}

/// Which angle a joint's transfer function reads (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeasuredAngle {
    /// The link-side joint angle θ (eq 4.47).
    LinkSide,
    /// The motor angle θm (eq 4.48), what the encoders read.
    Motor,
}

/// The zeros of one joint's angle-to-torque transfer function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTransfer {
    pub joint: String,
    pub angle: MeasuredAngle,
    pub zeros: Vec<NamedMode>,
}

/// Poles (shared by every joint's transfer function) and each joint's zeros.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolesZeros {
    pub joint_angles_rad: Vec<f64>,
    pub poles: Vec<NamedMode>,
    pub joints: Vec<JointTransfer>,
}

/// Poles and zeros of θ_j/τ_j for every joint j at the static equilibrium at
/// `joint_angles_rad` (§4.5; the module docs say what is held).
pub fn poles_and_zeros(
    model: &AssumedModesModel,
    joint_angles_rad: &[f64],
    angle: MeasuredAngle,
) -> Result<PolesZeros, ModalError> {
    let q = static_deflection(model, joint_angles_rad)?.q;
    let poles = free_modes(model, &q, &[])?;
    let mut joints = Vec::with_capacity(model.joint_count());
    for (j, link) in model.links.iter().enumerate() {
        let held: Vec<usize> = match (angle, model.motor_coordinate(j)) {
            (MeasuredAngle::LinkSide, Some(m)) => vec![model.joint_coordinate(j), m],
            (MeasuredAngle::Motor, Some(m)) => vec![m],
            (_, None) => vec![model.joint_coordinate(j)],
        };
        joints.push(JointTransfer {
            joint: link.joint_name.clone(),
            angle,
            zeros: free_modes(model, &q, &held)?,
        });
    }
    Ok(PolesZeros {
        joint_angles_rad: joint_angles_rad.to_vec(),
        poles,
        joints,
    })
}
