//! A simulation is the runtime's loop on the in-process simulated arm with
//! the simulated clock ([`run_loop`] on [`SimulatedHardware`], ideal
//! converters), recording the true arm for the measures as the sampled-data
//! simulator always did: the same [`RunLog`], bit for bit (tested against
//! the Chapter 11 comparison's CSVs).
//!
//! [`run`] runs as a simulation always has: no sensor monitor, no limits.
//! [`run_monitored`] adds the monitor and the fallback (`simulate
//! --disconnect`: the dead sensor is detected and the run falls back to PD).

use crate::faults::{Fault, MonitorSettings};
use crate::runtime::{
    ControllerRefs, Event, Frame, LoopError, LoopIo, LoopSettings, OperatorCommand, Pacing, run_loop,
};
use crate::sim_hardware::{SimulatedBoards, SimulatedHardware, TrueSample};
use flexarm_control::Controller;
use flexarm_control::shaping::command::ShapedCommand;
use flexarm_sim::plant::Plant;
use flexarm_sim::sim::{MIN_CONTROLLER_SAMPLES, PlannedWork, RunConfig, RunLog, SignalSample, SimError};
use flexarm_sim::simulated_arm::SignalSizeMismatch;

/// Runs `controller` against `plant` for `config.duration_s`; `progress`
/// is called with the fraction done, about a hundred times per run.
pub fn run(
    plant: Plant,
    controller: &mut dyn Controller,
    config: &RunConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, SimError> {
    Ok(simulate(plant, controller, None, config, progress)?.0)
}

/// [`run`] with the sensor monitor watching the boards and `fallback`
/// taking over from a controller that reads a sensor found faulty; the
/// faults found, with their times.
pub fn run_monitored<'a>(
    plant: Plant,
    controller: &'a mut dyn Controller,
    fallback: &'a mut dyn Controller,
    monitor: MonitorSettings,
    config: &RunConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunLog, Vec<Fault>), SimError> {
    simulate(plant, controller, Some((fallback, monitor)), config, progress)
}

/// The reference angles and progress, frame by frame.
struct Recording<'a> {
    log_every: u64,
    samples: u64,
    report_every: u64,
    references: Vec<Vec<f64>>,
    progress: &'a mut dyn FnMut(f64),
}

impl LoopIo for Recording<'_> {
    fn frame(&mut self, frame: &Frame, _wait: bool) -> bool {
        if frame.cycle < self.samples && frame.cycle.is_multiple_of(self.log_every) {
            self.references.push(frame.reference_rad[..frame.joints].to_vec());
        }
        if frame.cycle.is_multiple_of(self.report_every) {
            (self.progress)(frame.cycle as f64 / self.samples as f64);
        }
        true
    }

    fn event(&mut self, _event: &Event) {}

    fn command(&mut self) -> Option<OperatorCommand> {
        None
    }
}

