//! State observers (§8.4, §8.9): what the non-collocated controllers know of
//! the arm's states, from the encoders and the tip accelerometers.
//!
//! The thesis' observers implement [`Observer`] on its signal layout: they
//! take the sampled [`ThesisMeasurement`] and the voltages held over the
//! period that just ended, and return a [`StateEstimate`] of the reduced
//! model's 14 states. Every observer, those and the encoder-only Kalman
//! filter of any arm ([`arm_kalman`]), is an [`ArmObserver`] on signals sized
//! by the arm (the thesis' through one blanket adaptor, as its controllers
//! are [`crate::Controller`]s). Like controllers, observers own their state
//! and allocate nothing per update, so that they can run in a hard real-time loop.

pub mod arm_kalman;
pub mod least_squares;
pub mod linearized;
pub mod phase_compensation;
pub mod quasi_linear;
pub mod sliding;
pub mod tip_velocities;
pub mod watch;

use crate::thesis_layout::{JOINTS, TIP_CHANNELS};
use crate::{JointReference, Measurement, ThesisMeasurement};
use flexarm_model::kinematics::DOF;
use flexarm_model::linearize::STATES;
use flexarm_model::static_sag::StaticSagTable;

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

    /// The arm at rest at the measured angles, no vibration: what an
    /// observer starts from after its reset.
    pub fn at_rest(measurement: &ThesisMeasurement) -> Self {
        StateEstimate {
            joint_angles_rad: measurement.joint_angles_rad,
            ..Default::default()
        }
    }

    /// The configuration this estimate stands for, q = [θ; δ_s(θ) + δ_v]
    /// (docs/conventions.md §3): the nominal model's static sag at the
    /// estimated angles (`sag`) plus the estimated vibration, since the
    /// band-passed accelerometers see no sag. Where the sag cannot be solved
    /// (a singular stiffness) the vibration alone.
    #[inline]
    pub fn coordinates(&self, sag: &StaticSagTable) -> [f64; DOF] {
        let static_m = sag.at(&self.joint_angles_rad).unwrap_or([0.0; 4]);
        let mut q = [0.0; DOF];
        q[..3].copy_from_slice(&self.joint_angles_rad);
        for i in 0..4 {
            q[3 + i] = static_m[i] + self.vibration_m[i];
        }
        q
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

/// The estimated state of an arm of any shape, sized by it: what the thesis'
/// [`StateEstimate`] holds, for every joint and every sensed link.
/// Deflections are the vibration, as in [`StateEstimate`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArmEstimate {
    /// Joint (link-side) angles (rad, model convention), in joint order.
    pub joint_angles_rad: Vec<f64>,
    pub joint_velocities_rad_s: Vec<f64>,
    /// The tip deflection beyond the static deflection, y and z of each
    /// sensed link in turn (m; [`flexarm_model::arm::ArmModel::sensed_links`]).
    pub vibration_m: Vec<f64>,
    /// Their rates (m/s).
    pub vibration_rates_m_s: Vec<f64>,
}

impl ArmEstimate {
    /// All zeros for `joints` joints and `sensed_links` sensed links.
    pub fn zeros(joints: usize, sensed_links: usize) -> Self {
        ArmEstimate {
            joint_angles_rad: vec![0.0; joints],
            joint_velocities_rad_s: vec![0.0; joints],
            vibration_m: vec![0.0; 2 * sensed_links],
            vibration_rates_m_s: vec![0.0; 2 * sensed_links],
        }
    }
}

/// A sampled-data state observer on signals sized by the arm it was built
/// for; whoever runs it checks [`ArmObserver::joint_count`] and
/// [`ArmObserver::tip_channel_count`] against the arm before the first sample.
pub trait ArmObserver {
    /// Short name for reports (`kalman`, `linear`, …).
    fn name(&self) -> &str;

    /// Joints it reads the encoders of (and the voltages applied to).
    fn joint_count(&self) -> usize;

    /// Tip accelerometer channels it reads (0: the encoders only).
    fn tip_channel_count(&self) -> usize;

    /// An estimate of the sizes [`ArmObserver::update`] writes (allocated once, before a run).
    fn new_estimate(&self) -> ArmEstimate;

    /// Starts from the arm at rest at the measured angles.
    fn reset(&mut self, measurement: &Measurement);

    /// One sample: the estimate at `measurement.time_s` into `estimate`,
    /// given the voltages applied (after saturation) since the previous sample.
    fn update(&mut self, measurement: &Measurement, applied_volts: &[f64], estimate: &mut ArmEstimate);

    /// Generalised coordinates of its design model that
    /// [`ArmObserver::estimated_coordinates`] writes (0: the observer
    /// estimates tip deflections, not q; the thesis' observers, whose
    /// [`ArmEstimate`] [`crate::observers::watch::ObservedController`] turns
    /// into q with the design model's sag). Fixed from construction.
    fn estimated_coordinate_count(&self) -> usize {
        0
    }

    /// Its estimate of q after the last update, absolute (sag included), in
    /// the arm's order ([`crate::Controller::estimated_coordinates`]).
    fn estimated_coordinates(&self, q: &mut [f64]) {
        let _ = q;
    }
}

impl<T: Observer> ArmObserver for T {
    fn name(&self) -> &str {
        Observer::name(self)
    }

    fn joint_count(&self) -> usize {
        JOINTS
    }

    fn tip_channel_count(&self) -> usize {
        TIP_CHANNELS
    }

    fn new_estimate(&self) -> ArmEstimate {
        ArmEstimate::zeros(JOINTS, TIP_CHANNELS / 2)
    }

    fn reset(&mut self, measurement: &Measurement) {
        Observer::reset(self, &ThesisMeasurement::from_sized(measurement));
    }

    fn update(&mut self, measurement: &Measurement, applied_volts: &[f64], estimate: &mut ArmEstimate) {
        let applied = std::array::from_fn(|j| applied_volts.get(j).copied().unwrap_or(0.0));
        let e = Observer::update(self, &ThesisMeasurement::from_sized(measurement), &applied);
        estimate.joint_angles_rad.copy_from_slice(&e.joint_angles_rad);
        estimate
            .joint_velocities_rad_s
            .copy_from_slice(&e.joint_velocities_rad_s);
        estimate.vibration_m.copy_from_slice(&e.vibration_m);
        estimate
            .vibration_rates_m_s
            .copy_from_slice(&e.vibration_rates_m_s);
    }
}
