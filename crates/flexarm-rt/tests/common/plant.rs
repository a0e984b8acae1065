//! Shared by the remote-plant tests: the thesis arm, the settings both
//! runs use, the outputs of a cycle, and the same arm driven in-process.

use flexarm_model::ArmModel;
use flexarm_rt::hardware::ArmHardware;
use flexarm_rt::io::{Converter, HardwareInfo, RawInputs, RawOutputs};
use flexarm_rt::remote::{PlantServer, PlantSettings, RunningServer, ServerConfig};
use flexarm_rt::sim_hardware::{SimulatedBoards, SimulatedHardware};
use flexarm_sim::plant::{Integrator, Plant, PlantOptions, PlantState};
use flexarm_sim::sensors::AccelerometerConfig;
use std::sync::Arc;

pub fn thesis_arm() -> Arc<dyn ArmModel> {
    flexarm_model::robots::embedded_arm("thesis").unwrap().unwrap()
}

pub const INITIAL_RAD: [f64; 3] = [0.0, 0.3, -0.4];

/// A 1 kHz controller with the thesis' accelerometers (4 samples a period), ideal converters.
pub fn settings() -> PlantSettings {
    PlantSettings {
        period_s: 1e-3,
        accelerometers: Some(AccelerometerConfig::default()),
        accelerometer_adc: Converter::Ideal,
        dac: Converter::Ideal,
        initial_angles_rad: INITIAL_RAD.to_vec(),
    }
}

/// The arm a server builds for `settings`, built here in-process.
pub fn direct(settings: &PlantSettings) -> SimulatedHardware {
    let arm = thesis_arm();
    let plant = Plant::new(
        arm.clone(),
        Integrator::Rk4 { step_s: 1e-4 },
        PlantOptions::default(),
    );
    let initial = PlantState::at_rest(&*arm, &settings.initial_angles_rad);
    let boards = SimulatedBoards {
        accelerometer_adc: settings.accelerometer_adc,
        dac: settings.dac,
        ..SimulatedBoards::default()
    };
    SimulatedHardware::new(plant, initial, settings.accelerometers, settings.period_s, boards).unwrap()
}

/// A server on its own thread with a watchdog of `watchdog_timeout_s`.
pub fn serve(watchdog_timeout_s: f64) -> RunningServer {
    serve_with(ServerConfig {
        watchdog_timeout_s,
        ..ServerConfig::default()
    })
}

/// A server on its own thread simulating as `config` says.
pub fn serve_with(config: ServerConfig) -> RunningServer {
    PlantServer::bind("127.0.0.1:0", thesis_arm(), config)
        .unwrap()
        .spawn()
        .unwrap()
}

/// Cycle `k`'s outputs: sines of `amplitude_v` on every joint, brakes
/// released, amplifiers on, the heartbeat toggling.
pub fn outputs_of(info: &HardwareInfo, k: u64, amplitude_v: f64, outputs: &mut RawOutputs) {
    outputs.sequence = k + 1;
    outputs.heartbeat = k % 2;
    for j in 0..info.joints {
        let t = k as f64 * info.period_s;
        outputs.dac_counts[j] = info.dac.to_counts(amplitude_v * (7.0 * t + j as f64).sin());
    }
    outputs.brakes_engaged.fill(false);
    outputs.amplifiers_enabled.fill(true);
}

/// Runs `cycles` cycles (read, then write cycle k's outputs) and returns
/// every read, configure and activate done.
pub fn run(hardware: &mut dyn ArmHardware, cycles: u64) -> Vec<RawInputs> {
    hardware.configure().unwrap();
    hardware.activate().unwrap();
    let info = hardware.info().clone();
    let mut inputs = RawInputs::sized(&info);
    let mut outputs = RawOutputs::safe(&info);
    let mut reads = Vec::new();
    for k in 0..cycles {
        hardware.read(&mut inputs).unwrap();
        reads.push(inputs.clone());
        outputs_of(&info, k, 3.0, &mut outputs);
        hardware.write(&outputs).unwrap();
    }
    hardware.read(&mut inputs).unwrap();
    reads.push(inputs);
    reads
}

/// Every field of every read as bits: equal when the runs are bit-for-bit equal.
pub fn bits(reads: &[RawInputs]) -> Vec<Vec<u64>> {
    reads
        .iter()
        .map(|r| {
            let mut v = vec![r.time_s.to_bits(), r.sequence];
            v.extend(r.encoder_counts.iter().map(|c| c.to_bits()));
            v.extend(r.encoder_cable_ok.iter().map(|&b| u64::from(b)));
            v.extend(r.accelerometer_counts.iter().map(|c| c.to_bits()));
            v.extend(r.watchdog_tripped.iter().map(|&b| u64::from(b)));
            v
        })
        .collect()
}
