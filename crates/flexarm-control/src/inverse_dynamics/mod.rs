//! The passivity-based adaptive inverse dynamics of Chapter 10 (Slotine and Li)
//! and the composite INV-GS controller of eq 10.52, as run on the arm at 500 Hz
//! with friction compensation (§10.11).
//!
//! Control law, joint rows only (eq 10.34, τ = B†(…)):
//!
//! τ = Y(q, q̇, q̇_r, q̈_r) â + y₀ − K_D s,   s = θ̇ − θ̇_r          (eqs 10.39, 10.44)
//! â⁺ = â − T Γ⁻¹ Yᵀ s                                           (eq 10.46, forward Euler)
//!
//! The adaptation's sign makes V = ½ sᵀ D s + ½ ãᵀ Γ ã (eq 10.38, ã = â − a)
//! non-increasing: the closed loop gives D ṡ + C s = Y ã − K_D s, so
//! V̇ = −sᵀ K_D s + ãᵀ (Yᵀ s + Γ â̇) (Ḋ − 2C skew) and the bracket vanishes.
//!
//! **Reading of the outer loop (eqs 10.20, 10.35 and 10.36).** Eq 10.35 as printed,
//! q̈_r = q̈_d + p² K(p) e with K(p) = K_p + K_v p + K_I/p, would need the
//! third derivative of the error. The thesis' gains (k_p, k_v = 10, 6 for the
//! base; 12, 8 for shoulder and elbow, §10.8) are those of the PD outer loop of
//! eq 10.20, so K(p) is read as acting on e = θ_d − θ to give the correction of
//! the virtual acceleration, p²(θ_r − θ_d) = K(p) e:
//!
//! q̈_r = q̈_d + K_p e + K_v ė + K_I ∫e,   q̇_r = q̇_d + K_v e + K_p ∫e + K_I ∬e,
//!
//! q̇_r being the integral of q̈_r. On s = 0 the error obeys
//! z‴ + K_v z″ + K_p z′ + K_I z = 0 with z = ∬e, Hurwitz for K_v K_p > K_I (all
//! three joints). The integral gains 1, 2, 2 are those of §10.11; its slow
//! pole (≈ −0.1 s⁻¹) is the slow final approach the thesis reports there.
//!
//! The desired deflections are zero (q_d = [θ_d; 0]) and the outer loop acts on
//! the joints only, so the deflection parts of q̇_r, q̈_r are zero. Y is
//! evaluated at the best estimate of the configuration: q = [θ; δ_s(θ) + δ_v],
//! the static sag of the nominal model plus the estimated vibration, and
//! q̇ = [θ̇; δ̇_v]; so Ĝ balances the sagged arm exactly at rest. Gravity is
//! part of Ĝ (adapted through m2, m3): there is no separate gravity
//! compensation.
//!
//! Composite controller (eq 10.52): u = τ/K_T − K_δ [δ̇_v; δ_v] + friction
//! compensation, K_δ the deflection columns (states 3..7 and 10..14 of
//! [`flexarm_model::linearize::STATE_NAMES`]) of the scheduled LQR gain of §8.7 at the
//! current (θ2, θ3), in volts. Joint velocities and vibration come from the
//! [`LinearizedEstimator`] (eqs 8.15, 8.16, 8.17, 8.18 and 8.19).

pub mod regressor;

use super::compensation::{FrictionCompensation, FrictionCompensationParams};
use super::{JointReference, ThesisLayoutController, ThesisMeasurement, saturate};
use crate::gain_schedule::ScheduleLookup;
use crate::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use crate::observers::phase_compensation::PhaseCompensation;
use crate::observers::{Observer, StateEstimate};
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;
use flexarm_model::static_sag::StaticSagTable;
use regressor::PARAMETERS;
use std::sync::Arc;
use thiserror::Error;

