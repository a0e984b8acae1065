//! What the runtime's and the closed-loop tests share: the thesis arm on
//! the in-process backend, and a controller holding a reference on any arm.
#![allow(dead_code)] // each test binary uses its own part

pub mod plant;
pub mod relay;

use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_control::{Controller, JointReference};
use flexarm_model::arm::ArmModel;
use flexarm_model::motion::Reference;
use flexarm_model::robots;
use flexarm_rt::hardware::{ArmHardware, HardwareError};
use flexarm_rt::io::{HardwareInfo, RawInputs, RawOutputs};
use flexarm_rt::runtime::{Controllers, Frame, LoopChannels, LoopOutcome, LoopSettings, run_loop};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use flexarm_sim::simulated_arm::{PeriodCut, SimulatedArm};
use std::sync::Arc;

pub struct Rig {
    pub hardware: SimulatedHardware,
    pub controllers: Controllers,
    pub reference: Reference,
}

/// `choice` on the thesis arm following the standard manoeuvre, behind `boards`, at the controller's period
/// (or `period_s`).
pub fn rig(choice: ControllerChoice, boards: SimulatedBoards, period_s: Option<f64>) -> Rig {
    let model = robots::thesis();
    let designs = Designs::new(&model);
    let arm = Arc::clone(designs.arm());
    let plant = Plant::new(
        Arc::clone(&arm),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    let initial = PlantState::at_rest(&*arm, reference.initial_angles_rad());
    let accelerometers = choice.uses_accelerometers().then(AccelerometerConfig::default);
    let main = choice.build(&designs).unwrap();
    let period_s = period_s.unwrap_or(main.sample_period_s());
    let hardware = SimulatedHardware::new(plant, initial, accelerometers, period_s, boards).unwrap();
    Rig {
        hardware,
        controllers: Controllers {
            main,
            fallback: ControllerChoice::fallback_pd(&designs, period_s).unwrap(),
        },
        reference,
    }
}

/// Runs the loop on `hardware` (the rig's, or a wrapper of it) and returns
/// the outcome and every frame.
pub fn run(
    hardware: &mut dyn ArmHardware,
    controllers: &mut Controllers,
    reference: &Reference,
    settings: &LoopSettings,
    ring: usize,
) -> (LoopOutcome, Vec<Frame>) {
    let (frames_in, mut frames) = rtrb::RingBuffer::new(ring);
    let (events_in, _events) = rtrb::RingBuffer::new(1024);
    let (_operator, operator) = rtrb::RingBuffer::new(8);
    let mut channels = LoopChannels {
        frames: frames_in,
        events: events_in,
        operator,
    };
    let outcome = run_loop(
        hardware,
        controllers.borrowed(),
        reference,
        &Shaping::None,
        settings,
        &mut channels,
    )
    .unwrap();
    let mut all = Vec::new();
    while let Ok(f) = frames.pop() {
        all.push(f);
    }
    (outcome, all)
}

/// A fresh folder for a test's record.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-rt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A recorded session into `dir` on `hardware` (no stop, default
/// scheduling, no shaping), `on_frame` seeing every frame.
pub fn recorded(
    hardware: &mut (dyn ArmHardware + Send),
    controllers: &mut Controllers,
    reference: &Reference,
    settings: &LoopSettings,
    dir: &std::path::Path,
    on_frame: &mut dyn FnMut(&Frame),
) -> LoopOutcome {
    let stop = std::sync::atomic::AtomicBool::new(false);
    flexarm_rt::session::run_recorded(
        hardware,
        controllers,
        reference,
        &Shaping::None,
        settings,
        Default::default(),
        dir,
        &stop,
        &mut |_| {},
        on_frame,
    )
    .unwrap()
    .outcome
}

/// A simulated run's settings: simulated clock, no homing (the arm starts at the reference's start).
pub fn simulated(duration_s: f64) -> LoopSettings {
    LoopSettings {
        duration_s,
        homing_speed_rad_s: None,
        ..LoopSettings::default()
    }
}

/// The in-process arm with the true end-point vibration [y, z] (m) recorded
/// after every period, and hooks to break it: a heartbeat frozen from a
/// time on, a plant that vanishes after some cycles.
pub struct Watched {
    pub inner: SimulatedHardware,
    pub vibration_m: Vec<[f64; 2]>,
    /// When `Some`, the true q at every read (the state the cycle measures).
    pub q_at_read: Option<Vec<Vec<f64>>>,
    pub freeze_heartbeat_from_s: Option<f64>,
    pub vanish_after_writes: Option<usize>,
    frozen: Option<u64>,
    writes: usize,
}

impl Watched {
    pub fn new(inner: SimulatedHardware) -> Self {
        Watched {
            inner,
            vibration_m: Vec::with_capacity(100_000),
            q_at_read: None,
            freeze_heartbeat_from_s: None,
            vanish_after_writes: None,
            frozen: None,
            writes: 0,
        }
    }
}

impl ArmHardware for Watched {
    fn info(&self) -> &HardwareInfo {
        self.inner.info()
    }
    fn configure(&mut self) -> Result<(), HardwareError> {
        self.inner.configure()
    }
    fn activate(&mut self) -> Result<(), HardwareError> {
        self.inner.activate()
    }
    fn deactivate(&mut self) -> Result<(), HardwareError> {
        self.inner.deactivate()
    }
    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError> {
        if self.vanish_after_writes.is_some_and(|n| self.writes >= n) {
            return Err(HardwareError::Disconnected("the test pulled the plug".into()));
        }
        self.inner.read(inputs)?;
        if let Some(q) = self.q_at_read.as_mut() {
            q.push(self.inner.arm().state().q.clone());
        }
        Ok(())
    }
    fn write(&mut self, outputs: &RawOutputs) -> Result<(), HardwareError> {
        let mut outputs = outputs.clone();
        if self
            .freeze_heartbeat_from_s
            .is_some_and(|t| self.inner.time_s() >= t)
        {
            outputs.heartbeat = *self.frozen.get_or_insert(outputs.heartbeat);
        }
        self.inner.write(&outputs)?;
        self.writes += 1;
        let arm = self.inner.arm();
        self.vibration_m
            .push(arm.arm().end_point_vibration_m(&arm.state().q));
        Ok(())
    }
}

/// The plant's state after `duration_s` under `controller` holding
/// `reference`, from rest at `start_rad` (friction off, one plant advance
/// per sample), driven sample by sample through the simulated arm's
/// read/write surface as a real-time loop drives an arm.
pub fn state_after_holding(
    arm: &Arc<dyn ArmModel>,
    controller: &mut dyn Controller,
    start_rad: &[f64],
    reference: &JointReference,
    duration_s: f64,
) -> PlantState {
    let period_s = controller.sample_period_s();
    let options = PlantOptions {
        joint_friction: false,
        ..PlantOptions::default()
    };
    let plant = Plant::new(arm.clone(), Integrator::default(), options);
    let cut = PeriodCut {
        sub_steps: 1,
        chunks: 1,
        chunk_s: period_s,
    };
    let initial = PlantState::at_rest(&**arm, start_rad);
    let mut simulated = SimulatedArm::new(plant, initial, None, cut, period_s).unwrap();
    let mut volts = vec![0.0; arm.dims().joints];
    controller.reset(simulated.read(), reference);
    for k in 0..(duration_s / period_s).round() as usize {
        simulated.set_time(k as f64 * period_s);
        controller.update(simulated.read(), reference, &mut volts);
        simulated.write(&volts);
        simulated.advance_period(&mut |_, _, _| {}).unwrap();
    }
    simulated.state().clone()
}
