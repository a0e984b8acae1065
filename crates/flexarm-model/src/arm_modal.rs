//! Modes of any arm held at a configuration, as a modal test sees them
//! (§5.1): the joints locked by the brakes (the thesis' locked natural
//! frequencies, §4.5 and Table 6.2), or held by a joint PD of given gains
//! (Fig 5.1: the frequencies move with the gain). Both from the arm's own
//! linearisation ([`crate::arm_linear`]), so every arm behind
//! [`ArmModel`] has them; each mode is labelled by the plane the end point
//! moves in (docs/conventions.md §1: in-plane is the links' y, vertical when
//! the arm is upright).

use crate::arm::ArmModel;
use crate::arm_linear::ArmLinearizeError;
use crate::dynamics::Damping;
use crate::eigen::{self, EigenError};
use crate::modal::Plane;
use nalgebra::{Complex, DMatrix};
use serde::Serialize;
use thiserror::Error;

/// How the joints are held during the test.
#[derive(Debug, Clone, PartialEq)]
pub enum Hold {
    /// Every drive coordinate clamped (the brakes): only the flexible
    /// coordinates (and, in an arm with drive stiffness, the link-side joint
    /// angles) move.
    Locked,
    /// A joint PD about the configuration, u = −k_p (θ − θ0) − k_d θ̇ on each
    /// joint's drive coordinate, in volts per radian and volts per rad/s.
    Pd {
        kp_v_per_rad: Vec<f64>,
        kd_v_s_per_rad: Vec<f64>,
    },
}

/// One oscillatory mode of the held arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmMode {
    /// |λ|/2π (Hz): the undamped natural frequency for light damping.
    pub frequency_hz: f64,
    /// ζ = −Re λ / |λ|.
    pub damping_ratio: f64,
    /// The plane the end point moves in most.
    pub plane: Plane,
    /// The in-plane (y) share of the end point's squared displacement in the
    /// mode, in [0, 1]; NaN when the end point does not move (a mode the
    /// end point cannot see, such as the elbow torsion of §5.1.3).
    pub in_plane_share: f64,
    /// The mode shape over the arm's coordinates (real part after the
    /// largest entry is turned real and positive; largest |entry| = 1).
    pub shape: Vec<f64>,
}

