//! flexarm-control: the controllers, observers, gain schedules and designs of
//! Chapters 7-10, over the models of `flexarm-model`. One trait for every
//! control law of the thesis, so that the simulator (and later a real-time
//! loop on hardware) can run any of them.
//!
//! - [`pd`], [`lqr`], [`mrac`], [`inverse_dynamics`]: the control laws;
//!   [`joint_pd`]: the PD with gravity compensation for an arm of any shape;
//!   [`compensation`], [`filters`]: their gravity/friction feed-forward and filters.
//! - [`controllers`]: the thesis' controller set and the designs it is built from.
//! - [`arm_design`], [`gain_schedule`]: LQR designs and their schedules (§8.7-8.8).
//! - [`observers`]: the state estimators of Chapter 10.
//! - [`shaping`]: input shapers (ZV … EI, SI, multi-mode) and shaped references (§12.2.4).
//! - [`simd`]: the vector lanes of the per-sample kernels (private to the kernels).
//! - [`thesis_layout`]: the fixed-size signals of the thesis arm (3 joints, 4
//!   accelerometer channels) that its controllers and observers run on inside.
//!
//! A controller sees what the arm's sensors give and the desired motion, and
//! returns amplifier voltages (eq 4.10). It owns whatever state it needs
//! (filters, estimates) and allocates nothing in [`Controller::update`], so it
//! can run in a hard real-time loop.

pub mod arm_design;
pub mod arm_lqr;
pub mod compensation;
pub mod controllers;
mod cosine_table;
pub mod filters;
pub mod gain_schedule;
pub mod inverse_dynamics;
pub mod joint_pd;
pub mod lqr;
pub mod mrac;
pub mod observers;
pub mod pd;
pub mod reference_statics;
pub mod shaping;
pub(crate) mod simd;

pub mod thesis_layout;

pub use flexarm_model::trajectory::JointReference;
pub use thesis_layout::{ThesisLayoutController, ThesisMeasurement};

/// What the sensors report at one controller sample, sized by the arm: one
/// encoder angle per joint, one accelerometer reading per tip channel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measurement {
    /// Sample time (s).
    pub time_s: f64,
    /// Encoder angles, quantised to one count (rad, model convention), in joint order.
    pub joint_angles_rad: Vec<f64>,
    /// Tip accelerometers, y and z of each sensed link in turn (the thesis arm:
    /// [link-2 y, z, link-3 y, z]) after the band-pass, averaged over the
    /// controller period (m/s²); zero when the run has none.
    pub tip_accelerations_m_s2: Vec<f64>,
}

impl Measurement {
    /// All zeros for an arm of `joints` joints and `tip_channels` channels.
    pub fn zeros(joints: usize, tip_channels: usize) -> Self {
        Measurement {
            time_s: 0.0,
            joint_angles_rad: vec![0.0; joints],
            tip_accelerations_m_s2: vec![0.0; tip_channels],
        }
    }
}

/// The amplifiers' saturation (±`limits_v`): what the arm receives of a command,
/// and what a controller's observer must be told was applied.
#[inline]
pub fn saturate(volts: &[f64; 3], limits_v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| volts[j].clamp(-limits_v[j], limits_v[j]))
}

/// A sampled-data control law: measurement and reference in, volts out, on
/// signals sized by the arm it was built for ([`Controller::joint_count`],
/// [`Controller::tip_channel_count`]); whoever runs it checks those against
/// the arm before the first sample.
pub trait Controller {
    /// Short name for reports (`pd`, `pd-high`, …).
    fn name(&self) -> &str;

    /// The controller's sampling period (s); the simulator holds the output
    /// between samples (zero-order hold).
    fn sample_period_s(&self) -> f64;

    /// Joints it drives: the length of the references it reads and of the
    /// voltages it writes.
    fn joint_count(&self) -> usize;

    /// Tip accelerometer channels it reads (0: it uses only the encoders).
    fn tip_channel_count(&self) -> usize;

    /// Initialises internal state at the start of a run, before the first update.
    fn reset(&mut self, measurement: &Measurement, reference: &JointReference);

    /// One sample: the amplifier voltages (V), one per joint, into `volts_v`.
    fn update(&mut self, measurement: &Measurement, reference: &JointReference, volts_v: &mut [f64]);

    /// How many generalised coordinates [`Controller::estimated_coordinates`]
    /// writes: the coordinate count of the controller's design model (7 for
    /// the reduced model) when the controller estimates the arm's
    /// configuration, 0 when it does not (PD: encoders only). Fixed from
    /// construction, so that a recorder can size its columns before a run.
    fn estimated_coordinate_count(&self) -> usize {
        0
    }

    /// The controller's current estimate of its design model's generalised
    /// coordinates q (after the last update; after a reset, the arm at rest
    /// at the measured angles) into `q[..estimated_coordinate_count()]`, in
    /// the model's order and units (docs/conventions.md §3 and §8: the
    /// reduced model's [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z], rad and m). The
    /// flexible coordinates are absolute: the static sag at the estimated
    /// joint angles plus the estimated vibration, as the plant's q is. What
    /// an operator's plot or 3D view of "what the controller thinks" shows;
    /// it feeds nothing back. Allocation-free (the loop calls it every
    /// cycle); a controller without an estimate writes nothing, and `q`
    /// shorter than the count gets its first entries only.
    fn estimated_coordinates(&self, q: &mut [f64]) {
        let _ = q;
    }
}
