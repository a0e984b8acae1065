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

use crate::conditioning::Conditioning;
use crate::faults::{Fault, FaultCause, MonitorSettings, SensorMonitor};
use crate::hardware::{ArmHardware, HardwareError};
use crate::io::{RawInputs, RawOutputs};
use crate::safety::{SafetyEvent, SafetyLimits, SafetyState};
use crate::timing::{Histogram, TimingSummary};
use flexarm_control::shaping::command::{ShapedCommand, Shaping, ShapingError};
use flexarm_control::{Controller, JointReference, Measurement};
use flexarm_model::motion::Reference;
use flexarm_model::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Most joints and accelerometer channels a frame carries, and most A/D
/// samples per period (all channels).
pub const MAX_JOINTS: usize = 8;
pub const MAX_CHANNELS: usize = 16;
pub const MAX_RAW_SAMPLES: usize = 128;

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
    pub monitor: MonitorSettings,
    pub limits: SafetyLimits,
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
            monitor: MonitorSettings::default(),
            limits: SafetyLimits::default(),
            band_hz: [1.0, 40.0],
            homing_speed_rad_s: Some(0.1),
            max_consecutive_overruns: 3,
            fallback_on_sensor_fault: true,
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

/// Operator commands taken in one cycle; more wait for the next.
pub const MAX_COMMANDS_PER_CYCLE: usize = 8;

/// The rings between the loop and the rest of the program.
pub struct LoopChannels {
    pub frames: rtrb::Producer<Frame>,
    pub events: rtrb::Producer<Event>,
    /// The operator's commands (E-stop, stop, tele-operate, resume, reset).
    pub operator: rtrb::Consumer<OperatorCommand>,
}

/// What the operator can ask while the loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OperatorCommand {
    EStop,
    Stop,
    Teleoperate,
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

fn check_setting(what: &'static str, value: f64, low: f64, high: f64) -> Result<(), LoopError> {
    if (low..=high).contains(&value) {
        return Ok(());
    }
    Err(LoopError::Setting {
        what,
        value,
        range: format!("[{low}, {high}]"),
    })
}

/// The loop's working state, sized once.
struct Cycle {
    inputs: RawInputs,
    outputs: RawOutputs,
    measurement: Measurement,
    reference: JointReference,
    volts: Vec<f64>,
    last_angles: Vec<f64>,
    speeds: Vec<f64>,
}

