//! Controllers: one trait for every control law of the thesis, so that the
//! simulator (and later a real-time loop on hardware) can run any of them.
//!
//! A controller sees what the arm's sensors give and the desired motion, and
//! returns amplifier voltages (eq 4.10). It owns whatever state it needs
//! (filters, estimates) and allocates nothing in [`Controller::update`], so it
//! can run in a hard real-time loop.

pub mod compensation;
pub mod filters;
pub mod inverse_dynamics;
pub mod lqr;
pub mod mrac;
pub mod pd;

pub use crate::trajectory::JointReference;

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
