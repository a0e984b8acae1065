//! The loop itself ([`run_loop`]): one cycle is read, condition, check,
//! command, write, record.

use super::RESUME_TOLERANCE_RAD;
use super::{
    ControllerRefs, Ending, Event, Frame, LoopError, LoopIo, LoopOutcome, LoopSettings, MAX_CHANNELS,
    MAX_COMMANDS_PER_CYCLE, MAX_DURATION_S, MAX_ESTIMATES, MAX_FAULTS_KEPT, MAX_JOINTS, MAX_RATE_HZ,
    MAX_RAW_SAMPLES, MIN_RATE_HZ, OperatorCommand, Pacing, carried_estimates,
};
use crate::conditioning::Conditioning;
use crate::faults::{Fault, FaultCause, SensorMonitor};
use crate::hardware::ArmHardware;
use crate::io::{HardwareInfo, RawInputs, RawOutputs};
use crate::safety::{SafetyEvent, SafetyState};
use crate::timing::Histogram;
use flexarm_control::shaping::command::{ShapedCommand, Shaping};
use flexarm_control::{Controller, JointReference, Measurement};
use flexarm_model::motion::Reference;
use flexarm_model::trajectory::Trajectory;
use std::time::{Duration, Instant};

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
    /// The estimate of the controller that drove the cycle (`estimate_count` of them).
    estimates: [f64; MAX_ESTIMATES],
    estimate_count: usize,
}

impl Cycle {
    /// After `controller`'s update: its estimate, `count` coordinates
    /// ([`carried_estimates`], read once before the run).
    fn take_estimate(&mut self, controller: &dyn Controller, count: usize) {
        controller.estimated_coordinates(&mut self.estimates[..count]);
        self.estimate_count = count;
    }
}

