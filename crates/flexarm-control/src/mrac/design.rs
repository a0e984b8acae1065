//! Design time of §9.5 with the reference model of §9.8: the LQR, the
//! reference model, P of the Lyapunov equation 9.31 and C_e of eq 9.38.

use super::{
    INPUTS, JOINT_STATES, MracConfig, MracError, ReferenceGain, ReferenceInputMatrix, StateGain, StateMatrix,
};
use crate::arm_design;
use flexarm_linear::Mat;
use flexarm_linear::discretize::c2d;
use flexarm_linear::lyapunov::lyap;
use flexarm_model::linearize::{LinearModel, LinearizeOptions, STATES};
use flexarm_model::model::Model;
use nalgebra::SMatrix;

/// The design-time matrices of §9.5 and §9.8 (continuous time).
#[derive(Debug, Clone, PartialEq)]
pub struct MracDesign {
    /// The arm linearised at the design point (gravity and damping on).
    pub linear: LinearModel,
    /// LQR gain k (u = −k x).
    pub k: StateGain,
    /// k_r = k C† (eq 9.46).
    pub k_r: ReferenceGain,
    /// A_m = A_l − B_l k (eq 9.44).
    pub a_m: StateMatrix,
    /// B_m = B_l k_r (eq 9.45).
    pub b_m: ReferenceInputMatrix,
    /// P of eq 9.31.
    pub p: StateMatrix,
    /// C_e = Bᵀ P (eq 9.38).
    pub c_e: StateGain,
}

impl MracDesign {
    /// Steps 1-5 of §9.5 with the reference model of §9.8.
    pub fn new(config: &MracConfig, nominal: &Model) -> Result<Self, MracError> {
        config.check()?;
        let options = LinearizeOptions {
            gravity: true,
            damping: true,
            joints_locked: false,
        };
        let regulator = arm_design::lqr_at(
            nominal,
            config.design_angles_rad,
            options,
            &config.state_weights,
            &config.input_weights,
            None,
        )?;
        let linear = regulator.linear;
        let a_l = to_static(&linear.a);
        let b_l = to_static::<STATES, INPUTS>(&linear.b);
        let k = to_static(&regulator.regulator.gain);
        // C selects rows with orthonormal rows, so C† = Cᵀ and k C† picks k's columns.
        let k_r = ReferenceGain::from_fn(|r, c| k[(r, JOINT_STATES[c])]);
        let a_m = a_l - b_l * k;
        let b_m = b_l * k_r;
        let q = Mat::from_diagonal(&nalgebra::DVector::from_column_slice(&config.lyapunov_weights));
        // A_mᵀ P + P A_m + Q = 0 is lyap's A X + X Aᵀ + Q = 0 with A = A_mᵀ.
        let p_dyn = lyap(&to_dynamic(&a_m.transpose()), &q)?;
        let p = to_static(&p_dyn);
        let c_e = b_l.transpose() * p;
        Ok(MracDesign {
            linear,
            k,
            k_r,
            a_m,
            b_m,
            p,
            c_e,
        })
    }

    /// The reference model 9.3 sampled with a zero-order hold on r:
    /// `x_m[k+1] = Φ x_m[k] + Γ r[k]`.
    pub fn discrete_reference_model(
        &self,
        sample_period_s: f64,
    ) -> Result<(StateMatrix, ReferenceInputMatrix), MracError> {
        let (ad, bd) = c2d(&to_dynamic(&self.a_m), &to_dynamic(&self.b_m), sample_period_s)?;
        Ok((to_static(&ad), to_static(&bd)))
    }
}

/// A fixed-size copy of a design-time matrix (shapes fixed by the linear model).
fn to_static<const R: usize, const C: usize>(m: &Mat) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|r, c| m[(r, c)])
}

fn to_dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat {
    Mat::from_fn(R, C, |r, c| m[(r, c)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mrac::{StateVector, THESIS_LYAPUNOV_WEIGHTS};
    use flexarm_linear::discretize::pinv;
    use flexarm_model::linearize::{OperatingPoint, linearize};
    use flexarm_model::robots;
    use flexarm_model::trajectory::STANDARD_END_DEG;

    /// The arm linearised again at the thesis design point, independently of the design.
    fn linear_arm() -> LinearModel {
        let options = LinearizeOptions::default();
        let theta = STANDARD_END_DEG.map(f64::to_radians);
        linearize(
            &robots::thesis(),
            OperatingPoint::StaticEquilibrium { theta },
            options,
        )
        .unwrap()
    }

    /// Erzberger's conditions (eqs 9.13 and 9.14) for the model of §9.8, with B† and
    /// A_l from an independent linearisation; P of eq 9.31 is positive definite.
    #[test]
    fn enhanced_reference_model_meets_erzbergers_conditions() {
        let d = MracDesign::new(&MracConfig::thesis(), &robots::thesis()).unwrap();
        let lin = linear_arm();
        let b = &lin.b;
        let projector = Mat::identity(STATES, STATES) - b * pinv(b, None).unwrap();
        let a_gap = &projector * (to_dynamic(&d.a_m) - &lin.a);
        let b_gap = &projector * to_dynamic(&d.b_m);
        assert!(
            a_gap.norm() < 1e-12 * lin.a.norm(),
            "{} vs {}",
            a_gap.norm(),
            lin.a.norm()
        );
        assert!(b_gap.norm() < 1e-12 * d.b_m.norm(), "{}", b_gap.norm());
        // And A_m is the LQR closed loop: stable, so P > 0 with Q > 0.
        let p_eigen = flexarm_model::eigen::symmetric_eigenvalues(&to_dynamic(&d.p), "P").unwrap();
        assert!(p_eigen.iter().all(|l| *l > 0.0), "{p_eigen:?}");
        let q = StateMatrix::from_diagonal(&StateVector::from_column_slice(&THESIS_LYAPUNOV_WEIGHTS));
        let residual = d.a_m.transpose() * d.p + d.p * d.a_m + q;
        assert!(residual.norm() < 1e-9 * q.norm(), "{}", residual.norm());
    }
}
