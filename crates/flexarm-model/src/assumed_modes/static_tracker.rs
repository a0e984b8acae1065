//! The static deflection followed along a motion: what the end-point
//! vibration is measured from at every signal sample (1 kHz). A cold
//! [`static_deflection`] runs Newton with the exact Hessian of V (dual
//! numbers) from the undeformed arm; between two samples the joint angles move
//! little, so [`StaticTracker`] starts from the last solution and iterates
//! with the last Hessian held (the chord method: linear convergence at the
//! rate the Hessian changed), refactoring by a cold solve when that fails.

use crate::assumed_modes::analysis::{ModalError, StaticEquilibrium, select, static_deflection};
use crate::assumed_modes::cholesky::{cholesky_in_place, cholesky_solve};
use crate::assumed_modes::dynamics::{evaluate_potential_gradient, potential_hessian};
use crate::assumed_modes::model::{AssumedModesData, AssumedModesModel};
use nalgebra::DMatrix;

/// Chord iterations before a cold solve takes over.
const CHORD_ITERATIONS: usize = 30;

/// The last static solution and the factor of its flexible-coordinate Hessian.
#[derive(Debug, Clone)]
pub struct StaticTracker {
    last: Option<(Vec<f64>, StaticEquilibrium, DMatrix<f64>)>,
    data: AssumedModesData,
    flexible: Vec<usize>,
    step: Vec<f64>,
    zero: Vec<f64>,
}

impl StaticTracker {
    pub fn new(model: &AssumedModesModel) -> Self {
        let n = model.coordinate_count();
        StaticTracker {
            last: None,
            data: AssumedModesData::new(model),
            flexible: model.flexible_coordinates().collect(),
            step: vec![0.0; model.flexible_coordinates().len()],
            zero: vec![0.0; n],
        }
    }

    /// The static configuration at `joint_angles_rad`: its joint angles and
    /// flexible coordinates as [`static_deflection`]'s `q`; the motor angles
    /// of flexible drives follow the joint angles from the last cold solve
    /// (they do not enter the links' equilibrium).
    pub fn solve(
        &mut self,
        model: &AssumedModesModel,
        joint_angles_rad: &[f64],
    ) -> Result<&[f64], ModalError> {
        let warm = match &self.last {
            Some((angles, _, _)) if angles == joint_angles_rad => true,
            Some(_) => self.chord(model, joint_angles_rad),
            None => false,
        };
        if !warm {
            let eq = static_deflection(model, joint_angles_rad)?;
            let mut k = select(&potential_hessian(model, &eq.q)?, &self.flexible);
            cholesky_in_place(&mut k).map_err(|pivot| ModalError::SingularStiffness {
                coordinate: model.coordinate_names()[self.flexible[pivot]].clone(),
            })?;
            self.last = Some((joint_angles_rad.to_vec(), eq, k));
        }
        Ok(&self.last.as_ref().map(|(_, eq, _)| eq).expect("solved above").q)
    }

    /// Chord iterations from the last solution at the new angles; `false`
    /// when they do not converge (the caller solves cold).
    fn chord(&mut self, model: &AssumedModesModel, joint_angles_rad: &[f64]) -> bool {
        let Some((angles, eq, k)) = self.last.as_mut() else {
            return false;
        };
        let q = &mut eq.q;
        for (j, &a) in joint_angles_rad.iter().enumerate() {
            let link_side = model.joint_coordinate(j);
            if let Some(m) = model.motor_coordinate(j) {
                q[m] += a - q[link_side];
            }
            q[link_side] = a;
        }
        for _ in 0..CHORD_ITERATIONS {
            evaluate_potential_gradient(model, &mut self.data, q, &self.zero);
            for (s, &i) in self.step.iter_mut().zip(&self.flexible) {
                *s = -self.data.potential_gradient[i];
            }
            cholesky_solve(k, &mut self.step);
            let mut largest = 0.0f64;
            for (s, &i) in self.step.iter().zip(&self.flexible) {
                q[i] += s;
                largest = largest.max(s.abs());
            }
            let size = q.iter().fold(1e-3f64, |m, x| m.max(x.abs()));
            if !largest.is_finite() {
                return false;
            }
            if largest <= 1e-13 * size {
                angles.copy_from_slice(joint_angles_rad);
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assumed_modes::{compile, thesis_high_order};

    /// Along a motion (1 ms steps of a 1 rad/s sweep, then a jump), the
    /// tracked static deflection equals a cold Newton solve at every sample:
    /// both satisfy ∂V/∂p = 0 to round-off.
    #[test]
    fn tracked_static_deflection_equals_the_cold_solve() {
        let model = compile(&thesis_high_order()).unwrap();
        let mut tracker = StaticTracker::new(&model);
        let flexible: Vec<usize> = model.flexible_coordinates().collect();
        let mut angles: Vec<[f64; 3]> = (0..50)
            .map(|k| [0.001 * k as f64, 0.3 + 0.001 * k as f64, -0.5])
            .collect();
        angles.push([0.5, 1.2, 0.4]);
        for theta in &angles {
            let cold = static_deflection(&model, theta).unwrap();
            let tracked = tracker.solve(&model, theta).unwrap();
            for &i in &flexible {
                approx::assert_abs_diff_eq!(tracked[i], cold.q[i], epsilon = 1e-12);
            }
        }
    }
}
