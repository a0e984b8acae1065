//! The thesis arm's signal layout: 3 joints (base, shoulder, elbow) and 4 tip
//! accelerometer channels [link-2 y, z, link-3 y, z]. The controllers and
//! observers designed on the reduced 7-DOF model (Chapters 7-10) keep these
//! fixed-size signals inside, for their fixed-size kernels; one adaptor gives
//! each of them the sized [`Controller`] interface, and reports the layout so
//! that an arm of another shape is refused before a run rather than
//! misread.

use crate::{Controller, JointReference, Measurement};
use flexarm_model::kinematics::DOF;

/// Joints of the thesis layout.
pub const JOINTS: usize = 3;
/// Tip accelerometer channels of the thesis layout.
pub const TIP_CHANNELS: usize = 4;

/// What the sensors report at one controller sample, in the thesis layout.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThesisMeasurement {
    /// Sample time (s).
    pub time_s: f64,
    /// Encoder angles, quantised to one count (rad, model convention).
    pub joint_angles_rad: [f64; JOINTS],
    /// Tip accelerometers [link-2 y, z, link-3 y, z] after the band-pass, averaged
    /// over the controller period (m/s²); zero when the run has none.
    pub tip_accelerations_m_s2: [f64; TIP_CHANNELS],
}

impl ThesisMeasurement {
    /// The thesis layout's part of a sized measurement (a missing entry reads
    /// zero; [`Controller::joint_count`] and [`Controller::tip_channel_count`]
    /// tell the caller what the sizes must be).
    pub fn from_sized(m: &Measurement) -> Self {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        ThesisMeasurement {
            time_s: m.time_s,
            joint_angles_rad: std::array::from_fn(|j| at(&m.joint_angles_rad, j)),
            tip_accelerations_m_s2: std::array::from_fn(|c| at(&m.tip_accelerations_m_s2, c)),
        }
    }

    /// As a sized measurement.
    pub fn to_sized(&self) -> Measurement {
        Measurement {
            time_s: self.time_s,
            joint_angles_rad: self.joint_angles_rad.to_vec(),
            tip_accelerations_m_s2: self.tip_accelerations_m_s2.to_vec(),
        }
    }
}

/// A control law on the thesis layout; every one is a [`Controller`] for
/// arms with 3 joints and 4 tip channels. References are read by joint
/// index 0..3.
pub trait ThesisLayoutController {
    /// Short name for reports (`pd`, `pd-high`, …).
    fn name(&self) -> &str;

    /// The controller's sampling period (s).
    fn sample_period_s(&self) -> f64;

    /// Initialises internal state at the start of a run, before the first update.
    fn reset(&mut self, measurement: &ThesisMeasurement, reference: &JointReference);

    /// One sample: the voltages for base, shoulder and elbow amplifiers (V).
    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; JOINTS];

    /// The reduced model's coordinates q = [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z]
    /// (rad, m; the deflections absolute: sag plus vibration) as the
    /// controller estimates them ([`Controller::estimated_coordinates`]);
    /// `None` from a controller that estimates no configuration. A
    /// controller returns `Some` at every call or at none (the adaptor reads
    /// the count from it).
    fn estimated_coordinates(&self) -> Option<[f64; DOF]> {
        None
    }
}

impl<T: ThesisLayoutController> Controller for T {
    fn name(&self) -> &str {
        ThesisLayoutController::name(self)
    }

    fn sample_period_s(&self) -> f64 {
        ThesisLayoutController::sample_period_s(self)
    }

    fn joint_count(&self) -> usize {
        JOINTS
    }

    fn tip_channel_count(&self) -> usize {
        TIP_CHANNELS
    }

    fn reset(&mut self, measurement: &Measurement, reference: &JointReference) {
        ThesisLayoutController::reset(self, &ThesisMeasurement::from_sized(measurement), reference);
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]) {
        let volts =
            ThesisLayoutController::update(self, &ThesisMeasurement::from_sized(measurement), reference);
        for (out, v) in volts_v.iter_mut().zip(volts) {
            *out = v;
        }
    }

    fn estimated_coordinate_count(&self) -> usize {
        match ThesisLayoutController::estimated_coordinates(self) {
            Some(_) => DOF,
            None => 0,
        }
    }

    fn estimated_coordinates(&self, q: &mut [f64]) {
        if let Some(estimate) = ThesisLayoutController::estimated_coordinates(self) {
            for (out, v) in q.iter_mut().zip(estimate) {
                *out = v;
            }
        }
    }
}