/// Gains of the outer loop K(p) = K_p + K_v p + K_I/p (eq 10.36) per joint,
/// read as the virtual-acceleration correction (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterLoopGains {
    /// K_p (s⁻²).
    pub proportional_per_s2: [f64; 3],
    /// K_v (s⁻¹).
    pub derivative_per_s: [f64; 3],
    /// K_I (s⁻³).
    pub integral_per_s3: [f64; 3],
}

impl OuterLoopGains {
    /// §10.8 (k_p, k_v: base 10, 6; shoulder and elbow 12, 8) with the integral
    /// action of §10.11 (1, 2, 2).
    pub fn thesis() -> Self {
        OuterLoopGains {
            proportional_per_s2: [10.0, 12.0, 12.0],
            derivative_per_s: [6.0, 8.0, 8.0],
            integral_per_s3: [1.0, 2.0, 2.0],
        }
    }
}

/// Everything that defines an inverse dynamics controller instance.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamicsConfig {
    pub name: String,
    /// 500 Hz on the arm (§10.11).
    pub sample_period_s: f64,
    pub outer_loop: OuterLoopGains,
    /// K_D of eq 10.50 (N·m·s/rad).
    pub sliding_gain_n_m_s_per_rad: [f64; 3],
    /// Diagonal of Γ (eq 10.51), in the order of [`regressor::parameters`];
    /// `None` keeps the nominal parameters fixed (eq 10.34, the first run of §10.8).
    pub adaptation_weights: Option<[f64; PARAMETERS]>,
    /// The regulator −K_δ [δ̇; δ] of eq 10.52 (needs a gain schedule).
    pub vibration_regulator: bool,
    /// `None` runs without friction compensation and dither.
    pub friction_compensation: Option<FrictionCompensationParams>,
    /// Time constant of the estimator's differentiators (s).
    pub rate_filter_s: f64,
    /// The estimator's deflection phase compensation; `None` (the thesis)
    /// uses the band-passed readings as they are.
    pub phase_compensation: Option<PhaseCompensation>,
}

impl InverseDynamicsConfig {
    /// The composite controller run on the arm (§10.11): 500 Hz, K_D = 40
    /// (eq 10.50), the outer loop of §10.8 plus integral action, Γ = 20 I
    /// (eq 10.51), the scheduled vibration regulator and friction compensation.
    pub fn thesis() -> Self {
        InverseDynamicsConfig {
            name: "inv-gs".into(),
            sample_period_s: 2e-3,
            outer_loop: OuterLoopGains::thesis(),
            sliding_gain_n_m_s_per_rad: [40.0; 3],
            adaptation_weights: Some([20.0; PARAMETERS]),
            vibration_regulator: true,
            friction_compensation: Some(FrictionCompensationParams::thesis()),
            rate_filter_s: LinearizedEstimatorConfig::thesis().rate_filter_s,
            phase_compensation: None,
        }
    }

