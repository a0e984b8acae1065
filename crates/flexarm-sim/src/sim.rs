//! The sampled-data simulator: a controller running at its own rate drives
//! the simulated arm through a zero-order hold, reading quantised encoders
//! (Table 3.5), exactly as it would drive the real arm.

use crate::integrate::IntegrationError;
use crate::plant::{Integrator, Plant, PlantState};
use crate::sensors::AccelerometerConfig;
use crate::simulated_arm::{PeriodCut, SignalSizeMismatch, SimulatedArm};
use flexarm_control::Controller;
use flexarm_control::shaping::command::{ShapedCommand, Shaping, ShapingError};
use flexarm_model::arm::ArmModel;
use flexarm_model::bounds::{MAX_INTEGRATOR_STEPS, MAX_LOG_ROWS, MAX_SIGNAL_SAMPLES};
use flexarm_model::motion::Reference;
use flexarm_model::trajectory::JointReference;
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
/// `accelerometers`: as [`run`] does, for a backend that must advance the
/// arm exactly as it would.
pub fn period_cut(period_s: f64, accelerometers: Option<AccelerometerConfig>) -> PeriodCut {
    let cut = Chunking::of(period_s, accelerometers);
    let (sub_steps, chunks) = (cut.sub_steps as usize, cut.chunks as usize);
    PeriodCut {
        sub_steps,
        chunks,
        chunk_s: period_s / (sub_steps * chunks) as f64,
    }
}

/// Runs `controller` against `plant` for `config.duration_s`. `progress` is
/// called with the fraction done, about a hundred times per run.
pub fn run(
    plant: Plant,
    controller: &mut dyn Controller,
    config: &RunConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, SimError> {
    let period = controller.sample_period_s();
    for (what, value) in [
        ("controller sample period", period),
        ("duration", config.duration_s),
        ("log period", config.log_period_s),
    ] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(SimError::BadSetting { what, value });
        }
    }
    PlannedWork::of(period, config, plant.integrator()).check()?;
    let samples = (config.duration_s / period).round() as usize;
    if samples < MIN_CONTROLLER_SAMPLES {
        return Err(SimError::TooFewSamples {
            rate_hz: 1.0 / period,
            duration_s: config.duration_s,
            samples,
        });
    }
    let log_every = ((config.log_period_s / period).round() as usize).max(1);
    let mut impulse = config.impulse;
    let report_every = (samples / 100).max(1);
    // Accelerometer samples per controller period (the filters are designed
    // for the rate that results), plant chunks per sample, signal stride;
    // bounded by the work check above.
    let cut = Chunking::of(period, config.accelerometers);
    let (sub_steps, chunks, stride) = (cut.sub_steps as usize, cut.chunks as usize, cut.stride as usize);
    let chunk_s = period / (sub_steps * chunks) as f64;
    let period_cut = PeriodCut {
        sub_steps,
        chunks,
        chunk_s,
    };
    let mut log = RunLog {
        controller: controller.name().to_string(),
        rows: Vec::with_capacity(samples / log_every + 2),
        signals: Vec::with_capacity(samples * cut.signals_per_period() as usize + 1),
        sensed_links: plant.arm().sensed_links().iter().map(|l| l.joint + 1).collect(),
        sample_period_s: period,
        log_period_s: log_every as f64 * period,
        chunk_s,
    };
    let mut arm = SimulatedArm::new(
        plant,
        config.initial_state.clone(),
        config.accelerometers,
        period_cut,
        period,
    )?;
    SignalSizeMismatch::check(controller, arm.arm())?;
    let joints = arm.arm().dims().joints;
    if config.trajectory.joint_count() != joints {
        return Err(SimError::TrajectorySize {
            trajectory_joints: config.trajectory.joint_count(),
            arm: arm.arm().name().to_string(),
            arm_joints: joints,
        });
    }
    let start_s = config.initial_state.time_s;
    let mut commanded = ShapedCommand::new(&config.trajectory, &config.shaping)?;
    let mut reference = commanded.new_reference();
    log.signals.push(signal_sample(
        arm.arm(),
        &mut commanded,
        &mut reference,
        arm.state(),
        start_s,
    ));
    commanded.sample_into(start_s, &mut reference);
    controller.reset(arm.read(), &reference);
    let mut command = vec![0.0; joints];
    let pieces = period_cut.pieces();
    for k in 0..samples {
        let t = start_s + k as f64 * period;
        arm.set_time(t);
        if let Some(i) = impulse.filter(|i| i.time_s <= t) {
            arm.apply_tip_impulse(i.impulse_n_s);
            impulse = None;
        }
        commanded.sample_into(t, &mut reference);
        controller.update(arm.read(), &reference, &mut command);
        arm.write(&command);
        if k % log_every == 0 {
            // The end-point vibration of the signal sample just taken at this
            // state (an impulse changes q̇, not q): evaluated once per sample.
            let vibration = log.signals.last().map_or([0.0; 2], |s| s.tip_vibration_m);
            log.rows.push(log_row(&arm, vibration, &reference.angles_rad));
        }
        // Whether piece (1-based) of this period ends with a signal sample, and
        // its time as the controller's clock counts it (the plant's clock sums
        // chunks and drifts by round-off across sample boundaries).
        let signals = &mut log.signals;
        let trajectory = &mut commanded;
        let scratch = &mut reference;
        let mut after_piece = |piece: usize, state: &PlantState, arm: &dyn ArmModel| {
            if piece.is_multiple_of(stride) || piece == pieces {
                let time_s = if piece == pieces {
                    start_s + (k + 1) as f64 * period
                } else {
                    t + piece as f64 * chunk_s
                };
                signals.push(signal_sample(arm, trajectory, scratch, state, time_s));
            }
        };
        arm.advance_period(&mut after_piece)?;
        if k % report_every == 0 {
            progress(k as f64 / samples as f64);
        }
    }
    commanded.sample_into(arm.state().time_s, &mut reference);
    let vibration = arm.arm().end_point_vibration_m(&arm.state().q);
    let mut last = log_row(&arm, vibration, &reference.angles_rad);
    // The final row repeats the last logged voltages (none is commanded at the end).
    last.voltages_v = log
        .rows
        .last()
        .map_or_else(|| vec![0.0; joints], |r| r.voltages_v.clone());
    log.rows.push(last);
    progress(1.0);
    Ok(log)
}