/// Runs the loop on this thread until the reference ends, the operator
/// stops it, or a fault trips it. The hardware is configured and activated
/// here and deactivated before returning (on every path that can reach it).
pub fn run_loop(
    hardware: &mut dyn ArmHardware,
    controllers: &mut Controllers,
    reference: &Reference,
    shaping: &Shaping,
    settings: &LoopSettings,
    channels: &mut LoopChannels,
) -> Result<LoopOutcome, LoopError> {
    let info = hardware.info().clone();
    let period_s = info.period_s;
    check_setting("the loop rate (Hz)", 1.0 / period_s, MIN_RATE_HZ, MAX_RATE_HZ)?;
    check_setting("the duration (s)", settings.duration_s, period_s, MAX_DURATION_S)?;
    if let Some(speed) = settings.homing_speed_rad_s {
        check_setting(
            "the homing speed (rad/s)",
            speed,
            1e-3,
            settings.limits.max_speed_rad_s,
        )?;
    }
    if info.joints > MAX_JOINTS
        || info.accelerometer_channels > MAX_CHANNELS
        || info.accelerometer_channels * info.accelerometer_samples_per_period > MAX_RAW_SAMPLES
    {
        return Err(LoopError::TooLarge {
            joints: info.joints,
            channels: info.accelerometer_channels,
        });
    }
    for c in [&controllers.main, &controllers.fallback] {
        if c.joint_count() != info.joints {
            return Err(LoopError::Sizes {
                controller: c.name().to_string(),
                controller_joints: c.joint_count(),
                joints: info.joints,
            });
        }
    }
    if reference.joint_count() != info.joints {
        return Err(LoopError::ReferenceSize {
            reference_joints: reference.joint_count(),
            joints: info.joints,
        });
    }
    let mut command = ShapedCommand::new(reference, shaping)?;
    let mut conditioning = Conditioning::new(&info, settings.band_hz);
    let mut monitor = SensorMonitor::new(&info, settings.monitor);
    let mut cycle = Cycle {
        inputs: RawInputs::sized(&info),
        outputs: RawOutputs::safe(&info),
        measurement: Measurement::zeros(info.joints, info.accelerometer_channels),
        reference: command.new_reference(),
        volts: vec![0.0; info.joints],
        last_angles: vec![0.0; info.joints],
        speeds: vec![0.0; info.joints],
    };
    let mut outcome = LoopOutcome {
        ending: Ending::Finished,
        cycles: 0,
        final_state: SafetyState::PowerOff,
        faults: Vec::with_capacity(MAX_FAULTS_KEPT),
        faults_not_kept: 0,
        wake_late: None,
        compute: None,
        deadline_misses: 0,
        frames_lost: 0,
        fallback_from_cycle: None,
        hardware_error: None,
        wake_late_histogram: Histogram::default(),
        compute_histogram: Histogram::default(),
    };

    hardware.configure()?;
    hardware.read(&mut cycle.inputs)?;
    conditioning.measure(&info, &cycle.inputs, &mut cycle.measurement);
    cycle
        .last_angles
        .copy_from_slice(&cycle.measurement.joint_angles_rad);
    // The homing move: from where the encoders say to the reference's start.
    let homing = settings.homing_speed_rad_s.map(|speed| {
        let from = cycle.measurement.joint_angles_rad.clone();
        let to = reference.initial_angles_rad();
        let distance = from
            .iter()
            .zip(to)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The fifth-order step's peak speed is 1.875 × distance / duration (eq 7.8).
        let duration_s = (1.875 * distance / speed).max(10.0 * period_s);
        Trajectory::hold(&from)
            .then_step(to, duration_s)
            .unwrap_or_else(|_| Trajectory::hold(to))
    });
    let mut homing_reference = command.new_reference();
    hardware.activate()?;

    let mut state = SafetyState::PowerOff;
    let t0 = cycle.inputs.time_s;
    transition(&mut state, SafetyEvent::PowerOn, t0, 0, &mut channels.events);
    let homing_start_s = t0;
    if homing.is_none() {
        transition(&mut state, SafetyEvent::AtHome, t0, 0, &mut channels.events);
    }
    let mut running_start_s = f64::NAN;
    let mut fallback_active = false;
    let mut heartbeat = 0u64;
    let mut consecutive_overruns = 0u32;
    let mut lost_since_last = 0u64;
    let wall_start = Instant::now();
    let period = Duration::from_secs_f64(period_s);
    let mut k: u64 = 0;
    let mut next_scripted = 0;
    let mut commands = [OperatorCommand::EStop; MAX_COMMANDS_PER_CYCLE];
    loop {
        // Wake at the absolute deadline (wall clock) and record how late.
        let mut wake_late_ns = 0;
        if settings.pacing == Pacing::WallClock {
            let deadline = wall_start + Duration::from_secs_f64(k as f64 * period_s);
            wake_late_ns = sleep_until(deadline);
            outcome.wake_late_histogram.record(wake_late_ns);
        }
        let started = Instant::now();
        if k > 0 {
            if let Err(e) = hardware.read(&mut cycle.inputs) {
                trip(
                    &mut outcome,
                    &mut channels.events,
                    cycle.inputs.time_s,
                    k,
                    FaultCause::PlantLost,
                );
                outcome.hardware_error = Some(e.to_string());
                state = SafetyState::EStopped;
                break;
            }
            conditioning.measure(&info, &cycle.inputs, &mut cycle.measurement);
        }
        let time_s = cycle.inputs.time_s;
        for j in 0..info.joints {
            cycle.speeds[j] = (cycle.measurement.joint_angles_rad[j] - cycle.last_angles[j]) / period_s;
            cycle.last_angles[j] = cycle.measurement.joint_angles_rad[j];
        }
        // Operator commands: the script's due ones, then the operator's.
        let mut taken = 0;
        while taken < MAX_COMMANDS_PER_CYCLE
            && settings
                .script
                .get(next_scripted)
                .is_some_and(|c| c.at_s <= time_s + 1e-12)
        {
            commands[taken] = settings.script[next_scripted].command;
            (taken, next_scripted) = (taken + 1, next_scripted + 1);
        }
        while taken < MAX_COMMANDS_PER_CYCLE {
            let Ok(command_in) = channels.operator.pop() else {
                break;
            };
            commands[taken] = command_in;
            taken += 1;
        }
        for &command_in in &commands[..taken] {
            match command_in {
                OperatorCommand::EStop => {
                    trip(
                        &mut outcome,
                        &mut channels.events,
                        time_s,
                        k,
                        FaultCause::EmergencyStop,
                    );
                    transition(&mut state, SafetyEvent::EStop, time_s, k, &mut channels.events);
                }
                OperatorCommand::Stop => {
                    transition(&mut state, SafetyEvent::Stop, time_s, k, &mut channels.events);
                    outcome.ending = Ending::Stopped;
                }
                OperatorCommand::Teleoperate => transition(
                    &mut state,
                    SafetyEvent::Teleoperate,
                    time_s,
                    k,
                    &mut channels.events,
                ),
                OperatorCommand::Resume => {
                    transition(&mut state, SafetyEvent::Resume, time_s, k, &mut channels.events)
                }
                OperatorCommand::ResetFallback if fallback_active => {
                    fallback_active = false;
                    controllers.main.reset(&cycle.measurement, &cycle.reference);
                    let _ = channels.events.push(Event::FallbackReset { time_s, cycle: k });
                }
                OperatorCommand::ResetFallback => {}
            }
        }
        // Sensors and limits.
        let sensor_fault = monitor.check(&info, &cycle.inputs);
        let limit_fault = state
            .drives()
            .then(|| {
                settings.limits.check(
                    &cycle.measurement.joint_angles_rad,
                    &cycle.speeds,
                    &info.joint_range_rad,
                )
            })
            .flatten();
        for cause in [sensor_fault, limit_fault].into_iter().flatten() {
            let can_fall_back = cause.encoders_still_good();
            let falls_back = can_fall_back && settings.fallback_on_sensor_fault;
            if falls_back && controllers.main.tip_channel_count() > 0 && !fallback_active {
                fallback_active = true;
                outcome.fallback_from_cycle.get_or_insert(k);
                controllers.fallback.reset(&cycle.measurement, &cycle.reference);
                record(
                    &mut outcome,
                    &mut channels.events,
                    Fault {
                        time_s,
                        cycle: k,
                        cause,
                    },
                    true,
                );
            } else if can_fall_back {
                // A controller on encoders only goes on; the fault is logged once.
                if outcome.faults.iter().all(|f| f.cause != cause) {
                    record(
                        &mut outcome,
                        &mut channels.events,
                        Fault {
                            time_s,
                            cycle: k,
                            cause,
                        },
                        false,
                    );
                }
            } else if state != SafetyState::EStopped {
                trip(&mut outcome, &mut channels.events, time_s, k, cause);
                transition(&mut state, SafetyEvent::EStop, time_s, k, &mut channels.events);
            }
        }
        // The command.
        cycle.volts.fill(0.0);
        if let (SafetyState::Homing, Some(homing)) = (state, &homing) {
            homing.sample_into(time_s - homing_start_s, &mut homing_reference);
            if time_s - homing_start_s >= homing.end_time_s() {
                transition(&mut state, SafetyEvent::AtHome, time_s, k, &mut channels.events);
            } else {
                if k == 0 {
                    controllers.fallback.reset(&cycle.measurement, &homing_reference);
                }
                controllers
                    .fallback
                    .update(&cycle.measurement, &homing_reference, &mut cycle.volts);
            }
        }
        if state == SafetyState::Ready {
            transition(&mut state, SafetyEvent::Start, time_s, k, &mut channels.events);
            running_start_s = time_s;
            command.sample_into(0.0, &mut cycle.reference);
            controllers.main.reset(&cycle.measurement, &cycle.reference);
            if fallback_active {
                controllers.fallback.reset(&cycle.measurement, &cycle.reference);
            }
        }
        if state == SafetyState::Running {
            let t = time_s - running_start_s;
            if t >= settings.duration_s - 1e-9 {
                transition(&mut state, SafetyEvent::Finish, time_s, k, &mut channels.events);
            } else {
                command.sample_into(t, &mut cycle.reference);
            }
        }
        if state.drives() && state != SafetyState::Homing {
            // Tele-operation holds the reference where it is (a set-point the
            // operator moves is the next step); the controller keeps running.
            let active = if fallback_active {
                &mut controllers.fallback
            } else {
                &mut controllers.main
            };
            active.update(&cycle.measurement, &cycle.reference, &mut cycle.volts);
        }
        for (v, limit) in cycle.volts.iter_mut().zip(&info.voltage_limit_v) {
            *v = if v.is_finite() {
                v.clamp(-limit, *limit)
            } else {
                0.0
            };
        }
        // The outputs.
        let drives = state.drives();
        heartbeat = heartbeat.wrapping_add(1);
        cycle.outputs.sequence = k + 1;
        cycle.outputs.heartbeat = heartbeat;
        for j in 0..info.joints {
            cycle.outputs.dac_counts[j] = info.dac.to_counts(if drives { cycle.volts[j] } else { 0.0 });
            cycle.outputs.brakes_engaged[j] = !drives;
            cycle.outputs.amplifiers_enabled[j] = drives;
        }
        let stopping = matches!(state, SafetyState::Stopped | SafetyState::EStopped);
        let written = if stopping {
            Ok(())
        } else {
            hardware.write(&cycle.outputs)
        };
        let compute = started.elapsed();
        outcome.compute_histogram.record(compute.as_nanos() as u64);
        if compute > period {
            outcome.deadline_misses += 1;
            consecutive_overruns += 1;
        } else {
            consecutive_overruns = 0;
        }
        let frame = frame_of(
            &cycle,
            &info,
            k,
            time_s,
            state,
            fallback_active,
            lost_since_last,
            wake_late_ns,
            compute,
        );
        match settings.pacing {
            Pacing::Simulated => {
                let mut frame = frame;
                while let Err(rtrb::PushError::Full(back)) = channels.frames.push(frame) {
                    frame = back;
                    std::thread::yield_now();
                    if channels.frames.is_abandoned() {
                        break;
                    }
                }
                lost_since_last = 0;
            }
            Pacing::WallClock => match channels.frames.push(frame) {
                Ok(()) => lost_since_last = 0,
                Err(_) => {
                    lost_since_last += 1;
                    outcome.frames_lost += 1;
                }
            },
        }
        k += 1;
        if let Err(e) = written {
            trip(
                &mut outcome,
                &mut channels.events,
                time_s,
                k,
                FaultCause::PlantLost,
            );
            outcome.hardware_error = Some(e.to_string());
            state = SafetyState::EStopped;
            break;
        }
        if settings.pacing == Pacing::WallClock && consecutive_overruns >= settings.max_consecutive_overruns {
            trip(
                &mut outcome,
                &mut channels.events,
                time_s,
                k,
                FaultCause::Overrun {
                    compute_s: compute.as_secs_f64(),
                },
            );
            transition(&mut state, SafetyEvent::EStop, time_s, k, &mut channels.events);
        }
        if stopping {
            break;
        }
    }
    if state == SafetyState::EStopped {
        outcome.ending = Ending::Tripped;
    }
    // Make the arm safe: zero volts, brakes engaged (best effort: a lost
    // plant's own watchdog does it on its side).
    let _ = hardware.deactivate();
    outcome.cycles = k;
    outcome.final_state = state;
    outcome.wake_late = outcome.wake_late_histogram.summary();
    outcome.compute = outcome.compute_histogram.summary();
    Ok(outcome)
}

