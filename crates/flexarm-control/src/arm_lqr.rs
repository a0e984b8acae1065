//! LQR for an arm of any shape: the sampled-data regulator of §8.3 (the
//! continuous cost turned into its exact discrete equivalent, Appendix B.2.1)
//! on the arm linearised at a design configuration ([`ArmModel::linear_model`]),
//! with the full state estimated by a steady-state Kalman filter from the
//! encoders alone (`dlqe`), plus gravity compensation from the design model
//! (§7.5.1, [`ArmGravity`]).
//!
//! The thesis' LQR (crate::lqr) estimates its 14 states from the encoders and
//! the tip accelerometers through the reduced model's kinematics (§8.4); this
//! one needs no model of the sensors beyond the encoders, so it runs on any
//! arm whose flexible modes the joint angles observe. States x = [q̇; q − q0]
//! over every coordinate of the arm (docs/conventions.md §8); the reference
//! moves the joint and motor coordinates, the flexible ones are regulated to
//! their design-point deflection.
//!
//! Per sample, with y the encoder angles less their design values:
//! x̂ ← x̂ + M (y − C x̂) (measurement update), u = g(θ)/K_T + u_f − K (x̂ − x_r)
//! (u_f: eq 7.7 on three-joint arms, as the thesis' LQR has it), then
//! x̂ ← A_d x̂ + B_d (u_sat − u0) (prediction with the voltages applied).

use crate::compensation::{FrictionCompensation, FrictionCompensationParams, FrictionNeedsThreeJoints};
use crate::gain_schedule::AngleGrid;
use crate::observers::arm_kalman::{
    self, ArmDesignInputError, ArmKalmanConfig, ArmKalmanDesign, ArmKalmanError, ArmKalmanFilter,
    DEFAULT_VELOCITY_NOISE_PER_SAMPLE, multiply,
};
use crate::reference_statics::ReferenceStatics;
use crate::{Controller, JointReference, Measurement};
use flexarm_linear::LinearError;
use flexarm_linear::design::dlqr;
use flexarm_linear::discretize::{c2d, discrete_cost};
use flexarm_linear::{Complex, Mat};
use flexarm_model::arm::ArmModel;
use flexarm_model::arm_linear::ArmLinearModel;
use std::sync::Arc;
use thiserror::Error;

/// Everything that defines an arm LQR.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLqrConfig {
    pub name: String,
    /// The controller's sample period (s).
    pub sample_period_s: f64,
    /// Joint angles of the design configuration (rad, model convention, one per joint).
    pub design_angles_rad: Vec<f64>,
    /// Diagonal of the continuous state weight over x = [q̇; q − q0] (2n entries).
    pub state_weights: Vec<f64>,
    /// Diagonal of the input weight, per V² (one per joint).
    pub input_weights: Vec<f64>,
    /// The estimator's noise model ([`ArmKalmanConfig`]): the disturbance on
    /// every coordinate's velocity per sample (rad/s or m/s), forces anywhere
    /// on the arm (a tip impulse, an input disturbance), not only through the
    /// amplifiers; and the encoder noise (rad).
    pub velocity_noise_per_sample: f64,
    pub encoder_noise_rad: f64,
    /// Aim at the static configuration of the reference posture and feed
    /// forward the torques that hold it there (§7.5.1 with the links' sag and
    /// the drives' wind-up, [`ReferenceStatics`]), instead of the design
    /// point's deflection and holding voltages.
    pub gravity_compensation: bool,
    /// Eq 7.7 with its dither, on the estimated drive velocities (three-joint
    /// arms only, as [`crate::joint_pd`]); `None` without.
    pub friction_compensation: Option<FrictionCompensationParams>,
}

/// Bryson's rule of thumb (each weight 1 over the square of the largest
/// acceptable value) for [`ArmLqrConfig::bryson`]: joint and motor angles,
/// their rates, flexible coordinates (m of tip deflection, rad of twist) and
/// their rates.
pub const BRYSON_MAX_ANGLE_RAD: f64 = 0.01;
pub const BRYSON_MAX_RATE_RAD_S: f64 = 0.1;
pub const BRYSON_MAX_FLEXIBLE: f64 = 1e-3;
pub const BRYSON_MAX_FLEXIBLE_RATE: f64 = 1e-2;