fn simulate<'a>(
    plant: Plant,
    controller: &'a mut dyn Controller,
    watch: Option<(&'a mut dyn Controller, MonitorSettings)>,
    config: &RunConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunLog, Vec<Fault>), SimError> {
    let period = controller.sample_period_s();
    let controller_name = controller.name().to_string();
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
    let arm = plant.shared_arm();
    let joints = arm.dims().joints;
    let hardware = SimulatedHardware::new(
        plant,
        config.initial_state.clone(),
        config.accelerometers,
        period,
        SimulatedBoards::default(),
    )
    .map_err(|_| SimError::BadAccelerometers)?;
    let mut hardware = hardware
        .with_tip_impulse(config.impulse)
        .with_truth(log_every as u64, samples);
    SignalSizeMismatch::check(controller, &*arm)?;
    if config.trajectory.joint_count() != joints {
        return Err(SimError::TrajectorySize {
            trajectory_joints: config.trajectory.joint_count(),
            arm: arm.name().to_string(),
            arm_joints: joints,
        });
    }
    let mut command = ShapedCommand::new(&config.trajectory, &config.shaping)?;
    let (fallback, monitor) = match watch {
        Some((f, m)) => (Some(f), Some(m)),
        None => (None, None),
    };
    let settings = LoopSettings {
        pacing: Pacing::Simulated,
        duration_s: samples as f64 * period,
        monitor,
        limits: None,
        band_hz: config.accelerometers.map_or([1.0, 40.0], |a| a.band_hz),
        homing_speed_rad_s: None,
        ..LoopSettings::default()
    };
    let mut recording = Recording {
        log_every: log_every as u64,
        samples: samples as u64,
        report_every: (samples / 100).max(1) as u64,
        references: Vec::with_capacity(samples / log_every + 1),
        progress,
    };
    let refs = ControllerRefs {
        main: controller,
        fallback,
    };
    let outcome = run_loop(
        &mut hardware,
        refs,
        &config.trajectory,
        &config.shaping,
        &settings,
        &mut recording,
    )
    .map_err(|e| match e {
        LoopError::Shaping(e) => SimError::Shaping(e),
        other => SimError::Runtime(other.to_string()),
    })?;
    if let Some(failure) = hardware.failure() {
        return Err(SimError::Integration(failure.clone()));
    }
    let log = truth_log(&mut hardware, &mut command, recording.references, controller_name)
        .ok_or_else(|| SimError::Runtime("the simulation recorded no truth".into()))?;
    (recording.progress)(1.0);
    Ok((log, outcome.faults))
}

/// The simulator's [`RunLog`] from what `hardware` recorded of the true arm
/// ([`SimulatedHardware::with_truth`]) and the reference angles of its logged
/// cycles (`references`, in order): the rows with those references, the
/// final row at the plant's own clock after the last period (with the last
/// logged volts), and the full-rate signals with the tracking error against
/// `command` sampled at their times. `None` without a truth record.
pub fn truth_log(
    hardware: &mut SimulatedHardware,
    command: &mut ShapedCommand,
    references: Vec<Vec<f64>>,
    controller: String,
) -> Option<RunLog> {
    let mut truth = hardware.take_truth()?;
    let model = hardware.arm().arm();
    let joints = model.dims().joints;
    let mut rows = std::mem::take(&mut truth.rows);
    for (row, reference) in rows.iter_mut().zip(references) {
        row.reference_rad = reference;
    }
    let mut reference = command.new_reference();
    if let (Some(end), Some(last)) = (truth.end.take(), rows.last().cloned()) {
        command.sample_into(end.time_s, &mut reference);
        let mut deflections_m = vec![0.0; model.dims().tip_channels];
        model.link_tip_deflections_m(&end.q, &mut deflections_m);
        rows.push(flexarm_sim::sim::LogRow {
            time_s: end.time_s,
            joint_angles_rad: end.q[..joints].to_vec(),
            reference_rad: reference.angles_rad.clone(),
            joint_velocities_rad_s: end.qd[..joints].to_vec(),
            deflections_m,
            tip_vibration_m: model.end_point_vibration_m(&end.q),
            voltages_v: last.voltages_v,
            tip_accelerations_m_s2: hardware.arm().readings().to_vec(),
        });
    }
    let signals = truth
        .samples
        .iter()
        .map(|s: &TrueSample| {
            command.sample_into(s.time_s, &mut reference);
            SignalSample {
                time_s: s.time_s,
                tracking_error_rad: reference
                    .angles_rad
                    .iter()
                    .zip(&s.q_rad)
                    .map(|(r, q)| r - q)
                    .collect(),
                tip_vibration_m: s.tip_vibration_m,
            }
        })
        .collect();
    let period_s = hardware.info_period_s();
    Some(RunLog {
        controller,
        rows,
        signals,
        sensed_links: model.sensed_links().iter().map(|l| l.joint + 1).collect(),
        sample_period_s: period_s,
        log_period_s: truth.log_every as f64 * period_s,
        chunk_s: hardware.arm().cut().chunk_s,
    })
}
