//! State-feedback LQR of Chapter 8 on the estimated state, at a fixed design
//! point (§8.3-8.6) or gain-scheduled over the shoulder and elbow angles
//! (GS-LQR, §8.7-8.8), with gravity and friction compensation as the thesis
//! ran it on the arm at 1 kHz (Table 11.1).

use super::compensation::{FrictionCompensation, FrictionCompensationParams, GravityCompensation};
use super::{JointReference, ThesisLayoutController, ThesisMeasurement, saturate};
use crate::arm_design::{THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::gain_schedule::{PackedGain, ScheduleLookup};
use crate::observers::linearized::{LinearizedEstimator, LinearizedEstimatorConfig};
use crate::observers::{Observer, StateEstimate};
use crate::simd::{Lanes, Sample};
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;
use flexarm_model::static_sag::StaticSagTable;
use std::any::Any;
use std::sync::Arc;

/// Where the feedback gain comes from.
#[derive(Debug, Clone)]
pub enum GainSource {
    /// One gain designed at a fixed configuration (u = −K x, volts).
    Fixed(Box<PackedGain>),
    /// Interpolated from the schedule at the measured (θ2, θ3).
    Scheduled(Arc<ScheduleLookup>),
}

/// Everything that defines an LQR controller: its design and its loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrConfig {
    pub name: String,
    /// 1 kHz on the arm (§8.8); the gains are the discrete equivalent at this period.
    pub sample_period_s: f64,
    /// R_xx over x = [q̇; q] and R_uu on volts (eqs 8.8 and 8.9).
    pub state_weights: Vec<f64>,
    pub input_weights: Vec<f64>,
    /// Where a fixed-gain design linearises (rad); a schedule covers the grid instead.
    pub design_angles_rad: [f64; 3],
    /// The state estimate the regulator acts on (eqs 8.15, 8.16, 8.17, 8.18 and 8.19).
    pub estimator: LinearizedEstimatorConfig,
    pub gravity_compensation: bool,
    /// `None` runs without friction compensation and dither.
    pub friction_compensation: Option<FrictionCompensationParams>,
}

impl LqrConfig {
    /// The GS-LQR as run in §8.8: 1 kHz, eqs 8.8 and 8.9 weights, both compensations.
    pub fn thesis_scheduled() -> Self {
        LqrConfig {
            name: "gs-lqr".into(),
            sample_period_s: 1e-3,
            state_weights: THESIS_STATE_WEIGHTS.to_vec(),
            input_weights: THESIS_INPUT_WEIGHTS.to_vec(),
            design_angles_rad: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            estimator: LinearizedEstimatorConfig::thesis(),
            gravity_compensation: true,
            friction_compensation: Some(FrictionCompensationParams::thesis()),
        }
    }

    /// The fixed-gain LQR of §8.3-8.6, designed at θ2 = 0, θ3 = 90° (§8.5),
    /// with the same loop settings.
    pub fn thesis_fixed() -> Self {
        LqrConfig {
            name: "lqr".into(),
            ..Self::thesis_scheduled()
        }
    }

    /// The estimator at the controller's rate.
    pub fn estimator_at_rate(&self) -> LinearizedEstimatorConfig {
        LinearizedEstimatorConfig {
            sample_period_s: self.sample_period_s,
            ..self.estimator
        }
    }
}

/// u = u_gravity + u_friction − K(θ) (x̂ − x_ref): the regulator of eq 8.5
/// acting on the observer's deviation from the reference (docs/conventions.md §8).
#[derive(Debug, Clone)]
pub struct LqrController<O> {
    config: LqrConfig,
    gains: GainSource,
    observer: O,
    gravity: Option<GravityCompensation>,
    friction: Option<FrictionCompensation>,
    voltage_limit_v: [f64; 3],
    /// The voltages held since the last sample (after saturation), for the observer.
    applied_v: [f64; 3],
    /// The last sample's estimate, and the nominal model's sag that turns it
    /// into q for [`ThesisLayoutController::estimated_coordinates`] (read
    /// only when asked: the sample does not pay for it).
    estimate: StateEstimate,
    sag: Arc<StaticSagTable>,
}

impl<O: Observer> LqrController<O> {
    /// Builds the controller on the `nominal` model (the plant may differ).
    pub fn new(config: LqrConfig, gains: GainSource, observer: O, nominal: &Model) -> Self {
        LqrController {
            gravity: config
                .gravity_compensation
                .then(|| GravityCompensation::new(nominal)),
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            voltage_limit_v: nominal.joints.map(|j| j.voltage_limit_v),
            applied_v: [0.0; 3],
            estimate: StateEstimate::default(),
            sag: Arc::new(StaticSagTable::new(nominal)),
            config,
            gains,
            observer,
        }
    }