impl ArmLqrConfig {
    /// Weights by Bryson's rule for `arm` (the constants above; inputs up to
    /// each amplifier's voltage limit), designed at `design_angles_rad`, at
    /// 1 kHz like the thesis' LQR (§8.5), encoder noise of one count.
    pub fn bryson(arm: &dyn ArmModel, design_angles_rad: Vec<f64>) -> Self {
        let dims = arm.dims();
        let n = dims.coordinates;
        let drives: Vec<usize> = (0..dims.joints)
            .flat_map(|j| [j, arm.drive_coordinate(j)])
            .collect();
        let weight = |max: f64| 1.0 / (max * max);
        let mut state_weights = vec![0.0; 2 * n];
        for i in 0..n {
            let (rate, value) = if drives.contains(&i) {
                (BRYSON_MAX_RATE_RAD_S, BRYSON_MAX_ANGLE_RAD)
            } else {
                (BRYSON_MAX_FLEXIBLE_RATE, BRYSON_MAX_FLEXIBLE)
            };
            state_weights[i] = weight(rate);
            state_weights[n + i] = weight(value);
        }
        ArmLqrConfig {
            name: "lqr".into(),
            sample_period_s: 1e-3,
            design_angles_rad,
            state_weights,
            input_weights: arm.joints().iter().map(|j| weight(j.voltage_limit_v)).collect(),
            velocity_noise_per_sample: DEFAULT_VELOCITY_NOISE_PER_SAMPLE,
            encoder_noise_rad: arm_kalman::one_count_noise_rad(arm),
            gravity_compensation: true,
            friction_compensation: None,
        }
    }
}

/// An arm LQR that cannot be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmLqrError {
    #[error(transparent)]
    Input(#[from] ArmDesignInputError),
    #[error("the regulator: {0}")]
    Regulator(LinearError),
    #[error(transparent)]
    Estimator(#[from] ArmKalmanError),
    #[error(transparent)]
    Friction(#[from] FrictionNeedsThreeJoints),
    #[error("the static equations are singular at the design point (a coordinate without stiffness)")]
    SingularStatics,
    #[error(
        "a gain schedule covers the shoulder and elbow of a three-joint arm; this one has {joints} joints"
    )]
    ScheduleNeedsThreeJoints { joints: usize },
    #[error(
        "a gain schedule of {points} designs exceeds the limit of {MAX_SCHEDULE_POINTS} (a coarser grid)"
    )]
    TooManyPoints { points: usize },
}

/// The design behind an [`ArmLqr`]: the regulator's gain and the Kalman
/// filter on the same discretised arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLqrDesign {
    /// K (joints × 2n): u = −K x.
    pub gain: Mat,
    /// The discrete closed-loop poles of the regulator (z-plane).
    pub regulator_poles: Vec<Complex>,
    /// The linear model, A_d and B_d, and the estimator (encoders only).
    pub estimator: ArmKalmanDesign,
}

impl ArmLqrDesign {
    /// The design for `arm` under `config`.
    pub fn new(config: &ArmLqrConfig, arm: &dyn ArmModel) -> Result<Self, ArmLqrError> {
        let dims = arm.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let noise = ArmKalmanConfig {
            sample_period_s: config.sample_period_s,
            design_angles_rad: config.design_angles_rad.clone(),
            velocity_noise_per_sample: config.velocity_noise_per_sample,
            encoder_noise_rad: config.encoder_noise_rad,
            input_disturbance_v_per_sample: None,
        };
        noise.check(arm)?;
        ArmDesignInputError::check_lengths(
            arm,
            &[
                ("state_weights", config.state_weights.len(), 2 * n),
                ("input_weights", config.input_weights.len(), m),
            ],
        )?;
        let input_weight = config.input_weights.iter().copied().fold(f64::INFINITY, f64::min);
        ArmDesignInputError::check_positive(&[("input_weights", input_weight)])?;
        let linear = arm
            .linear_model(&config.design_angles_rad)
            .map_err(ArmDesignInputError::from)?;
        let ts = config.sample_period_s;
        let q = diagonal(&config.state_weights);
        let r = diagonal(&config.input_weights);
        let cost = discrete_cost(&linear.a, &linear.b, &q, &r, ts).map_err(ArmLqrError::Regulator)?;
        let (ad, bd) = c2d(&linear.a, &linear.b, ts).map_err(ArmLqrError::Regulator)?;
        let regulator = dlqr(&ad, &bd, &cost.q, &cost.r, Some(&cost.n)).map_err(ArmLqrError::Regulator)?;
        let estimator =
            ArmKalmanDesign::from_discrete(arm, linear, ad, bd, &noise).map_err(ArmKalmanError::Estimator)?;
        Ok(ArmLqrDesign {
            gain: regulator.gain,
            regulator_poles: regulator.closed_loop_poles,
            estimator,
        })
    }

