//! A run the page asks for: a controller (with an experiment file's
//! settings) on the in-process simulated arm through the runtime's loop
//! (its safety chain, sensor monitor and fallback), a standard test of
//! §11.3 or a motion from the builder, optionally shaped, a payload change,
//! another embedded arm as the plant and an injected sensor fault; the
//! record the history keeps.

use crate::lab::Lab;
use crate::store::NewRun;
use flexarm_control::Controller;
use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::{ShapedCommand, Shaping};
use flexarm_control::shaping::{ShaperKind, ShaperOptions};
use flexarm_model::motion::{MotionSpec, Reference};
use flexarm_rt::hardware::ArmHardware;
use flexarm_rt::io::Converter;
use flexarm_rt::recorder;
use flexarm_rt::remote::{PlantSettings, RemoteConfig, RemoteHardware};
use flexarm_rt::runtime::{
    ControllerRefs, Event, Frame, LoopIo, LoopSettings, OperatorCommand, Pacing, carried_estimates, run_loop,
};
use flexarm_rt::sim_hardware::{ScheduledFault, SimulatedBoards, SimulatedHardware};
use flexarm_study::experiments::{self, StandardTest};
use flexarm_study::in_process::simulated_hardware;
use flexarm_study::metrics;
use flexarm_study::motion_runs::{ModeSource, ModelHold, ShaperRequest, design_shaping};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use thiserror::Error;

/// Longest run the page may ask for (s of the arm's time).
pub const MAX_DURATION_S: f64 = 60.0;
/// Most cycles a run may have (60 s of PD at its 5 kHz): a run holds its
/// every frame (about 300 bytes of CSV each) and its true arm until stored.
pub const MAX_CYCLES: usize = 300_000;

/// Largest payload change (kg, either sign).
pub const MAX_PAYLOAD_DELTA_KG: f64 = 5.0;

/// What the page sends: `POST /api/runs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// A controller key (pd, pd-high, lqr, gs-lqr, mrac, inv-gs).
    pub controller: String,
    /// The standard test of §11.3 run when no motion is given.
    #[serde(default)]
    pub test: TestKind,
    /// A motion to follow instead of a standard test: the motion file's
    /// keys (docs/motion-file.md) as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSpec>,
    /// An input shaper on the reference (§12.2.4), designed on the design model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaper: Option<ShaperChoice>,
    /// Controller and sensor settings: an experiment file's text
    /// (docs/experiment-file.md) over the thesis' defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<String>,
    /// The simulated arm, an embedded robot (default: the design model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<String>,
    /// Run on the remote plant at this address (a `flexarm plant` the
    /// server was started with, `flexarm serve --plant ADDR`) instead of
    /// the in-process arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remote_plant: Option<std::net::SocketAddr>,
    /// The arm's time the run lasts (s); by default the test's, or a
    /// motion's (shaped) command plus [`SETTLE_S`].
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Mass added at the tip of the plant (kg); the controller keeps the nominal model.
    #[serde(default)]
    pub payload_delta_kg: f64,
    /// A sensor fault the simulated boards develop.
    #[serde(default)]
    pub fault: Option<ScheduledFault>,
    /// Ideal A/D and D/A (the Chapter 11 simulations) instead of 12-bit boards.
    #[serde(default)]
    pub ideal_converters: bool,
    /// The accelerometers' noise seed (repeats of a run differ by it).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// How long a motion's run goes on after its command ends, by default (s).
pub const SETTLE_S: f64 = 5.0;

/// Most modes a shaper is designed for.
pub const MAX_SHAPED_MODES: usize = 4;

/// The shaper a run asks for: designed on the design model's first `modes`
/// lightly damped modes, held by the PD or the brakes, scheduled along a
/// motion (a shaper per segment, from the modes where it ends).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaperChoice {
    pub kind: ShaperKind,
    #[serde(default = "default_shaped_modes")]
    pub modes: usize,
    #[serde(default = "default_hold")]
    pub hold: ModelHold,
    /// The vibration the EI and SI shapers allow (fraction; default 5 %).
    #[serde(default)]
    pub tolerance: Option<f64>,
}

fn default_shaped_modes() -> usize {
    2
}

