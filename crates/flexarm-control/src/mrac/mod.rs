//! The model reference adaptive controller of Chapter 9 with the enhanced
//! reference model of §9.8, as run on the arm at 1 kHz (§9.10, Table 11.1).
//!
//! Design (§9.5, §9.8): an LQR gain k on the arm linearised at a design point;
//! the reference model is that linear arm under the LQR, A_m = A_l − B_l k
//! (eq 9.44), driven by r = [θ̇_d; θ_d] through B_m = B_l k_r (eq 9.45) with
//! k_r = k C† (eq 9.46); P solves A_mᵀ P + P A_m = −Q (eq 9.31) and
//! C_e = Bᵀ P (eq 9.38).
//!
//! Run time: the plant state x from the [`LinearizedEstimator`], the model
//! state x_m, the error x_e = x_m − x and y_e = C_e x_e adapt the gains
//! (eqs 9.41 and 9.42), and u = −(k + δk) x + (k_r + δk_r) r (eq 9.20), plus the
//! gravity and friction compensation the thesis ran with (§9.10).
//!
//! Readings chosen where the thesis is silent:
//! - The design point is the static equilibrium at the standard manoeuvre's
//!   end posture (40°, 50°, −40°) (§9.10 does not say; §9.6 used the home
//!   position in simulation), linearised with gravity and damping.
//! - x holds deviations from the design point: joint angles against q0,
//!   deflections as the vibration beyond the static sag (what band-passed
//!   accelerometers see, [`StateEstimate`]), and r = [θ̇_d; θ_d − θ0]. The
//!   feedback replaces the linear model's u0 by the gravity compensation at
//!   the measured angles.
//! - The adaptation signs are derived in [`law`]; eq 9.41 as printed has the
//!   wrong sign on δk.
//! - k_r = k C† (eq 9.46) makes the reference model's steady state differ from
//!   r away from the design point: A_l's gravity stiffness and the sag change
//!   meet the deflection gains (0.1 rad off the design point on every joint
//!   the model settles 12 % beyond it at the shoulder). At the design point,
//!   where the manoeuvre ends, it is exact.

pub mod design;
pub mod law;

pub use design::MracDesign;
pub use law::MracLaw;

