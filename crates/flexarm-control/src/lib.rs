//! flexarm-control: the controllers, observers, gain schedules and designs of
//! Chapters 7-10, over the models of `flexarm-model`. One trait for every
//! control law of the thesis, so that the simulator (and later a real-time
//! loop on hardware) can run any of them.
//!
//! - [`pd`], [`lqr`], [`mrac`], [`inverse_dynamics`]: the control laws;
//!   [`compensation`], [`filters`]: their gravity/friction feed-forward and filters.
//! - [`controllers`]: the thesis' controller set and the designs it is built from.
//! - [`arm_design`], [`gain_schedule`]: LQR designs and their schedules (§8.7-8.8).
//! - [`observers`]: the state estimators of Chapter 10.
//! - [`simd`]: the vector lanes of the per-sample kernels (private to the kernels).
//!
//! A controller sees what the arm's sensors give and the desired motion, and
//! returns amplifier voltages (eq 4.10). It owns whatever state it needs
//! (filters, estimates) and allocates nothing in [`Controller::update`], so it
//! can run in a hard real-time loop.

pub mod arm_design;
pub mod compensation;
pub mod controllers;
mod cosine_table;
pub mod filters;
pub mod gain_schedule;
pub mod inverse_dynamics;
pub mod lqr;
pub mod mrac;
pub mod observers;
pub mod pd;
pub(crate) mod simd;

pub use flexarm_model::trajectory::JointReference;

/// What the sensors report at one controller sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Sample time (s).
    pub time_s: f64,
    /// Encoder angles, quantised to one count (rad, model convention).
    pub joint_angles_rad: [f64; 3],
    /// Tip accelerometers [link-2 y, z, link-3 y, z] after the band-pass, averaged
    /// over the controller period (m/s²); zero when the run has none.
    pub tip_accelerations_m_s2: [f64; 4],
}

/// The amplifiers' saturation (±`limits_v`): what the arm receives of a command,
/// and what a controller's observer must be told was applied.
#[inline]
pub fn saturate(volts: &[f64; 3], limits_v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| volts[j].clamp(-limits_v[j], limits_v[j]))
}

/// A sampled-data control law: measurement and reference in, volts out.
pub trait Controller {
    /// Short name for reports (`pd`, `pd-high`, …).
    fn name(&self) -> &str;

    /// The controller's sampling period (s); the simulator holds the output
    /// between samples (zero-order hold).
    fn sample_period_s(&self) -> f64;

    /// Initialises internal state at the start of a run, before the first update.
    fn reset(&mut self, measurement: &Measurement, reference: &JointReference);

    /// One sample: the voltages for base, shoulder and elbow amplifiers (V).
    fn update(&mut self, measurement: &Measurement, reference: &JointReference) -> [f64; 3];
}