/// Everything the run's sizes must satisfy, before anything moves.
fn check(
    info: &HardwareInfo,
    controllers: &ControllerRefs,
    reference: &Reference,
    settings: &LoopSettings,
) -> Result<(), LoopError> {
    let period_s = info.period_s;
    check_setting("the loop rate (Hz)", 1.0 / period_s, MIN_RATE_HZ, MAX_RATE_HZ)?;
    check_setting("the duration (s)", settings.duration_s, period_s, MAX_DURATION_S)?;
    if let Some(speed) = settings.homing_speed_rad_s {
        let top = settings
            .limits
            .as_ref()
            .map_or(f64::INFINITY, |l| l.max_speed_rad_s);
        check_setting("the homing speed (rad/s)", speed, 1e-3, top)?;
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
    for c in std::iter::once(&*controllers.main).chain(controllers.fallback.as_deref()) {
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
    Ok(())
}

/// The homing move: from where the encoders say (`from`) to the
/// reference's start, a fifth-order step (eq 7.8) whose fastest joint peaks
/// at `speed_rad_s` (the step's peak speed is 1.875 × distance / duration).
fn homing_move(from: &[f64], to: &[f64], speed_rad_s: f64, period_s: f64) -> Trajectory {
    let distance = from
        .iter()
        .zip(to)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let duration_s = (1.875 * distance / speed_rad_s).max(10.0 * period_s);
    Trajectory::hold(from)
        .then_step(to, duration_s)
        .unwrap_or_else(|_| Trajectory::hold(to))
}

/// Runs the loop on this thread until the reference has run
/// `settings.duration_s`, the operator stops it, or a fault trips it. The
/// hardware is configured and activated here and deactivated before
/// returning. Frames, events and operator commands go through `io`.
pub fn run_loop(
    hardware: &mut dyn ArmHardware,
    controllers: ControllerRefs,
    reference: &Reference,
    shaping: &Shaping,
    settings: &LoopSettings,
    io: &mut dyn LoopIo,
) -> Result<LoopOutcome, LoopError> {
    let info = hardware.info().clone();
    check(&info, &controllers, reference, settings)?;
    let ControllerRefs { main, mut fallback } = controllers;
    let period_s = info.period_s;
    let mut command = ShapedCommand::new(reference, shaping)?;
    let mut conditioning = Conditioning::new(&info, settings.band_hz);
    let mut monitor = settings.monitor.map(|m| SensorMonitor::new(&info, m));
    let mut cycle = Cycle {
        inputs: RawInputs::sized(&info),
        outputs: RawOutputs::safe(&info),
        measurement: Measurement::zeros(info.joints, info.accelerometer_channels),
        reference: command.new_reference(),
        volts: vec![0.0; info.joints],
        last_angles: vec![0.0; info.joints],
        speeds: vec![0.0; info.joints],
        estimates: [0.0; MAX_ESTIMATES],
        estimate_count: 0,
    };
    let main_estimates = carried_estimates(&*main);
    let fallback_estimates = fallback.as_deref().map_or(0, carried_estimates);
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
    let homing = settings.homing_speed_rad_s.map(|speed| {
        homing_move(
            &cycle.measurement.joint_angles_rad,
            reference.initial_angles_rad(),
            speed,
            period_s,
        )
    });
    let mut homing_reference = command.new_reference();
    hardware.activate()?;

    let mut state = SafetyState::PowerOff;
    let t0 = cycle.inputs.time_s;
    transition(&mut state, SafetyEvent::PowerOn, t0, 0, io);
    if homing.is_none() {
        transition(&mut state, SafetyEvent::AtHome, t0, 0, io);
    }
    let mut running_start_s = f64::NAN;
    let mut jog = Teleoperation {
        velocity_rad_s: vec![0.0; info.joints],
        offset_rad: vec![0.0; info.joints],
        paused_at_s: 0.0,
        began_s: 0.0,
    };
    let mut fallback_active = false;
    // Accelerometer channels found faulty (bit c): the tip limit ignores them.
    let mut suspect_channels = 0u32;
    let mut heartbeat = 0u64;
    let mut consecutive_overruns = 0u32;
    let mut lost_since_last = 0u64;
    let wall_start = Instant::now();
    let period = Duration::from_secs_f64(period_s);
    let mut next_scripted = 0;
    let mut commands = [OperatorCommand::EStop; MAX_COMMANDS_PER_CYCLE];
    let mut k: u64 = 0;
    loop {
        // Wake at the absolute deadline (wall clock) and record how late.
        let mut wake_late_ns = 0;
        if settings.pacing == Pacing::WallClock {
            wake_late_ns = sleep_until(wall_start + Duration::from_secs_f64(k as f64 * period_s));
            outcome.wake_late_histogram.record(wake_late_ns);
        }
        let started = Instant::now();
        if k > 0 {
            if let Err(e) = hardware.read(&mut cycle.inputs) {
                record(
                    &mut outcome,
                    io,
                    fault(cycle.inputs.time_s, k, FaultCause::PlantLost),
                    false,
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
            let Some(command_in) = io.command() else {
                break;
            };
            commands[taken] = command_in;
            taken += 1;
        }
        for &command_in in &commands[..taken] {
            match command_in {
                OperatorCommand::EStop => {
                    record(
                        &mut outcome,
                        io,
                        fault(time_s, k, FaultCause::EmergencyStop),
                        false,
                    );
                    transition(&mut state, SafetyEvent::EStop, time_s, k, io);
                }
                OperatorCommand::Stop => {
                    transition(&mut state, SafetyEvent::Stop, time_s, k, io);
                    outcome.ending = Ending::Stopped;
                }
                OperatorCommand::Teleoperate if state == SafetyState::Running => {
                    jog.begin(time_s - running_start_s, time_s);
                    transition(&mut state, SafetyEvent::Teleoperate, time_s, k, io);
                }
                OperatorCommand::Teleoperate => {}
                OperatorCommand::Jog { joint, direction } if state == SafetyState::Teleoperation => {
                    if let Some(v) = jog.velocity_rad_s.get_mut(joint) {
                        *v = f64::from(direction.signum()) * settings.jog_speed_rad_s;
                    }
                }
                OperatorCommand::Jog { .. } => {}
                OperatorCommand::Resume if state == SafetyState::Teleoperation => match jog.farthest() {
                    Some((joint, offset_rad)) if offset_rad.abs() > RESUME_TOLERANCE_RAD => {
                        io.event(&Event::ResumeRefused {
                            time_s,
                            cycle: k,
                            joint,
                            offset_rad,
                        });
                    }
                    _ => {
                        // The motion goes on from where it paused.
                        running_start_s += time_s - jog.began_s;
                        jog.velocity_rad_s.fill(0.0);
                        transition(&mut state, SafetyEvent::Resume, time_s, k, io);
                    }
                },
                OperatorCommand::Resume => {}
                OperatorCommand::ResetFallback if fallback_active => {
                    fallback_active = false;
                    main.reset(&cycle.measurement, &cycle.reference);
                    io.event(&Event::FallbackReset { time_s, cycle: k });
                }
                OperatorCommand::ResetFallback => {}
            }
        }

        // Sensors and limits.
        let sensor_fault = monitor.as_mut().and_then(|m| m.check(&info, &cycle.inputs));
        let limit_fault = settings.limits.as_ref().filter(|_| state.drives()).and_then(|l| {
            l.check(
                &cycle.measurement.joint_angles_rad,
                &cycle.speeds,
                &info.joint_range_rad,
            )
        });
        if let Some(channel) = sensor_fault.and_then(|f| f.accelerometer_channel()) {
            suspect_channels |= 1 << channel;
        }
        let tip_fault = settings
            .limits
            .as_ref()
            .filter(|_| state.drives())
            .and_then(|l| l.check_tip(&cycle.measurement.tip_accelerations_m_s2, suspect_channels));
        for cause in [sensor_fault, limit_fault, tip_fault].into_iter().flatten() {
            let seen = fault(time_s, k, cause);
            if cause.encoders_still_good() {
                let can_switch =
                    settings.fallback_on_sensor_fault && fallback.is_some() && main.tip_channel_count() > 0;
                if can_switch && !fallback_active {
                    fallback_active = true;
                    outcome.fallback_from_cycle.get_or_insert(k);
                    if let Some(f) = fallback.as_deref_mut() {
                        f.reset(&cycle.measurement, &cycle.reference);
                    }
                    record(&mut outcome, io, seen, true);
                } else if outcome.faults.iter().all(|f| f.cause != cause) {
                    // The controller goes on; the fault is logged once.
                    record(&mut outcome, io, seen, false);
                }
            } else if state != SafetyState::EStopped {
                record(&mut outcome, io, seen, false);
                transition(&mut state, SafetyEvent::EStop, time_s, k, io);
            }
        }

        // The command.
        cycle.volts.fill(0.0);
        cycle.estimate_count = 0;
        if let (SafetyState::Homing, Some(homing)) = (state, &homing) {
            homing.sample_into(time_s - t0, &mut homing_reference);
            if time_s - t0 >= homing.end_time_s() {
                transition(&mut state, SafetyEvent::AtHome, time_s, k, io);
            } else {
                let (homer, estimates): (&mut dyn Controller, usize) = match fallback.as_deref_mut() {
                    Some(f) => (f, fallback_estimates),
                    None => (&mut *main, main_estimates),
                };
                if k == 0 {
                    homer.reset(&cycle.measurement, &homing_reference);
                }
                homer.update(&cycle.measurement, &homing_reference, &mut cycle.volts);
                cycle.take_estimate(homer, estimates);
            }
        }
        if state == SafetyState::Ready {
            transition(&mut state, SafetyEvent::Start, time_s, k, io);
            running_start_s = time_s;
            command.sample_into(0.0, &mut cycle.reference);
            main.reset(&cycle.measurement, &cycle.reference);
            if let (true, Some(f)) = (fallback_active, fallback.as_deref_mut()) {
                f.reset(&cycle.measurement, &cycle.reference);
            }
        }
        if state == SafetyState::Running {
            let t = time_s - running_start_s;
            if t >= settings.duration_s - 1e-9 {
                transition(&mut state, SafetyEvent::Finish, time_s, k, io);
            } else {
                command.sample_into(t, &mut cycle.reference);
            }
        }
        if state == SafetyState::Teleoperation {
            jog.reference_into(&mut command, period_s, &mut cycle.reference);
        }
        if matches!(state, SafetyState::Running | SafetyState::Teleoperation) {
            let (active, estimates): (&mut dyn Controller, usize) =
                match (fallback_active, fallback.as_deref_mut()) {
                    (true, Some(f)) => (f, fallback_estimates),
                    _ => (&mut *main, main_estimates),
                };
            active.update(&cycle.measurement, &cycle.reference, &mut cycle.volts);
            cycle.take_estimate(active, estimates);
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
        let written = match stopping {
            true => Ok(()),
            false => hardware.write(&cycle.outputs),
        };
        let compute = started.elapsed();
        outcome.compute_histogram.record(compute.as_nanos() as u64);
        if compute > period {
            outcome.deadline_misses += 1;
            consecutive_overruns += 1;
        } else {
            consecutive_overruns = 0;
        }
        let timing = (wake_late_ns, compute.as_nanos() as u64);
        let frame = frame_of(&cycle, &info, k, state, fallback_active, lost_since_last, timing);
        if io.frame(&frame, settings.pacing == Pacing::Simulated) {
            lost_since_last = 0;
        } else {
            lost_since_last += 1;
            outcome.frames_lost += 1;
        }
        k += 1;
        if let Err(e) = written {
            record(&mut outcome, io, fault(time_s, k, FaultCause::PlantLost), false);
            outcome.hardware_error = Some(e.to_string());
            state = SafetyState::EStopped;
            break;
        }
        if settings.pacing == Pacing::WallClock && consecutive_overruns >= settings.max_consecutive_overruns {
            let compute_s = compute.as_secs_f64();
            record(
                &mut outcome,
                io,
                fault(time_s, k, FaultCause::Overrun { compute_s }),
                false,
            );
            transition(&mut state, SafetyEvent::EStop, time_s, k, io);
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

fn fault(time_s: f64, cycle: u64, cause: FaultCause) -> Fault {
    Fault { time_s, cycle, cause }
}

/// `state` after `event`, announced through `io`; an event the state does
/// not take changes nothing.
fn transition(state: &mut SafetyState, event: SafetyEvent, time_s: f64, cycle: u64, io: &mut dyn LoopIo) {
    if let Ok(next) = state.after(event) {
        io.event(&Event::State {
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

fn record(outcome: &mut LoopOutcome, io: &mut dyn LoopIo, fault: Fault, fell_back: bool) {
    if outcome.faults.len() < MAX_FAULTS_KEPT {
        outcome.faults.push(fault);
    } else {
        outcome.faults_not_kept += 1;
    }
    io.event(&Event::Fault { fault, fell_back });
}

/// Flags as bits, flag j at bit j.
fn bits(flags: &[bool]) -> u32 {
    flags
        .iter()
        .enumerate()
        .fold(0, |b, (j, &f)| b | (u32::from(f) << j))
}

/// The cycle's frame; `timing` is (wake-up lateness, compute time) in ns.
fn frame_of(
    cycle: &Cycle,
    info: &HardwareInfo,
    k: u64,
    state: SafetyState,
    fallback: bool,
    lost_before: u64,
    (wake_late_ns, compute_ns): (u64, u64),
) -> Frame {
    let (joints, channels, raw) = (
        info.joints,
        info.accelerometer_channels,
        cycle.inputs.accelerometer_counts.len(),
    );
    let mut frame = Frame {
        cycle: k,
        time_s: cycle.inputs.time_s,
        state,
        fallback,
        lost_before,
        joints,
        channels,
        reference_rad: [0.0; MAX_JOINTS],
        angles_rad: [0.0; MAX_JOINTS],
        volts_v: [0.0; MAX_JOINTS],
        accelerations_m_s2: [0.0; MAX_CHANNELS],
        input_time_s: cycle.inputs.time_s,
        input_sequence: cycle.inputs.sequence,
        encoder_counts: [0.0; MAX_JOINTS],
        cable_ok_bits: bits(&cycle.inputs.encoder_cable_ok),
        watchdog_bits: bits(&cycle.inputs.watchdog_tripped),
        raw_samples: raw,
        accelerometer_counts: [0.0; MAX_RAW_SAMPLES],
        wake_late_ns,
        compute_ns,
        estimate_count: cycle.estimate_count,
        estimates: cycle.estimates,
    };
    frame.reference_rad[..joints].copy_from_slice(&cycle.reference.angles_rad);
    frame.angles_rad[..joints].copy_from_slice(&cycle.measurement.joint_angles_rad);
    for (v, (counts, drives)) in frame.volts_v[..joints].iter_mut().zip(
        cycle
            .outputs
            .dac_counts
            .iter()
            .zip(&cycle.outputs.amplifiers_enabled),
    ) {
        *v = if *drives { info.dac.to_value(*counts) } else { 0.0 };
    }
    frame.accelerations_m_s2[..channels].copy_from_slice(&cycle.measurement.tip_accelerations_m_s2);
    frame.encoder_counts[..joints].copy_from_slice(&cycle.inputs.encoder_counts);
    frame.accelerometer_counts[..raw].copy_from_slice(&cycle.inputs.accelerometer_counts);
    frame
}

/// Tele-operation's state: the motion's clock paused at `paused_at_s` (the
/// loop's `began_s`), each joint's reference moved by the operator's jog.
struct Teleoperation {
    velocity_rad_s: Vec<f64>,
    offset_rad: Vec<f64>,
    paused_at_s: f64,
    began_s: f64,
}

impl Teleoperation {
    fn begin(&mut self, motion_time_s: f64, time_s: f64) {
        self.velocity_rad_s.fill(0.0);
        self.offset_rad.fill(0.0);
        (self.paused_at_s, self.began_s) = (motion_time_s, time_s);
    }

    /// The joint jogged farthest from where it was, and by how much (rad).
    fn farthest(&self) -> Option<(usize, f64)> {
        self.offset_rad
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    }

    /// One period of jogging, and the reference it gives: the paused
    /// motion's angles plus the offsets, moving at the jog velocities.
    fn reference_into(&mut self, command: &mut ShapedCommand, period_s: f64, reference: &mut JointReference) {
        command.sample_into(self.paused_at_s, reference);
        for j in 0..self.offset_rad.len() {
            self.offset_rad[j] += self.velocity_rad_s[j] * period_s;
            reference.angles_rad[j] += self.offset_rad[j];
            reference.velocities_rad_s[j] = self.velocity_rad_s[j];
            reference.accelerations_rad_s2[j] = 0.0;
        }
    }
}