use super::compensation::{FrictionCompensation, FrictionCompensationParams, GravityCompensation};
use super::{JointReference, ThesisLayoutController, ThesisMeasurement, saturate};
use crate::arm_design::{DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use crate::observers::{Observer, StateEstimate};
use flexarm_linear::LinearError;
use flexarm_model::kinematics::DOF;
use flexarm_model::linearize::STATES;
use flexarm_model::model::Model;
use flexarm_model::static_sag::StaticSagTable;
use flexarm_model::trajectory::STANDARD_END_DEG;
use nalgebra::{SMatrix, SVector};
use std::sync::Arc;
use thiserror::Error;

/// Number of inputs (amplifier voltages).
pub const INPUTS: usize = 3;
/// Length of the reference r = [θ̇_d; θ_d] of eq 9.46.
pub const REFERENCES: usize = 6;

/// x = [q̇; q] deviations from the design point (docs/conventions.md §3).
pub type StateVector = SVector<f64, STATES>;
/// r = [θ̇_d; θ_d − θ0] (rad/s, rad).
pub type ReferenceVector = SVector<f64, REFERENCES>;
/// Volts.
pub type InputVector = SVector<f64, INPUTS>;
/// k, δk and C_e: 3 × 14.
pub type StateGain = SMatrix<f64, INPUTS, STATES>;
/// k_r, δk_r: 3 × 6.
pub type ReferenceGain = SMatrix<f64, INPUTS, REFERENCES>;
/// 14 × 14.
pub type StateMatrix = SMatrix<f64, STATES, STATES>;
/// 14 × 6.
pub type ReferenceInputMatrix = SMatrix<f64, STATES, REFERENCES>;

/// Indices in x of the outputs C selects (eq 9.46): joint velocities, then angles.
pub const JOINT_STATES: [usize; REFERENCES] = [0, 1, 2, 7, 8, 9];

/// Q of eq 9.47, the weights of the Lyapunov equation 9.31.
pub const THESIS_LYAPUNOV_WEIGHTS: [f64; STATES] = [
    0.2, 1.0, 1.0, 0.1, 0.01, 0.1, 0.01, 1.0, 5.0, 5.0, 1.0, 0.1, 1.0, 0.5,
];

#[derive(Debug, Clone, PartialEq, Error)]
pub enum MracError {
    #[error(transparent)]
    Design(#[from] DesignError),
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("{what} must be {requirement}, got {value}")]
    BadSetting {
        what: &'static str,
        requirement: &'static str,
        value: f64,
    },
}

/// Everything that defines an MRAC instance.
#[derive(Debug, Clone, PartialEq)]
pub struct MracConfig {
    pub name: String,
    /// 1 kHz on the arm (§9.10).
    pub sample_period_s: f64,
    /// Joint angles of the design point (rad, model coordinates): the static
    /// equilibrium the LQR and the reference model are linearised about.
    pub design_angles_rad: [f64; 3],
    /// R_xx and R_uu of the LQR (eqs 8.8 and 8.9).
    pub state_weights: [f64; STATES],
    pub input_weights: [f64; INPUTS],
    /// Q of eq 9.31.
    pub lyapunov_weights: [f64; STATES],
    /// α of eqs 9.41 and 9.42 (α1 = α2, §9.4).
    pub integral_adaptation: f64,
    /// β of eqs 9.41 and 9.42 (β1 = β2).
    pub proportional_adaptation: f64,
    pub estimator: LinearizedEstimatorConfig,
    pub gravity_compensation: bool,
    /// `None` runs without friction compensation and dither.
    pub friction_compensation: Option<FrictionCompensationParams>,
}

impl MracConfig {
    /// §9.10: 1 kHz, α = 1, β = 0.1, Q of eq 9.47, the LQR weights of §8.3,
    /// both compensations. The design point is the standard manoeuvre's end
    /// posture (docs/conventions.md §2), where the arm is regulated and the
    /// tracking measures are taken; the thesis linearised at its home position
    /// for the simulations of §9.6 and does not say where for §9.10.
    pub fn thesis() -> Self {
        MracConfig {
            name: "mrac".into(),
            sample_period_s: 1e-3,
            design_angles_rad: STANDARD_END_DEG.map(f64::to_radians),
            state_weights: THESIS_STATE_WEIGHTS,
            input_weights: THESIS_INPUT_WEIGHTS,
            lyapunov_weights: THESIS_LYAPUNOV_WEIGHTS,
            integral_adaptation: 1.0,
            proportional_adaptation: 0.1,
            estimator: LinearizedEstimatorConfig::thesis(),
            gravity_compensation: true,
            friction_compensation: Some(FrictionCompensationParams::thesis()),
        }
    }

    fn check(&self) -> Result<(), MracError> {
        let positive = |what, value: f64| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(MracError::BadSetting {
                    what,
                    requirement: "positive and finite",
                    value,
                })
            }
        };
        let non_negative = |what, value: f64| {
            if value >= 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(MracError::BadSetting {
                    what,
                    requirement: "non-negative and finite",
                    value,
                })
            }
        };
        positive("sample period", self.sample_period_s)?;
        non_negative("integral adaptation gain α", self.integral_adaptation)?;
        non_negative("proportional adaptation gain β", self.proportional_adaptation)?;
        self.lyapunov_weights
            .iter()
            .try_for_each(|&q| positive("Lyapunov weight", q))?;
        if let Some(theta) = self.design_angles_rad.iter().find(|a| !a.is_finite()) {
            return Err(MracError::BadSetting {
                what: "design angle",
                requirement: "finite",
                value: *theta,
            });
        }
        Ok(())
    }
}

