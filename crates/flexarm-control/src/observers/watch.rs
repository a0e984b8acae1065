//! An observer watching a controller (§8.9.1: the observers were run beside
//! the high-gain PD on the trapezoidal trajectory of Figure 8.29 and their
//! estimates compared with the true states).
//!
//! [`ObservedController`] is a [`Controller`]: it runs the inner controller
//! unchanged and feeds the observer the same measurements and the voltages
//! actually applied over the period that just ended (the controller's output
//! saturated at the amplifier limits, as the simulator applies them). The
//! estimates go into a buffer allocated at construction, so the loop still
//! allocates nothing; with the run's log period equal to the controller
//! period, row k of the log and estimate k share their time.

use super::{Observer, StateEstimate};
use crate::{JointReference, ThesisLayoutController, ThesisMeasurement};
use flexarm_model::model::Model;

/// One recorded estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimedEstimate {
    pub time_s: f64,
    pub estimate: StateEstimate,
}

/// A controller with an observer riding along.
#[derive(Debug, Clone)]
pub struct ObservedController<C: ThesisLayoutController, O: Observer> {
    controller: C,
    observer: O,
    voltage_limits_v: [f64; 3],
    applied_volts: [f64; 3],
    estimates: Vec<TimedEstimate>,
}

impl<C: ThesisLayoutController, O: Observer> ObservedController<C, O> {
    /// Room for `duration_s` of estimates at the controller's rate (the
    /// samples beyond are not recorded); `nominal` gives the amplifier limits.
    pub fn new(controller: C, observer: O, nominal: &Model, duration_s: f64) -> Self {
        let samples = (duration_s.max(0.0) / controller.sample_period_s()).ceil();
        let capacity = if samples.is_finite() {
            samples as usize + 2
        } else {
            0
        };
        ObservedController {
            voltage_limits_v: std::array::from_fn(|j| nominal.joints[j].voltage_limit_v),
            controller,
            observer,
            applied_volts: [0.0; 3],
            estimates: Vec::with_capacity(capacity),
        }
    }

    /// The estimates, one per controller sample, in time order.
    pub fn estimates(&self) -> &[TimedEstimate] {
        &self.estimates
    }

    pub fn observer(&self) -> &O {
        &self.observer
    }
}

impl<C: ThesisLayoutController, O: Observer> ThesisLayoutController for ObservedController<C, O> {
    fn name(&self) -> &str {
        self.controller.name()
    }

    fn sample_period_s(&self) -> f64 {
        self.controller.sample_period_s()
    }

    fn reset(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) {
        self.controller.reset(measurement, reference);
        self.observer.reset(measurement);
        self.applied_volts = [0.0; 3];
        self.estimates.clear();
    }

    fn update(&mut self, measurement: &ThesisMeasurement, reference: &JointReference) -> [f64; 3] {
        let estimate = self.observer.update(measurement, &self.applied_volts);
        if self.estimates.len() < self.estimates.capacity() {
            self.estimates.push(TimedEstimate {
                time_s: measurement.time_s,
                estimate,
            });
        }
        let command = self.controller.update(measurement, reference);
        self.applied_volts =
            std::array::from_fn(|j| command[j].clamp(-self.voltage_limits_v[j], self.voltage_limits_v[j]));
        command
    }
}
