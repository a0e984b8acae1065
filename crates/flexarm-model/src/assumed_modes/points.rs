//! Kinematics of any point of a link (eqs 4.33 and 4.34): position, velocity,
//! Jacobian and the velocity-product acceleration, so that the acceleration of
//! the point is J q̈ + J̇ q̇ (a tip accelerometer, later).

use crate::assumed_modes::compile::station;
use crate::assumed_modes::dynamics::{DynamicsError, check_length};
use crate::assumed_modes::kinematics::{walk_links, walk_to_point};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel, FrameBuffers};
use crate::assumed_modes::shapes::{ShapeError, gauss_legendre_unit};
use nalgebra::DMatrix;
use std::sync::OnceLock;
use thiserror::Error;

/// Why a point cannot be evaluated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PointError {
    #[error("link {joint} does not exist (the arm has {count})")]
    UnknownLink { joint: usize, count: usize },
    #[error("{x_m} m is outside link {joint} (length {length_m} m)")]
    OutsideLink { joint: usize, x_m: f64, length_m: f64 },
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    #[error(transparent)]
    Shape(#[from] ShapeError),
}

/// The 24-point Gauss rule of the foreshortening integral up to a point,
/// computed once.
fn inner_points() -> Result<&'static [(f64, f64)], ShapeError> {
    static POINTS: OnceLock<Result<Vec<(f64, f64)>, ShapeError>> = OnceLock::new();
    POINTS
        .get_or_init(|| gauss_legendre_unit(24))
        .as_deref()
        .map_err(Clone::clone)
}

/// A point of a link at (q, q̇), base-frame coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PointKinematics {
    pub position_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
    /// ∂v/∂q̇, 3 × n.
    pub jacobian: DMatrix<f64>,
    /// J̇ q̇: the acceleration at q̈ = 0, m/s².
    pub bias_acceleration_m_s2: [f64; 3],
    /// The deformed frame at the point, by columns (its local axes in the base frame).
    pub rotation: [[f64; 3]; 3],
}

/// The point x (m) along link `joint`, offset by `offset_m` in the deformed
/// frame there.
pub fn point_kinematics(
    model: &AssumedModesModel,
    q: &[f64],
    qd: &[f64],
    joint: usize,
    x_m: f64,
    offset_m: [f64; 3],
) -> Result<PointKinematics, PointError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    let link = model.links.get(joint).ok_or(PointError::UnknownLink {
        joint,
        count: model.links.len(),
    })?;
    if !(0.0..=link.length_m).contains(&x_m) {
        return Err(PointError::OutsideLink {
            joint,
            x_m,
            length_m: link.length_m,
        });
    }
    let at = station(link, x_m, inner_points()?);
    let mut frames = FrameBuffers::<f64>::new(n);
    walk_to_point(model, joint, &at, offset_m, q, qd, &mut frames);
    let f = &frames.chain;
    let mut jacobian = DMatrix::zeros(3, n);
    for &k in &link.active {
        for r in 0..3 {
            jacobian[(r, k)] = f.linear_jacobian[k][r];
        }
    }
    Ok(PointKinematics {
        position_m: f.position,
        velocity_m_s: f.velocity,
        jacobian,
        bias_acceleration_m_s2: f.linear_bias,
        rotation: f.rotation,
    })
}

/// The tip of link `joint` (x = L).
pub fn tip_kinematics(
    model: &AssumedModesModel,
    q: &[f64],
    qd: &[f64],
    joint: usize,
) -> Result<PointKinematics, PointError> {
    let length = model
        .links
        .get(joint)
        .ok_or(PointError::UnknownLink {
            joint,
            count: model.links.len(),
        })?
        .length_m;
    point_kinematics(model, q, qd, joint, length, [0.0; 3])
}

/// A link's deformed tip as [`visit_tips`] sees it: the fields of
/// [`PointKinematics`] the accelerometers need, the Jacobian as the frame's
/// columns (non-zero only for `active`).
pub(crate) struct TipView<'a> {
    pub(crate) position_m: [f64; 3],
    pub(crate) rotation: [[f64; 3]; 3],
    pub(crate) bias_acceleration_m_s2: [f64; 3],
    /// The coordinates that move the tip, ascending.
    pub(crate) active: &'a [usize],
    /// ∂v/∂q̇_k by coordinate k.
    pub(crate) jacobian: &'a [[f64; 3]],
}

/// Every link's deformed tip at (q, q̇) from one walk of the chain in the
/// workspace's frames, calling `visit(joint, tip)` link by link: the same
/// frames [`tip_kinematics`] computes, without a walk per tip and without
/// allocating.
pub(crate) fn visit_tips(
    model: &AssumedModesModel,
    data: &mut AssumedModesData,
    q: &[f64],
    qd: &[f64],
    mut visit: impl FnMut(usize, TipView<'_>),
) -> Result<(), PointError> {
    let n = model.coordinate_count();
    check_length("q", q, n)?;
    check_length("q̇", qd, n)?;
    walk_links(model, q, qd, &mut data.frames, |link, frames| {
        let tip = &frames.tip;
        visit(
            link.joint_coordinate,
            TipView {
                position_m: tip.position,
                rotation: tip.rotation,
                bias_acceleration_m_s2: tip.linear_bias,
                active: &link.active,
                jacobian: &tip.linear_jacobian,
            },
        );
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assumed_modes::{compile, thesis_high_order, thesis_layout, thesis_sized_layout};

    /// One walk gives each link's tip exactly as [`tip_kinematics`] does
    /// link by link, with and without geometric stiffening.
    #[test]
    fn one_walk_gives_every_tip() {
        let mut stiffened = thesis_sized_layout(2, true);
        stiffened.geometric_stiffening = true;
        for spec in [thesis_high_order(), thesis_layout(&stiffened)] {
            let model = compile(&spec).unwrap();
            let mut data = AssumedModesData::new(&model);
            let n = model.coordinate_count();
            let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.011 * i as f64).collect();
            let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.13 * i as f64).collect();
            let mut visited = Vec::new();
            visit_tips(&model, &mut data, &q, &qd, |joint, tip| {
                let expected = tip_kinematics(&model, &q, &qd, joint).unwrap();
                assert_eq!(tip.position_m, expected.position_m);
                assert_eq!(tip.rotation, expected.rotation);
                assert_eq!(tip.bias_acceleration_m_s2, expected.bias_acceleration_m_s2);
                for k in 0..n {
                    let column = if tip.active.contains(&k) {
                        tip.jacobian[k]
                    } else {
                        [0.0; 3]
                    };
                    for r in 0..3 {
                        assert_eq!(column[r], expected.jacobian[(r, k)], "joint {joint}, column {k}");
                    }
                }
                visited.push(joint);
            })
            .unwrap();
            assert_eq!(visited, (0..model.joint_count()).collect::<Vec<_>>());
        }
    }
}
