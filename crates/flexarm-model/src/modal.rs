//! Modal analysis of the linearised arm (§4.5, §5.1.3-5.1.4): natural
//! frequencies, damping ratios and mode shapes of the unlocked system (the
//! poles) or the joint-locked one (the zeros, and what the modal tests of
//! Chapter 5 measured with the brakes on), each mode labelled by the plane it
//! moves in and the link that deflects most.

use crate::eigen::{self, EigenError};
use crate::kinematics::DOF;
use crate::linearize::{LinearModel, LinearizeError, LinearizeOptions, OperatingPoint, linearize};
use crate::model::Model;
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// In the arm's vertical plane (the y deflections) or out of it (z); docs/conventions.md §1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Plane {
    InPlane,
    OutOfPlane,
}

/// The link whose tip deflects most in a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Link {
    Link2,
    Link3,
}

/// One oscillatory mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency |λ|/2π (Hz).
    pub frequency_hz: f64,
    /// ζ = −Re λ / |λ|.
    pub damping_ratio: f64,
    pub plane: Plane,
    pub link: Link,
    /// Magnitudes of the mode shape over q (largest deflection entry = 1;
    /// joint entries in rad per metre of that deflection).
    pub shape_magnitude: [f64; DOF],
}

/// The oscillatory modes of `lin` (poles with positive imaginary part), by
/// ascending natural frequency. Real poles (rigid-body or unstable motion) and
/// the zero poles of locked joints are not modes and are left out. An
/// eigenvalue iteration that does not converge is an error, not a hang.
pub fn modes(lin: &LinearModel) -> Result<Vec<Mode>, EigenError> {
    let a = &lin.a;
    let eigenvalues = eigen::complex_eigenvalues(a, "the linearised arm's A matrix")?;
    let mut modes: Vec<Mode> = eigenvalues
        .iter()
        // Locked joints leave exact zero eigenvalues that rounding may split.
        .filter(|l| l.norm() > 1e-6 && l.im > 1e-6 * l.norm())
        .map(|&lambda| {
            let v = eigen::eigenvector(a, lambda);
            // Position part of the state [q̇; q].
            let shape: [Complex<f64>; DOF] = std::array::from_fn(|i| v[DOF + i]);
            let energy = |i: usize| shape[i].norm_sqr();
            let plane = if energy(3) + energy(5) >= energy(4) + energy(6) {
                Plane::InPlane
            } else {
                Plane::OutOfPlane
            };
            let link = if energy(3) + energy(4) >= energy(5) + energy(6) {
                Link::Link2
            } else {
                Link::Link3
            };
            let largest = (3..DOF)
                .map(|i| shape[i].norm())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            Mode {
                frequency_hz: lambda.norm() / std::f64::consts::TAU,
                damping_ratio: -lambda.re / lambda.norm(),
                plane,
                link,
                shape_magnitude: shape.map(|s| s.norm() / largest),
            }
        })
        .collect();
    modes.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    // A repeated frequency (the vertical arm bends alike in both planes) has
    // a two-dimensional eigenspace; the computed vectors are an arbitrary mix,
    // but by the arm's mirror symmetry it holds one mode of each plane.
    for i in 1..modes.len() {
        let (a, b) = (modes[i - 1].frequency_hz, modes[i].frequency_hz);
        if (b - a).abs() <= 1e-7 * b {
            modes[i - 1].plane = Plane::InPlane;
            modes[i].plane = Plane::OutOfPlane;
        }
    }
    Ok(modes)
}

/// The modes at one configuration of a map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapPoint {
    pub shoulder_rad: f64,
    pub elbow_rad: f64,
    /// All oscillatory modes there, ascending (the dominant four come first).
    pub modes: Vec<Mode>,
}