    /// The linear model the design was made on.
    pub fn linear(&self) -> &ArmLinearModel {
        &self.estimator.linear
    }
}

fn diagonal(weights: &[f64]) -> Mat {
    Mat::from_diagonal(&nalgebra::DVector::from_column_slice(weights))
}

/// The designs an [`ArmLqr`] switches between: one (the fixed LQR) or one
/// per point of a shoulder × elbow grid (joints 2 and 3 of a three-joint arm
/// whose first axis is vertical, as the thesis' GS-LQR, §8.7), each at the
/// first joint's design angle.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLqrDesigns {
    /// Row-major over (shoulder, elbow) when scheduled.
    pub points: Vec<ArmLqrDesign>,
    pub grid: Option<[AngleGrid; 2]>,
}

impl ArmLqrDesigns {
    /// The fixed design of `config`.
    pub fn fixed(config: &ArmLqrConfig, arm: &dyn ArmModel) -> Result<Self, ArmLqrError> {
        Ok(ArmLqrDesigns {
            points: vec![ArmLqrDesign::new(config, arm)?],
            grid: None,
        })
    }

    /// A design at every point of the `shoulder` × `elbow` grid (rad).
    pub fn scheduled(
        config: &ArmLqrConfig,
        arm: &dyn ArmModel,
        shoulder: AngleGrid,
        elbow: AngleGrid,
    ) -> Result<Self, ArmLqrError> {
        if arm.dims().joints != 3 {
            return Err(ArmLqrError::ScheduleNeedsThreeJoints {
                joints: arm.dims().joints,
            });
        }
        let points = shoulder.points.saturating_mul(elbow.points);
        if points > MAX_SCHEDULE_POINTS {
            return Err(ArmLqrError::TooManyPoints { points });
        }
        let mut designs = Vec::with_capacity(points);
        for i in 0..shoulder.points {
            for k in 0..elbow.points {
                let at = ArmLqrConfig {
                    design_angles_rad: vec![config.design_angles_rad[0], shoulder.angle(i), elbow.angle(k)],
                    ..config.clone()
                };
                designs.push(ArmLqrDesign::new(&at, arm)?);
            }
        }
        Ok(ArmLqrDesigns {
            points: designs,
            grid: Some([shoulder, elbow]),
        })
    }

    /// The design nearest to the measured joint angles.
    fn nearest(&self, theta_rad: &[f64]) -> &ArmLqrDesign {
        let Some([shoulder, elbow]) = &self.grid else {
            return &self.points[0];
        };
        let pick = |grid: &AngleGrid, angle: f64| {
            let (low, high, fraction) = grid.locator().locate(angle);
            if fraction < 0.5 { low } else { high }
        };
        &self.points[pick(shoulder, theta_rad[1]) * elbow.points + pick(elbow, theta_rad[2])]
    }
}

/// Most designs a schedule may hold (each 2n × 2n matrices of a
/// discretised arm): the thesis' 0.1 rad grid over its joint ranges is 704.
pub const MAX_SCHEDULE_POINTS: usize = 5_000;

/// The sampled-data LQR with its Kalman filter and gravity compensation,
/// fixed or gain-scheduled ([`ArmLqrDesigns`]). The estimate is kept in
/// absolute coordinates z = [q̇; q] ([`ArmKalmanFilter`]), so that switching
/// the design (its A_d, B_d, M and equilibrium) between grid points moves no
/// state.
#[derive(Debug, Clone)]
pub struct ArmLqr {
    config: ArmLqrConfig,
    designs: Arc<ArmLqrDesigns>,
    statics: Option<ReferenceStatics>,
    friction: Option<FrictionCompensation>,
    /// Per joint: its coordinate, its drive coordinate, K_T (N·m/V), the voltage limit (V).
    joints: Vec<(usize, usize, f64, f64)>,
    /// ẑ, a priori between samples.
    filter: ArmKalmanFilter,
    /// Scratch: ẑ − z_r, the gravity torques, the volts less u0, the drive
    /// velocities and the feedback voltages.
    error: Vec<f64>,
    gravity_n_m: Vec<f64>,
    applied: Vec<f64>,
    velocity_rad_s: Vec<f64>,
    feedback_v: Vec<f64>,
}