/// Why the held modes were not computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmModalError {
    #[error(transparent)]
    Linearize(#[from] ArmLinearizeError),
    #[error(transparent)]
    Eigen(#[from] EigenError),
    #[error("PD gains for {given} joints on an arm of {joints} joints")]
    GainCount { given: usize, joints: usize },
    #[error("PD gain {gain} of joint {joint} is {value}: it must be finite and ≥ 0")]
    Gain {
        gain: &'static str,
        joint: usize,
        value: f64,
    },
    #[error("the locked arm's mass matrix is singular: no coordinate is left free to move")]
    NothingFree,
}

/// The oscillatory modes of `arm` held by `hold` about its static
/// equilibrium at the joint angles `theta_rad` (gravity and damping as in the
/// model), ascending in frequency. Real eigenvalues (rigid or overdamped
/// motion) are left out.
pub fn held_modes(arm: &dyn ArmModel, theta_rad: &[f64], hold: &Hold) -> Result<Vec<ArmMode>, ArmModalError> {
    let lin = arm.linear_model(theta_rad)?;
    let n = arm.dims().coordinates;
    let joints = arm.dims().joints;
    // The system matrix and the map from its eigenvectors' position part to q.
    let (a, position_of): (DMatrix<f64>, Vec<usize>) = match hold {
        Hold::Locked => {
            let drives: Vec<usize> = (0..joints).map(|j| arm.drive_coordinate(j)).collect();
            let free: Vec<usize> = (0..n).filter(|i| !drives.contains(i)).collect();
            (locked_system(arm, &lin.a, &lin.q0, &free)?, free)
        }
        Hold::Pd {
            kp_v_per_rad,
            kd_v_s_per_rad,
        } => {
            for gains in [kp_v_per_rad, kd_v_s_per_rad] {
                if gains.len() != joints {
                    return Err(ArmModalError::GainCount {
                        given: gains.len(),
                        joints,
                    });
                }
            }
            let mut a = lin.a.clone();
            for j in 0..joints {
                let d = arm.drive_coordinate(j);
                for (gain, value, column) in [("k_p", kp_v_per_rad[j], n + d), ("k_d", kd_v_s_per_rad[j], d)]
                {
                    if !(value.is_finite() && value >= 0.0) {
                        return Err(ArmModalError::Gain {
                            gain,
                            joint: j,
                            value,
                        });
                    }
                    // ẋ = A x + B u with u_j = −gain · x[column].
                    for r in 0..2 * n {
                        a[(r, column)] -= lin.b[(r, j)] * value;
                    }
                }
            }
            (a, (0..n).collect())
        }
    };
    let free = position_of.len();
    let eigenvalues = eigen::complex_eigenvalues(&a, "the held arm's system matrix")?;
    let mut modes: Vec<ArmMode> = eigenvalues
        .iter()
        .filter(|l| l.norm() > 1e-6 && l.im > 1e-6 * l.norm())
        .map(|&lambda| {
            let v = eigen::eigenvector(&a, lambda);
            let mut shape = vec![0.0; n];
            let largest = (0..free)
                .map(|k| v[free + k])
                .max_by(|x, y| x.norm().total_cmp(&y.norm()))
                .unwrap_or(Complex::new(1.0, 0.0));
            let turn = largest.conj() / largest.norm().max(f64::MIN_POSITIVE);
            for (k, &i) in position_of.iter().enumerate() {
                shape[i] = (v[free + k] * turn).re / largest.norm().max(f64::MIN_POSITIVE);
            }
            let in_plane_share = end_point_share(arm, &lin.q0, &shape);
            ArmMode {
                frequency_hz: lambda.norm() / std::f64::consts::TAU,
                damping_ratio: -lambda.re / lambda.norm(),
                plane: if in_plane_share >= 0.5 {
                    Plane::InPlane
                } else {
                    Plane::OutOfPlane
                },
                in_plane_share,
                shape,
            }
        })
        .collect();
    modes.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    // A repeated frequency has a two-dimensional eigenspace whose computed
    // vectors are an arbitrary mix; by the arm's mirror symmetry it holds one
    // mode of each plane (as `modal::modes` does for the reduced model).
    for i in 1..modes.len() {
        let (f0, f1) = (modes[i - 1].frequency_hz, modes[i].frequency_hz);
        if (f1 - f0).abs() <= 1e-7 * f1 {
            let first_in = modes[i - 1].in_plane_share >= modes[i].in_plane_share;
            modes[i - 1].plane = if first_in {
                Plane::InPlane
            } else {
                Plane::OutOfPlane
            };
            modes[i].plane = if first_in {
                Plane::OutOfPlane
            } else {
                Plane::InPlane
            };
        }
    }
    Ok(modes)
}

/// The locked subsystem's [ẋ_f] = [[−M_ff⁻¹C_ff, −M_ff⁻¹K_ff], [I, 0]] x_f over
/// the free coordinates, from the unlocked A = [[−M⁻¹C, −M⁻¹K], [I, 0]] and
/// the mass matrix D(q0): C = −D A_vv and K = −D A_vq, then the free rows and
/// columns (a clamped coordinate's constraint force drops out of them).
fn locked_system(
    arm: &dyn ArmModel,
    a: &DMatrix<f64>,
    q0: &[f64],
    free: &[usize],
) -> Result<DMatrix<f64>, ArmModalError> {
    let (n, m) = (q0.len(), free.len());
    let mut data = arm.new_data();
    let none = Damping {
        viscous: false,
        structural: false,
    };
    arm.mass_and_forces(&mut data, q0, &vec![0.0; n], &vec![0.0; arm.dims().joints], none);
    let mass = DMatrix::from_row_slice(n, n, &data.mass);
    let damping = -&mass * a.view((0, 0), (n, n));
    let stiffness = -&mass * a.view((0, n), (n, n));
    let pick = |full: &DMatrix<f64>| DMatrix::from_fn(m, m, |r, c| full[(free[r], free[c])]);
    let lu = pick(&mass).lu();
    let (minv_c, minv_k) = match (lu.solve(&pick(&damping)), lu.solve(&pick(&stiffness))) {
        (Some(c), Some(k)) if m > 0 => (c, k),
        _ => return Err(ArmModalError::NothingFree),
    };
    let mut sys = DMatrix::zeros(2 * m, 2 * m);
    sys.view_mut((0, 0), (m, m)).copy_from(&(-minv_c));
    sys.view_mut((0, m), (m, m)).copy_from(&(-minv_k));
    sys.view_mut((m, 0), (m, m)).fill_with_identity();
    Ok(sys)
}

/// The in-plane share y²/(y² + z²) of the end point's displacement along
/// `shape` (central difference of [`ArmModel::end_point_vibration_m`], a
/// step small enough to be linear); NaN if the end point does not move.
fn end_point_share(arm: &dyn ArmModel, q0: &[f64], shape: &[f64]) -> f64 {
    let step = 1e-6;
    let at = |sign: f64| {
        let q: Vec<f64> = q0.iter().zip(shape).map(|(q, s)| q + sign * step * s).collect();
        arm.end_point_vibration_m(&q)
    };
    let (plus, minus) = (at(1.0), at(-1.0));
    let (y, z) = (plus[0] - minus[0], plus[1] - minus[1]);
    let total = y * y + z * z;
    if total > 0.0 { y * y / total } else { f64::NAN }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assumed_modes::{AssumedModesData, modal_analysis_of, static_deflection};
    use crate::linearize::{LinearizeOptions, OperatingPoint, linearize};
    use crate::{modal, robots};

    /// On the reduced arm the locked modes are those of its own
    /// linearisation with the joints locked (a separate path: the model's
    /// locked dynamics, not the unlocked A and D(q0)), frequency, damping and
    /// plane, straight and bent.
    #[test]
    fn locked_modes_of_the_reduced_arm_are_its_locked_linearisation() {
        let arm = robots::embedded_arm("thesis").unwrap().unwrap();
        for theta in [[0.0, 0.0, 0.0], [0.0, 0.7, 1.4], [0.4, -0.3, -1.1]] {
            let ours = held_modes(arm.as_ref(), &theta, &Hold::Locked).unwrap();
            let options = LinearizeOptions {
                joints_locked: true,
                ..Default::default()
            };
            let lin = linearize(
                &robots::thesis(),
                OperatingPoint::StaticEquilibrium { theta },
                options,
            )
            .unwrap();
            let reference = modal::modes(&lin).unwrap();
            assert_eq!(ours.len(), reference.len(), "at {theta:?}");
            for (o, r) in ours.iter().zip(&reference) {
                approx::assert_relative_eq!(o.frequency_hz, r.frequency_hz, max_relative = 1e-9);
                approx::assert_relative_eq!(o.damping_ratio, r.damping_ratio, max_relative = 1e-7);
                assert_eq!(o.plane, r.plane, "{theta:?} at {} Hz", o.frequency_hz);
            }
        }
    }

    /// On the assumed-modes arm (motor angles held by the brakes, the
    /// link-side joint angles free on the drive stiffness), without damping,
    /// the locked system's frequencies are those of its symmetric modal
    /// analysis K φ = ω² D φ over the same free coordinates (a separate path:
    /// the second derivatives of the potential and the Cholesky of D).
    #[test]
    fn locked_modes_of_the_assumed_modes_arm_are_its_modal_analysis() {
        let mut spec = robots::embedded_flexible_spec("thesis-high-order").unwrap();
        // Undamped: γ acts on the elastic stiffness only (not on gravity's),
        // so even the structural damping is not exactly proportional to K.
        spec.arm.structural_damping = crate::assumed_modes::StructuralDamping::None;
        for joint in &mut spec.arm.joints {
            joint.viscous_damping_n_m_s_rad = 0.0;
        }
        let robot = crate::flexible_robot::compile_flexible(&spec).unwrap();
        let arm: &dyn ArmModel = &robot;
        let theta = [0.2, 0.6, 1.2];
        let ours = held_modes(arm, &theta, &Hold::Locked).unwrap();
        let model = robot.model();
        let equilibrium = static_deflection(model, &theta).unwrap();
        let mut data = AssumedModesData::new(model);
        let drives: Vec<usize> = (0..3).map(|j| arm.drive_coordinate(j)).collect();
        let free: Vec<usize> = (0..model.coordinate_count())
            .filter(|i| !drives.contains(i))
            .collect();
        let reference = modal_analysis_of(model, &mut data, &equilibrium.q, &free).unwrap();
        assert_eq!(ours.len(), reference.frequencies_rad_s.len());
        for (o, w) in ours.iter().zip(&reference.frequencies_rad_s) {
            approx::assert_relative_eq!(o.frequency_hz * std::f64::consts::TAU, *w, max_relative = 1e-8);
        }
    }

    /// PD gains of zero leave the free arm (rigid motion: no extra modes
    /// beyond the unlocked ones); very stiff PD gains approach the locked
    /// frequencies from below (Fig 5.1), and a moderate gain lies between.
    #[test]
    fn pd_held_frequencies_rise_with_the_gain_towards_the_locked_ones() {
        let arm = robots::embedded_arm("thesis").unwrap().unwrap();
        let theta = [0.0, 0.3, 0.5];
        let locked = held_modes(arm.as_ref(), &theta, &Hold::Locked).unwrap();
        let pd = |kp: f64| {
            let hold = Hold::Pd {
                kp_v_per_rad: vec![kp; 3],
                kd_v_s_per_rad: vec![0.0; 3],
            };
            held_modes(arm.as_ref(), &theta, &hold).unwrap()
        };
        let first_in_plane = |modes: &[ArmMode]| {
            modes
                .iter()
                .find(|m| m.plane == Plane::InPlane && m.frequency_hz > 1.0)
                .unwrap()
                .frequency_hz
        };
        let (soft, stiff) = (first_in_plane(&pd(50.0)), first_in_plane(&pd(1e6)));
        let locked_f = first_in_plane(&locked);
        assert!(soft < stiff && stiff < locked_f, "{soft} {stiff} {locked_f}");
        approx::assert_relative_eq!(stiff, locked_f, max_relative = 1e-3);
    }

    #[test]
    fn bad_gains_are_typed_errors() {
        let arm = robots::embedded_arm("thesis").unwrap().unwrap();
        let hold = Hold::Pd {
            kp_v_per_rad: vec![1.0; 2],
            kd_v_s_per_rad: vec![0.0; 3],
        };
        assert!(matches!(
            held_modes(arm.as_ref(), &[0.0; 3], &hold),
            Err(ArmModalError::GainCount { given: 2, joints: 3 })
        ));
        let hold = Hold::Pd {
            kp_v_per_rad: vec![1.0, f64::NAN, 1.0],
            kd_v_s_per_rad: vec![0.0; 3],
        };
        assert!(matches!(
            held_modes(arm.as_ref(), &[0.0; 3], &hold),
            Err(ArmModalError::Gain { joint: 1, .. })
        ));
    }
}