/// Why a modal map was not computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModalMapError {
    #[error(
        "a modal map of {points} configurations exceeds the limit of {limit} \
         (fewer or coarser angles, e.g. a larger step)"
    )]
    TooManyPoints { points: usize, limit: usize },
    #[error("at shoulder {shoulder_deg:.4}°, elbow {elbow_deg:.4}°")]
    Linearize {
        shoulder_deg: f64,
        elbow_deg: f64,
        #[source]
        source: LinearizeError,
    },
    #[error("at shoulder {shoulder_deg:.4}°, elbow {elbow_deg:.4}°")]
    Eigen {
        shoulder_deg: f64,
        elbow_deg: f64,
        #[source]
        source: EigenError,
    },
}

/// Modes over a grid of shoulder × elbow angles (the analogue of Figures
/// 5.10, 5.11 and 5.12), about the static equilibrium at each point, base angle 0 (it
/// changes nothing, §5.1.4). Points are spread over the available cores;
/// the result is in row-major order (shoulder outer, elbow inner). At most
/// [`crate::bounds::MAX_GRID_POINTS`] points; an error names the configuration
/// where it arose. `progress(done, total)` is called from the worker threads
/// after each point.
pub fn modal_map(
    model: &Model,
    shoulder_rad: &[f64],
    elbow_rad: &[f64],
    options: LinearizeOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<MapPoint>, ModalMapError> {
    let points = shoulder_rad.len().saturating_mul(elbow_rad.len());
    if points > crate::bounds::MAX_GRID_POINTS {
        return Err(ModalMapError::TooManyPoints {
            points,
            limit: crate::bounds::MAX_GRID_POINTS,
        });
    }
    let grid: Vec<(f64, f64)> = shoulder_rad
        .iter()
        .flat_map(|&s| elbow_rad.iter().map(move |&e| (s, e)))
        .collect();
    let done = AtomicUsize::new(0);
    let point = |&(shoulder, elbow): &(f64, f64)| {
        let at = OperatingPoint::StaticEquilibrium {
            theta: [0.0, shoulder, elbow],
        };
        let (shoulder_deg, elbow_deg) = (shoulder.to_degrees(), elbow.to_degrees());
        let lin = linearize(model, at, options).map_err(|source| ModalMapError::Linearize {
            shoulder_deg,
            elbow_deg,
            source,
        })?;
        let point = MapPoint {
            shoulder_rad: shoulder,
            elbow_rad: elbow,
            modes: modes(&lin).map_err(|source| ModalMapError::Eigen {
                shoulder_deg,
                elbow_deg,
                source,
            })?,
        };
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, grid.len());
        Ok(point)
    };
    crate::parallel::try_map(&grid, point)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics;
    use crate::linearize::{LinearizeOptions, OperatingPoint, STATES, linearize};
    use crate::robots;

    fn locked(theta: [f64; 3], damping: bool) -> Vec<Mode> {
        let options = LinearizeOptions {
            damping,
            joints_locked: true,
            ..Default::default()
        };
        modes(
            &linearize(
                &robots::thesis(),
                OperatingPoint::StaticEquilibrium { theta },
                options,
            )
            .unwrap(),
        )
        .unwrap()
    }

    /// The eigenvectors satisfy A v = λ v (residual), checked on the unlocked arm.
    #[test]
    fn eigenvectors_are_eigenvectors() {
        let lin = linearize(
            &robots::thesis(),
            OperatingPoint::StaticEquilibrium {
                theta: [0.0, 0.7, -0.7],
            },
            LinearizeOptions::default(),
        )
        .unwrap();
        let eigenvalues = eigen::complex_eigenvalues(&lin.a, "A").unwrap();
        for lambda in eigenvalues.iter().filter(|l| l.im > 1.0) {
            let v = eigen::eigenvector(&lin.a, *lambda);
            let av = lin.a.map(|x| Complex::new(x, 0.0)) * &v;
            let residual = (av - v.map(|x| x * lambda)).norm() / lambda.norm();
            assert!(residual < 1e-8, "residual {residual} at {lambda}");
        }
    }

    /// Straight horizontal arm: the first locked pair are the two bending
    /// directions at the same frequency, one in each plane; their frequency is
    /// the generalised eigenvalue computed independently.
    #[test]
    fn straight_arm_locked_modes_come_in_plane_pairs() {
        let m = locked([0.0; 3], false);
        assert_eq!(m.len(), 4);
        let w = dynamics::locked_natural_frequencies_rad_s(&robots::thesis(), &[0.0; 3]).unwrap();
        for (mode, w) in m.iter().zip(&w) {
            approx::assert_relative_eq!(mode.frequency_hz * std::f64::consts::TAU, w, max_relative = 1e-9);
            assert!(mode.damping_ratio.abs() < 1e-9);
        }
        assert_ne!(m[0].plane, m[1].plane);
        assert_ne!(m[2].plane, m[3].plane);
        // The first pair moves both masses together, the tip most (§5.1.3).
        assert_eq!(m[0].link, Link::Link3);
    }

    /// §5.1.4: the vertical (in-plane) locked frequencies depend on the elbow
    /// angle alone, not on the shoulder's; checked across the map.
    #[test]
    fn in_plane_locked_frequencies_depend_on_the_elbow_only() {
        let model = robots::thesis();
        let options = LinearizeOptions {
            gravity: false,
            damping: false,
            joints_locked: true,
        };
        let shoulder = [-0.4, 0.3, 1.2];
        let elbow = [-1.2, -0.4, 0.5, 1.3];
        let map = modal_map(&model, &shoulder, &elbow, options, &|_, _| {}).unwrap();
        assert_eq!(map.len(), 12);
        for (e_index, _) in elbow.iter().enumerate() {
            let in_plane = |s_index: usize| -> Vec<f64> {
                map[s_index * elbow.len() + e_index]
                    .modes
                    .iter()
                    .filter(|m| m.plane == Plane::InPlane)
                    .map(|m| m.frequency_hz)
                    .collect()
            };
            let reference = in_plane(0);
            assert_eq!(reference.len(), 2);
            for s_index in 1..shoulder.len() {
                for (a, b) in in_plane(s_index).iter().zip(&reference) {
                    approx::assert_relative_eq!(a, b, max_relative = 1e-9);
                }
            }
        }
    }

    /// With structural damping the first locked mode of each plane has the
    /// robot file's ratio there (the thesis file's modal damping, Tables
    /// 5.2-5.3: 0.68 % vertical, 0.18 % horizontal; docs/conventions.md §6).
    #[test]
    fn first_locked_mode_has_the_specified_damping() {
        let m = locked([0.0; 3], true);
        for (plane, measured) in [(Plane::InPlane, 0.0068), (Plane::OutOfPlane, 0.0018)] {
            let first = m.iter().find(|mode| mode.plane == plane).unwrap();
            approx::assert_relative_eq!(first.damping_ratio, measured, max_relative = 1e-6);
        }
    }

    /// A robot whose base inertia is 1e-20 kg·m² (it passed the robot file's
    /// validation): nalgebra's uncapped QR iteration looped forever on its A
    /// matrix at this configuration (`flexarm modal` hung); now a typed error.
    #[test]
    fn an_ill_conditioned_arm_is_an_eigen_error_not_a_hang() {
        let mut model = robots::thesis();
        model.joints[0].inertia_kg_m2 = 1e-20;
        let theta = [0.0, 40f64.to_radians(), -40f64.to_radians()];
        let lin = linearize(
            &model,
            OperatingPoint::StaticEquilibrium { theta },
            LinearizeOptions::default(),
        )
        .unwrap();
        assert_eq!(
            modes(&lin),
            Err(EigenError::NoConvergence {
                what: "the linearised arm's A matrix",
                iterations: eigen::iteration_cap(STATES),
            })
        );
    }

    /// A map beyond the limit is refused before any point is computed.
    #[test]
    fn a_map_of_too_many_points_is_refused() {
        let angles: Vec<f64> = (0..400).map(|i| f64::from(i) * 1e-3).collect();
        let err = modal_map(
            &robots::thesis(),
            &angles,
            &angles,
            LinearizeOptions::default(),
            &|_, _| {},
        )
        .unwrap_err();
        assert_eq!(
            err,
            ModalMapError::TooManyPoints {
                points: 160_000,
                limit: crate::bounds::MAX_GRID_POINTS
            }
        );
    }
}
