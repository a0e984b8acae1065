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
//! (eqs 9.41-9.42), and u = −(k + δk) x + (k_r + δk_r) r (eq 9.20), plus the
//! gravity and friction compensation the thesis ran with (§9.10).
//!
//! **Signs.** With A_m − A + B k = −B Δ (a matched mismatch), the error obeys
//! ẋ_e = A_m x_e + B (δk − Δ) x − B δk_r r (eq 9.27 with B_m = B k_r), and
//! V = x_eᵀ P x_e + tr(k̃ᵀ k̃)/α + tr(k̃_rᵀ k̃_r)/α, k̃ = δk − Δ, k̃_r = δk_r
//! (eq 9.28 with Φ = Ψ = I/α, the "constant terms" of §9.4), has
//! V̇ = −x_eᵀ Q x_e + 2 tr(k̃ᵀ (y_e xᵀ + δk̇/α)) + 2 tr(k̃_rᵀ (δk̇_r/α − y_e rᵀ)).
//! So δk̇ = −α y_e xᵀ and δk̇_r = +α y_e rᵀ: the signs of eqs 9.36-9.37. The
//! integral forms 9.39 and 9.41 drop the minus on δk (with u = −(k + δk) x
//! that would *raise* V); this module keeps the signs of eqs 9.36-9.37 for
//! both the integral and the proportional (β) parts, so that every term of the
//! adaptation pushes the plant towards the model.

use super::compensation::{FrictionCompensation, FrictionCompensationParams, GravityCompensation};
use super::{Controller, JointReference, Measurement};
use crate::arm_design::{self, DesignError, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::experiments::STANDARD_END_DEG;
use crate::linearize::{LinearModel, LinearizeOptions, STATES};
use crate::model::Model;
use crate::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig, deflection_map};
use crate::observers::{Observer, StateEstimate};
use flexarm_linear::discretize::c2d;
use flexarm_linear::lyapunov::lyap;
use flexarm_linear::{LinearError, Mat};
use nalgebra::{SMatrix, SVector};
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
    /// R_xx and R_uu of the LQR (eqs 8.8-8.9).
    pub state_weights: [f64; STATES],
    pub input_weights: [f64; INPUTS],
    /// Q of eq 9.31.
    pub lyapunov_weights: [f64; STATES],
    /// α of eqs 9.41-9.42 (α1 = α2, §9.4).
    pub integral_adaptation: f64,
    /// β of eqs 9.41-9.42 (β1 = β2).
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
        let a_l = StateMatrix::from_fn(|r, c| linear.a[(r, c)]);
        let b_l = SMatrix::<f64, STATES, INPUTS>::from_fn(|r, c| linear.b[(r, c)]);
        let k = StateGain::from_fn(|r, c| regulator.regulator.gain[(r, c)]);
        // C selects rows with orthonormal rows, so C† = Cᵀ and k C† picks k's columns.
        let k_r = ReferenceGain::from_fn(|r, c| k[(r, JOINT_STATES[c])]);
        let a_m = a_l - b_l * k;
        let b_m = b_l * k_r;
        let q = Mat::from_diagonal(&nalgebra::DVector::from_column_slice(&config.lyapunov_weights));
        let a_m_dyn = Mat::from_fn(STATES, STATES, |r, c| a_m[(r, c)]);
        // A_mᵀ P + P A_m + Q = 0 is lyap's A X + X Aᵀ + Q = 0 with A = A_mᵀ.
        let p_dyn = lyap(&a_m_dyn.transpose(), &q)?;
        let p = StateMatrix::from_fn(|r, c| p_dyn[(r, c)]);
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
    /// x_m[k+1] = Φ x_m[k] + Γ r[k].
    pub fn discrete_reference_model(
        &self,
        sample_period_s: f64,
    ) -> Result<(StateMatrix, ReferenceInputMatrix), MracError> {
        let a = Mat::from_fn(STATES, STATES, |r, c| self.a_m[(r, c)]);
        let b = Mat::from_fn(STATES, REFERENCES, |r, c| self.b_m[(r, c)]);
        let (ad, bd) = c2d(&a, &b, sample_period_s)?;
        Ok((
            StateMatrix::from_fn(|r, c| ad[(r, c)]),
            ReferenceInputMatrix::from_fn(|r, c| bd[(r, c)]),
        ))
    }
}

/// The adaptation law of eqs 9.38-9.42 and the control law 9.20 on fixed-size
/// vectors, with the signs derived in the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct MracLaw {
    k: StateGain,
    k_r: ReferenceGain,
    c_e: StateGain,
    /// α.
    pub integral_gain: f64,
    /// β.
    pub proportional_gain: f64,
    /// ∫ α (−y_e xᵀ) dt, the integral part of δk.
    state_integral: StateGain,
    /// ∫ α y_e rᵀ dt, the integral part of δk_r.
    reference_integral: ReferenceGain,
}

