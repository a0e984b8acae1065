//! The reduced 7-DOF model of Chapter 6 behind the arm interface
//! ([`ArmModel`]): its hand-derived, fixed-size internals (dynamics.rs,
//! kinematics.rs, accelerometers.rs) do the work; this file only copies
//! between the interface's slices and the model's arrays.

use crate::accelerometers::{self, CHANNELS};
use crate::arm::{ArmData, ArmModel, Dims, DriveInputs, DynamicsError, SensedLink};
use crate::arm_linear::{ArmLinearModel, ArmLinearizeError};
use crate::dynamics::{self, Damping, Matrix7, Vector7};
use crate::kinematics::{self, DOF};
use crate::linearize::{self, LinearizeOptions, OperatingPoint};
use crate::model::{JointParams, Model, ModelError};
use std::sync::Arc;

/// The reduced model's sizes: 3 joints, q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z]
/// (eq 6.26), accelerometers [a2y, a2z, a3y, a3z] (eq 8.14).
pub const REDUCED_DIMS: Dims = Dims {
    joints: 3,
    coordinates: DOF,
    tip_channels: CHANNELS,
};

fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| v[i])
}

fn array_bool(v: &[bool]) -> [bool; 3] {
    [v[0], v[1], v[2]]
}

impl ArmModel for Model {
    fn name(&self) -> &str {
        &self.name
    }

    fn dims(&self) -> Dims {
        REDUCED_DIMS
    }

    fn joints(&self) -> &[JointParams] {
        &self.joints
    }

    fn gravity_m_s2(&self) -> f64 {
        self.params.g
    }

    fn drive_coordinate(&self, joint: usize) -> usize {
        joint
    }

    fn potential_gradient(&self, q: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&dynamics::potential_gradient(self, &array::<DOF>(q)));
    }

    fn mass_and_forces(
        &self,
        data: &mut ArmData,
        q: &[f64],
        qd: &[f64],
        joint_torque_n_m: &[f64],
        damping: Damping,
    ) {
        let (q, qd) = (array::<DOF>(q), array::<DOF>(qd));
        let t = dynamics::terms(self, &q, &qd);
        let force = dynamics::applied_forces(self, &t, &qd, &array::<3>(joint_torque_n_m), damping);
        for (r, row) in t.mass_matrix.iter().enumerate() {
            data.mass[r * DOF..(r + 1) * DOF].copy_from_slice(row);
        }
        data.force.copy_from_slice(&force);
    }

    /// The 7 × 7 solve of [`dynamics::solve_accelerations`], friction
    /// subtracted after the damping as the plant always did.
    fn accelerations(
        &self,
        _data: &mut ArmData,
        q: &[f64],
        qd: &[f64],
        drive: &DriveInputs,
        qdd: &mut [f64],
        lock_torque: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let (q, qd) = (array::<DOF>(q), array::<DOF>(qd));
        let t = dynamics::terms(self, &q, &qd);
        let mut force = dynamics::applied_forces(self, &t, &qd, &array::<3>(drive.torque_n_m), drive.damping);
        for i in 0..3 {
            if drive.friction_n_m[i] != 0.0 {
                force[i] -= drive.friction_n_m[i];
            }
        }
        let locked = array_bool(drive.locked);
        let (a, lock) = dynamics::solve_accelerations(&t.mass_matrix, &force, locked)
            .ok_or(DynamicsError::MassMatrixNotPositiveDefinite)?;
        qdd.copy_from_slice(&a);
        lock_torque.copy_from_slice(&lock);
        Ok(())
    }

    fn as_dyn(&self) -> &dyn ArmModel {
        self
    }

    fn rest_configuration(&self, theta_rad: &[f64], q: &mut [f64]) {
        let theta = array::<3>(theta_rad);
        let delta = dynamics::static_deflection(self, &theta).unwrap_or([0.0; 4]);
        q[..3].copy_from_slice(&theta);
        q[3..].copy_from_slice(&delta);
    }

    fn tip_specific_force(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let a = accelerometers::tip_specific_force(self, &array(q), &array(qd), &array(qdd));
        out.copy_from_slice(&a);
    }

    fn end_point_vibration_m(&self, q: &[f64]) -> [f64; 2] {
        tip_vibration(self, &array(q))
    }

    fn sensed_links(&self) -> Vec<SensedLink> {
        [
            ("link2", 1, self.params.l2_flexible),
            ("link3", 2, self.params.l3_flexible),
        ]
        .map(|(key, joint, flexible_length_m)| SensedLink {
            key: key.into(),
            joint,
            rigidity_key: format!("{key}.bending_rigidity_n_m2"),
            flexible_length_m,
        })
        .to_vec()
    }

    fn link_tip_deflections_m(&self, q: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&q[3..DOF]);
    }

    fn tip_impulse_response(
        &self,
        q: &[f64],
        impulse_n_s: [f64; 2],
        dqd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let q = array::<DOF>(q);
        let k = kinematics::evaluate(self, &q, &[0.0; DOF]);
        let (s3, c3) = q[2].sin_cos();
        // Forearm y and z axes in F2: columns of R23.
        let p_f2 = [-s3 * impulse_n_s[0], c3 * impulse_n_s[0], impulse_n_s[1]];
        let generalized = Vector7::from_fn(|j, _| kinematics::dot(k.tip.jacobian[j], p_f2));
        let d = Matrix7::from(dynamics::mass_matrix(self, &q));
        let dq = d
            .cholesky()
            .map(|c| c.solve(&generalized))
            .ok_or(DynamicsError::MassMatrixNotPositiveDefinite)?;
        dqd.copy_from_slice(dq.as_slice());
        Ok(())
    }

    fn energies_j(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let (q, qd) = (array::<DOF>(q), array::<DOF>(qd));
        (
            dynamics::kinetic_energy(self, &q, &qd),
            dynamics::potential_energy(self, &q),
        )
    }

    fn with_payload_delta(&self, delta_kg: f64) -> Result<Arc<dyn ArmModel>, ModelError> {
        Ok(Arc::new(Model::with_payload_delta(self, delta_kg)?))
    }

    fn linear_model(&self, theta_rad: &[f64]) -> Result<ArmLinearModel, ArmLinearizeError> {
        let theta: [f64; 3] = theta_rad.try_into().map_err(|_| ArmLinearizeError::JointCount {
            given: theta_rad.len(),
            joints: 3,
        })?;
        let at = OperatingPoint::StaticEquilibrium { theta };
        let lin = linearize::linearize(self, at, LinearizeOptions::default())?;
        Ok(ArmLinearModel {
            a: lin.a,
            b: lin.b,
            q0: lin.q0.to_vec(),
            u0_v: lin.u0.to_vec(),
        })
    }
}

