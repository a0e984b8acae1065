//! The fixed-rate loop: on its own thread, each cycle reads the boards,
//! conditions the signals, checks the sensors and the limits, runs the
//! controller (or its fallback), writes the outputs and streams a frame to a
//! wait-free ring ([`rtrb`]) for the recorder, never waiting on it in real
//! time. Its clock is the backend's (a simulated arm runs as fast as the
//! machine allows, the same inputs giving the same frames bit for bit) or
//! the wall clock, at absolute deadlines (start + k × period), with the
//! lateness of every wake-up and the compute time of every cycle recorded.
//!
//! **Faults.** A fault that leaves the encoders good (an accelerometer dead,
//! stuck, saturated, noisy or NaN) switches a controller that reads the
//! accelerometers to the fallback, PD with gravity and friction compensation
//! (encoders only, §7.3), in the cycle it is detected, latched until the
//! operator resets it (§12.2.4's reconfigurable control). Any other fault
//! (an encoder, a limit, the plant's watchdog, a lost plant, the E-stop,
//! repeated overruns) stops the arm: zero volts, brakes engaged, the
//! hardware deactivated, the state latched as e-stopped.

use crate::faults::{Fault, MonitorSettings};
use crate::hardware::HardwareError;
use crate::safety::{SafetyLimits, SafetyState};
use crate::timing::{Histogram, TimingSummary};
use flexarm_control::Controller;
use flexarm_control::shaping::command::ShapingError;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Most joints and accelerometer channels a frame carries, and most A/D
/// samples per period (all channels).
pub const MAX_JOINTS: usize = 8;
pub const MAX_CHANNELS: usize = 16;
pub const MAX_RAW_SAMPLES: usize = 128;

/// Most generalised coordinates of a controller's estimate a frame carries
/// ([`Frame::estimates`]): the reduced model's 7 and the embedded
/// assumed-modes arms' (tested) fit. A controller whose design model has
/// more runs as any other, its frames carrying no estimate.
pub const MAX_ESTIMATES: usize = 32;

/// The estimated coordinates `controller`'s frames carry: its
/// [`Controller::estimated_coordinate_count`], or 0 when that exceeds
/// [`MAX_ESTIMATES`].
pub fn carried_estimates(controller: &dyn Controller) -> usize {
    match controller.estimated_coordinate_count() {
        n if n <= MAX_ESTIMATES => n,
        _ => 0,
    }
}

/// Longest run (s) and fastest and slowest rates (Hz) the loop accepts.
pub const MAX_DURATION_S: f64 = 24.0 * 3600.0;
pub const MAX_RATE_HZ: f64 = 100_000.0;
pub const MIN_RATE_HZ: f64 = 1.0;

/// How the loop keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Pacing {
    /// The backend's clock: no sleeping; the ring's consumer is waited for
    /// (no frame is ever dropped), so a run is reproducible bit for bit.
    Simulated,
    /// The wall clock at absolute deadlines; frames the consumer has not
    /// taken in time are dropped and counted, never waited for.
    WallClock,
}

/// The loop's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopSettings {
    pub pacing: Pacing,
    /// How long the reference runs once the arm is running (s).
    pub duration_s: f64,
    /// The sensor monitor; `None` checks no sensor (a simulation that must
    /// run as the simulator always did).
    pub monitor: Option<MonitorSettings>,
    /// The limits; `None` enforces none (likewise).
    pub limits: Option<SafetyLimits>,
    /// The accelerometers' band-pass (Hz), §8.4.
    pub band_hz: [f64; 2],
    /// Homing speed (rad/s, the fastest joint's peak): the arm is first
    /// moved from where it is to the reference's start; `None` when it
    /// starts there (a simulation).
    pub homing_speed_rad_s: Option<f64>,
    /// Consecutive cycles over their period that stop the arm (wall clock).
    pub max_consecutive_overruns: u32,
    /// Whether a sensor fault that leaves the encoders good switches to the
    /// fallback (off: the fault is logged and the controller goes on, as
    /// the thesis' arm did, §12.2.4).
    pub fallback_on_sensor_fault: bool,
    /// How fast a jog moves a joint in tele-operation (rad/s).
    pub jog_speed_rad_s: f64,
    /// Operator commands at given times of the loop's clock (s), in order:
    /// a scripted session (tests, a lab's procedure), as deterministic as the run.
    pub script: Vec<ScriptedCommand>,
}

/// An operator command at a time of the loop's clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScriptedCommand {
    pub at_s: f64,
    pub command: OperatorCommand,
}