fn default_hold() -> ModelHold {
    ModelHold::Pd
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TestKind {
    /// §11.3.1.
    #[default]
    Tracking,
    /// §11.3.2.
    Disturbance,
}

impl TestKind {
    fn standard(self) -> StandardTest {
        match self {
            TestKind::Tracking => StandardTest::Tracking,
            TestKind::Disturbance => StandardTest::Disturbance,
        }
    }
}

/// A request that cannot run: which field, and why.
#[derive(Debug, Clone, PartialEq, Error, Serialize)]
#[error("{field}: {reason}")]
pub struct RequestError {
    /// The field, dotted into nested ones (`motion.segment[2].to_m`).
    pub field: String,
    pub reason: String,
}

/// A refusal of `field` for `reason`.
pub(crate) fn refuse(field: impl Into<String>, reason: impl Into<String>) -> RequestError {
    RequestError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// What a run shows as it goes: each frame, and each event (a state
/// change, a fault and what the loop did about it).
pub enum Watched<'a> {
    Frame(&'a Frame),
    Event(&'a Event),
}

/// Most operator commands waiting for the loop (App. C.2's panel: a person
/// clicks far slower than the loop reads them).
pub const MAX_QUEUED_COMMANDS: usize = 64;

/// The operator's hold on a run going on: the E-stop, a flag the loop reads
/// every cycle and nothing can hold up, and the other commands of App.
/// C.2's panel (stop, tele-operation, jog, resume, reset the fallback),
/// queued for the loop, which takes them without waiting.
#[derive(Default)]
pub struct Controls {
    estop: AtomicBool,
    commands: std::sync::Mutex<std::collections::VecDeque<OperatorCommand>>,
}

impl Controls {
    /// Presses the E-stop: the loop stops the arm in its next cycle.
    pub fn estop(&self) {
        self.estop.store(true, Ordering::Relaxed);
    }

    /// Queues `command` for the loop; `false` when [`MAX_QUEUED_COMMANDS`] wait already.
    pub fn send(&self, command: OperatorCommand) -> bool {
        let mut queue = self.commands.lock().unwrap_or_else(|p| p.into_inner());
        if queue.len() >= MAX_QUEUED_COMMANDS {
            return false;
        }
        queue.push_back(command);
        true
    }

    /// The next command for the loop, the E-stop first; never waits.
    fn next(&self, estop_sent: &mut bool) -> Option<OperatorCommand> {
        if self.estop.load(Ordering::Relaxed) && !*estop_sent {
            *estop_sent = true;
            return Some(OperatorCommand::EStop);
        }
        self.commands
            .try_lock()
            .ok()
            .and_then(|mut queue| queue.pop_front())
    }
}

/// Collects the frames as CSV and the references of the logged cycles,
/// shows each frame and event to `watch` (a live plot), and passes the
/// operator's `controls` to the loop.
struct Collect<'a> {
    csv: String,
    format: recorder::FramesCsv,
    references: Vec<Vec<f64>>,
    log_every: u64,
    watch: &'a mut dyn FnMut(Watched),
    controls: &'a Controls,
    estop_sent: bool,
}

impl LoopIo for Collect<'_> {
    fn frame(&mut self, frame: &Frame, _wait: bool) -> bool {
        self.format.line(&mut self.csv, frame);
        if frame.cycle.is_multiple_of(self.log_every) {
            self.references.push(frame.reference_rad[..frame.joints].to_vec());
        }
        (self.watch)(Watched::Frame(frame));
        true
    }

    fn event(&mut self, event: &Event) {
        (self.watch)(Watched::Event(event));
    }

    fn command(&mut self) -> Option<OperatorCommand> {
        self.controls.next(&mut self.estop_sent)
    }
}

/// A run checked and built, ready to go: its controllers, the in-process
/// arm recording its truth, the (shaped) reference and the loop's settings.
pub struct Prepared {
    request: RunRequest,
    choice: ControllerChoice,
    /// The standard test, or `None` for a motion.
    test: Option<StandardTest>,
    main: Box<dyn Controller + Send>,
    fallback: Box<dyn Controller + Send>,
    hardware: Backend,
    /// The controller's period (s), the loop's.
    period_s: f64,
    reference: Reference,
    shaping: Shaping,
    /// When the (shaped) command stops moving (s): tracking is measured after it.
    command_end_s: f64,
    settings: LoopSettings,
    log_every: u64,
    cycles: usize,
}

impl Prepared {
    /// The controller's period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The estimated coordinates either controller's frames carry (the
    /// estimate columns of its frames.csv).
    pub fn estimate_columns(&self) -> usize {
        carried_estimates(self.main.as_ref()).max(carried_estimates(self.fallback.as_ref()))
    }
}

/// Runs `request` on `lab`'s arm on the simulated clock; the record for
/// the history, or which field of the request cannot run.
pub fn execute(lab: &Lab, request: &RunRequest) -> Result<NewRun, RequestError> {
    let prepared = prepare(lab, request, Pacing::Simulated)?;
    run_prepared(prepared, &mut |_| {}, &Controls::default())
}

/// `request` checked and built on `lab`'s arm, paced by `pacing`.
pub fn prepare(lab: &Lab, request: &RunRequest, pacing: Pacing) -> Result<Prepared, RequestError> {
    let choice = ControllerChoice::from_key(&request.controller).ok_or_else(|| {
        let known: Vec<_> = ControllerChoice::ALL.iter().map(|c| c.key()).collect();
        refuse(
            "controller",
            format!(
                "unknown controller {:?} (known: {})",
                request.controller,
                known.join(", ")
            ),
        )
    })?;
    let (designs, experiment) = lab
        .designs_for(request.experiment.as_deref())
        .map_err(|reason| refuse("experiment", reason))?;
    let joints = designs.arm().dims().joints;
    let (test, reference): (Option<StandardTest>, Reference) = match &request.motion {
        Some(_) if request.test != TestKind::Tracking => {
            return Err(refuse(
                "test",
                "a motion is tracked: leave the test out (the disturbance test holds the arm still)",
            ));
        }
        Some(spec) => (None, Reference::Motion(crate::motions::plan(lab, spec)?)),
        None => {
            let test = request.test.standard();
            (Some(test), experiments::reference(test, joints).into())
        }
    };
    if !(request.payload_delta_kg.is_finite() && request.payload_delta_kg.abs() <= MAX_PAYLOAD_DELTA_KG) {
        return Err(refuse(
            "payload_delta_kg",
            format!(
                "{}: it must be within ±{MAX_PAYLOAD_DELTA_KG} kg",
                request.payload_delta_kg
            ),
        ));
    }
    let plant = lab
        .plant(request.plant.as_deref())
        .map_err(|reason| refuse("plant", reason))?;
    let arm = plant
        .with_payload_delta(request.payload_delta_kg)
        .map_err(|e| refuse("payload_delta_kg", e.to_string()))?;
    if let Reference::Motion(plan) = &reference {
        flexarm_model::motion::check(plan, &*arm).map_err(|e| refuse("motion", e.to_string()))?;
    }
    let shaping = match &request.shaper {
        None => Shaping::None,
        Some(_) if test == Some(StandardTest::Disturbance) => {
            return Err(refuse(
                "shaper",
                "the disturbance test's reference does not move: there is nothing to shape",
            ));
        }
        Some(shaper) => design_shaper(&designs, &reference, shaper)?,
    };
    // Tracking is measured from the end of the move (§11.2): the standard
    // manoeuvre's rise time, a motion's last moving segment, plus what a
    // shaper adds.
    let command_end_s = match &reference {
        Reference::Motion(plan) => plan.manoeuvre_end_s(),
        Reference::Trajectory(_) => flexarm_model::trajectory::STANDARD_RISE_TIME_S,
    } + shaping.added_time_s(&reference);
    let duration_s = request.duration_s.unwrap_or(match test {
        Some(StandardTest::Tracking) => 10.0,
        Some(StandardTest::Disturbance) => {
            experiments::DISTURBANCE_TIME_S + experiments::DISTURBANCE_WINDOW_S
        }
        None => command_end_s + SETTLE_S,
    });
    if !(duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        return Err(refuse(
            "duration_s",
            format!("{duration_s}: it must be in (0, {MAX_DURATION_S}] s"),
        ));
    }
    let main = choice
        .build(&designs)
        .map_err(|e| refuse("controller", e.to_string()))?;
    let period_s = main.sample_period_s();
    if duration_s < 10.0 * period_s {
        return Err(refuse(
            "duration_s",
            format!(
                "{duration_s} s is under ten of {}'s periods ({period_s} s)",
                choice.key()
            ),
        ));
    }
    let fallback =
        ControllerChoice::fallback_pd(&designs, period_s).map_err(|e| refuse("controller", e.to_string()))?;
    let accelerometer_config = flexarm_sim::sensors::AccelerometerConfig {
        seed: request.seed.unwrap_or(1),
        ..experiment.accelerometers
    };
    let accelerometers = choice.uses_accelerometers().then_some(accelerometer_config);
    let (accelerometer_adc, dac) = match request.ideal_converters {
        true => (Converter::Ideal, Converter::Ideal),
        false => (Converter::twelve_bit(5.0 * 9.80665), Converter::twelve_bit(10.0)),
    };
    let boards = SimulatedBoards {
        accelerometer_adc,
        dac,
        faults: request.fault.into_iter().collect(),
        ..SimulatedBoards::default()
    };
    let log_every = ((1e-3 / period_s).round() as u64).max(1);
    let cycles = (duration_s / period_s).round();
    if cycles > MAX_CYCLES as f64 {
        return Err(refuse(
            "duration_s",
            format!(
                "{duration_s} s at {}'s {:.0} Hz is {cycles} cycles; a run has at most {MAX_CYCLES}",
                choice.key(),
                1.0 / period_s
            ),
        ));
    }
    let cycles = cycles as usize;
    let hardware = match request.remote_plant {
        None => Backend::InProcess(Box::new(
            simulated_hardware(arm, &reference, test, accelerometers, period_s, boards)
                .map_err(|e| refuse("fault", e.to_string()))?
                .with_truth(log_every, cycles),
        )),
        Some(address) => {
            remote_allowed(lab, address, request, test)?;
            let settings = PlantSettings {
                period_s,
                accelerometers,
                accelerometer_adc,
                dac,
                initial_angles_rad: reference.initial_angles_rad().to_vec(),
            };
            Backend::Remote(Box::new(
                RemoteHardware::connect(address, &settings, RemoteConfig::default()).map_err(|e| {
                    refuse(
                        "remote_plant",
                        format!("the plant at {address} does not answer: {e}"),
                    )
                })?,
            ))
        }
    };
    let settings = LoopSettings {
        pacing,
        duration_s,
        homing_speed_rad_s: None,
        // The simulated arm is not hurt by a late cycle, and the server's
        // machine is shared: only a second of them in a row stops it (a
        // lab's arm keeps the runtime's rule of three).
        max_consecutive_overruns: (1.0 / period_s).ceil() as u32,
        ..LoopSettings::default()
    };
    Ok(Prepared {
        request: request.clone(),
        choice,
        test,
        main,
        fallback,
        hardware,
        period_s,
        reference,
        shaping,
        command_end_s,
        settings,
        log_every,
        cycles,
    })
}

/// Measures as the history keeps them: key, label, value or null, and the reason for a null.
fn named_json(named: &[metrics::NamedMeasure]) -> serde_json::Value {
    named
        .iter()
        .map(|m| serde_json::json!({ "key": m.key, "label": m.label, "value": m.value.value(), "note": m.value.reason() }))
        .collect()
}

/// The arm a run drives.
enum Backend {
    /// The simulated arm in this process, recording its truth for the measures.
    InProcess(Box<SimulatedHardware>),
    /// A `flexarm plant` over UDP: the boards' readings only.
    Remote(Box<RemoteHardware>),
}

impl Backend {
    fn get(&mut self) -> &mut dyn ArmHardware {
        match self {
            Backend::InProcess(h) => h.as_mut(),
            Backend::Remote(h) => h.as_mut(),
        }
    }
}

/// Whether `request` may run on a remote plant: one the server was started
/// with, and no setting only the in-process arm has.
fn remote_allowed(
    lab: &Lab,
    address: std::net::SocketAddr,
    request: &RunRequest,
    test: Option<StandardTest>,
) -> Result<(), RequestError> {
    if !lab.remote_plants().contains(&address) {
        let known: Vec<String> = lab.remote_plants().iter().map(ToString::to_string).collect();
        return Err(refuse(
            "remote_plant",
            match known.is_empty() {
                true => {
                    format!("{address}: the server knows no remote plant (start it with --plant ADDRESS)")
                }
                false => format!(
                    "{address} is not one of the server's plants ({})",
                    known.join(", ")
                ),
            },
        ));
    }
    let in_process_only = [
        (
            request.fault.is_some(),
            "fault",
            "faults are injected into the in-process arm",
        ),
        (
            request.plant.is_some(),
            "plant",
            "the remote plant simulates its own robot",
        ),
        (
            request.payload_delta_kg != 0.0,
            "payload_delta_kg",
            "the remote plant's payload is its robot file's",
        ),
        (
            test == Some(StandardTest::Disturbance),
            "test",
            "the impulse at the tip is given to the in-process arm",
        ),
    ];
    match in_process_only.iter().find(|(given, _, _)| *given) {
        Some((_, field, reason)) => Err(refuse(
            *field,
            format!("{reason}: leave it out for a remote plant"),
        )),
        None => Ok(()),
    }
}

/// The shaping `shaper` asks for on `reference`, designed on `designs`' model.
fn design_shaper(
    designs: &Designs,
    reference: &Reference,
    shaper: &ShaperChoice,
) -> Result<Shaping, RequestError> {
    if !(1..=MAX_SHAPED_MODES).contains(&shaper.modes) {
        return Err(refuse(
            "shaper.modes",
            format!("{}: shape 1 to {MAX_SHAPED_MODES} modes", shaper.modes),
        ));
    }
    let mut options = ShaperOptions::default();
    if let Some(tolerance) = shaper.tolerance {
        if !(tolerance > 0.0 && tolerance < 1.0) {
            return Err(refuse(
                "shaper.tolerance",
                format!("{tolerance}: the vibration allowed is a fraction in (0, 1)"),
            ));
        }
        options.tolerance = tolerance;
    }
    let request = ShaperRequest {
        kind: shaper.kind,
        modes: ModeSource::Model {
            count: shaper.modes,
            hold: shaper.hold,
        },
        options,
    };
    design_shaping(designs, reference, &request).map_err(|e| {
        // The chain of causes: which mode, which segment, why.
        let mut reason = e.to_string();
        let mut cause = std::error::Error::source(&e);
        while let Some(c) = cause {
            reason.push_str(": ");
            reason.push_str(&c.to_string());
            cause = c.source();
        }
        refuse("shaper", reason)
    })
}

/// Runs `prepared`, showing every frame and event to `watch`, taking the
/// operator's `controls`. The record for the history.
pub fn run_prepared(
    prepared: Prepared,
    watch: &mut dyn FnMut(Watched),
    controls: &Controls,
) -> Result<NewRun, RequestError> {
    let estimate_columns = prepared.estimate_columns();
    let Prepared {
        request,
        choice,
        test,
        mut main,
        mut fallback,
        mut hardware,
        period_s: _,
        reference,
        shaping,
        command_end_s,
        settings,
        log_every,
        cycles,
    } = prepared;
    // frames.csv with the estimate columns either controller's frames carry.
    let format = recorder::FramesCsv::new(hardware.get().info(), estimate_columns);
    let mut collect = Collect {
        csv: format.header(),
        format,
        references: Vec::with_capacity(cycles / log_every as usize + 2),
        log_every,
        watch,
        controls,
        estop_sent: false,
    };
    let refs = ControllerRefs {
        main: main.as_mut(),
        fallback: Some(fallback.as_mut()),
    };
    let outcome = run_loop(
        hardware.get(),
        refs,
        &reference,
        &shaping,
        &settings,
        &mut collect,
    )
    .map_err(|e| refuse("controller", e.to_string()))?;
    let mut command =
        ShapedCommand::new(&reference, &shaping).map_err(|e| refuse("shaper", e.to_string()))?;
    let truth = match &mut hardware {
        Backend::InProcess(simulated) => flexarm_rt::simulation::truth_log(
            simulated,
            &mut command,
            collect.references,
            choice.key().into(),
        )
        .ok_or("the run was too long to record the simulated arm's truth"),
        Backend::Remote(_) => Err("the remote plant reports only its sensors, not the true arm"),
    };
    // A measure without a value is null with its reason, never 0.
    let measures = match (&truth, test) {
        (Ok(log), Some(StandardTest::Disturbance)) => named_json(
            &metrics::disturbance_measures(
                &log.signals,
                experiments::DISTURBANCE_TIME_S,
                experiments::DISTURBANCE_WINDOW_S,
            )
            .named(),
        ),
        (Ok(log), _) => named_json(&metrics::tracking_measures(&log.signals, command_end_s).named()),
        (Err(why), test) => {
            let rows: &[(&str, &str)] = match test {
                Some(StandardTest::Disturbance) => &metrics::DISTURBANCE_ROWS,
                _ => &metrics::TRACKING_ROWS,
            };
            rows.iter()
                .map(|(key, label)| serde_json::json!({ "key": key, "label": label, "value": null, "note": why }))
                .collect()
        }
    };
    Ok(NewRun {
        controller: choice.key().to_string(),
        test: test.map_or("motion", StandardTest::key).to_string(),
        ending: format!("{:?}", outcome.ending).to_lowercase(),
        request: serde_json::to_value(&request).unwrap_or(serde_json::Value::Null),
        outcome: serde_json::to_value(&outcome).unwrap_or(serde_json::Value::Null),
        measures,
        frames_csv: collect.csv,
    })
}