impl ArmLqr {
    /// Designs the fixed controller on the `nominal` arm.
    pub fn new(config: ArmLqrConfig, nominal: Arc<dyn ArmModel>) -> Result<Self, ArmLqrError> {
        let designs = Arc::new(ArmLqrDesigns::fixed(&config, &*nominal)?);
        Self::with_designs(config, nominal, designs)
    }

    /// The controller on designs made (and shared) beforehand; `config`'s
    /// design angles are those of the first, whose linear model the
    /// reference statics start from.
    pub fn with_designs(
        config: ArmLqrConfig,
        nominal: Arc<dyn ArmModel>,
        designs: Arc<ArmLqrDesigns>,
    ) -> Result<Self, ArmLqrError> {
        let friction = FrictionCompensation::for_arm(config.friction_compensation, &*nominal)?;
        let statics = match config.gravity_compensation {
            true => Some(
                ReferenceStatics::new(nominal.clone(), designs.points[0].linear())
                    .ok_or(ArmLqrError::SingularStatics)?,
            ),
            false => None,
        };
        let dims = nominal.dims();
        let (n, m) = (dims.coordinates, dims.joints);
        let joints = nominal
            .joints()
            .iter()
            .enumerate()
            .map(|(j, p)| {
                (
                    j,
                    nominal.drive_coordinate(j),
                    p.torque_constant_n_m_per_v,
                    p.voltage_limit_v,
                )
            })
            .collect();
        let filter = ArmKalmanFilter::new(&*nominal, &designs.points[0].estimator);
        Ok(ArmLqr {
            statics,
            friction,
            config,
            designs,
            joints,
            filter,
            error: vec![0.0; 2 * n],
            gravity_n_m: vec![0.0; m],
            applied: vec![0.0; m],
            velocity_rad_s: vec![0.0; m],
            feedback_v: vec![0.0; m],
        })
    }

    /// The (first) design.
    pub fn design(&self) -> &ArmLqrDesign {
        &self.designs.points[0]
    }

    /// The state estimate ẑ of z = [q̇; q] after the last update (a priori).
    pub fn estimate(&self) -> &[f64] {
        self.filter.estimate()
    }
}

impl Controller for ArmLqr {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn joint_count(&self) -> usize {
        self.joints.len()
    }

    fn tip_channel_count(&self) -> usize {
        0
    }