    /// The adaptive inverse dynamics alone (§10.6-10.8), without the regulator.
    pub fn thesis_without_regulator() -> Self {
        InverseDynamicsConfig {
            name: "inv".into(),
            vibration_regulator: false,
            ..Self::thesis()
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum InverseDynamicsError {
    #[error("sample period must be positive and finite, got {0} s")]
    BadSamplePeriod(f64),
    #[error("adaptation weights (Γ) must be positive and finite, got {0:?}")]
    BadAdaptationWeights([f64; PARAMETERS]),
    #[error("the vibration regulator of eq 10.52 needs a gain schedule")]
    MissingSchedule,
    #[error(
        "the gain schedule was designed for a {schedule_s} s sample period, the controller runs at {controller_s} s"
    )]
    SchedulePeriodMismatch { schedule_s: f64, controller_s: f64 },
}

/// Adaptive inverse dynamics (eqs 10.39, 10.46) with the optional vibration
/// regulator of eq 10.52.
#[derive(Debug, Clone)]
pub struct InverseDynamicsController {
    config: InverseDynamicsConfig,
    /// The controller's model: geometry and stiffness for Y, nominal masses for the sag.
    model: Model,
    /// The nominal model's static sag, tabulated for the per-step lookup.
    sag: StaticSagTable,
    estimator: LinearizedEstimator,
    schedule: Option<Arc<ScheduleLookup>>,
    friction: Option<FrictionCompensation>,
    torque_constant_n_m_per_v: [f64; 3],
    voltage_limit_v: [f64; 3],
    initial_estimates: [f64; PARAMETERS],
    estimates: [f64; PARAMETERS],
    /// ∫e and ∬e of the outer loop (rad·s, rad·s²).
    error_integral: [f64; 3],
    error_double_integral: [f64; 3],
    /// Voltages of the previous sample (for the estimator), clamped at the nominal limits.
    last_volts: [f64; 3],
    /// The configuration Y was last evaluated at, q = [θ; δ_s(θ) + δ_v]:
    /// the controller's estimate of q ([`ThesisLayoutController::estimated_coordinates`]).
    configuration: [f64; DOF],
}

impl InverseDynamicsController {
    /// Builds the controller on the `nominal` model (what the controller
    /// believes the arm to be; its parameters are the initial estimates).
    /// `schedule` supplies K_δ and must be designed for the controller's
    /// sample period (e.g. `ScheduleDesign { sample_time_s: 2e-3, ..ScheduleDesign::thesis(model) }`).
    pub fn new(
        config: InverseDynamicsConfig,
        nominal: &Model,
        schedule: Option<Arc<ScheduleLookup>>,
    ) -> Result<Self, InverseDynamicsError> {
        let period = config.sample_period_s;
        if !(period > 0.0 && period.is_finite()) {
            return Err(InverseDynamicsError::BadSamplePeriod(period));
        }
        if let Some(weights) = config.adaptation_weights
            && !weights.iter().all(|w| *w > 0.0 && w.is_finite())
        {
            return Err(InverseDynamicsError::BadAdaptationWeights(weights));
        }
        if config.vibration_regulator {
            let s = schedule.as_ref().ok_or(InverseDynamicsError::MissingSchedule)?;
            if (s.sample_time_s() - period).abs() > 1e-9 * period {
                return Err(InverseDynamicsError::SchedulePeriodMismatch {
                    schedule_s: s.sample_time_s(),
                    controller_s: period,
                });
            }
        }
        let estimator = LinearizedEstimator::new(
            LinearizedEstimatorConfig {
                sample_period_s: period,
                rate_filter_s: config.rate_filter_s,
                phase_compensation: config.phase_compensation,
            },
            nominal,
        );
        let initial_estimates = regressor::parameters(nominal);
        Ok(InverseDynamicsController {
            estimator,
            schedule: if config.vibration_regulator {
                schedule
            } else {
                None
            },
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            torque_constant_n_m_per_v: nominal.joints.map(|j| j.torque_constant_n_m_per_v),
            voltage_limit_v: nominal.joints.map(|j| j.voltage_limit_v),
            initial_estimates,
            estimates: initial_estimates,
            error_integral: [0.0; 3],
            error_double_integral: [0.0; 3],
            last_volts: [0.0; 3],
            configuration: [0.0; DOF],
            model: nominal.clone(),
            sag: StaticSagTable::new(nominal),
            config,
        })
    }

    /// Current estimates â = [I_m1, I_m2, I_m3 (kg·m²), m2, m3 (kg)].
    pub fn parameter_estimates(&self) -> [f64; PARAMETERS] {
        self.estimates
    }

