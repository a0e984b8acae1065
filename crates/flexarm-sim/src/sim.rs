//! A sampled-data run's description, its record and its bounds: what a
//! controller running at its own rate through a zero-order hold on the
//! simulated arm is asked to do ([`RunConfig`]), what the run records
//! ([`RunLog`]: logged rows and the measures' full-rate signals), how a
//! period is cut ([`period_cut`]) and the work a run may take
//! ([`PlannedWork`]). The run itself is the runtime's loop on the
//! in-process arm (`flexarm_rt::simulation::run`).

use crate::integrate::IntegrationError;
use crate::plant::{Integrator, PlantState};
use crate::sensors::AccelerometerConfig;
use crate::simulated_arm::{PeriodCut, SignalSizeMismatch};
use flexarm_control::shaping::command::{Shaping, ShapingError};
use flexarm_model::bounds::{MAX_INTEGRATOR_STEPS, MAX_LOG_ROWS, MAX_SIGNAL_SAMPLES};
use flexarm_model::motion::Reference;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The message includes the integrator's; it is not also the `source`,
    /// so an error chain (`{:#}`) says it once.
    #[error("simulation diverged: {0}")]
    Integration(IntegrationError),
    #[error("{what} must be positive and finite, got {value}")]
    BadSetting { what: &'static str, value: f64 },
    #[error(
        "accelerometer settings: non-negative noise and a pass band below the Nyquist frequency are needed"
    )]
    BadAccelerometers,
    #[error(transparent)]
    SignalSizes(#[from] SignalSizeMismatch),
    #[error("the reference moves {trajectory_joints} joints; the arm \"{arm}\" has {arm_joints}")]
    TrajectorySize {
        trajectory_joints: usize,
        arm: String,
        arm_joints: usize,
    },
    #[error("the shaping of the reference")]
    Shaping(#[from] ShapingError),
    /// The runtime's loop refused the run (a size or setting the checks
    /// before it should have caught).
    #[error("the runtime's loop: {0}")]
    Runtime(String),
    #[error(
        "the controller's sample rate of {rate_hz} Hz gives only {samples} samples in the {duration_s} s run; \
         at least {MIN_CONTROLLER_SAMPLES} are needed: raise the rate or lengthen the run"
    )]
    TooFewSamples {
        rate_hz: f64,
        duration_s: f64,
        samples: usize,
    },
    #[error("too much work: {count:.3e} {what}, more than the limit of {limit:e} ({hint})")]
    TooMuchWork {
        what: &'static str,
        count: f64,
        limit: f64,
        hint: &'static str,
    },
}

/// The work a run implies, computed from its settings before it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedWork {
    /// Controller samples × accelerometer samples per controller period ×
    /// integrator steps per accelerometer sample (for the adaptive integrator,
    /// the fewest its largest step allows).
    pub integrator_steps: f64,
    pub logged_rows: f64,
    /// Controller samples × signal samples per period ([`MAX_SIGNAL_PERIOD_S`]), plus the first.
    pub signal_samples: f64,
}

/// How a controller period is cut up (counts as `f64`, so that absurd
/// settings overflow nothing before the work check refuses them).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Chunking {
    /// Accelerometer samples per period (at least one).
    sub_steps: f64,
    /// Plant advances per accelerometer sample, none longer than [`MAX_SIGNAL_PERIOD_S`].
    chunks: f64,
    /// A signal sample every `stride` plant advances (and at the period's end):
    /// at most [`MAX_SIGNAL_PERIOD_S`] apart, no denser than that needs.
    stride: f64,
}

impl Chunking {
    fn of(period_s: f64, accelerometers: Option<AccelerometerConfig>) -> Self {
        let sub_steps = accelerometers.map_or(1.0, |c| (period_s * c.sample_rate_hz).round().max(1.0));
        let chunks = (period_s / sub_steps / MAX_SIGNAL_PERIOD_S).ceil().max(1.0);
        let per_period = (period_s / MAX_SIGNAL_PERIOD_S).ceil().max(1.0);
        let stride = (sub_steps * chunks / per_period).floor().max(1.0);
        Chunking {
            sub_steps,
            chunks,
            stride,
        }
    }

    /// Signal samples per controller period.
    fn signals_per_period(&self) -> f64 {
        (self.sub_steps * self.chunks / self.stride).ceil()
    }
}

impl PlannedWork {
    /// The work of running a controller of period `period_s` for `config`
    /// on a plant integrated by `integrator`; all settings positive.
    pub fn of(period_s: f64, config: &RunConfig, integrator: Integrator) -> Self {
        let samples = (config.duration_s / period_s).round().max(1.0);
        let cut = Chunking::of(period_s, config.accelerometers);
        let step_s = match integrator {
            Integrator::Rk4 { step_s } => step_s,
            Integrator::DormandPrince(t) => t.max_step_s,
        };
        let pieces = cut.sub_steps * cut.chunks;
        let per_chunk = (period_s / pieces / step_s).ceil().max(1.0);
        let log_every = (config.log_period_s / period_s).round().max(1.0);
        PlannedWork {
            integrator_steps: samples * pieces * per_chunk,
            logged_rows: samples / log_every + 2.0,
            signal_samples: samples * cut.signals_per_period() + 1.0,
        }
    }