/// Flags as bits, flag j at bit j.
fn bits(flags: &[bool]) -> u32 {
    flags
        .iter()
        .enumerate()
        .fold(0, |b, (j, &f)| b | (u32::from(f) << j))
}

/// `state` after `event`, announced on `events`; an event the state does
/// not take changes nothing.
fn transition(
    state: &mut SafetyState,
    event: SafetyEvent,
    time_s: f64,
    cycle: u64,
    events: &mut rtrb::Producer<Event>,
) {
    if let Ok(next) = state.after(event) {
        let _ = events.push(Event::State {
            time_s,
            cycle,
            from: *state,
            to: next,
        });
        *state = next;
    }
}

/// Sleeps to `deadline` (the last 200 µs spinning) and returns how late
/// the wake-up was (ns).
fn sleep_until(deadline: Instant) -> u64 {
    const SPIN: Duration = Duration::from_micros(200);
    let now = Instant::now();
    if deadline > now + SPIN {
        std::thread::sleep(deadline - now - SPIN);
    }
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
    Instant::now().saturating_duration_since(deadline).as_nanos() as u64
}

fn record(outcome: &mut LoopOutcome, events: &mut rtrb::Producer<Event>, fault: Fault, fell_back: bool) {
    if outcome.faults.len() < MAX_FAULTS_KEPT {
        outcome.faults.push(fault);
    } else {
        outcome.faults_not_kept += 1;
    }
    let _ = events.push(Event::Fault { fault, fell_back });
}