    /// −K_δ [δ̇_v; δ_v] of eq 10.52 at the current shoulder and elbow angles (V).
    fn vibration_volts(&self, estimate: &StateEstimate, reference: &JointReference) -> [f64; 3] {
        let Some(schedule) = &self.schedule else {
            return [0.0; 3];
        };
        let theta = &estimate.joint_angles_rad;
        // Only the vibration states [δ̇; δ] feed back; the joint rows are the outer loop's.
        let mut x = estimate.deviation(reference);
        for c in (0..3).chain(7..10) {
            x[c] = 0.0;
        }
        schedule.feedback(theta[1], theta[2], &x)
    }
}

impl ThesisLayoutController for InverseDynamicsController {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn reset(&mut self, measurement: &ThesisMeasurement, _reference: &JointReference) {
        self.estimator.reset(measurement);
        self.estimates = self.initial_estimates;
        self.error_integral = [0.0; 3];
        self.error_double_integral = [0.0; 3];
        self.last_volts = [0.0; 3];
        self.configuration = StateEstimate::at_rest(measurement).coordinates(&self.sag);
    }

    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        let period = self.config.sample_period_s;
        let estimate = self.estimator.update(measurement, &self.last_volts);
        let theta = estimate.joint_angles_rad;
        let theta_dot = estimate.joint_velocities_rad_s;
        let g = &self.config.outer_loop;

        // Outer loop: virtual reference velocity and acceleration, and s.
        let mut qd_r = [0.0; DOF];
        let mut qdd_r = [0.0; DOF];
        let mut s = [0.0; 3];
        let mut error = [0.0; 3];
        for j in 0..3 {
            error[j] = reference.angles_rad[j] - theta[j];
            let error_rate = reference.velocities_rad_s[j] - theta_dot[j];
            qdd_r[j] = reference.accelerations_rad_s2[j]
                + g.proportional_per_s2[j] * error[j]
                + g.derivative_per_s[j] * error_rate
                + g.integral_per_s3[j] * self.error_integral[j];
            qd_r[j] = reference.velocities_rad_s[j]
                + g.derivative_per_s[j] * error[j]
                + g.proportional_per_s2[j] * self.error_integral[j]
                + g.integral_per_s3[j] * self.error_double_integral[j];
            s[j] = theta_dot[j] - qd_r[j];
        }

        // The configuration Y is evaluated at: sag plus estimated vibration.
        let q = estimate.coordinates(&self.sag);
        self.configuration = q;
        let mut qd = [0.0; DOF];
        qd[..3].copy_from_slice(&theta_dot);
        qd[3..].copy_from_slice(&estimate.vibration_rates_m_s);
        let regression = regressor::joint_regression(&self.model, &q, &qd, &qd_r, &qdd_r);
        let model_torque = regression.torque_n_m(&self.estimates);
        let feedback_n_m: [f64; 3] =
            std::array::from_fn(|j| -self.config.sliding_gain_n_m_s_per_rad[j] * s[j]);

        // Adaptation (eq 10.46) and the outer loop's integrators, forward Euler.
        if let Some(weights) = self.config.adaptation_weights {
            for c in 0..PARAMETERS {
                let ys: f64 = (0..3).map(|i| regression.regressor[i][c] * s[i]).sum();
                self.estimates[c] -= period * ys / weights[c];
            }
        }
        for j in 0..3 {
            self.error_double_integral[j] += period * self.error_integral[j];
            self.error_integral[j] += period * error[j];
        }

        let kt = self.torque_constant_n_m_per_v;
        let feedback_v: [f64; 3] = std::array::from_fn(|j| feedback_n_m[j] / kt[j]);
        let vibration = self.vibration_volts(&estimate, reference);
        // Eq 7.7 near rest follows the direction the feedback pushes (−K_D s),
        // not the gravity-balancing part of τ.
        let friction = self
            .friction
            .map_or([0.0; 3], |f| f.volts(measurement.time_s, &theta_dot, &feedback_v));
        let volts: [f64; 3] =
            std::array::from_fn(|j| model_torque[j] / kt[j] + feedback_v[j] + vibration[j] + friction[j]);
        self.last_volts = saturate(&volts, &self.voltage_limit_v);
        volts
    }

    /// The configuration of the last sample: the encoders, the nominal sag
    /// and the estimated vibration. The adapted parameters
    /// ([`InverseDynamicsController::parameter_estimates`]) are masses and
    /// inertias, no coordinates, and are not reported here.
    fn estimated_coordinates(&self) -> Option<[f64; DOF]> {
        Some(self.configuration)
    }
}