impl MracLaw {
    pub fn new(design: &MracDesign, integral_gain: f64, proportional_gain: f64) -> Self {
        MracLaw {
            k: design.k,
            k_r: design.k_r,
            c_e: design.c_e,
            integral_gain,
            proportional_gain,
            state_integral: StateGain::zeros(),
            reference_integral: ReferenceGain::zeros(),
        }
    }

    /// Zeroes the integral parts of δk and δk_r.
    pub fn reset(&mut self) {
        self.state_integral = StateGain::zeros();
        self.reference_integral = ReferenceGain::zeros();
    }

    /// y_e = C_e (x_m − x) (eqs 9.6, 9.38).
    pub fn output_error(&self, x: &StateVector, x_m: &StateVector) -> InputVector {
        self.c_e * (x_m - x)
    }

    /// The directions of adaptation per unit gain, (−y_e xᵀ, y_e rᵀ): δk̇ and
    /// δk̇_r of eqs 9.36-9.37 are α times them.
    pub fn directions(
        &self,
        x: &StateVector,
        x_m: &StateVector,
        r: &ReferenceVector,
    ) -> (StateGain, ReferenceGain) {
        let y_e = self.output_error(x, x_m);
        (-(y_e * x.transpose()), y_e * r.transpose())
    }

    /// u = −(k + δk) x + (k_r + δk_r) r (eq 9.20), volts about the design point.
    pub fn control(
        &self,
        x: &StateVector,
        r: &ReferenceVector,
        delta_k: &StateGain,
        delta_k_r: &ReferenceGain,
    ) -> InputVector {
        -(self.k + delta_k) * x + (self.k_r + delta_k_r) * r
    }

    /// One sample of length `dt_s`: the integrals advance by α dt times the
    /// directions (rectangle rule), δk = integral + β·direction (eqs 9.41-9.42),
    /// and the control of eq 9.20 is returned.
    pub fn step(
        &mut self,
        x: &StateVector,
        x_m: &StateVector,
        r: &ReferenceVector,
        dt_s: f64,
    ) -> InputVector {
        let (dk, dkr) = self.directions(x, x_m, r);
        self.state_integral += dk * (self.integral_gain * dt_s);
        self.reference_integral += dkr * (self.integral_gain * dt_s);
        let delta_k = self.state_integral + dk * self.proportional_gain;
        let delta_k_r = self.reference_integral + dkr * self.proportional_gain;
        self.control(x, r, &delta_k, &delta_k_r)
    }

