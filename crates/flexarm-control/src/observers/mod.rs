//! State observers (§8.4, §8.9): what the non-collocated controllers know of
//! the arm's 14 states, from the encoders and the tip accelerometers.
//!
//! Every observer implements [`Observer`]: it takes the sampled
//! [`ThesisMeasurement`] and the voltages held over the period that just ended, and
//! returns a [`StateEstimate`]. Like controllers, observers own their state and
//! allocate nothing per update, so that they can run in a hard real-time loop.

pub mod arm_kalman;
pub mod least_squares;
pub mod linearized;
pub mod phase_compensation;
pub mod quasi_linear;
pub mod sliding;
pub mod tip_velocities;
pub mod watch;

use crate::{JointReference, ThesisMeasurement};
use flexarm_model::linearize::STATES;

/// The estimated state, split as the thesis' state vector x = [q̇; q] (eq 6.27).
///
/// Deflections are the **vibration**: the deflection beyond the static sag at
/// the current joint angles (docs/conventions.md §4). That is what band-passed
/// accelerometers can see, and it is the deviation of the deflection states
/// from the static equilibrium the LQR designs linearise about.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StateEstimate {
    pub joint_angles_rad: [f64; 3],
    pub joint_velocities_rad_s: [f64; 3],
    /// [δ2y, δ2z, δ3y, δ3z] beyond the static deflection (m).
    pub vibration_m: [f64; 4],
    /// Their rates (m/s).
    pub vibration_rates_m_s: [f64; 4],
}

impl StateEstimate {
    /// x − x_ref in the order of [`flexarm_model::linearize::STATE_NAMES`]: joint errors
    /// against the reference, deflections against zero vibration.
    #[inline]
    pub fn deviation(&self, reference: &JointReference) -> [f64; STATES] {
        let mut x = [0.0; STATES];
        for j in 0..3 {
            x[j] = self.joint_velocities_rad_s[j] - reference.velocities_rad_s[j];
            x[7 + j] = self.joint_angles_rad[j] - reference.angles_rad[j];
        }
        x[3..7].copy_from_slice(&self.vibration_rates_m_s);
        x[10..14].copy_from_slice(&self.vibration_m);
        x
    }
}

/// A sampled-data state observer.
pub trait Observer {
    /// Short name for reports (`linear`, `ls`, `quasi-linear`, `sliding`).
    fn name(&self) -> &str;

    /// Starts from the arm at rest at the measured angles.
    fn reset(&mut self, measurement: &ThesisMeasurement);

    /// One sample: the estimate at `measurement.time_s`, given the voltages
    /// that were applied (after saturation) since the previous sample.
    fn update(&mut self, measurement: &ThesisMeasurement, applied_volts: &[f64; 3]) -> StateEstimate;
}