/// MRAC with the enhanced reference model, the linearised estimator and the
/// compensations of §7.5.
#[derive(Debug, Clone)]
pub struct MracController {
    config: MracConfig,
    design: MracDesign,
    law: MracLaw,
    /// Φ, Γ of the sampled reference model.
    model_transition: StateMatrix,
    model_input: ReferenceInputMatrix,
    /// x_m at the current sample.
    model_state: StateVector,
    estimator: LinearizedEstimator,
    /// The nominal amplifier limits (V).
    voltage_limit_v: [f64; 3],
    gravity: Option<GravityCompensation>,
    friction: Option<FrictionCompensation>,
    /// The last command clamped to the nominal amplifier limits: what the
    /// estimator is told was applied.
    applied_v: [f64; 3],
    /// The last sample's estimate and the nominal sag that turns it into q
    /// ([`ThesisLayoutController::estimated_coordinates`], read only when asked).
    estimate: StateEstimate,
    sag: Arc<StaticSagTable>,
}

impl MracController {
    /// Designs the controller on the `nominal` model (§9.5, §9.8).
    pub fn new(config: MracConfig, nominal: &Model) -> Result<Self, MracError> {
        let design = MracDesign::new(&config, nominal)?;
        let (model_transition, model_input) = design.discrete_reference_model(config.sample_period_s)?;
        let estimator_config = LinearizedEstimatorConfig {
            sample_period_s: config.sample_period_s,
            ..config.estimator
        };
        Ok(MracController {
            law: MracLaw::new(
                &design,
                config.integral_adaptation,
                config.proportional_adaptation,
            ),
            model_transition,
            model_input,
            model_state: StateVector::zeros(),
            estimator: LinearizedEstimator::new(estimator_config, nominal),
            voltage_limit_v: nominal.joints.map(|j| j.voltage_limit_v),
            gravity: config
                .gravity_compensation
                .then(|| GravityCompensation::new(nominal)),
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            applied_v: [0.0; 3],
            estimate: StateEstimate::default(),
            sag: Arc::new(StaticSagTable::new(nominal)),
            design,
            config,
        })
    }

    pub fn design(&self) -> &MracDesign {
        &self.design
    }

    pub fn law(&self) -> &MracLaw {
        &self.law
    }

    /// x_m at the current sample.
    pub fn model_state(&self) -> &StateVector {
        &self.model_state
    }

    /// The estimate as deviations from the design point: joint angles against
    /// q0, deflections as the vibration (the deviation from the static sag,
    /// which is what the linear model's deflection states are at q0).
    fn state(&self, estimate: &StateEstimate) -> StateVector {
        let q0 = &self.design.linear.q0;
        let mut x = StateVector::zeros();
        for j in 0..3 {
            x[j] = estimate.joint_velocities_rad_s[j];
            x[7 + j] = estimate.joint_angles_rad[j] - q0[j];
        }
        for i in 0..4 {
            x[3 + i] = estimate.vibration_rates_m_s[i];
            x[10 + i] = estimate.vibration_m[i];
        }
        x
    }

    fn reference(&self, reference: &JointReference) -> ReferenceVector {
        let q0 = &self.design.linear.q0;
        ReferenceVector::from_fn(|i, _| {
            if i < 3 {
                reference.velocities_rad_s[i]
            } else {
                reference.angles_rad[i - 3] - q0[i - 3]
            }
        })
    }
}

impl ThesisLayoutController for MracController {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    /// x_m starts at the measured state (the arm at rest, the vibration the
    /// accelerometers read); δk and δk_r start at zero.
    fn reset(&mut self, measurement: &ThesisMeasurement, _reference: &JointReference) {
        self.estimator.reset(measurement);
        self.estimate = self.estimator.at_rest(measurement);
        self.model_state = self.state(&self.estimate);
        self.law.reset();
        self.applied_v = [0.0; 3];
    }

