//! The loop's own cost per cycle (issue 14 §6: ≤ 1 µs in-process beyond
//! the controller): 10 000 cycles on the simulated clock against a backend
//! that does nothing and a controller that writes zeros, with the thesis
//! arm's sizes (3 joints, 4 accelerometer channels, 4 A/D samples each per
//! period, so the conditioning and the monitor do their full work); beside
//! it the same loop with PD and GS-LQR on the simulated arm (the plant's
//! integration dominates).

use flexarm_control::controllers::{ControllerChoice, Designs};
use flexarm_control::shaping::command::Shaping;
use flexarm_control::{Controller, JointReference, Measurement};
use flexarm_model::motion::Reference;
use flexarm_model::robots;
use flexarm_rt::hardware::{ArmHardware, HardwareError};
use flexarm_rt::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_rt::runtime::{Controllers, LoopChannels, LoopSettings, run_loop};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use std::sync::Arc;

fn main() {
    divan::main();
}

const CYCLES: usize = 10_000;

/// A backend that answers at once: the encoders at the reference's start,
/// noise-like A/D counts (so the monitor sees a live sensor).
struct Null {
    info: HardwareInfo,
    angles: Vec<f64>,
    tick: u64,
}

impl ArmHardware for Null {
    fn info(&self) -> &HardwareInfo {
        &self.info
    }
    fn configure(&mut self) -> Result<(), HardwareError> {
        Ok(())
    }
    fn activate(&mut self) -> Result<(), HardwareError> {
        Ok(())
    }
    fn deactivate(&mut self) -> Result<(), HardwareError> {
        Ok(())
    }
    fn read(&mut self, inputs: &mut RawInputs) -> Result<(), HardwareError> {
        inputs.time_s = self.tick as f64 * self.info.period_s;
        inputs.sequence = self.tick;
        inputs.encoder_counts.copy_from_slice(&self.angles);
        for (k, c) in inputs.accelerometer_counts.iter_mut().enumerate() {
            *c = ((self.tick as usize * 7 + k * 13) % 5) as f64 * 1e-3;
        }
        Ok(())
    }
    fn write(&mut self, _outputs: &RawOutputs) -> Result<(), HardwareError> {
        self.tick += 1;
        Ok(())
    }
}

struct Zero;

impl Controller for Zero {
    fn name(&self) -> &str {
        "zero"
    }
    fn sample_period_s(&self) -> f64 {
        1e-3
    }
    fn joint_count(&self) -> usize {
        3
    }
    fn tip_channel_count(&self) -> usize {
        4
    }
    fn reset(&mut self, _: &Measurement, _: &JointReference) {}
    fn update(&mut self, _: &Measurement, _: &JointReference, volts_v: &mut [f64]) {
        volts_v.fill(0.0);
    }
}

fn settings(period_s: f64) -> LoopSettings {
    LoopSettings {
        duration_s: CYCLES as f64 * period_s,
        homing_speed_rad_s: None,
        ..LoopSettings::default()
    }
}

fn go(hardware: &mut dyn ArmHardware, controllers: &mut Controllers, reference: &Reference, period_s: f64) {
    let (frames_in, _frames) = rtrb::RingBuffer::new(CYCLES + 8);
    let (events_in, _events) = rtrb::RingBuffer::new(64);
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
        &settings(period_s),
        &mut channels,
    )
    .expect("runs");
    assert_eq!(outcome.cycles as usize, CYCLES + 1);
}

#[divan::bench(sample_count = 20)]
fn loop_alone_per_10000_cycles(bencher: divan::Bencher) {
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    let angles = reference.initial_angles_rad().to_vec();
    bencher
        .counter(divan::counter::ItemsCount::new(CYCLES))
        .with_inputs(|| {
            let info = HardwareInfo {
                name: "null".into(),
                joints: 3,
                accelerometer_channels: 4,
                accelerometer_samples_per_period: 4,
                encoder_rad_per_count: vec![0.0; 3],
                accelerometer_adc: Converter::Ideal,
                dac: Converter::Ideal,
                voltage_limit_v: vec![10.0; 3],
                joint_range_rad: vec![(-10.0, 10.0); 3],
                period_s: 1e-3,
                accelerometer_rest_m_s2: Some(vec![0.0; 4]),
            };
            let hardware = Null {
                info,
                angles: angles.clone(),
                tick: 0,
            };
            let controllers = Controllers {
                main: Box::new(Zero),
                fallback: Box::new(Zero),
            };
            (hardware, controllers)
        })
        .bench_local_values(|(mut hardware, mut controllers)| {
            go(&mut hardware, &mut controllers, &reference, 1e-3)
        });
}

#[divan::bench(args = ["pd", "gs-lqr"], sample_count = 5)]
fn on_the_simulated_arm_per_10000_cycles(bencher: divan::Bencher, controller: &str) {
    let choice = ControllerChoice::from_key(controller).expect("a controller");
    let designs = Designs::new(&robots::thesis());
    let arm = Arc::clone(designs.arm());
    let reference = Reference::Trajectory(flexarm_model::trajectory::standard_manoeuvre());
    bencher
        .counter(divan::counter::ItemsCount::new(CYCLES))
        .with_inputs(|| {
            let main = choice.build(&designs).expect("builds");
            let period_s = main.sample_period_s();
            let plant = Plant::new(
                Arc::clone(&arm),
                Integrator::Rk4 { step_s: 1e-4 },
                PlantOptions::default(),
            );
            let initial = PlantState::at_rest(&*arm, reference.initial_angles_rad());
            let sensors = choice.uses_accelerometers().then(AccelerometerConfig::default);
            let hardware =
                SimulatedHardware::new(plant, initial, sensors, period_s, SimulatedBoards::default())
                    .expect("boards");
            let controllers = Controllers {
                main,
                fallback: ControllerChoice::fallback_pd(&designs, period_s).expect("pd"),
            };
            (hardware, controllers, period_s)
        })
        .bench_local_values(|(mut hardware, mut controllers, period_s)| {
            go(&mut hardware, &mut controllers, &reference, period_s)
        });
}