/// Tip displacement relative to the static deflection at the same joint angles
/// (what the tip accelerometers see: the vibration, not the sag), forearm frame.
pub fn tip_vibration(model: &Model, q: &[f64; DOF]) -> [f64; 2] {
    let theta = [q[0], q[1], q[2]];
    let Some(delta) = dynamics::static_deflection(model, &theta) else {
        let d = kinematics::tip_deflection_in_forearm_frame(model, q);
        return [d[1], d[2]];
    };
    // Both deflected positions share the rigid one, so their difference is the vibration.
    let static_q = [
        theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
    ];
    let tip = |q: &[f64; DOF]| kinematics::evaluate(model, q, &[0.0; DOF]).tip.position;
    let (now, sag) = (tip(q), tip(&static_q));
    // F2 → F3 is R23ᵀ.
    let (s3, c3) = q[2].sin_cos();
    let d = [now[0] - sag[0], now[1] - sag[1], now[2] - sag[2]];
    [-s3 * d[0] + c3 * d[1], d[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots;

    /// Zero at the static equilibrium; elsewhere the difference of the two tip
    /// deflections (each against the rigid arm) computed by the kinematics.
    #[test]
    fn tip_vibration_is_the_deflection_beyond_the_sag() {
        let model = robots::thesis();
        let theta = [0.3, 0.6, -0.9];
        let delta = dynamics::static_deflection(&model, &theta).unwrap();
        let mut q = [
            theta[0], theta[1], theta[2], delta[0], delta[1], delta[2], delta[3],
        ];
        let at_rest = tip_vibration(&model, &q);
        assert!(at_rest[0].abs() < 1e-15 && at_rest[1].abs() < 1e-15);
        let sag = kinematics::tip_deflection_in_forearm_frame(&model, &q);
        q[5] += 2e-3;
        q[6] -= 1e-3;
        let now = kinematics::tip_deflection_in_forearm_frame(&model, &q);
        let v = tip_vibration(&model, &q);
        approx::assert_abs_diff_eq!(v[0], now[1] - sag[1], epsilon = 1e-15);
        approx::assert_abs_diff_eq!(v[1], now[2] - sag[2], epsilon = 1e-15);
    }
}