/// The measures' signals at `state`, stamped `time_s`; `reference` is scratch
/// sized by the trajectory.
fn signal_sample(
    arm: &dyn ArmModel,
    trajectory: &mut ShapedCommand,
    reference: &mut JointReference,
    state: &PlantState,
    time_s: f64,
) -> SignalSample {
    trajectory.sample_into(time_s, reference);
    SignalSample {
        time_s,
        tracking_error_rad: reference
            .angles_rad
            .iter()
            .enumerate()
            .map(|(j, r)| r - state.q[j])
            .collect(),
        tip_vibration_m: arm.end_point_vibration_m(&state.q),
    }
}

/// The logged row of `arm` now: its true state, the voltages it holds, the
/// readings it gave, the desired angles `reference_rad`.
fn log_row(arm: &SimulatedArm, tip_vibration_m: [f64; 2], reference_rad: &[f64]) -> LogRow {
    let (model, state) = (arm.arm(), arm.state());
    let dims = model.dims();
    let mut deflections_m = vec![0.0; dims.tip_channels];
    model.link_tip_deflections_m(&state.q, &mut deflections_m);
    LogRow {
        time_s: state.time_s,
        joint_angles_rad: state.q[..dims.joints].to_vec(),
        reference_rad: reference_rad.to_vec(),
        joint_velocities_rad_s: state.qd[..dims.joints].to_vec(),
        deflections_m,
        tip_vibration_m,
        voltages_v: arm.held_voltages_v().to_vec(),
        tip_accelerations_m_s2: arm.readings().to_vec(),
    }
}
