//! State-feedback LQR of Chapter 8 on the estimated state, at a fixed design
//! point (§8.3-8.6) or gain-scheduled over the shoulder and elbow angles
//! (GS-LQR, §8.7-8.8), with gravity and friction compensation as the thesis
//! ran it on the arm at 1 kHz (Table 11.1).

use super::compensation::{FrictionCompensation, FrictionCompensationParams, GravityCompensation};
use super::{Controller, JointReference, Measurement, saturate};
use crate::arm_design::{THESIS_INPUT_WEIGHTS, THESIS_STATE_WEIGHTS};
use crate::gain_schedule::{Gain, GainSchedule};
use crate::linearize::STATES;
use crate::model::Model;
use crate::observers::Observer;
use crate::observers::linearized::LinearizedEstimatorConfig;
use std::sync::Arc;

/// Where the feedback gain comes from.
#[derive(Debug, Clone)]
pub enum GainSource {
    /// One gain designed at a fixed configuration (u = −K x, volts).
    Fixed(Box<Gain>),
    /// Interpolated from the schedule at the measured (θ2, θ3).
    Scheduled(Arc<GainSchedule>),
}

/// Everything that defines an LQR controller: its design and its loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrConfig {
    pub name: String,
    /// 1 kHz on the arm (§8.8); the gains are the discrete equivalent at this period.
    pub sample_period_s: f64,
    /// R_xx over x = [q̇; q] and R_uu on volts (eqs 8.8-8.9).
    pub state_weights: [f64; STATES],
    pub input_weights: [f64; 3],
    /// Where a fixed-gain design linearises (rad); a schedule covers the grid instead.
    pub design_angles_rad: [f64; 3],
    /// The state estimate the regulator acts on (eqs 8.15-8.19).
    pub estimator: LinearizedEstimatorConfig,
    pub gravity_compensation: bool,
    /// `None` runs without friction compensation and dither.
    pub friction_compensation: Option<FrictionCompensationParams>,
}

impl LqrConfig {
    /// The GS-LQR as run in §8.8: 1 kHz, eqs 8.8-8.9 weights, both compensations.
    pub fn thesis_scheduled() -> Self {
        LqrConfig {
            name: "gs-lqr".into(),
            sample_period_s: 1e-3,
            state_weights: THESIS_STATE_WEIGHTS,
            input_weights: THESIS_INPUT_WEIGHTS,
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
    /// Scratch for the scheduled gain, so that update allocates nothing.
    gain: Gain,
}

impl<O: Observer> LqrController<O> {
    /// Builds the controller on the `nominal` model (the plant may differ).
    pub fn new(config: LqrConfig, gains: GainSource, observer: O, nominal: &Model) -> Self {
        let gain = match &gains {
            GainSource::Fixed(k) => **k,
            GainSource::Scheduled(_) => [[0.0; STATES]; 3],
        };
        LqrController {
            gravity: config
                .gravity_compensation
                .then(|| GravityCompensation::new(nominal)),
            friction: config
                .friction_compensation
                .map(|p| FrictionCompensation::new(p, nominal)),
            voltage_limit_v: nominal.joints.map(|j| j.voltage_limit_v),
            applied_v: [0.0; 3],
            config,
            gains,
            observer,
            gain,
        }
    }

    pub fn observer(&self) -> &O {
        &self.observer
    }
}

/// u = −K x. Accumulated column by column, velocities and positions apart:
/// six independent sums instead of three 14-long chains (a floating-point sum
/// cannot be reordered by the compiler), which halves the step's latency.
fn regulate(gain: &Gain, x: &[f64; STATES]) -> [f64; 3] {
    let half = STATES / 2;
    let (mut rates, mut positions) = ([0.0; 3], [0.0; 3]);
    for c in 0..half {
        for r in 0..3 {
            rates[r] += gain[r][c] * x[c];
            positions[r] += gain[r][half + c] * x[half + c];
        }
    }
    std::array::from_fn(|r| -(rates[r] + positions[r]))
}

impl<O: Observer> Controller for LqrController<O> {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    fn reset(&mut self, measurement: &Measurement, _reference: &JointReference) {
        self.observer.reset(measurement);
        self.applied_v = [0.0; 3];
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference) -> [f64; 3] {
        let estimate = self.observer.update(measurement, &self.applied_v);
        if let GainSource::Scheduled(schedule) = &self.gains {
            let theta = &estimate.joint_angles_rad;
            schedule.gain_at(theta[1], theta[2], &mut self.gain);
        }
        let x = estimate.deviation(reference);
        let feedback = regulate(&self.gain, &x);
        let gravity = self
            .gravity
            .map_or([0.0; 3], |c| c.volts(&estimate.joint_angles_rad));
        let friction = self.friction.map_or([0.0; 3], |c| {
            c.volts(measurement.time_s, &estimate.joint_velocities_rad_s, &feedback)
        });
        let command: [f64; 3] = std::array::from_fn(|j| feedback[j] + gravity[j] + friction[j]);
        self.applied_v = saturate(&command, &self.voltage_limit_v);
        command
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The split accumulation is the matrix-vector product −K x.
    #[test]
    fn regulate_is_minus_k_x() {
        let gain: Gain =
            std::array::from_fn(|r| std::array::from_fn(|c| (r as f64 + 1.0) * (c as f64 - 6.5)));
        let x: [f64; STATES] = std::array::from_fn(|c| ((c * 7) % 5) as f64 - 2.0);
        let k = nalgebra::SMatrix::<f64, 3, STATES>::from_fn(|r, c| gain[r][c]);
        let expected = -(k * nalgebra::SVector::<f64, STATES>::from_column_slice(&x));
        let u = regulate(&gain, &x);
        for r in 0..3 {
            approx::assert_abs_diff_eq!(u[r], expected[r], epsilon = 1e-12);
        }
    }
}