    /// One 1 kHz sample: estimate, adapt and command at t_k, then advance x_m
    /// to t_{k+1} under the held reference.
    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        let estimate = self.estimator.update(measurement, &self.applied_v);
        self.estimate = estimate;
        let x = self.state(&estimate);
        let r = self.reference(reference);
        let feedback = self
            .law
            .step(&x, &self.model_state, &r, self.config.sample_period_s);
        self.model_state = self.model_transition * self.model_state + self.model_input * r;
        let feedback: [f64; 3] = feedback.into();
        let gravity = self
            .gravity
            .map_or([0.0; 3], |c| c.volts(&measurement.joint_angles_rad));
        let friction = self.friction.map_or([0.0; 3], |c| {
            c.volts(measurement.time_s, &estimate.joint_velocities_rad_s, &feedback)
        });
        let command: [f64; 3] = std::array::from_fn(|j| feedback[j] + gravity[j] + friction[j]);
        self.applied_v = saturate(&command, &self.voltage_limit_v);
        command
    }

    /// The linearised estimator's joint angles (the encoders) and vibration
    /// of the last sample, the nominal sag added. MRAC's adapted gains are
    /// no coordinates and are not reported here ([`MracController::law`]).
    fn estimated_coordinates(&self) -> Option<[f64; DOF]> {
        Some(self.estimate.coordinates(&self.sag))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm_design;
    use flexarm_linear::Mat;
    use flexarm_model::linearize::LinearizeOptions;
    use flexarm_model::robots;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// Without adaptation (α = β = 0) the law is the LQR tracking law
    /// u = −k (x − Cᵀ r), and the linear arm under it is the reference model:
    /// A_l x + B_l u = A_m x + B_m r, with A_l, B_l and k computed afresh.
    #[test]
    fn without_adaptation_the_linear_arm_is_the_reference_model() {
        let config = MracConfig {
            integral_adaptation: 0.0,
            proportional_adaptation: 0.0,
            ..MracConfig::thesis()
        };
        let nominal = robots::thesis();
        let controller = MracController::new(config.clone(), &nominal).unwrap();
        let mut law = controller.law().clone();
        let d = controller.design();
        let lqr = arm_design::lqr_at(
            &nominal,
            config.design_angles_rad,
            LinearizeOptions::default(),
            &THESIS_STATE_WEIGHTS,
            &THESIS_INPUT_WEIGHTS,
            None,
        )
        .unwrap();
        let k = &lqr.regulator.gain;
        let lin = &lqr.linear;
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..20 {
            let x = StateVector::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let x_m = StateVector::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let r = ReferenceVector::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let u = law.step(&x, &x_m, &r, 1e-3);
            let mut tracking = Mat::from_column_slice(STATES, 1, x.as_slice());
            for (i, &s) in JOINT_STATES.iter().enumerate() {
                tracking[(s, 0)] -= r[i];
            }
            let expected = -(k * &tracking);
            for j in 0..INPUTS {
                approx::assert_abs_diff_eq!(u[j], expected[(j, 0)], epsilon = 1e-9 * expected.amax());
            }
            let u_dyn = Mat::from_column_slice(INPUTS, 1, u.as_slice());
            let x_dyn = Mat::from_column_slice(STATES, 1, x.as_slice());
            let plant = &lin.a * &x_dyn + &lin.b * &u_dyn;
            let model = d.a_m * x + d.b_m * r;
            for i in 0..STATES {
                approx::assert_abs_diff_eq!(plant[(i, 0)], model[i], epsilon = 1e-9 * model.amax());
            }
        }
        assert_eq!(law.integrals().0.amax(), 0.0);
    }

    #[test]
    fn bad_settings_are_errors() {
        let model = robots::thesis();
        let bad = [
            MracConfig {
                sample_period_s: 0.0,
                ..MracConfig::thesis()
            },
            MracConfig {
                integral_adaptation: -1.0,
                ..MracConfig::thesis()
            },
            MracConfig {
                lyapunov_weights: [0.0; STATES],
                ..MracConfig::thesis()
            },
        ];
        for config in bad {
            assert!(matches!(
                MracController::new(config, &model),
                Err(MracError::BadSetting { .. })
            ));
        }
    }
}