fn trip(
    outcome: &mut LoopOutcome,
    events: &mut rtrb::Producer<Event>,
    time_s: f64,
    cycle: u64,
    cause: FaultCause,
) {
    record(outcome, events, Fault { time_s, cycle, cause }, false);
}

#[allow(clippy::too_many_arguments)]
fn frame_of(
    cycle: &Cycle,
    info: &crate::io::HardwareInfo,
    k: u64,
    time_s: f64,
    state: SafetyState,
    fallback: bool,
    lost_before: u64,
    wake_late_ns: u64,
    compute: Duration,
) -> Frame {
    let mut frame = Frame {
        cycle: k,
        time_s,
        state,
        fallback,
        lost_before,
        joints: info.joints,
        channels: info.accelerometer_channels,
        reference_rad: [0.0; MAX_JOINTS],
        angles_rad: [0.0; MAX_JOINTS],
        volts_v: [0.0; MAX_JOINTS],
        accelerations_m_s2: [0.0; MAX_CHANNELS],
        input_time_s: cycle.inputs.time_s,
        input_sequence: cycle.inputs.sequence,
        encoder_counts: [0.0; MAX_JOINTS],
        cable_ok_bits: bits(&cycle.inputs.encoder_cable_ok),
        watchdog_bits: bits(&cycle.inputs.watchdog_tripped),
        raw_samples: cycle.inputs.accelerometer_counts.len(),
        accelerometer_counts: [0.0; MAX_RAW_SAMPLES],
        wake_late_ns,
        compute_ns: compute.as_nanos() as u64,
    };
    frame.encoder_counts[..info.joints].copy_from_slice(&cycle.inputs.encoder_counts);
    let raw = cycle.inputs.accelerometer_counts.len();
    frame.accelerometer_counts[..raw].copy_from_slice(&cycle.inputs.accelerometer_counts);
    let j = info.joints;
    frame.reference_rad[..j].copy_from_slice(&cycle.reference.angles_rad);
    frame.angles_rad[..j].copy_from_slice(&cycle.measurement.joint_angles_rad);
    for (v, (counts, drives)) in frame.volts_v[..j].iter_mut().zip(
        cycle
            .outputs
            .dac_counts
            .iter()
            .zip(&cycle.outputs.amplifiers_enabled),
    ) {
        *v = if *drives { info.dac.to_value(*counts) } else { 0.0 };
    }
    let c = info.accelerometer_channels;
    frame.accelerations_m_s2[..c].copy_from_slice(&cycle.measurement.tip_accelerations_m_s2);
    frame
}