    /// The integral parts of (δk, δk_r).
    pub fn integrals(&self) -> (&StateGain, &ReferenceGain) {
        (&self.state_integral, &self.reference_integral)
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
    /// The controller's model, for the deflection map at reset.
    nominal: Model,
    gravity: Option<GravityCompensation>,
    friction: Option<FrictionCompensation>,
    /// The last command clamped to the nominal amplifier limits: what the
    /// estimator is told was applied.
    applied_v: [f64; 3],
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
            nominal: nominal.clone(),
            gravity: config
                .gravity_compensation
                .then(|| GravityCompensation::new(nominal)),
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            applied_v: [0.0; 3],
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

impl Controller for MracController {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    /// x_m starts at the measured state (the arm at rest, the vibration the
    /// accelerometers read); δk and δk_r start at zero.
    fn reset(&mut self, measurement: &Measurement, _reference: &JointReference) {
        self.estimator.reset(measurement);
        let w = deflection_map(&self.nominal, measurement.joint_angles_rad[2]);
        let a = &measurement.tip_accelerations_m_s2;
        let at_rest = StateEstimate {
            joint_angles_rad: measurement.joint_angles_rad,
            vibration_m: std::array::from_fn(|i| (0..4).map(|c| w[(i, c)] * a[c]).sum()),
            ..Default::default()
        };
        self.model_state = self.state(&at_rest);
        self.law.reset();
        self.applied_v = [0.0; 3];
    }

    /// One 1 kHz sample: estimate, adapt and command at t_k, then advance x_m
    /// to t_{k+1} under the held reference.
    fn update(&mut self, measurement: &Measurement, reference: &JointReference) -> [f64; 3] {
        let estimate = self.estimator.update(measurement, &self.applied_v);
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
        self.applied_v = std::array::from_fn(|j| {
            let limit = self.nominal.joints[j].voltage_limit_v;
            command[j].clamp(-limit, limit)
        });
        command
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::{STANDARD_START_DEG, standard_manoeuvre};
    use crate::linearize::{OperatingPoint, linearize};
    use crate::plant::{Integrator, Plant, PlantOptions, PlantState};
    use crate::robots;
    use crate::sensors::AccelerometerConfig;
    use crate::sim::{self, RunConfig};
    use flexarm_linear::discretize::pinv;

    fn design() -> MracDesign {
        MracDesign::new(&MracConfig::thesis(), &robots::thesis()).unwrap()
    }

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

    fn dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat {
        Mat::from_fn(R, C, |r, c| m[(r, c)])
    }

    /// A deterministic pseudo-random number in [−1, 1) (a 64-bit LCG).
    fn uniform(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Erzberger's conditions (eqs 9.13-9.14) for the model of §9.8, with B† and
    /// A_l from an independent linearisation; P of eq 9.31 is positive definite.
    #[test]
    fn enhanced_reference_model_meets_erzbergers_conditions() {
        let d = design();
        let lin = linear_arm();
        let b = &lin.b;
        let projector = Mat::identity(STATES, STATES) - b * pinv(b, None);
        let a_gap = &projector * (dynamic(&d.a_m) - &lin.a);
        let b_gap = &projector * dynamic(&d.b_m);
        assert!(
            a_gap.norm() < 1e-12 * lin.a.norm(),
            "{} vs {}",
            a_gap.norm(),
            lin.a.norm()
        );
        assert!(b_gap.norm() < 1e-12 * d.b_m.norm(), "{}", b_gap.norm());
        // And A_m is the LQR closed loop: stable, so P > 0 with Q > 0.
        let p_eigen = d.p.symmetric_eigenvalues();
        assert!(p_eigen.min() > 0.0, "{p_eigen}");
        let q = StateMatrix::from_diagonal(&StateVector::from_column_slice(&THESIS_LYAPUNOV_WEIGHTS));
        let residual = d.a_m.transpose() * d.p + d.p * d.a_m + q;
        assert!(residual.norm() < 1e-9 * q.norm(), "{}", residual.norm());
    }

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
        let lin = linear_arm();
        let mut seed = 7;
        for _ in 0..20 {
            let x = StateVector::from_fn(|_, _| uniform(&mut seed));
            let x_m = StateVector::from_fn(|_, _| uniform(&mut seed));
            let r = ReferenceVector::from_fn(|_, _| uniform(&mut seed));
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

    /// §9.4: on a linear arm with a matched mismatch A = A_l + B_l Δ, the
    /// pure-integral law (β = 0) makes V = x_eᵀ P x_e + tr(k̃ᵀ k̃)/α + tr(k̃_rᵀ k̃_r)/α,
    /// k̃ = δk − Δ, k̃_r = δk_r (the ideal adjustments δk* = Δ, δk_r* = 0), a
    /// Lyapunov function: V̇ = −x_eᵀ Q x_e. Integrated with RK4 (plant, model,
    /// gains and ∫ x_eᵀ Q x_e dt together), V never rises, V + ∫ x_eᵀ Q x_e
    /// stays V(0), and the model-following error decays.
    #[test]
    fn adaptation_makes_the_lyapunov_function_decrease() {
        const N: usize = 2 * STATES + INPUTS * (STATES + REFERENCES) + 1;
        let d = design();
        let alpha = 200.0;
        let law = MracLaw::new(&d, alpha, 0.0);
        let b = SMatrix::<f64, STATES, INPUTS>::from_fn(|r, c| d.linear.b[(r, c)]);
        let a_l = StateMatrix::from_fn(|r, c| d.linear.a[(r, c)]);
        // The arm is 40 % weaker in feedback than designed and has a spring on the angles.
        let mut mismatch = d.k * 0.4;
        for j in 0..INPUTS {
            mismatch[(j, 7 + j)] += 3.0;
        }
        let a = a_l + b * mismatch;
        let q = StateMatrix::from_diagonal(&StateVector::from_column_slice(&THESIS_LYAPUNOV_WEIGHTS));
        let reference = |t: f64| {
            let (amplitude, omega) = ([0.3, 0.2, 0.25], [1.3, 2.1, 0.7]);
            ReferenceVector::from_fn(|i, _| {
                let j = i % 3;
                if i < 3 {
                    amplitude[j] * omega[j] * (omega[j] * t).cos()
                } else {
                    amplitude[j] * (omega[j] * t).sin()
                }
            })
        };
        let unpack = |z: &SVector<f64, N>| {
            let x = StateVector::from_fn(|i, _| z[i]);
            let x_m = StateVector::from_fn(|i, _| z[STATES + i]);
            let dk = StateGain::from_column_slice(&z.as_slice()[2 * STATES..2 * STATES + INPUTS * STATES]);
            let start = 2 * STATES + INPUTS * STATES;
            let dkr = ReferenceGain::from_column_slice(&z.as_slice()[start..start + INPUTS * REFERENCES]);
            (x, x_m, dk, dkr)
        };
        let rate = |t: f64, z: &SVector<f64, N>| {
            let (x, x_m, dk, dkr) = unpack(z);
            let r = reference(t);
            let u = law.control(&x, &r, &dk, &dkr);
            let (gx, gr) = law.directions(&x, &x_m, &r);
            let x_e = x_m - x;
            let mut dz = SVector::<f64, N>::zeros();
            let gains = 2 * STATES;
            let reference_gains = gains + INPUTS * STATES;
            dz.fixed_rows_mut::<STATES>(0).copy_from(&(a * x + b * u));
            dz.fixed_rows_mut::<STATES>(STATES)
                .copy_from(&(d.a_m * x_m + d.b_m * r));
            dz.as_mut_slice()[gains..reference_gains].copy_from_slice((gx * alpha).as_slice());
            dz.as_mut_slice()[reference_gains..N - 1].copy_from_slice((gr * alpha).as_slice());
            dz[N - 1] = x_e.dot(&(q * x_e));
            dz
        };
        let lyapunov = |z: &SVector<f64, N>| {
            let (x, x_m, dk, dkr) = unpack(z);
            let x_e = x_m - x;
            let k_tilde = dk - mismatch;
            (x_e.transpose() * d.p * x_e)[(0, 0)] + (k_tilde.norm_squared() + dkr.norm_squared()) / alpha
        };
        // Start on the model with unadapted gains.
        let mut z = SVector::<f64, N>::zeros();
        let (h, steps) = (1e-3, 40_000);
        let v0 = lyapunov(&z);
        let mut v = v0;
        let mut peak_error: f64 = 0.0;
        let mut late_error: f64 = 0.0;
        for n in 0..steps {
            let t = n as f64 * h;
            let k1 = rate(t, &z);
            let k2 = rate(t + h / 2.0, &(z + k1 * (h / 2.0)));
            let k3 = rate(t + h / 2.0, &(z + k2 * (h / 2.0)));
            let k4 = rate(t + h, &(z + k3 * h));
            z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            let next = lyapunov(&z);
            assert!(next <= v + 1e-12 * v0, "V rose at t = {t}: {v} → {next}");
            v = next;
            let (x, x_m, _, _) = unpack(&z);
            let error = (x_m - x).norm();
            peak_error = peak_error.max(error);
            if n >= steps - 5000 {
                late_error = late_error.max(error);
            }
        }
        // Dissipation identity: V(T) + ∫ x_eᵀ Q x_e dt = V(0).
        let dissipated = z[N - 1];
        approx::assert_relative_eq!(v + dissipated, v0, max_relative = 1e-8);
        assert!(dissipated > 0.01 * v0, "{dissipated} of {v0}");
        assert!(
            late_error < 0.05 * peak_error,
            "late {late_error}, peak {peak_error}"
        );
    }

    /// The standard manoeuvre (0°, 90°, 0°) → (40°, 50°, −40°) in 1 s on the
    /// simulated arm (payload as designed, accelerometers on, friction in the
    /// plant): after 3 s every joint is within 0.2° of the target, the
    /// end-point vibration of the last second is below 3 mm, and the motion
    /// stays bounded (vibration under 10 cm, finite commands).
    #[test]
    fn standard_manoeuvre_reaches_the_target() {
        let model = robots::thesis();
        let mut controller = MracController::new(MracConfig::thesis(), &model).unwrap();
        let config = RunConfig {
            duration_s: 3.0,
            log_period_s: 1e-2,
            initial_state: PlantState::at_rest(&model, STANDARD_START_DEG.map(f64::to_radians)),
            trajectory: standard_manoeuvre(),
            impulse: None,
            accelerometers: Some(AccelerometerConfig::default()),
        };
        let mut plant = Plant::new(model, Integrator::default(), PlantOptions::default());
        let log = sim::run(&mut plant, &mut controller, &config, &mut |_| {}).unwrap();
        let last = log.rows.last().unwrap();
        let errors_deg: [f64; 3] =
            std::array::from_fn(|j| last.joint_angles_rad[j].to_degrees() - STANDARD_END_DEG[j]);
        let peak_vibration = |from_s: f64| {
            log.rows
                .iter()
                .filter(|r| r.time_s >= from_s)
                .flat_map(|r| r.tip_vibration_m)
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        assert!(errors_deg.iter().all(|e| e.abs() < 0.2), "{errors_deg:?}");
        assert!(peak_vibration(2.0) < 3e-3, "{}", peak_vibration(2.0));
        assert!(peak_vibration(0.0) < 0.1, "{}", peak_vibration(0.0));
        assert!(
            log.rows
                .iter()
                .all(|r| r.voltages_v.iter().all(|v| v.is_finite()))
        );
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
