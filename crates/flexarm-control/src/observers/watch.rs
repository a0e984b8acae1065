//! An observer watching a controller (§8.9.1: the observers were run beside
//! the high-gain PD on the trapezoidal trajectory of Figure 8.29 and their
//! estimates compared with the true states).
//!
//! [`ObservedController`] is a [`Controller`]: it runs the inner controller
//! unchanged and feeds the observer the same measurements and the voltages
//! actually applied over the period that just ended (the controller's output
//! saturated at the amplifier limits, as the simulator applies them). The
//! estimates go into a record allocated at construction, so the loop still
//! allocates nothing; with the run's log period equal to the controller
//! period, row k of the log and estimate k share their time.

use super::{ArmEstimate, ArmObserver, StateEstimate};
use crate::{Controller, JointReference, Measurement};
use flexarm_model::kinematics::DOF;
use flexarm_model::model::Model;
use flexarm_model::static_sag::StaticSagTable;

/// One recorded estimate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimedEstimate {
    pub time_s: f64,
    pub estimate: ArmEstimate,
}

/// A controller with an observer riding along.
pub struct ObservedController {
    controller: Box<dyn Controller + Send>,
    observer: Box<dyn ArmObserver + Send>,
    voltage_limits_v: Vec<f64>,
    applied_volts: Vec<f64>,
    estimate: ArmEstimate,
    /// One row per sample: its time, then the estimate's entries in the
    /// order of [`ArmEstimate`]'s fields; `capacity` rows at most.
    record: Vec<f64>,
    capacity: usize,
    /// The design model's sag, which turns a thesis-layout estimate
    /// (3 joints, the vibration of links 2 and 3) into q ([`ObservedController::with_design_model`]).
    sag: Option<StaticSagTable>,
}

impl ObservedController {
    /// Room for `duration_s` of estimates at the controller's rate (the
    /// samples beyond are not recorded); `voltage_limits_v` are the
    /// amplifier limits of the design model (one per joint).
    pub fn new(
        controller: Box<dyn Controller + Send>,
        observer: Box<dyn ArmObserver + Send>,
        voltage_limits_v: Vec<f64>,
        duration_s: f64,
    ) -> Self {
        let samples = (duration_s.max(0.0) / controller.sample_period_s()).ceil();
        let capacity = if samples.is_finite() {
            samples as usize + 2
        } else {
            0
        };
        let estimate = observer.new_estimate();
        let stride = 1 + estimate_len(&estimate);
        ObservedController {
            applied_volts: vec![0.0; voltage_limits_v.len()],
            voltage_limits_v,
            controller,
            observer,
            estimate,
            record: Vec::with_capacity(capacity.saturating_mul(stride)),
            capacity,
            sag: None,
        }
    }

    /// With the reduced design model `nominal` the observer's estimate is
    /// reported as q ([`Controller::estimated_coordinates`]) when it is of
    /// the thesis layout: its vibration of links 2 and 3 plus `nominal`'s
    /// static sag at the estimated angles.
    pub fn with_design_model(mut self, nominal: &Model) -> Self {
        self.sag = Some(StaticSagTable::new(nominal));
        self
    }

    /// The sag table when the observer's estimate is the thesis layout's.
    fn thesis_sag(&self) -> Option<&StaticSagTable> {
        let e = &self.estimate;
        let thesis = e.joint_angles_rad.len() == 3 && e.vibration_m.len() == DOF - 3;
        self.sag.as_ref().filter(|_| thesis)
    }

    /// The estimates, one per controller sample, in time order.
    pub fn estimates(&self) -> Vec<TimedEstimate> {
        let stride = 1 + estimate_len(&self.estimate);
        self.record
            .chunks_exact(stride)
            .map(|row| {
                let mut estimate = self.estimate.clone();
                let mut rest = row[1..].iter().copied();
                for field in fields_mut(&mut estimate) {
                    for (v, r) in field.iter_mut().zip(&mut rest) {
                        *v = r;
                    }
                }
                TimedEstimate {
                    time_s: row[0],
                    estimate,
                }
            })
            .collect()
    }
}

fn estimate_len(e: &ArmEstimate) -> usize {
    2 * e.joint_angles_rad.len() + 2 * e.vibration_m.len()
}

fn fields_mut(e: &mut ArmEstimate) -> [&mut Vec<f64>; 4] {
    [
        &mut e.joint_angles_rad,
        &mut e.joint_velocities_rad_s,
        &mut e.vibration_m,
        &mut e.vibration_rates_m_s,
    ]
}

impl Controller for ObservedController {
    fn name(&self) -> &str {
        self.controller.name()
    }

    fn sample_period_s(&self) -> f64 {
        self.controller.sample_period_s()
    }

    fn joint_count(&self) -> usize {
        self.controller.joint_count()
    }

    /// What the controller or the observer reads, whichever is more.
    fn tip_channel_count(&self) -> usize {
        self.controller
            .tip_channel_count()
            .max(self.observer.tip_channel_count())
    }

    fn reset(&mut self, measurement: &Measurement, reference: &JointReference) {
        self.controller.reset(measurement, reference);
        self.observer.reset(measurement);
        self.applied_volts.fill(0.0);
        self.record.clear();
    }

    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]) {
        self.observer
            .update(measurement, &self.applied_volts, &mut self.estimate);
        let stride = 1 + estimate_len(&self.estimate);
        if self.record.len() / stride < self.capacity {
            self.record.push(measurement.time_s);
            for field in fields_mut(&mut self.estimate) {
                self.record.extend_from_slice(field);
            }
        }
        self.controller.update(measurement, reference, volts_v);
        for ((applied, volts), &limit) in self
            .applied_volts
            .iter_mut()
            .zip(&*volts_v)
            .zip(&self.voltage_limits_v)
        {
            *applied = volts.clamp(-limit, limit);
        }
    }
    /// The observer's estimate of q when it has one (its own, or a thesis
    /// layout's with the design model's sag), else the inner controller's.
    fn estimated_coordinate_count(&self) -> usize {
        match (self.observer.estimated_coordinate_count(), self.thesis_sag()) {
            (0, Some(_)) => DOF,
            (0, None) => self.controller.estimated_coordinate_count(),
            (n, _) => n,
        }
    }

    fn estimated_coordinates(&self, q: &mut [f64]) {
        match (self.observer.estimated_coordinate_count(), self.thesis_sag()) {
            (0, Some(sag)) => {
                let e = &self.estimate;
                let thesis = StateEstimate {
                    joint_angles_rad: std::array::from_fn(|j| e.joint_angles_rad[j]),
                    vibration_m: std::array::from_fn(|i| e.vibration_m[i]),
                    ..Default::default()
                };
                for (out, v) in q.iter_mut().zip(thesis.coordinates(sag)) {
                    *out = v;
                }
            }
            (0, None) => self.controller.estimated_coordinates(q),
            _ => self.observer.estimated_coordinates(q),
        }
    }
}