    /// Starts at rest at the measured angles, the flexible coordinates at
    /// the nearest design's deflection.
    fn reset(&mut self, measurement: &Measurement, _reference: &JointReference) {
        let design = self.designs.nearest(&measurement.joint_angles_rad);
        self.filter
            .reset(&design.estimator, &measurement.joint_angles_rad);
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]) {
        let design = self.designs.nearest(&measurement.joint_angles_rad);
        let linear = design.linear();
        let q0 = &linear.q0;
        self.filter
            .correct(&design.estimator, &measurement.joint_angles_rad);
        let estimate = self.filter.estimate();
        let n = estimate.len() / 2;
        // ẑ − z_r: with gravity compensation z_r is the reference's static
        // configuration; without, the design's equilibrium moved by the
        // reference's joint angles (a flexible drive keeping its wind-up).
        self.error.copy_from_slice(estimate);
        match self.statics.as_mut() {
            Some(statics) => {
                let rest = statics.solve(&reference.angles_rad, &mut self.gravity_n_m);
                for i in 0..n {
                    self.error[n + i] = estimate[n + i] - rest[i];
                }
            }
            None => {
                for i in 0..n {
                    self.error[n + i] = estimate[n + i] - q0[i];
                }
                for &(j, drive, kt, _) in &self.joints {
                    let moved = reference.angles_rad[j] - q0[j];
                    for i in [j, drive] {
                        self.error[n + i] = estimate[n + i] - (q0[i] + moved);
                    }
                    self.gravity_n_m[j] = linear.u0_v[j] * kt;
                }
            }
        }
        for &(j, drive, ..) in &self.joints {
            for i in [j, drive] {
                self.error[i] = estimate[i] - reference.velocities_rad_s[j];
            }
        }
        multiply(&design.gain, &self.error, &mut self.applied);
        for (j, feedback) in self.feedback_v.iter_mut().enumerate() {
            *feedback = -self.applied[j];
        }
        volts_v.copy_from_slice(&self.feedback_v);
        if let Some(friction) = &self.friction {
            for (&(_, drive, ..), velocity) in self.joints.iter().zip(&mut self.velocity_rad_s) {
                *velocity = estimate[drive];
            }
            friction.add_to(
                measurement.time_s,
                &self.velocity_rad_s,
                &self.feedback_v,
                volts_v,
            );
        }
        for (&(j, _, kt, limit), volts) in self.joints.iter().zip(volts_v.iter_mut()) {
            *volts += self.gravity_n_m[j] / kt;
            // What the estimator is told was applied: the saturated command
            // less what holds the equilibrium it predicts about (below).
            let held = match self.statics {
                Some(_) => self.gravity_n_m[j] / kt,
                None => linear.u0_v[j],
            };
            self.applied[j] = volts.clamp(-limit, limit) - held;
        }
        // Prediction about an equilibrium: the reference's static
        // configuration when it is tracked (so a model linearised at a nearby
        // grid point predicts no drift where the arm rests), else the design's.
        let rest = self.statics.as_ref().map(|s| s.configuration());
        let equilibrium = rest.unwrap_or(q0);
        self.filter.predict(&design.estimator, equilibrium, &self.applied);
    }

    fn estimated_coordinate_count(&self) -> usize {
        self.filter.estimate().len() / 2
    }

    /// q of ẑ = [q̇; q], every coordinate of the arm in its order (absolute:
    /// the filter keeps z itself), a priori for the next sample as
    /// [`ArmLqr::estimate`] is.
    fn estimated_coordinates(&self, q: &mut [f64]) {
        let z = self.filter.estimate();
        for (out, v) in q.iter_mut().zip(&z[z.len() / 2..]) {
            *out = *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm_design::{self, THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
    use flexarm_model::linearize::LinearizeOptions;
    use flexarm_model::robots;

    /// On the thesis' reduced model with the thesis' weights (eqs 8.8 and
    /// 8.9) the regulator is the thesis LQR's discrete design (arm_design).
    #[test]
    fn on_the_thesis_arm_the_gain_is_the_thesis_lqr() {
        let model = robots::thesis();
        let theta = [0.0, 0.0, 90f64.to_radians()];
        let config = ArmLqrConfig {
            state_weights: THESIS_STATE_WEIGHTS.to_vec(),
            input_weights: THESIS_INPUT_WEIGHTS.to_vec(),
            ..ArmLqrConfig::bryson(&model, theta.to_vec())
        };
        let design = ArmLqrDesign::new(&config, &model).unwrap();
        let thesis = arm_design::lqr_at(
            &model,
            theta,
            LinearizeOptions::default(),
            &THESIS_STATE_WEIGHTS,
            &THESIS_INPUT_WEIGHTS,
            Some(1e-3),
        )
        .unwrap();
        let scale = thesis.regulator.gain.amax();
        assert!((&design.gain - &thesis.regulator.gain).amax() < 1e-9 * scale);
        assert!(design.regulator_poles.iter().all(|p| p.norm() < 1.0));
        assert!(design.estimator.poles.iter().all(|p| p.norm() < 1.0));
    }

    /// Sizes that do not fit the arm are refused, naming the key.
    #[test]
    fn weights_of_another_size_are_refused() {
        let arm = robots::embedded_arm("planar-two-link").unwrap().unwrap();
        let mut config = ArmLqrConfig::bryson(&*arm, vec![0.0, 0.0]);
        config.state_weights.pop();
        let err = ArmLqrDesign::new(&config, &*arm).unwrap_err();
        assert!(err.to_string().contains("state_weights has 11 entries"), "{err}");
    }
}