impl Default for LoopSettings {
    fn default() -> Self {
        LoopSettings {
            pacing: Pacing::Simulated,
            duration_s: 10.0,
            monitor: Some(MonitorSettings::default()),
            limits: Some(SafetyLimits::default()),
            band_hz: [1.0, 40.0],
            homing_speed_rad_s: Some(0.1),
            max_consecutive_overruns: 3,
            fallback_on_sensor_fault: true,
            jog_speed_rad_s: 0.05,
            script: Vec::new(),
        }
    }
}

/// One cycle as streamed to the recorder (fixed size: no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub cycle: u64,
    /// The backend's clock (s).
    pub time_s: f64,
    pub state: SafetyState,
    /// Whether the fallback drove this cycle.
    pub fallback: bool,
    /// Frames dropped just before this one (wall clock, ring full): a gap.
    pub lost_before: u64,
    pub joints: usize,
    pub channels: usize,
    pub reference_rad: [f64; MAX_JOINTS],
    /// Encoder angles (rad).
    pub angles_rad: [f64; MAX_JOINTS],
    /// The volts written (after clipping to the amplifiers' limits).
    pub volts_v: [f64; MAX_JOINTS],
    /// The conditioned accelerometer readings (m/s²).
    pub accelerations_m_s2: [f64; MAX_CHANNELS],
    /// The boards' inputs as read (what a replay gives back): their clock
    /// and sequence, the encoder counts, cable and watchdog flags (bit j
    /// for joint j) and the period's A/D samples (`raw_samples` of them).
    pub input_time_s: f64,
    pub input_sequence: u64,
    pub encoder_counts: [f64; MAX_JOINTS],
    pub cable_ok_bits: u32,
    pub watchdog_bits: u32,
    pub raw_samples: usize,
    pub accelerometer_counts: [f64; MAX_RAW_SAMPLES],
    /// How late the cycle woke (ns; 0 on the simulated clock).
    pub wake_late_ns: u64,
    /// Read to write (ns, the wall clock, on either clock).
    pub compute_ns: u64,
    /// What the controller that drove this cycle (the main one, the
    /// fallback, or the homing controller) estimates of its design model's
    /// generalised coordinates q after its update, `estimate_count` of them
    /// ([`Controller::estimated_coordinates`]: the reduced model's
    /// [θ1, θ2, θ3, δ2y, δ2z, δ3y, δ3z], rad and m, deflections absolute);
    /// 0 when no controller ran or it estimates none (PD). For the operator
    /// page's plot and 3D view (`flexarm_model::arm_points`).
    pub estimate_count: usize,
    pub estimates: [f64; MAX_ESTIMATES],
}

impl Frame {
    /// The estimated coordinates this frame carries (empty: none).
    pub fn estimated_coordinates(&self) -> &[f64] {
        &self.estimates[..self.estimate_count]
    }
}

/// Something the operator must see, streamed beside the frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum Event {
    /// A state change.
    State {
        time_s: f64,
        cycle: u64,
        from: SafetyState,
        to: SafetyState,
    },
    /// A fault and what the loop did: switched to the fallback, or stopped.
    Fault { fault: Fault, fell_back: bool },
    /// The operator reset a latched fallback: the full controller again.
    FallbackReset { time_s: f64, cycle: u64 },
    /// A resume refused: `joint` is `offset_rad` away from the paused motion.
    ResumeRefused {
        time_s: f64,
        cycle: u64,
        joint: usize,
        offset_rad: f64,
    },
}

/// Why the loop could not start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoopError {
    #[error("the hardware")]
    Hardware(#[from] HardwareError),
    #[error("the shaping of the reference")]
    Shaping(#[from] ShapingError),
    #[error("{what} is {value}: it must lie in {range}")]
    Setting {
        what: &'static str,
        value: f64,
        range: String,
    },
    #[error(
        "the arm has {joints} joints and {channels} accelerometer channels; the runtime carries at most {MAX_JOINTS} and {MAX_CHANNELS}, and {MAX_RAW_SAMPLES} A/D samples a period"
    )]
    TooLarge { joints: usize, channels: usize },
    #[error("the controller {controller} drives {controller_joints} joints; the arm has {joints}")]
    Sizes {
        controller: String,
        controller_joints: usize,
        joints: usize,
    },
    #[error("the reference moves {reference_joints} joints; the arm has {joints}")]
    ReferenceSize { reference_joints: usize, joints: usize },
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ending {
    /// The reference ran its duration; the arm stopped normally.
    Finished,
    /// The operator stopped it.
    Stopped,
    /// A fault or the E-stop stopped it.
    Tripped,
}