    /// Refuses work beyond [`MAX_INTEGRATOR_STEPS`], [`MAX_LOG_ROWS`] or
    /// [`MAX_SIGNAL_SAMPLES`] (or not a number).
    pub fn check(&self) -> Result<(), SimError> {
        let checks = [
            (
                "integrator steps",
                self.integrator_steps,
                MAX_INTEGRATOR_STEPS,
                "shorten the duration, lower the controller or accelerometer rate, or take a larger integrator step",
            ),
            (
                "logged rows",
                self.logged_rows,
                MAX_LOG_ROWS,
                "lower the log rate or shorten the duration",
            ),
            (
                "signal samples for the measures",
                self.signal_samples,
                MAX_SIGNAL_SAMPLES,
                "shorten the duration or lower the accelerometer rate",
            ),
        ];
        for (what, count, limit, hint) in checks {
            if count.is_nan() || count > limit {
                return Err(SimError::TooMuchWork {
                    what,
                    count,
                    limit,
                    hint,
                });
            }
        }
        Ok(())
    }
}

impl From<IntegrationError> for SimError {
    fn from(e: IntegrationError) -> Self {
        SimError::Integration(e)
    }
}

/// Fewest controller samples a run may have: below it the controller hardly
/// acts and the measures would describe the initial state, not the control.
pub const MIN_CONTROLLER_SAMPLES: usize = 10;

/// Longest interval between two [`SignalSample`]s (s): the plant is advanced
/// in chunks no longer than this, whatever the controller's rate, so the
/// measures see the motion at least at 1 kHz.
pub const MAX_SIGNAL_PERIOD_S: f64 = 1e-3;

/// An impulsive load at the tip (§11.3.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipImpulse {
    pub time_s: f64,
    /// Along the undeformed forearm's y (in the arm's vertical plane) and z
    /// (out of it) axes, N·s (docs/conventions.md §4).
    pub impulse_n_s: [f64; 2],
}

/// One simulation run: initial state, reference, disturbances, and logging.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    pub duration_s: f64,
    /// Interval between logged rows (s); rounded to whole controller samples.
    pub log_period_s: f64,
    pub initial_state: PlantState,
    /// What the joints follow: a fifth-order trajectory or a planned motion.
    pub trajectory: Reference,
    /// How `trajectory` is shaped before the controller sees it; the shaped
    /// reference is the run's reference everywhere (the controller's, the
    /// logged `reference_rad` and the tracking errors).
    pub shaping: Shaping,
    pub impulse: Option<TipImpulse>,
    /// Tip accelerometers sampled at their own rate (several samples per
    /// controller period, averaged); `None` for controllers that use only encoders.
    pub accelerometers: Option<AccelerometerConfig>,
}

/// One logged sample of a run; the per-joint and per-channel signals are
/// sized by the arm ([`flexarm_model::arm::Dims`]).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LogRow {
    pub time_s: f64,
    /// True joint angles (rad), in joint order.
    pub joint_angles_rad: Vec<f64>,
    /// Desired joint angles (rad).
    pub reference_rad: Vec<f64>,
    pub joint_velocities_rad_s: Vec<f64>,
    /// Tip deflections of the sensed links in their link frames, [y, z] per
    /// link (the thesis arm: [δ2y, δ2z, δ3y, δ3z]) (m).
    pub deflections_m: Vec<f64>,
    /// End-point vibration: tip displacement minus its static (gravity)
    /// value at the same joint angles, in the last link's frame [y, z] (m).
    pub tip_vibration_m: [f64; 2],
    /// Amplifier voltages after saturation (V), one per joint.
    pub voltages_v: Vec<f64>,
    /// The accelerometer readings the controller was given (m/s²), one per tip channel.
    pub tip_accelerations_m_s2: Vec<f64>,
}

/// What the performance measures (§11.2) are computed from, at the full rate
/// of the simulation: at every controller sample, and between samples so that
/// none is more than [`MAX_SIGNAL_PERIOD_S`] apart, whatever the log rate.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SignalSample {
    pub time_s: f64,
    /// θ_ref(t) − θ(t), per joint (rad).
    pub tracking_error_rad: Vec<f64>,
    /// End-point vibration [y, z] (m), as [`LogRow::tip_vibration_m`].
    pub tip_vibration_m: [f64; 2],
}

/// The recorded run.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RunLog {
    pub controller: String,
    /// Logged rows, at the log rate (for CSV and plots).
    pub rows: Vec<LogRow>,
    /// The measures' signals, at the full rate.
    pub signals: Vec<SignalSample>,
    /// The links whose deflections and accelerometer channels the rows
    /// carry, in that order, numbered as the thesis numbers them: by the
    /// joint that moves them, from 1 (the thesis arm: links 2 and 3).
    pub sensed_links: Vec<usize>,
    /// The controller's sample period (s).
    pub sample_period_s: f64,
    /// The interval between logged rows as used: whole controller samples (s).
    pub log_period_s: f64,
    /// How far the plant is advanced at a time, between two signal samples (s);
    /// a fixed integrator step longer than this is cut to it.
    pub chunk_s: f64,
}

impl RunLog {
    pub fn times(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r.time_s).collect()
    }
}

/// How a run cuts one controller period of `period_s` (s, positive) with
/// `accelerometers`: accelerometer samples per period, plant advances per
/// sample, none longer than [`MAX_SIGNAL_PERIOD_S`].
pub fn period_cut(period_s: f64, accelerometers: Option<AccelerometerConfig>) -> PeriodCut {
    let cut = Chunking::of(period_s, accelerometers);
    let (sub_steps, chunks) = (cut.sub_steps as usize, cut.chunks as usize);
    PeriodCut {
        sub_steps,
        chunks,
        chunk_s: period_s / (sub_steps * chunks) as f64,
    }
}

/// Every how many plant advances a run takes a signal sample (and at each
/// period's end), for a controller of period `period_s` (s, positive) with
/// `accelerometers`: at most [`MAX_SIGNAL_PERIOD_S`] apart.
pub fn signal_stride(period_s: f64, accelerometers: Option<AccelerometerConfig>) -> usize {
    Chunking::of(period_s, accelerometers).stride as usize
}