    pub fn observer(&self) -> &O {
        &self.observer
    }
}

impl<O: Observer + 'static> ThesisLayoutController for LqrController<O> {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn reset(&mut self, measurement: &ThesisMeasurement, _reference: &JointReference) {
        self.observer.reset(measurement);
        self.applied_v = [0.0; 3];
        self.estimate = StateEstimate::at_rest(measurement);
    }

    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        crate::simd::widest(self, measurement, reference)
    }

    /// The observer's estimate of the last sample, the sag added.
    fn estimated_coordinates(&self) -> Option<[f64; DOF]> {
        Some(self.estimate.coordinates(&self.sag))
    }
}

impl<O: Observer + 'static> Sample for LqrController<O> {
    #[inline(always)]
    fn sample<V: Lanes>(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        let estimate = observe::<O, V>(&mut self.observer, measurement, &self.applied_v);
        self.estimate = estimate;
        let x = estimate.deviation(reference);
        let theta = &estimate.joint_angles_rad;
        let feedback = match &self.gains {
            GainSource::Fixed(gain) => gain.feedback_in::<V>(&x),
            GainSource::Scheduled(schedule) => schedule.feedback_in::<V>(theta[1], theta[2], &x),
        };
        let gravity = match &self.gravity {
            Some(compensation) => compensation.volts(theta),
            None => [0.0; 3],
        };
        let friction = match &self.friction {
            Some(compensation) => {
                compensation.volts_in::<V>(measurement.time_s, &estimate.joint_velocities_rad_s, &feedback)
            }
            None => [0.0; 3],
        };
        let command: [f64; 3] = std::array::from_fn(|j| feedback[j] + gravity[j] + friction[j]);
        self.applied_v = saturate(&command, &self.voltage_limit_v);
        command
    }
}

/// The observer's step inside the sample's lanes `V`: the linearised
/// estimator runs its four-lane kernels there; any other observer its scalar
/// [`Observer::update`]. The type test is resolved at compile time (one
/// monomorphised copy per observer type), so the lane choice stays private to
/// the kernels instead of being a parameter of the public trait.
#[inline(always)]
fn observe<O: Observer + 'static, V: Lanes>(
    observer: &mut O,
    measurement: &ThesisMeasurement,
    applied_volts: &[f64; 3],
) -> StateEstimate {
    match (observer as &mut dyn Any).downcast_mut::<LinearizedEstimator>() {
        Some(linear) => linear.update_in::<V>(measurement),
        None => observer.update(measurement, applied_volts),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::cost_probe;
    use crate::gain_schedule::{GainSchedule, ScheduleDesign};
    use crate::observers::linearized::LinearizedEstimator;
    use crate::simd::Portable;
    use flexarm_model::angle_grid::AngleGrid;
    use flexarm_model::robots;

    /// The step as the loop runs it (AVX2 kernels where the CPU has them)
    /// gives the portable variant's bits, scheduled (on a small grid around
    /// the probe's posture, θ2 = 0.87, θ3 = −0.70) and fixed.
    #[test]
    fn wide_step_gives_the_portable_bits() {
        let model = robots::thesis();
        let design = ScheduleDesign {
            shoulder: AngleGrid {
                start_rad: 0.7,
                step_rad: 0.1,
                points: 3,
            },
            elbow: AngleGrid {
                start_rad: -0.8,
                step_rad: 0.1,
                points: 3,
            },
            ..ScheduleDesign::thesis(&model)
        };
        let schedule = GainSchedule::build(&model, &design).unwrap();
        let lookup = Arc::new(ScheduleLookup::from(&schedule));
        let fixed = PackedGain::from(&schedule.gains[4]);
        for gains in [GainSource::Scheduled(lookup), GainSource::Fixed(Box::new(fixed))] {
            let config = LqrConfig::thesis_scheduled();
            let estimator = LinearizedEstimator::new(config.estimator_at_rate(), &model);
            let mut wide = LqrController::new(config, gains, estimator, &model);
            let mut portable = wide.clone();
            let (reference, stream) = cost_probe(1e-3, 200);
            let stream: Vec<_> = stream.iter().map(ThesisMeasurement::from_sized).collect();
            wide.reset(&stream[0], &reference);
            portable.reset(&stream[0], &reference);
            for measurement in &stream {
                let expected = portable.sample::<Portable>(measurement, &reference);
                let got = wide.update(measurement, &reference);
                assert_eq!(got.map(f64::to_bits), expected.map(f64::to_bits));
                assert!(got.iter().any(|&u| u != 0.0));
            }
        }
    }
}