/// What a run did, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct LoopOutcome {
    pub ending: Ending,
    pub cycles: u64,
    pub final_state: SafetyState,
    /// Every fault, in order (the first [`MAX_FAULTS_KEPT`]).
    pub faults: Vec<Fault>,
    pub faults_not_kept: u64,
    pub wake_late: Option<TimingSummary>,
    pub compute: Option<TimingSummary>,
    /// Cycles whose compute time exceeded the period.
    pub deadline_misses: u64,
    /// Frames dropped because the recorder fell behind (wall clock).
    pub frames_lost: u64,
    /// The cycle the fallback took over, if it did.
    pub fallback_from_cycle: Option<u64>,
    /// The backend's error where the plant was lost.
    pub hardware_error: Option<String>,
    #[serde(skip)]
    pub wake_late_histogram: Histogram,
    #[serde(skip)]
    pub compute_histogram: Histogram,
}

/// Faults a run's outcome keeps; later ones are counted.
pub const MAX_FAULTS_KEPT: usize = 256;

/// How close to where tele-operation began every joint must be jogged back
/// before the motion resumes (rad): the reference must not jump.
pub const RESUME_TOLERANCE_RAD: f64 = 1e-3;

/// Operator commands taken in one cycle; more wait for the next.
pub const MAX_COMMANDS_PER_CYCLE: usize = 8;

/// Where the loop's frames and events go and its operator commands come
/// from: the rings to another thread ([`LoopChannels`]), or a simulation's
/// own record. Called from the loop: implementations must not block on the
/// wall clock.
pub trait LoopIo {
    /// Takes a frame; `wait`: it may wait for room (the simulated clock).
    /// `false` when it could not take it (counted lost, a gap).
    fn frame(&mut self, frame: &Frame, wait: bool) -> bool;
    fn event(&mut self, event: &Event);
    /// The next operator command, if one is waiting.
    fn command(&mut self) -> Option<OperatorCommand>;
}

/// The rings between the loop and the rest of the program.
pub struct LoopChannels {
    pub frames: rtrb::Producer<Frame>,
    pub events: rtrb::Producer<Event>,
    /// The operator's commands (E-stop, stop, tele-operate, resume, reset).
    pub operator: rtrb::Consumer<OperatorCommand>,
}

impl LoopIo for LoopChannels {
    fn frame(&mut self, frame: &Frame, wait: bool) -> bool {
        let mut frame = *frame;
        loop {
            match self.frames.push(frame) {
                Ok(()) => return true,
                Err(rtrb::PushError::Full(back)) if wait && !self.frames.is_abandoned() => {
                    frame = back;
                    std::thread::yield_now();
                }
                Err(_) => return false,
            }
        }
    }

    fn event(&mut self, event: &Event) {
        let _ = self.events.push(*event);
    }

    fn command(&mut self) -> Option<OperatorCommand> {
        self.operator.pop().ok()
    }
}

/// What the operator can ask while the loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OperatorCommand {
    EStop,
    Stop,
    /// Pause the motion and hand the joints to the operator (App. C.2's
    /// tele-operation: each joint driven CW or CCW from the panel).
    Teleoperate,
    /// In tele-operation, drive `joint` (from 0) at the jog speed in
    /// `direction` (+1, −1; 0 stops it).
    Jog {
        joint: usize,
        direction: i8,
    },
    /// Back to the motion, where it was paused: refused until every jogged
    /// joint is back within [`RESUME_TOLERANCE_RAD`] of where it was.
    Resume,
    /// Back to the full controller after a sensor fault (the sensor fixed).
    ResetFallback,
}

/// The controllers a run uses: the one under test and the fallback.
pub struct Controllers {
    pub main: Box<dyn Controller + Send>,
    /// PD with gravity and friction compensation: encoders only.
    pub fallback: Box<dyn Controller + Send>,
}

/// The controllers of one call of [`run_loop`], borrowed.
pub struct ControllerRefs<'a> {
    pub main: &'a mut dyn Controller,
    /// For sensor faults and homing; `None`: a sensor fault is logged and
    /// the main controller goes on, and homing uses the main controller.
    pub fallback: Option<&'a mut dyn Controller>,
}

impl Controllers {
    /// The estimate columns a record of these controllers needs: the most
    /// either's frames carry ([`carried_estimates`]).
    pub fn estimate_columns(&self) -> usize {
        carried_estimates(self.main.as_ref()).max(carried_estimates(self.fallback.as_ref()))
    }

    /// Both, borrowed for [`run_loop`].
    pub fn borrowed(&mut self) -> ControllerRefs<'_> {
        ControllerRefs {
            main: self.main.as_mut(),
            fallback: Some(self.fallback.as_mut()),
        }
    }
}

mod run;
pub use run::run_loop;
