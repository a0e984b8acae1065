//! The static configuration an arm rests in at reference joint angles, and
//! the drive torques that hold it there: what a regulator of every coordinate
//! (crate::arm_lqr) must aim at away from its design point, where the links
//! sag differently under gravity and flexible drives wind up differently.
//!
//! The link angles are set to the reference; the other coordinates (the
//! flexible ones and the motor angles of flexible drives) solve the static
//! equations of every coordinate but the drive coordinates, ∂V/∂q = 0, by
//! chord steps with the Hessian of V at the design point, warm-started from
//! the previous sample's solution: a reference that moves smoothly needs only
//! a few steps a sample ([`CHORD_STEPS`], a fixed cap). No allocation.

use flexarm_linear::Mat;
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_linear::ArmLinearModel;
use flexarm_model::dynamics::Damping;
use std::sync::Arc;

/// Chord steps per sample (each one evaluation of the arm's forces).
pub const CHORD_STEPS: usize = 3;

const NO_DAMPING: Damping = Damping {
    viscous: false,
    structural: false,
};

/// The tracker of the reference's static configuration.
#[derive(Debug, Clone)]
pub struct ReferenceStatics {
    arm: Arc<dyn ArmModel>,
    /// The solved coordinates (all but the joints' link angles) and the
    /// coordinates whose static equation holds (all but the drive coordinates).
    unknowns: Vec<usize>,
    equations: Vec<usize>,
    /// The chord step's matrix: the inverse of ∂²V/∂q_E∂q_U at the design point.
    step: Mat,
    /// The configuration (warm start), ∂V/∂q there, scratch.
    q: Vec<f64>,
    gradient: Vec<f64>,
    residual: Vec<f64>,
}

impl ReferenceStatics {
    /// The tracker for `arm`, starting at the equilibrium of `linear` (its
    /// design point); `None` if the static equations are singular there.
    pub fn new(arm: Arc<dyn ArmModel>, linear: &ArmLinearModel) -> Option<Self> {
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let drives: Vec<usize> = (0..m).map(|j| arm.drive_coordinate(j)).collect();
        let unknowns: Vec<usize> = (m..n).collect();
        let equations: Vec<usize> = (0..n).filter(|i| !drives.contains(i)).collect();
        // At the equilibrium ∂q̈/∂q = −D⁻¹ ∂²V/∂q² (the residual is zero), so
        // the Hessian is −D times the position block of A's acceleration rows.
        let mut data = arm.new_data();
        arm.mass_and_forces(&mut data, &linear.q0, &vec![0.0; n], &vec![0.0; m], NO_DAMPING);
        let mass = Mat::from_row_slice(n, n, &data.mass);
        let hessian = -(mass * linear.a.view((0, n), (n, n)));
        let block = Mat::from_fn(equations.len(), unknowns.len(), |r, c| {
            hessian[(equations[r], unknowns[c])]
        });
        let step = block.try_inverse()?;
        Some(ReferenceStatics {
            residual: vec![0.0; equations.len()],
            unknowns,
            equations,
            step,
            q: linear.q0.clone(),
            gradient: vec![0.0; n],
            arm,
        })
    }

    /// The static configuration at the link angles `theta_rad` (after
    /// [`CHORD_STEPS`] from the last one), and into `torque_n_m` the drive
    /// torques that hold it (N·m).
    pub fn solve(&mut self, theta_rad: &[f64], torque_n_m: &mut [f64]) -> &[f64] {
        self.q[..theta_rad.len()].copy_from_slice(theta_rad);
        for _ in 0..CHORD_STEPS {
            self.arm.potential_gradient(&self.q, &mut self.gradient);
            for (r, &e) in self.residual.iter_mut().zip(&self.equations) {
                *r = self.gradient[e];
            }
            for (c, &u) in self.unknowns.iter().enumerate() {
                let change: f64 = self
                    .step
                    .row(c)
                    .iter()
                    .zip(&self.residual)
                    .map(|(a, r)| a * r)
                    .sum();
                self.q[u] -= change;
            }
        }
        self.arm.potential_gradient(&self.q, &mut self.gradient);
        for (j, torque) in torque_n_m.iter_mut().enumerate() {
            *torque = self.gradient[self.arm.drive_coordinate(j)];
        }
        &self.q
    }

    /// The configuration of the last [`ReferenceStatics::solve`].
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// Largest |∂V/∂q| over the static equations at the last solution (N·m or N).
    pub fn residual(&self) -> f64 {
        self.equations
            .iter()
            .map(|&e| self.gradient[e].abs())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexarm_model::robots;

    /// From the design point to a posture 40° away in steps of 0.2° a sample,
    /// as a 1 s manoeuvre sampled at 200 Hz would move: the tracked
    /// configuration is the arm's static deflection there (its own Newton
    /// solve, `rest_configuration`) and the torques hold it.
    #[test]
    fn it_tracks_the_static_deflection_along_a_move() {
        let arm = robots::embedded_arm("thesis-high-order").unwrap().unwrap();
        let design = [0.0, 0.0, 90f64.to_radians()];
        let linear = arm.linear_model(&design).unwrap();
        let mut statics = ReferenceStatics::new(arm.clone(), &linear).unwrap();
        let end = [40f64.to_radians(), 50f64.to_radians(), -40f64.to_radians()];
        let mut torque = [0.0; 3];
        let steps = 200;
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            let theta: Vec<f64> = (0..3).map(|j| design[j] + s * (end[j] - design[j])).collect();
            statics.solve(&theta, &mut torque);
        }
        let q = statics.solve(&end, &mut torque).to_vec();
        let mut rest = vec![0.0; q.len()];
        arm.rest_configuration(&end, &mut rest);
        for i in 0..q.len() {
            approx::assert_abs_diff_eq!(q[i], rest[i], epsilon = 1e-9);
        }
        assert!(statics.residual() < 1e-6, "{}", statics.residual());
        // Held: the static equations of the drive coordinates balance the torques.
        let hold = arm.linear_model(&end).unwrap().u0_v;
        for j in 0..3 {
            let kt = arm.joints()[j].torque_constant_n_m_per_v;
            approx::assert_relative_eq!(torque[j], hold[j] * kt, max_relative = 1e-6, epsilon = 1e-9);
        }
    }
}
